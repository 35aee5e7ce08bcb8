#!/usr/bin/env python3
"""Independent check of `flowguide ftle`: FTLE at sample nodes from scipy's DOP853 at
rtol = atol = 1e-12 (the node and its four grid neighbours, central differences as flowguide
does), against the field flowguide wrote. Prints the differences at interior nodes off the
ridges (sigma gradient below its median) and on them, and the symmetry
FTLE_bwd(x, y) = FTLE_fwd(2 - x, 1 - y) at t0 = 0.

Usage: ftle_reference.py FIELD_BOTH.npy --t0 0 --duration 15 [--samples 40]
(FIELD_BOTH.npy from `flowguide ftle --both`, shape (2, ny, nx), on the whole domain)
"""
import argparse
import math

import numpy as np
from scipy.integrate import solve_ivp

A, EPS, OM = 0.1, 0.25, 2 * math.pi / 10


def v(t, p):
    x, y = p
    s = math.sin(OM * t)
    a, b = EPS * s, 1 - 2 * EPS * s
    f = a * x * x + b * x
    df = 2 * a * x + b
    return [-math.pi * A * math.sin(math.pi * f) * math.cos(math.pi * y),
            math.pi * A * math.cos(math.pi * f) * math.sin(math.pi * y) * df]


def advect(x, y, t0, T):
    r = solve_ivp(v, (t0, t0 + T), [x, y], method="DOP853", rtol=1e-12, atol=1e-12)
    return r.y[:, -1]


def ftle_at(i, j, nx, ny, t0, T):
    hx, hy = 2.0 / (nx - 1), 1.0 / (ny - 1)
    xe = advect((i + 1) * hx, j * hy, t0, T)
    xw = advect((i - 1) * hx, j * hy, t0, T)
    yn = advect(i * hx, (j + 1) * hy, t0, T)
    ys = advect(i * hx, (j - 1) * hy, t0, T)
    F = np.array([[(xe[0] - xw[0]) / (2 * hx), (yn[0] - ys[0]) / (2 * hy)],
                  [(xe[1] - xw[1]) / (2 * hx), (yn[1] - ys[1]) / (2 * hy)]])
    lam = np.linalg.eigvalsh(F.T @ F).max()
    return 0.5 * math.log(lam) / abs(T)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("field")
    ap.add_argument("--t0", type=float, default=0.0)
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--samples", type=int, default=40)
    a = ap.parse_args()
    both = np.load(a.field)
    fwd, bwd = both[0], both[1]
    ny, nx = fwd.shape
    gy, gx = np.gradient(fwd)
    g = np.hypot(gx, gy)
    calm = g < np.median(g)
    rng = np.random.default_rng(7)
    off, on = [], []
    for _ in range(a.samples):
        i, j = int(rng.integers(2, nx - 2)), int(rng.integers(2, ny - 2))
        d = abs(ftle_at(i, j, nx, ny, a.t0, a.duration) - fwd[j, i])
        (off if calm[j, i] else on).append(d)
    print(f"grid {nx} x {ny}, t0 = {a.t0}, T = {a.duration}, {a.samples} random interior nodes")
    if off:
        print(f"off the ridges: {len(off)} nodes, max |ours - DOP853| = {max(off):.2e}")
    if on:
        print(f"on the ridges:  {len(on)} nodes, max |ours - DOP853| = {max(on):.2e}")
    sym = np.abs(bwd - fwd[::-1, ::-1])
    print(f"symmetry |bwd(x, y) - fwd(2 - x, 1 - y)|: max {sym.max():.2e}, interior max {sym[1:-1, 1:-1].max():.2e}")
    print(f"field max: {fwd.max():.4f} (interior {fwd[1:-1, 1:-1].max():.4f})")


if __name__ == "__main__":
    main()

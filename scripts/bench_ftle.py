#!/usr/bin/env python3
"""Driver of scripts/bench-ftle: times one 1001 x 501 double-gyre FTLE field (t0 = 0, T = 15)
from flowguide (the CLI, whole process: advection, FTLE, .npy write) and from numbacs 0.2.0
(flow map by DOP853 at its default tolerances, then ftle_grid_2D; first call with JIT, then
warm), and compares the two fields at interior nodes."""
import argparse
import os
import subprocess
import tempfile
import time

import numpy as np
from numbacs.diagnostics import ftle_grid_2D
from numbacs.flows import get_predefined_flow
from numbacs.integration import flowmap_grid_2D

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "flowguide")
NX, NY, T0, T = 1001, 501, 0.0, 15.0


def ours():
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "f.npy")
        c = time.perf_counter()
        subprocess.run([BIN, "ftle", "--t0", str(T0), "--duration", str(T), "--nx", str(NX),
                        "--ny", str(NY), "--out", out], check=True, stdout=subprocess.DEVNULL)
        dt = time.perf_counter() - c
        return dt, np.load(out)


def numbacs():
    funcptr, params, domain = get_predefined_flow("double_gyre", int_direction=1.0)
    x = np.linspace(0.0, 2.0, NX)
    y = np.linspace(0.0, 1.0, NY)
    c = time.perf_counter()
    fm = flowmap_grid_2D(funcptr, T0, T, x, y, params)
    f = ftle_grid_2D(fm, T, x[1] - x[0], y[1] - y[0])
    return time.perf_counter() - c, f.T  # numbacs is (nx, ny); ours (ny, nx)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    print(f"double gyre FTLE, {NX} x {NY}, t0 = {T0}, T = {T}; {os.cpu_count()} cores\n")
    nb_first, nb_field = numbacs()
    nb = [numbacs()[0] for _ in range(a.repeat)]
    fg = []
    for _ in range(a.repeat):
        dt, field = ours()
        fg.append(dt)
    diff = np.abs(field[1:-1, 1:-1] - nb_field[1:-1, 1:-1])
    print("| tool | time (s) |")
    print("|---|---|")
    print(f"| numbacs 0.2.0, first call (JIT) | {nb_first:.2f} |")
    print(f"| numbacs 0.2.0, warm (best of {a.repeat}) | {min(nb):.2f} |")
    print(f"| flowguide ftle, whole process (best of {a.repeat}) | {min(fg):.3f} |")
    print(f"\nwarm numbacs / flowguide: {min(nb) / min(fg):.1f}x; with JIT: {nb_first / min(fg):.1f}x")
    print(f"interior |flowguide - numbacs|: median {np.median(diff):.1e}, 99th pct {np.percentile(diff, 99):.1e}, "
          f"max {diff.max():.1e} (numbacs integrates at rtol 1e-6)")
    print(f"interior max sigma: flowguide {field[1:-1, 1:-1].max():.4f}, numbacs {nb_field[1:-1, 1:-1].max():.4f}")


if __name__ == "__main__":
    main()

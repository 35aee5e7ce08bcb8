#!/usr/bin/env python3
"""Driver of scripts/bench-ftle: times one 1001 x 501 double-gyre FTLE field (t0 = 0, T = 15)
from flowguide (the CLI, whole process: advection, FTLE, .npy write) and from numbacs 0.2.0
(flow map by DOP853 at its default tolerances, then ftle_grid_2D; first call with JIT, then
warm), and compares the two fields at interior nodes.

With `--gridded H`: the gyre exported by `flowguide flow export` at spacing H (frame step
0.05, float32, model times 0..20) and the same file given to both: `flowguide ftle --flow`
(Catmull-Rom) and numbacs' gridded flow (`get_interp_arrays_2D`: its cubic spline of the
file's nodes, read here with netCDF4, then the same flow map and ftle_grid_2D)."""
import argparse
import os
import subprocess
import tempfile
import time

import numpy as np
from numbacs.diagnostics import ftle_grid_2D
from numbacs.flows import get_flow_2D, get_interp_arrays_2D, get_predefined_flow
from numbacs.integration import flowmap_grid_2D

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")),
                   os.environ.get("FLOWGUIDE_BIN_PROFILE", "release"), "flowguide")
NX, NY, T0, T = 1001, 501, 0.0, 15.0
# flowguide's default [frames] (crates/core/src/frames.rs): the exported file is in metres and
# seconds, 100 m and 80 s to the model unit.
LEN_M, TIME_S = 100.0, 80.0


def ours(flow=None):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "f.npy")
        c = time.perf_counter()
        subprocess.run([BIN, "ftle", "--t0", str(T0), "--duration", str(T), "--nx", str(NX),
                        "--ny", str(NY), "--out", out, *(["--flow", flow] if flow else [])],
                       check=True, stdout=subprocess.DEVNULL)
        dt = time.perf_counter() - c
        return dt, np.load(out)


def export(h, path):
    subprocess.run([BIN, "flow", "export", "--spacing", str(h), "--t-range", "0,20", "--t-step",
                    "0.05", "--out", path], check=True, stdout=subprocess.DEVNULL)


def gridded_flow(path):
    """numbacs' cubic-spline flow of the file's nodes, in model units."""
    import netCDF4

    with netCDF4.Dataset(path) as f:
        t = f["time"][:].filled() / TIME_S
        x = f["x"][:].filled() / LEN_M
        y = f["y"][:].filled() / LEN_M
        # (time, y, x) in m/s -> numbacs' (time, x, y) in model units
        # (numbacs' spline prefilter needs C-contiguous arrays)
        u, v = (np.ascontiguousarray(
            np.asarray(f[n][:].filled(np.nan), float).transpose(0, 2, 1) * TIME_S / LEN_M)
            for n in ("u", "v"))
    assert np.isfinite(u).all() and np.isfinite(v).all()
    grid_vel, cu, cv = get_interp_arrays_2D(t, x, y, u, v)
    # The callback reads the coefficient arrays in place: they are returned to stay alive.
    return get_flow_2D(grid_vel, cu, cv), np.array([1.0]), (cu, cv)


def numbacs(flow=None):
    if flow is None:
        funcptr, params, domain = get_predefined_flow("double_gyre", int_direction=1.0)
    else:
        funcptr, params, _ = flow
    x = np.linspace(0.0, 2.0, NX)
    y = np.linspace(0.0, 1.0, NY)
    c = time.perf_counter()
    fm = flowmap_grid_2D(funcptr, T0, T, x, y, params)
    f = ftle_grid_2D(fm, T, x[1] - x[0], y[1] - y[0])
    return time.perf_counter() - c, f.T  # numbacs is (nx, ny); ours (ny, nx)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--gridded", type=float, metavar="H",
                    help="both on the gyre exported at spacing H (model units)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        nc, flow = None, None
        what = "double gyre"
        if a.gridded:
            nc = os.path.join(d, "gyre.nc")
            export(a.gridded, nc)
            c = time.perf_counter()
            flow = gridded_flow(nc)
            what = (f"gridded double gyre (spacing {a.gridded}, frame step 0.05, "
                    f"{os.path.getsize(nc) / 1e6:.0f} MB; numbacs read + spline "
                    f"{time.perf_counter() - c:.2f} s, not in its times below)")
        print(f"{what} FTLE, {NX} x {NY}, t0 = {T0}, T = {T}; {os.cpu_count()} cores\n")
        nb_first, nb_field = numbacs(flow)
        nb = [numbacs(flow)[0] for _ in range(a.repeat)]
        fg = []
        for _ in range(a.repeat):
            dt, field = ours(nc)
            fg.append(dt)
    diff = np.abs(field[1:-1, 1:-1] - nb_field[1:-1, 1:-1])
    nan = int(np.isnan(diff).sum())
    diff = diff[np.isfinite(diff)]
    print("| tool | time (s) |")
    print("|---|---|")
    print(f"| numbacs 0.2.0, first call (JIT) | {nb_first:.2f} |")
    print(f"| numbacs 0.2.0, warm (best of {a.repeat}) | {min(nb):.2f} |")
    print(f"| flowguide ftle, whole process (best of {a.repeat}) | {min(fg):.3f} |")
    print(f"\nwarm numbacs / flowguide: {min(nb) / min(fg):.1f}x; with JIT: {nb_first / min(fg):.1f}x")
    print(f"interior |flowguide - numbacs|: median {np.median(diff):.1e}, 99th pct {np.percentile(diff, 99):.1e}, "
          f"max {diff.max():.1e} (numbacs integrates at rtol 1e-6); {nan} interior nodes NaN")
    print(f"interior max sigma: flowguide {np.nanmax(field[1:-1, 1:-1]):.4f}, numbacs {nb_field[1:-1, 1:-1].max():.4f}")


if __name__ == "__main__":
    main()

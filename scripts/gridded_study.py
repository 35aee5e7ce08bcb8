#!/usr/bin/env python3
"""The gridded flow against the analytic double gyre it was exported from, and at scale.

convergence: the gyre exported at spacings 0.04, 0.02, 0.01 (frame step 0.05, float32) and
read back; closed-loop j_total at T_H = 4, R/Q = 2, 3, 5 and the FTLE field at 1001 x 501,
T = 15, against the analytic flow; the observed orders.
scale: a synthetic Gulf-sized file (1000 x 800 x 120, HYCOM layout), a 24-hour run planned on
it under /usr/bin/time -v: peak memory, solve times, the file's size.

Usage: scripts/gridded_study.py [convergence|scale|all] [--spacings 0.04,0.02,0.01]
(after `cargo build --release --workspace`; FLOWGUIDE_BIN_PROFILE=ci for the `ci` profile's
binaries). Each step is logged to stderr with its elapsed time as it ends.
"""

import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROFILE = os.environ.get("FLOWGUIDE_BIN_PROFILE", "release")
BIN = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / PROFILE / "flowguide"
START = time.time()


def log(msg):
    print(f"[{time.time() - START:7.0f} s] {msg}", file=sys.stderr, flush=True)


def fg(*args, timed=False):
    cmd = [str(BIN), *map(str, args)]
    if timed:
        cmd = ["/usr/bin/time", "-v", *cmd]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: {p.stderr}")
    dt = time.time() - t0
    log(f"{' '.join(map(str, args[:2]))} ... {dt:.1f} s")
    return p, dt


def j_total(path):
    return json.loads(Path(path).read_text())["summary"]["j_total"]


def convergence(tmp, spacings):
    rqs = [2.0, 3.0, 5.0]
    ref = {}
    for rq in rqs:
        out = tmp / f"analytic-{rq}.json"
        fg("simulate", "--config", ROOT / "config/paper.toml", "--r-over-q", rq, "--no-timing", "--out", out)
        ref[rq] = j_total(out)
    fa = tmp / "ftle-analytic.npy"
    _, ta = fg("ftle", "--t0", 0, "--duration", 15, "--out", fa)
    sa = np.load(fa)
    rows = []
    for h in spacings:
        nc = tmp / f"gyre-{h}.nc"
        fg("flow", "export", "--spacing", h, "--t-range", "0,85", "--t-step", 0.05, "--out", nc)
        size = nc.stat().st_size
        # The paper's config on the exported file; no keep-out cost (the gyre has no land,
        # and the analytic run has none at its walls).
        cfg = tmp / f"gyre-{h}.toml"
        cfg.write_text(f'[flow]\nkind = "gridded"\nfile = "{nc}"\nland_weight = 0.0\n')
        js = {}
        for rq in rqs:
            out = tmp / f"gridded-{h}-{rq}.json"
            fg("simulate", "--config", cfg, "--r-over-q", rq, "--no-timing", "--out", out)
            js[rq] = j_total(out)
        f = tmp / f"ftle-{h}.npy"
        _, tg = fg("ftle", "--flow", nc, "--t0", 0, "--duration", 15, "--out", f)
        s = np.load(f)
        nan = int(np.isnan(s).sum())
        d = np.abs(s - sa)
        rows.append({
            "h": h,
            "file_mb": size / 1e6,
            "j_total": js,
            "j_err": {rq: abs(js[rq] - ref[rq]) for rq in rqs},
            "ftle_max_err": float(np.nanmax(d)),
            "ftle_mean_err": float(np.nanmean(d)),
            "ftle_nan": nan,
            "ftle_s": tg,
        })
    print("analytic j_total:", {rq: round(ref[rq], 6) for rq in rqs}, f"; FTLE 1001x501 T=15 {ta:.2f} s")
    print("| h | file MB | " + " | ".join(f"j_total R/Q={rq} (err)" for rq in rqs) + " | FTLE max err | FTLE mean err | NaN nodes | FTLE s |")
    print("|---|---|" + "---|" * len(rqs) + "---|---|---|---|")
    for r in rows:
        js = " | ".join(f"{r['j_total'][rq]:.6f} ({r['j_err'][rq]:.2e})" for rq in rqs)
        print(f"| {r['h']} | {r['file_mb']:.0f} | {js} | {r['ftle_max_err']:.2e} | {r['ftle_mean_err']:.2e} | {r['ftle_nan']} | {r['ftle_s']:.2f} |")
    for a, b in zip(rows, rows[1:]):
        order = lambda x, y: math.log2(x / y) if x > 0 and y > 0 else float("nan")
        js = ", ".join(f"R/Q={rq}: {order(a['j_err'][rq], b['j_err'][rq]):.2f}" for rq in rqs)
        print(f"order {a['h']} -> {b['h']}: j_total {js}; FTLE mean {order(a['ftle_mean_err'], b['ftle_mean_err']):.2f}")


def scale(tmp):
    nc = tmp / "gulf-big.nc"
    _, tw = fg("flow", "synth", "--nx", 1000, "--ny", 800, "--frames", 120, "--depths", "0", "--out", nc)
    size = nc.stat().st_size
    cfg = tmp / "gulf.toml"
    cfg.write_text((ROOT / "config/gulf-synthetic.toml").read_text().replace("out/gulf.nc", str(nc)))
    out = tmp / "gulf-run.json"
    p, tr = fg("simulate", "--config", cfg, "--duration", 24, "--out", out, timed=True)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
    doc = json.loads(out.read_text())
    s = doc["summary"]
    print(f"file {nc.name}: 1000 x 800 x 120 frames, {size / 1e6:.0f} MB (written in {tw:.0f} s)")
    print(f"24 h run (240 steps, T_H = 4 h): wall {tr:.1f} s, peak RSS {int(rss.group(1)) / 1024:.0f} MB, "
          f"solve ms median {s['solve_ms']['median']:.2f} p95 {s['solve_ms']['p95']:.2f} max {s['solve_ms']['max']:.2f}, "
          f"fallbacks {s['fallbacks']}, end {doc.get('end', 'completed')}")


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("what", nargs="?", default="all", choices=["convergence", "scale", "all"])
    ap.add_argument("--spacings", default="0.04,0.02,0.01")
    a = ap.parse_args()
    what = a.what
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        if what in ("convergence", "all"):
            convergence(d, [float(h) for h in a.spacings.split(",")])
        if what in ("scale", "all"):
            scale(d)

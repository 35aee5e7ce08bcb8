#!/usr/bin/env python3
"""Driver of scripts/bench-sweep: the seed's sweep (T_H = 0.5..10 by 0.5, R = 10^(0.04k - 2),
k = 0..99, 800 steps each) sampled at one point per chosen horizon, run side by side through
`flowguide simulate` and the CasADi + IPOPT reference (scripts/mpc_ipopt.py), one process at a
time. Prints a markdown table of wall-clock seconds per closed-loop run and the extrapolation
of each to the whole 2000-run sweep (mean over the sample x 2000 runs / 2 cores)."""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "flowguide")


def timed(cmd):
    t = time.perf_counter()
    r = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return time.perf_counter() - t, r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--horizons", default="0.5,1.5,2.5,3.5,4.5,5.5,6.5,7.5,8.5,9.5",
                    help="comma-separated horizons of the sample (one R value each)")
    args = ap.parse_args()
    hs = [float(h) for h in args.horizons.split(",")]
    rows, ours_t, ref_t = [], [], []
    for i, th in enumerate(hs):
        k = (37 * i + 11) % 100  # spread the R values over the grid
        rq = 10 ** (0.04 * k - 2)
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "run.json")
            t_ours, _ = timed([BIN, "simulate", "--horizon", str(th), "--r-over-q", repr(rq),
                               "--out", out])
            with open(out) as f:
                j_ours = json.load(f)["summary"]["j_total"]
        t_ref, text = timed([sys.executable, os.path.join(ROOT, "scripts", "mpc_ipopt.py"),
                             "--horizon", str(th), "--r-over-q", repr(rq)])
        j_ref = json.loads(text)["j_total"]
        ours_t.append(t_ours)
        ref_t.append(t_ref)
        rows.append((th, rq, t_ours, t_ref, j_ours, j_ref))
        print(f"T_H {th} R/Q {rq:.4g}: flowguide {t_ours:.2f} s, IPOPT {t_ref:.1f} s",
              file=sys.stderr, flush=True)
    print("| T_H | R/Q | flowguide s/run | CasADi+IPOPT s/run | ratio | j_total ours | j_total IPOPT |")
    print("|---|---|---|---|---|---|---|")
    for th, rq, a, b, ja, jb in rows:
        print(f"| {th} | {rq:.4g} | {a:.3f} | {b:.2f} | {b / a:.0f}x | {ja:.4f} | {jb:.4f} |")
    mo, mr = sum(ours_t) / len(ours_t), sum(ref_t) / len(ref_t)
    print()
    print(f"mean per run: flowguide {mo:.3f} s, IPOPT {mr:.2f} s ({mr / mo:.0f}x)")
    print(f"2000 runs on 2 cores, extrapolated: flowguide {2000 * mo / 2 / 60:.1f} min, "
          f"IPOPT {2000 * mr / 2 / 3600:.1f} h")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Driver of scripts/bench-series: times `flowguide ftle --frames K` directly and with each
composition scheme (whole processes, one after the other on the same machine, best of
--repeat: the host is shared and noisy), then compares
every composed frame with the direct one: the distribution of |sigma_composed - sigma_direct|,
the same away from the ridges (more than 3 nodes from where the direct sigma exceeds half its
maximum), and how well the ridge regions (sigma > half the maximum) overlap (intersection over
union)."""
import argparse
import os
import subprocess
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "flowguide")
NX, NY = 501, 251
NEAR = 3  # nodes: "on a ridge" is within this many nodes of sigma > max / 2


def run(out, frames, duration, extra):
    cmd = [BIN, "ftle", "--t0", "0", "--duration", str(duration), "--nx", str(NX), "--ny", str(NY),
           "--frames", str(frames), "--frame-step", "0.1", "--out", out] + extra
    c = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - c


def near_ridges(direct):
    ridge = direct > 0.5 * direct.max()
    near = np.zeros_like(ridge)
    for dj in range(-NEAR, NEAR + 1):
        for di in range(-NEAR, NEAR + 1):
            near |= np.roll(np.roll(ridge, dj, 0), di, 1)
    return ridge, near


def compare(comp, direct):
    e = np.abs(comp - direct)
    rows = []
    for k in range(direct.shape[0]):
        ridge, near = near_ridges(direct[k])
        cr = comp[k] > 0.5 * direct[k].max()
        rows.append((np.median(e[k]), np.percentile(e[k], 95), np.percentile(e[k], 99), e[k].max(),
                     np.percentile(e[k][~near], 99), e[k][~near].max(),
                     (cr & ridge).sum() / max((cr | ridge).sum(), 1), np.isfinite(comp[k]).all()))
    return np.array(rows, dtype=float)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    print(f"double gyre FTLE series: {a.frames} frames, frame step 0.1, T = {a.duration}, "
          f"{NX} x {NY}; {os.cpu_count()} cores\n")
    with tempfile.TemporaryDirectory() as d:
        runs = [("direct (`--frames`)", []),
                ("`--compose` (slide, anchors every 50)", ["--compose"]),
                ("`--compose --anchor-every 100`", ["--compose", "--anchor-every", "100"]),
                ("`--compose --slide-tol 1e-3`", ["--compose", "--slide-tol", "1e-3"]),
                ("`--compose doubling`", ["--compose", "doubling"])]
        times, fields = [], []
        for i, (_, extra) in enumerate(runs):
            out = os.path.join(d, f"{i}.npy")
            times.append(min(run(out, a.frames, a.duration, extra) for _ in range(a.repeat)))
            fields.append(np.load(out))
        print(f"| scheme | time (s), best of {a.repeat} | direct / this |")
        print("|---|---|---|")
        for (name, _), t in zip(runs, times):
            print(f"| {name} | {t:.2f} | {times[0] / t:.1f}x |")
        print("\n|sigma - direct| over all frames (per-frame statistics: median over frames / worst frame)\n")
        print("| scheme | median | 95th pct | 99th pct | max | off-ridge 99th pct | off-ridge max | ridge IoU | all finite |")
        print("|---|---|---|---|---|---|---|---|---|")
        for (name, _), f in zip(runs[1:], fields[1:]):
            s = compare(f, fields[0])
            med, worst = np.median(s, axis=0), s.max(axis=0)
            iou_worst = s[:, 6].min()
            cells = [f"{med[c]:.1e} / {worst[c]:.1e}" for c in range(6)]
            print(f"| {name} | " + " | ".join(cells) + f" | {med[6]:.3f} / {iou_worst:.3f} | {bool(s[:, 7].all())} |")


if __name__ == "__main__":
    main()

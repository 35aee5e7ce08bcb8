#!/usr/bin/env python3
"""Driver of scripts/bench-series: times `flowguide ftle --frames K` directly and with each
composition scheme (whole processes, one after the other on the same machine, best of
--repeat: the host is shared and noisy), then compares
every composed frame with the direct one: |sigma_composed - sigma_direct| over all nodes of all
frames (largest, 99th percentile, fraction above 1e-2), the 99th percentile away from the
ridges (more than 3 nodes from where the direct sigma exceeds half its maximum), and how well
the ridge regions (sigma > half the maximum) overlap (intersection over union, worst frame)."""
import argparse
import os
import subprocess
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(os.environ.get("CARGO_TARGET_DIR") or os.path.join(ROOT, "target"), "release", "flowguide")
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


BIG = 1e-2  # an error above this is "off" (a few percent of the field's maximum, 0.44)


def compare(comp, direct):
    e = np.abs(comp - direct)
    off, iou = [], []
    for k in range(direct.shape[0]):
        ridge, near = near_ridges(direct[k])
        cr = comp[k] > 0.5 * direct[k].max()
        off.append(e[k][~near])
        iou.append((cr & ridge).sum() / max((cr | ridge).sum(), 1))
    off = np.concatenate(off)
    return (e.max(), np.percentile(e, 99), (e > BIG).mean(), np.percentile(off, 99), min(iou),
            bool(np.isfinite(comp).all()))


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
                ("`--compose` (the default: slide, anchors every 50, `--slide-tol 1e-4`)", ["--compose"]),
                ("`--compose --slide-tol 3e-4`", ["--compose", "--slide-tol", "3e-4"]),
                ("`--compose --slide-tol 1e-3`", ["--compose", "--slide-tol", "1e-3"]),
                ("`--compose --slide-tol off`", ["--compose", "--slide-tol", "off"]),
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
        print(f"\n|sigma - direct| over all nodes of all {a.frames} frames\n")
        print(f"| scheme | direct / this | max | 99th pct | nodes above {BIG:g} | off-ridge 99th pct | ridge IoU (worst frame) | all finite |")
        print("|---|---|---|---|---|---|---|---|")
        for (name, _), f, t in zip(runs[1:], fields[1:], times[1:]):
            mx, p99, big, off99, iou, fin = compare(f, fields[0])
            print(f"| {name} | {times[0] / t:.1f}x | {mx:.2e} | {p99:.1e} | {100 * big:.2f}% | {off99:.1e} | {iou:.3f} | {fin} |")


if __name__ == "__main__":
    main()

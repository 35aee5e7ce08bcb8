#!/usr/bin/env python3
"""One run in a wrong forecast: the forecast's true error at the vehicle (truth minus
forecast) against the guidance's on-line estimate, along the track.

Reads the records of `flowguide simulate --out RUN.json` (its `trajectory`) or of
`flowguide-mission --out DIR` (DIR/track.json) run with a `[plant_flow]` and
`mpc.correction.mode = "bias"`; prints how far the estimate is from the error and draws
the track and both components against time. Usage:

  scripts/forecast_run.py out/mission/track.json --png docs/figures/forecast-mission.png
"""
import argparse
import json
import math
import statistics


def records(path):
    with open(path) as f:
        doc = json.load(f)
    recs = doc["trajectory"] if isinstance(doc, dict) else doc
    recs = [r for r in recs if r.get("forecast") and r.get("correction")]
    if not recs:
        raise SystemExit(f"{path}: no step has both `forecast` and `correction` "
                         "(run with [plant_flow] and mpc.correction.mode = \"bias\")")
    return recs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("track")
    ap.add_argument("--png")
    a = ap.parse_args()
    recs = records(a.track)
    t = [r["t"] - recs[0]["t"] for r in recs]
    err = [(r["vx"] - r["forecast"][0], r["vy"] - r["forecast"][1]) for r in recs]
    est = [tuple(r["correction"]) for r in recs]
    miss = [math.hypot(e[0] - c[0], e[1] - c[1]) for e, c in zip(err, est)]
    size = [math.hypot(*e) for e in err]
    n = len(recs)
    for name, lo, hi in (("first quarter", 0, n // 4), ("last half", n // 2, n)):
        print(f"{name}: median |error| {statistics.median(size[lo:hi]):.4f}, "
              f"median |estimate - error| {statistics.median(miss[lo:hi]):.4f} (model velocity)")
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.2),
                                       gridspec_kw={"width_ratios": [1, 1.4]})
        ax0.plot([r["x"] for r in recs], [r["y"] for r in recs], linewidth=1)
        ax0.plot(recs[0]["x"], recs[0]["y"], "o", label="start")
        ax0.set_aspect("equal")
        ax0.set_xlim(0, 2)
        ax0.set_ylim(0, 1)
        ax0.set_title("track (model frame)")
        ax0.legend(fontsize=7)
        for i, (name, colour) in enumerate((("east", "tab:blue"), ("north", "tab:red"))):
            ax1.plot(t, [e[i] for e in err], color=colour, linewidth=1,
                     label=f"truth - forecast, {name}")
            ax1.plot(t, [c[i] for c in est], color=colour, linestyle="--", linewidth=1,
                     label=f"estimate, {name}")
        ax1.set_xlabel("model time since the first step")
        ax1.set_ylabel("model velocity")
        ax1.set_title("the forecast's error at the vehicle, and the guidance's estimate")
        ax1.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(a.png, dpi=120)
        print(f"figure: {a.png}")


if __name__ == "__main__":
    main()

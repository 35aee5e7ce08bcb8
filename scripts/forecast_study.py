#!/usr/bin/env python3
"""The robustness of the MPC to a wrong forecast, from the rows of the forecast studies:

  flowguide sweep config/sweeps/forecast-eddies.toml --out E.jsonl          # 400 runs
  flowguide sweep config/sweeps/forecast-eddies-perfect.toml --out EP.jsonl # 200 runs
  scripts/forecast_study.py eddies E.jsonl EP.jsonl [--png FIG.png]

  flowguide sweep config/sweeps/forecast-mismatch.toml --out M.jsonl
  flowguide sweep config/sweeps/forecast-mismatch-perfect.toml --out MP.jsonl
  scripts/forecast_study.py mismatch M.jsonl MP.jsonl

Each run is compared with the perfect-forecast run of the same truth (the planner told the
truth: `plant_flow.known = true`): for each case (T_H, R/Q) and forecast error, the median and
range over the seeds of J / J_perfect and of the final error, with and without the on-line
correction; the figure draws median J / J_perfect against the error.

Standard library for the tables; matplotlib (the test venv's) for the figure."""
import argparse
import json
import statistics
import sys

PEAK_SPEED = 0.3141592653589793  # the paper's gyre: pi A, A = 0.1


def rows(path):
    with open(path) as f:
        out = [json.loads(line) for line in f if line.strip()]
    bad = [r for r in out if r.get("error")]
    if bad:
        sys.exit(f"{path}: {len(bad)} rows failed, first: {bad[0]['error']}")
    return out


def spread(values):
    return statistics.median(values), min(values), max(values)


def key_of(p, names):
    return tuple(p[n] for n in names)


def eddies(path, perfect_path, png):
    names = ("mpc.horizon", "mpc.r_over_q", "plant_flow.eddies.rms", "plant_flow.eddies.seed")
    perfect = {key_of(r["params"], names): r["summary"] for r in rows(perfect_path)}
    groups = {}
    for r in rows(path):
        p = r["params"]
        k = key_of(p, names)
        groups.setdefault(k[:3] + (p["mpc.correction.mode"],), []).append(
            (r["summary"], perfect[k], k[3]))
    cases = sorted({k[:2] for k in groups})
    levels = sorted({k[2] for k in groups})
    print("| T_H | R/Q | eddy RMS (% of peak) | correction | J / J_perfect median (min..max) | "
          "final error median (min..max) | perfect final error median | seeds | "
          "seeds with J / final error below the uncorrected run's |")
    print("|---|---|---|---|---|---|---|---|---|")
    curves = {}
    for th, rq in cases:
        for mode in ("off", "bias"):
            for rms in levels:
                pairs = groups[(th, rq, rms, mode)]
                ratio = spread([s["j_total"] / q["j_total"] for s, q, _ in pairs])
                e = spread([s["final_error"] for s, _, _ in pairs])
                ep = statistics.median(q["final_error"] for _, q, _ in pairs)
                wins = "-"
                if mode == "bias":
                    off = {seed: s for s, _, seed in groups[(th, rq, rms, "off")]}
                    jw = sum(s["j_total"] < off[seed]["j_total"] for s, _, seed in pairs)
                    ew = sum(s["final_error"] < off[seed]["final_error"] for s, _, seed in pairs)
                    wins = f"{jw} / {ew}"
                pct = 100 * rms / PEAK_SPEED
                curves.setdefault((th, rq, mode), []).append((pct, ratio[0]))
                print(f"| {th:g} | {rq:g} | {pct:.0f} | {mode} | "
                      f"{ratio[0]:.3f} ({ratio[1]:.3f}..{ratio[2]:.3f}) | "
                      f"{e[0]:.4f} ({e[1]:.4f}..{e[2]:.4f}) | {ep:.4f} | {len(pairs)} | {wins} |")
    if png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4.5))
        colour = {case: f"C{i}" for i, case in enumerate(cases)}
        for (th, rq, mode), pts in sorted(curves.items()):
            xs, ys = zip(*pts)
            ax.plot(xs, ys, marker="o", color=colour[(th, rq)],
                    linestyle="-" if mode == "bias" else "--",
                    label=f"T_H={th:g}, R/Q={rq:g}, correction {mode}")
        ax.axhline(1.1, color="grey", linewidth=0.8, linestyle=":")
        ax.set_xlabel("eddy RMS speed, % of the gyre's peak speed")
        ax.set_ylabel("median J / perfect-forecast J (10 seeds)")
        ax.set_title("MPC in a forecast without the eddies the truth has")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(png, dpi=120)
        print(f"\nfigure: {png}")


def mismatch(path, perfect_path):
    names = ("mpc.horizon", "mpc.r_over_q", "plant_flow.omega", "plant_flow.time_shift")
    perfect = {key_of(r["params"], names): r["summary"] for r in rows(perfect_path)}
    omega0 = 0.6283185307179586
    print("| T_H | R/Q | truth's omega / forecast's | truth ahead by (model time) | correction | "
          "J / J_perfect | final error | perfect final error |")
    print("|---|---|---|---|---|---|---|---|")
    for r in sorted(rows(path), key=lambda r: key_of(r["params"], names)
                    + (r["params"]["mpc.correction.mode"],)):
        p = r["params"]
        k = key_of(p, names)
        s, q = r["summary"], perfect[k]
        print(f"| {k[0]:g} | {k[1]:g} | {k[2] / omega0:.2f} | {k[3]:g} | "
              f"{p['mpc.correction.mode']} | {s['j_total'] / q['j_total']:.3f} | "
              f"{s['final_error']:.4f} | {q['final_error']:.4f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", choices=["eddies", "mismatch"])
    ap.add_argument("rows")
    ap.add_argument("perfect", help="the rows of the matching *-perfect.toml sweep")
    ap.add_argument("--png")
    a = ap.parse_args()
    if a.study == "eddies":
        eddies(a.rows, a.perfect, a.png)
    else:
        mismatch(a.rows, a.perfect)


if __name__ == "__main__":
    main()

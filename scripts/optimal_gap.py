#!/usr/bin/env python3
"""The gap table: J_MPC / J_opt over the seed's horizons and weights.

For each R/Q of the seed's log grid (R = 10^(0.04 k - 2), Q = 1; every `--every`-th k), one
`flowguide optimal` run starts the whole-mission SQP from no thrust, from the closed loops
of the MPC at every horizon of the seed's sweep (T_H = 0.5, 1.0, ..., 10, plus 12) and from
those at T_H = 2 and 4 with the terminal cost-to-go (`--terminal value`): each plain
start's `start_score` is that horizon's closed loop, the best local optimum is J_opt (the
best found: an upper bound on the optimum, so the gaps are lower bounds). The
ratio is given in both metric conventions: the squared cost the MPC and the optimum minimise
(`j_total`), and the seed's code's sums of magnitudes (`authors.j_total`) of the same two
trajectories (the optimum minimises the first, not the second, so that ratio can be < 1).

Usage: scripts/optimal_gap.py --flowguide target/ci/flowguide --out DIR [--every 5] [--figure PNG]
Writes DIR/rq-<R/Q>.json (the optimal documents), DIR/gap.csv and prints the markdown tables;
`--figure` needs matplotlib (e.g. the pinned `.venv-gcs` of gcs/requirements.txt).
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys

HORIZONS = [0.5 * i for i in range(1, 21)] + [12.0]
VALUE_HORIZONS = [2.0, 4.0]


def distinct(values, rel=1e-6):
    """The values that differ from each other by more than `rel` relative."""
    out = []
    for v in sorted(values):
        if not out or abs(v / out[-1] - 1) > rel:
            out.append(v)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--flowguide", default="target/ci/flowguide")
    ap.add_argument("--out", required=True)
    ap.add_argument("--every", type=int, default=5)
    ap.add_argument("--rq", type=float, nargs="*", help="these R/Q instead of the log grid")
    ap.add_argument("--table-only", action="store_true", help="read DIR's documents, run nothing")
    ap.add_argument("--figure", help="also draw the gap over (R/Q, T_H) to this PNG (matplotlib)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rqs = args.rq or [round(10 ** (0.04 * k - 2), 6) for k in range(0, 100, args.every)]
    rows = []
    for i, rq in enumerate(rqs):
        path = os.path.join(args.out, f"rq-{rq:g}.json")
        if not args.table_only and not os.path.exists(path):
            print(f"[{i + 1}/{len(rqs)}] R/Q {rq:g}", file=sys.stderr, flush=True)
            subprocess.run(
                [
                    args.flowguide, "optimal", "--r-over-q", str(rq),
                    "--start-horizons", ",".join(f"{h:g}" for h in HORIZONS),
                    "--terminal", "value", "--value-horizons", ",".join(f"{h:g}" for h in VALUE_HORIZONS),
                    "--terminal-cache", os.path.join(args.out, "terminal-cache"),
                    "--no-timing", "--out", path,
                ],
                check=True, stdout=subprocess.DEVNULL,
            )
        with open(path) as f:
            doc = json.load(f)
        b = doc["starts"][doc["best"]]["score"]
        for s in doc["starts"]:
            if s["start"]["kind"] != "mpc" or s["start"].get("value"):
                continue
            m = s["start_score"]
            rows.append({
                "r_over_q": rq,
                "horizon": s["start"]["horizon"],
                "j_mpc": m["j_total"],
                "j_opt": b["j_total"],
                "gap": m["j_total"] / b["j_total"],
                "authors_j_mpc": m["authors"]["j_total"],
                "authors_j_opt": b["authors"]["j_total"],
                "authors_gap": m["authors"]["j_total"] / b["authors"]["j_total"],
                "reach": sum(abs(x["score"]["j_total"] / b["j_total"] - 1) < 1e-6
                             for x in doc["starts"]),
                "optima": len(distinct([x["score"]["j_total"] for x in doc["starts"]])),
            })
    with open(os.path.join(args.out, "gap.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    hs = sorted({r["horizon"] for r in rows})
    for key, name in (("gap", "j_total (squared, what is minimised)"),
                      ("authors_gap", "the seed's code's sums of magnitudes")):
        print(f"\nJ_MPC / J_opt, {name}: median [min, max] over {len(rqs)} R/Q\n")
        print("| T_H | median | min | max | R/Q of the max |")
        print("|---|---|---|---|---|")
        for h in hs:
            g = [r for r in rows if r["horizon"] == h]
            v = [r[key] for r in g]
            worst = max(g, key=lambda r: r[key])
            print(f"| {h:g} | {statistics.median(v):.3f} | {min(v):.3f} | {max(v):.3f} "
                  f"| {worst['r_over_q']:g} |")
    n = len(HORIZONS) + len(VALUE_HORIZONS) + 1
    print(f"\nJ_opt per R/Q: how many of the {n} starts reach it (within 1e-6), how many distinct"
          " local optima they reach\n")
    print("| R/Q | J_opt | starts reaching it | local optima |")
    print("|---|---|---|---|")
    for rq in rqs:
        r = next(r for r in rows if r["r_over_q"] == rq)
        print(f"| {rq:g} | {r['j_opt']:.4f} | {r['reach']} of {n} | {r['optima']} |")
    if args.figure:
        figure(rows, rqs, args.figure)


def figure(rows, rqs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    hs = sorted({r["horizon"] for r in rows})
    grid = [[next(r["gap"] for r in rows if r["horizon"] == h and r["r_over_q"] == rq)
             for rq in rqs] for h in hs]
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [3, 2]})
    im = a.pcolormesh(range(len(rqs) + 1), range(len(hs) + 1), grid,
                      norm=LogNorm(vmin=1.0, vmax=max(max(g) for g in grid)), cmap="magma_r")
    a.set_xticks([i + 0.5 for i in range(0, len(rqs), 2)])
    a.set_xticklabels([f"{rqs[i]:.3g}" for i in range(0, len(rqs), 2)], rotation=45)
    a.set_yticks([i + 0.5 for i in range(len(hs))])
    a.set_yticklabels([f"{h:g}" for h in hs], fontsize=7)
    a.set_xlabel("R/Q")
    a.set_ylabel("T_H")
    a.set_title("J_MPC / J_opt (squared cost)")
    fig.colorbar(im, ax=a)
    for key, label in (("gap", "squared cost"), ("authors_gap", "the seed's code's sums")):
        med = [statistics.median(r[key] for r in rows if r["horizon"] == h) for h in hs]
        b.plot(hs, med, marker="o", label=label)
    b.axhline(1.05, color="grey", lw=0.8, ls="--")
    b.set_yscale("log")
    b.set_xlabel("T_H")
    b.set_ylabel("median over R/Q of J_MPC / J_opt")
    b.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()

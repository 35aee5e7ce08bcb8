#!/usr/bin/env python3
"""The robustness study of docs/forecast.md: each run against the perfect-forecast run of the
same truth, with honest statistics.

  flowguide sweep config/sweeps/robust/eddies.toml --no-timing --out E.jsonl
  flowguide sweep config/sweeps/robust/eddies-perfect.toml --no-timing --out EP.jsonl
  scripts/robust_study.py E.jsonl EP.jsonl [more pairs ...] [--md TABLE.md] [--png FIG.png]

Arguments come in pairs: the rows of a sweep and of its `-perfect` twin (the planner told the
truth). A *cell* is every swept value but the correction's mode, `plant_flow.known` and the
seed; within a cell runs are paired by seed with the perfect run of the same truth. For each
cell and mode:

- the median of J / J_perfect with a percentile-bootstrap 95 % interval (2000 resamples of the
  seeds, seeded: the same table every time);
- how many runs settled (final error <= 0.05) against how many perfect-forecast runs did;
- the paired Wilcoxon signed-rank test of J against the uncorrected run's (two-sided; the exact
  conditional distribution of the rank sum, average ranks for ties, zero differences dropped);
- the median final error.

`--compact`: one row a cell, each mode as "median [interval], settled, p".

The error's size is given as % of the gyre's peak speed (pi A = 0.3142) and of its domain RMS
speed (0.224). Standard library only (matplotlib, the test venv's, for the figure)."""
import argparse
import json
import math
import random
import statistics
import sys

PEAK_SPEED = math.pi * 0.1
RMS_SPEED = 0.224
SETTLED = 0.05
BOOTSTRAP = 2000
PAIRING = ("mpc.correction.mode", "plant_flow.known", "plant_flow.eddies.seed")
MODES = ("off", "on", "bias", "kalman", "phase", "field")


def rows(path):
    with open(path) as f:
        out = [json.loads(line) for line in f if line.strip()]
    bad = [r for r in out if r.get("error")]
    if bad:
        sys.exit(f"{path}: {len(bad)} rows failed, first: {bad[0]['error']}")
    return out


def cell_of(params):
    return tuple(sorted((k, json.dumps(v)) for k, v in params.items() if k not in PAIRING))


def median_ci(values, rng):
    meds = []
    n = len(values)
    for _ in range(BOOTSTRAP):
        meds.append(statistics.median(values[rng.randrange(n)] for _ in range(n)))
    meds.sort()
    return statistics.median(values), meds[int(0.025 * BOOTSTRAP)], meds[int(0.975 * BOOTSTRAP) - 1]


def wilcoxon(diffs):
    """Two-sided p of the signed-rank test: exact over the 2^n sign flips of the ranks."""
    d = [x for x in diffs if x != 0.0]
    n = len(d)
    if n == 0:
        return 1.0
    order = sorted(range(n), key=lambda i: abs(d[i]))
    ranks = [0.0] * n
    i = 0
    while i < n:
        j = i
        while j + 1 < n and abs(d[order[j + 1]]) == abs(d[order[i]]):
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2 + 1
        i = j + 1
    twice = [int(round(2 * r)) for r in ranks]
    total = sum(twice)
    w = sum(t for t, x in zip(twice, d) if x > 0)
    counts = [0] * (total + 1)
    counts[0] = 1
    for t in twice:
        for s in range(total, t - 1, -1):
            counts[s] += counts[s - t]
    allc = 2 ** n
    lo = sum(counts[: w + 1]) / allc
    hi = sum(counts[w:]) / allc
    return min(1.0, 2 * min(lo, hi))


def gyre(x, y, t, A=0.1, eps=0.25, omega=2 * math.pi / 10):
    """The double gyre of the paper (with the df/dx factor)."""
    a = eps * math.sin(omega * t)
    b = 1 - 2 * a
    f = a * x * x + b * x
    dfdx = 2 * a * x + b
    return (-math.pi * A * math.sin(math.pi * f) * math.cos(math.pi * y),
            math.pi * A * math.cos(math.pi * f) * math.sin(math.pi * y) * dfdx)


def gyre_error_rms(params):
    """RMS over the domain and the mission (t in [0, 80]) of the truth's gyre less the
    forecast's, for a truth shifted in time, displaced, drifting, scaled or with its own omega
    (the eddies apart)."""
    s = params.get("plant_flow.time_shift", 0.0)
    d = params.get("plant_flow.displacement", [0.0, 0.0])
    c = params.get("plant_flow.drift", [0.0, 0.0])
    k = params.get("plant_flow.speed_scale", 1.0)
    om = params.get("plant_flow.omega", 2 * math.pi / 10)
    acc, n = 0.0, 0
    for it in range(81):
        t = it * 1.0
        for i in range(41):
            for j in range(21):
                x, y = 2 * i / 40, j / 20
                vf = gyre(x, y, t)
                vt = gyre(x - d[0] - c[0] * t, y - d[1] - c[1] * t, t + s, omega=om)
                acc += (k * vt[0] - vf[0]) ** 2 + (k * vt[1] - vf[1]) ** 2
                n += 1
    return math.sqrt(acc / n)


def label(cell):
    parts = []
    params = {k: json.loads(v) for k, v in cell}
    if "case" in params:
        case = dict(CASES.get(params["case"], {}))
        rms = case.get("plant_flow.eddies.rms", params.get("plant_flow.eddies.rms", 0.0))
        e = math.hypot(gyre_error_rms(case), rms)
        parts.append(f"error {100 * e / PEAK_SPEED:.0f} % of peak ({100 * e / RMS_SPEED:.0f} % of RMS)")
    for k, v in cell:
        v = json.loads(v)
        if k == "plant_flow.eddies.rms":
            parts.append(f"eddies {100 * v / PEAK_SPEED:.0f} % of peak ({100 * v / RMS_SPEED:.0f} % of RMS)")
        elif k == "plant_flow.eddies.length":
            parts.append(f"L {v:g}")
        elif k == "plant_flow.eddies.modes" or (k == "plant_flow.eddies.rms" and "case" in params):
            continue
        elif k == "case":
            parts.insert(0, str(v))
        else:
            parts.append(f"{k.split('.')[-1]} {v}")
    return ", ".join(parts)


CASES = {}


def study(pairs, rng, sweeps):
    for path in sweeps:
        load_cases(path)
    out = []
    for path, perfect_path in pairs:
        perfect = {}
        for r in rows(perfect_path):
            p = r["params"]
            perfect[(cell_of(p), p.get("plant_flow.eddies.seed"))] = r["summary"]
        cells = {}
        for r in rows(path):
            p = r["params"]
            c = cell_of(p)
            seed = p.get("plant_flow.eddies.seed")
            cells.setdefault(c, {}).setdefault(p["mpc.correction.mode"], {})[seed] = r["summary"]
        for c, by_mode in cells.items():
            seeds = sorted(by_mode.get("off", {}))
            ref = [perfect[(c, s)] for s in seeds]
            perf_settled = sum(q["final_error"] <= SETTLED for q in ref)
            for mode in MODES:
                runs = by_mode.get(mode)
                if not runs:
                    continue
                ratio = [runs[s]["j_total"] / perfect[(c, s)]["j_total"] for s in seeds]
                med, lo, hi = median_ci(ratio, rng)
                settled = sum(runs[s]["final_error"] <= SETTLED for s in seeds)
                p = None
                if mode != "off":
                    p = wilcoxon([runs[s]["j_total"] - by_mode["off"][s]["j_total"] for s in seeds])
                off_med = statistics.median(
                    by_mode["off"][s]["j_total"] / perfect[(c, s)]["j_total"] for s in seeds)
                out.append(dict(cell=label(c), mode=mode, n=len(seeds), median=med, lo=lo, hi=hi,
                                settled=settled, perfect_settled=perf_settled, p=p,
                                final=statistics.median(runs[s]["final_error"] for s in seeds),
                                worse_than_off=med > off_med))
    return out


def load_cases(sweep_toml):
    """The fields each named case of a sweep file sets (tomllib: Python 3.11)."""
    import tomllib
    with open(sweep_toml, "rb") as f:
        spec = tomllib.load(f)
    for axis in spec.get("axis", []):
        for case in axis.get("cases", []):
            CASES[case["name"]] = case["set"]


def table(res):
    lines = ["| truth | correction | median J / J_perfect [95 % CI] | settled / perfect's | "
             "p (Wilcoxon, against off) | median final error |",
             "|---|---|---|---|---|---|"]
    for r in res:
        p = "" if r["p"] is None else (f"{r['p']:.2g}")
        lines.append(f"| {r['cell']} | {r['mode']} | {r['median']:.3f} [{r['lo']:.3f}, {r['hi']:.3f}] | "
                     f"{r['settled']} / {r['perfect_settled']} of {r['n']} | {p} | {r['final']:.3f} |")
    return "\n".join(lines)


def compact(res):
    """One row a cell: each mode's median [interval], settled count and p against off."""
    modes = [m for m in MODES if any(r["mode"] == m for r in res)]
    cells = list(dict.fromkeys(r["cell"] for r in res))
    by = {(r["cell"], r["mode"]): r for r in res}
    head = "| truth | perfect settled | " + " | ".join(modes) + " |"
    lines = [head, "|---|---|" + "---|" * len(modes)]
    for c in cells:
        first = by[(c, modes[0])]
        row = [c, f"{first['perfect_settled']} of {first['n']}"]
        for mo in modes:
            r = by.get((c, mo))
            if r is None:
                row.append("")
                continue
            p = "" if r["p"] is None else f", p {r['p']:.2g}"
            row.append(f"{r['median']:.3f} [{r['lo']:.3f}, {r['hi']:.3f}], {r['settled']}{p}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def goals(res, ratio_goal):
    """The issue's goals for mode `on`: median <= goal, settled >= 90 % of perfect's, not worse than off."""
    lines = []
    for r in res:
        if r["mode"] != "on":
            continue
        ok_ratio = r["median"] <= ratio_goal
        ok_settle = r["settled"] >= 0.9 * r["perfect_settled"]
        ok_off = not r["worse_than_off"]
        lines.append((r["cell"], ok_ratio, ok_settle, ok_off))
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", help="pairs: ROWS.jsonl PERFECT.jsonl ...")
    ap.add_argument("--md", help="write the table here too")
    ap.add_argument("--sweep", action="append", default=[],
                    help="a sweep file with named cases (their errors are measured for the table)")
    ap.add_argument("--goal", type=float, default=1.10, help="the median ratio goal for `on`")
    ap.add_argument("--compact", action="store_true",
                    help="one row a cell, the modes side by side")
    a = ap.parse_args()
    if len(a.files) % 2:
        sys.exit("give the rows files in pairs: ROWS PERFECT")
    rng = random.Random(20261224)
    res = study(list(zip(a.files[::2], a.files[1::2])), rng, a.sweep)
    text = compact(res) if a.compact else table(res)
    g = goals(res, a.goal)
    met = sum(all(x[1:]) for x in g)
    text += f"\n\n`on` meets all three goals (median <= {a.goal:g}, settled >= 90 % of the perfect " \
            f"forecast's, median not above `off`'s) in {met} of {len(g)} cells"
    misses = [f"{c} ({', '.join(n for n, ok in zip(('ratio', 'settled', 'vs off'), x) if not ok)})"
              for c, *x in g if not all(x)]
    if misses:
        text += "; not in: " + "; ".join(misses)
    print(text)
    if a.md:
        with open(a.md, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()

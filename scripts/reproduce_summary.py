#!/usr/bin/env python3
"""Prints the numbers docs/reproduction.md quotes, from the files scripts/reproduce wrote.
Standard library only."""
import json
import math
import os
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "out/reproduce"


def rows(name):
    with open(os.path.join(out, name)) as f:
        return [json.loads(line) for line in f if line.strip()]


def study(name):
    with open(os.path.join(out, name)) as f:
        return json.load(f)


seed = rows("seed.jsonl")
by = {(r["params"]["mpc.horizon"], r["params"]["mpc.r_over_q"]): r for r in seed}
print(f"seed sweep: {len(seed)} rows, {sum('error' in r for r in seed)} failed")

print("\n## T_H = 4 along R/Q (j_total, class, orbit radius, period)")
for (h, q), r in sorted(by.items()):
    if h == 4.0 and (q < 0.05 or 1.5 < q < 3.5 or 20 < q < 32 or q > 80):
        s, f = r["summary"], r["features"]
        print(f"  R/Q {q:8.4f}: J {s['j_total']:7.3f}  energy {s['energy']:.4f}  "
              f"{f['approach']['class']:8s} radius {f['orbit']['mean_radius']:.3f} "
              f"period {f['orbit']['period']} locked {f['orbit']['locked']}")

st = study("seed-study.json")
print("\n## jumps along R/Q per horizon (count; the largest R/Q jump above R/Q = 10)")
for a in sorted(st["along_r_over_q"], key=lambda a: a["group"]["mpc.horizon"]):
    jumps = [b for b in a["bifurcations"] if b["jump"]]
    big = [b for b in jumps if b["param_before"] > 10]
    top = max(big, key=lambda b: abs(b["j_after"] - b["j_before"]), default=None)
    where = f"{top['param_before']:.2f} -> {top['param_after']:.2f} ({top['j_before']:.2f} -> {top['j_after']:.2f})" if top else "-"
    print(f"  T_H {a['group']['mpc.horizon']:4}: {len(jumps):3d} jumps, "
          f"{sum(b['class_before'] != b['class_after'] for b in a['bifurcations']):3d} class changes; largest past 10: {where}")

print("\n## horizons: median j_total / best over T_H at equal R/Q; fraction within 5%")
for h in st["horizons"]:
    print(f"  T_H {h['horizon']:4}: {h['median_ratio_to_best']:.3f}  {h['within_5_percent']:.2f}")

print("\n## Pareto fronts (seed sweep): front size, knee")
for f in sorted(st["fronts"], key=lambda f: f["group"]["mpc.horizon"]):
    k = f["knee"]
    print(f"  T_H {f['group']['mpc.horizon']:4}: {len(f['front']):3d} of {f['points']}, knee "
          + (f"R/Q {k['r_over_q']:.3g} (state error {k['state_error']:.2f}, energy {k['energy']:.4f})" if k else "none"))

fs = study("frequency-study.json")
print("\n## frequency sweep: knee per (period, T_H); min state error at energy <= 0.1")
freq = rows("frequency.jsonl")
for f in sorted(fs["fronts"], key=lambda f: (-f["group"]["flow.omega"], f["group"]["mpc.horizon"])):
    w, h = f["group"]["flow.omega"], f["group"]["mpc.horizon"]
    k = f["knee"]
    cheap = [p["state_error"] for p in f["front"] if p["energy"] <= 0.1]
    print(f"  period {2 * math.pi / w:4.1f} T_H {h:4}: knee R/Q {k['r_over_q']:.3g} "
          f"se {k['state_error']:.2f} e {k['energy']:.4f}; best se at e<=0.1: {min(cheap) if cheap else float('nan'):.2f}"
          if k else f"  period {2 * math.pi / w:4.1f} T_H {h:4}: no knee")
locks = {}
for r in freq:
    if "summary" not in r:
        continue
    p = 2 * math.pi / r["params"]["flow.omega"]
    lk = r["features"]["orbit"]["locked"]
    locks.setdefault(round(p, 1), []).append(lk)
print("\n## orbit locking per gyre period (fraction of runs locked 1:1 / any p:q)")
for p, l in sorted(locks.items()):
    print(f"  period {p:4}: 1:1 {sum(x == '1:1' for x in l) / len(l):.2f}, any {sum(x is not None for x in l) / len(l):.2f} of {len(l)}")

print("\n## energy spikes at repelling crossings, T_H = 4")
for rq in (2, 3, 15, 25, 50, 100):
    for T in (5, 15):
        p = os.path.join(out, f"th4-rq{rq}-lcs{T}.json")
        a = json.load(open(p))["lcs"]
        al = a["repelling_alignment"]
        rep = sum(c["kind"] == "repelling" for c in a["crossings"])
        print(f"  R/Q {rq:3} |T| {T:2}: {len(al['spikes'])} spikes, {rep:3d} repelling crossings, "
              f"aligned {al['aligned_fraction']:.2f} vs baseline {al['baseline_fraction']:.2f}, p {al['p_value']:.3f}")

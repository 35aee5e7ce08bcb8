#!/usr/bin/env python3
"""Prints every number docs/reproduction.md quotes, from the files scripts/reproduce wrote, one
section per claim; each section names the files (and so the commands) it reads. Standard
library only. Usage: scripts/reproduce_summary.py [OUTDIR]"""
import glob
import json
import math
import os
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "out/reproduce"
METRICS = ("squared", "authors")
# The LCS fields of the single runs: the seed code's stretch (|T| = 15) and sigma (|T| = 15, 5)
# with half-maximum crests on our grid; then, on the seed's grid (dx 0.005, frames every 0.2,
# the stretch at |T| = 15), its drawn contour at 0.15 and crests with no threshold.
FIELDS = ("stretch15", "exponent15", "exponent5", "seedgrid-contour", "seedgrid-crest0")


def path(name):
    return os.path.join(out, name)


def have(name):
    return os.path.exists(path(name))


def rows(name):
    with open(path(name)) as f:
        return [json.loads(line) for line in f if line.strip()]


def load(name):
    with open(path(name)) as f:
        return json.load(f)


def costs(summary, metric):
    """(state error, energy, total) of a run summary in a convention."""
    s = summary if metric == "squared" else summary["authors"]
    return s["state_error"], s["energy"], s["j_total"]


def section(title, reads):
    print(f"\n## {title}\n   (reads {reads})")


def spearman(pairs):
    def ranks(v):
        order = sorted(range(len(v)), key=lambda i: v[i])
        r = [0.0] * len(v)
        i = 0
        while i < len(order):
            j = i
            while j + 1 < len(order) and v[order[j + 1]] == v[order[i]]:
                j += 1
            for k in order[i:j + 1]:
                r[k] = 0.5 * (i + j)
            i = j + 1
        return r
    if len(pairs) < 3:
        return float("nan")
    rx, ry = ranks([p[0] for p in pairs]), ranks([p[1] for p in pairs])
    mx, my = sum(rx) / len(rx), sum(ry) / len(ry)
    cov = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    return cov / math.sqrt(sum((a - mx) ** 2 for a in rx) * sum((b - my) ** 2 for b in ry))


def by_hq(rs):
    return {(r["params"]["mpc.horizon"], r["params"]["mpc.r_over_q"]): r for r in rs if "summary" in r}


def jumps(study, horizon):
    for a in study["along_r_over_q"]:
        if a["group"].get("mpc.horizon") == horizon:
            return a["bifurcations"]
    return []


# ---------------------------------------------------------------------------------------------
seed = rows("seed.jsonl")
S = by_hq(seed)
print(f"seed sweep: {len(seed)} rows, {sum('error' in r for r in seed)} failed")
# The frequency study, or its T_H = 7.5 slice (the same runs) when only that was run.
FREQ = "frequency" if have("frequency.jsonl") else "frequency-th7.5"
for name in ("rq-linear", "rq-linear-cold", FREQ, "thrust", "dt"):
    if have(f"{name}.jsonl"):
        rs = rows(f"{name}.jsonl")
        print(f"{name} sweep: {len(rs)} rows, {sum('error' in r for r in rs)} failed")

def _s00():
    section("Fig. 2: T_H = 4 along R/Q on the seed's linear grid and on the log grid",
            "rq-linear.jsonl, seed.jsonl (flowguide sweep)")
    for grid, rs in (("linear", by_hq(rows("rq-linear.jsonl")) if have("rq-linear.jsonl") else {}), ("log", S)):
        for (h, q), r in sorted(rs.items()):
            if h != 4.0:
                continue
            show = q in (0.0, 1.0, 2.0, 3.0, 15.0, 25.0, 26.0, 99.0) if grid == "linear" else (
                q < 0.011 or 1.5 < q < 3.5 or 13 < q < 16 or 20 < q < 32 or q > 80)
            if not show:
                continue
            s, f = r["summary"], r["features"]
            se, e, j = costs(s, "squared")
            ae, ae_u, aj = costs(s, "authors")
            print(f"  {grid:6s} R/Q {q:8.4f}: squared J {j:7.3f} (state {se:7.3f}, energy {e:.4f}); authors J {aj:8.3f} "
                  f"(state {ae:7.3f}, energy {ae_u:.4f}); {f['approach']['class']:8s} radius {f['orbit']['mean_radius']:.3f} "
                  f"period {f['orbit']['period']} locked {f['orbit']['locked']}")


def _s01():
    section("Fig. 2: energy falls and J_u grows with R/Q (T_H = 4), monotone steps",
            "seed.jsonl, rq-linear.jsonl")
    for grid, name in (("log", "seed.jsonl"), ("linear", "rq-linear.jsonl")):
        if not have(name):
            continue
        seq = sorted((q, r["summary"]) for (h, q), r in by_hq(rows(name)).items() if h == 4.0)
        for m in METRICS:
            e = [costs(s, m)[1] for _, s in seq]
            ju = [(s["j_control"] if m == "squared" else s["authors"]["j_control"]) for _, s in seq]
            se = [costs(s, m)[0] for _, s in seq]
            n = len(seq) - 1
            print(f"  {grid:6s} {m:7s}: energy falls in {sum(b < a for a, b in zip(e, e[1:]))} of {n} steps "
                  f"({e[0]:.4g} -> {e[-1]:.4g}); J_u grows in {sum(b > a for a, b in zip(ju, ju[1:]))} of {n} "
                  f"({ju[0]:.4g} -> {ju[-1]:.4g}); state error grows in {sum(b > a for a, b in zip(se, se[1:]))} of {n}, "
                  f"Spearman(state error, R/Q) {spearman([(q, x) for (q, _), x in zip(seq, se)]):.2f}")


def _s02():
    section("Fig. 2: jumps of J along R/Q at T_H = 4", "seed-METRIC.json, rq-linear-METRIC.json (flowguide analyze --metric)")
    for name in ("seed", "rq-linear"):
        for m in METRICS:
            if not have(f"{name}-{m}.json"):
                continue
            b = [x for x in jumps(load(f"{name}-{m}.json"), 4.0) if x["jump"]]
            txt = ", ".join(f"{x['param_before']:.3g}->{x['param_after']:.3g} ({x['j_before']:.2f}->{x['j_after']:.2f})" for x in b)
            print(f"  {name:9s} {m:7s}: {len(b)} jumps: {txt}")


def _s03():
    section("Fig. 2: the orbit radius between R/Q = 25 and 26", "th4-rqN-analysis.json (flowguide analyze th4-rqN.json)")
    for rq in (2, 3, 15, 25, 26, 50, 100):
        a = load(f"th4-rq{rq}-analysis.json")
        o = a["orbit"]
        print(f"  R/Q {rq:3}: mean radius {o['mean_radius']:.3f}, period {o['period']}, locked {o['locked']}")


def _s04():
    section("Fig. 2 inset: the settled agent against the intersections of repelling and attracting ridges",
            "th4-rqN-lcs-{" + ",".join(FIELDS) + "}.json (flowguide analyze RUN --lcs ...)")
    for rq in (2, 3, 15, 25, 50, 100):
        for field in FIELDS:
            if not have(f"th4-rq{rq}-lcs-{field}.json"):
                continue
            # A median over no intersections is infinite (null in JSON).
            st = {k: float("inf") if v is None else v for k, v in load(f"th4-rq{rq}-lcs-{field}.json")["station"].items()}
            print(f"  R/Q {rq:3} {field:16s}: {st['mean_intersections']:6.1f} intersections a frame; median distance "
                  f"{st['median_distance']:.3f}, {100 * st['within_fraction']:3.0f}% within 0.05; goal {st['goal_median_distance']:.3f} "
                  f"({100 * st['goal_within_fraction']:3.0f}%); shifted baseline {st['baseline_median_distance']:.3f}, p {st['p_value']:.3f}")


def _s05():
    section("Fig. 3 and appendix: bifurcations against the ridges between the parting runs",
            "split-*.json (flowguide analyze A --lcs --against B)")
    for p in sorted(glob.glob(path("split-*.json"))):
        a = load(os.path.basename(p))
        sp = a["split"]
        tag = os.path.basename(p)[len("split-"):-len(".json")]
        rep, att = sp["repelling"], sp["attracting"]
        ts = f"{sp['t_split']:.1f}" if sp["t_split"] is not None else "never"
        print(f"  {tag:28s}: part at t = {ts}; repelling ridge between them {100 * rep['fraction']:3.0f}% of the next 2 "
              f"(any time: {100 * rep['chance']:3.0f}%), attracting {100 * att['fraction']:3.0f}% ({100 * att['chance']:3.0f}%); "
              f"classes {a['approach']['class']}")
    for p in sorted(glob.glob(path("b-*.json"))):
        tag = os.path.basename(p)[2:-5]
        b = load(os.path.basename(p))
        print(f"  {tag:28s}: the second run's j_total {b['summary']['j_total']:.2f}")


def _s06():
    section("Fig. 3: horizons at R/Q = 2 (the linear grid's R/Q 2, where T_H = 4 loops)", "rq-linear.jsonl")
    if not have("rq-linear.jsonl"):
        return
    for (h, q), r in sorted(by_hq(rows("rq-linear.jsonl")).items()):
        if q == 2.0:
            s, a = r["summary"], r["features"]["approach"]
            print(f"  T_H {h:4}: {a['class']:8s} reach {a['reach_time']:.1f}, squared J {costs(s, 'squared')[2]:.2f} "
                  f"(energy {costs(s, 'squared')[1]:.3f}), authors J {costs(s, 'authors')[2]:.2f} "
                  f"(energy {costs(s, 'authors')[1]:.3f})")


def _s07():
    section("Appendix: jumps and class changes along R/Q per horizon (linear grid 0..99 and log grid)",
            "rq-linear-METRIC.json, rq-linear-cold-METRIC.json, seed-METRIC.json")
    for name in ("rq-linear", "rq-linear-cold", "seed"):
        for m in METRICS:
            if not have(f"{name}-{m}.json"):
                continue
            st = load(f"{name}-{m}.json")
            cells = []
            for a in sorted(st["along_r_over_q"], key=lambda a: a["group"]["mpc.horizon"]):
                b = a["bifurcations"]
                cells.append(f"{a['group']['mpc.horizon']:g}: {sum(x['jump'] for x in b)}/{sum(x['class_before'] != x['class_after'] for x in b)}")
            print(f"  {name:14s} {m:7s} (T_H: jumps/class changes): " + ", ".join(cells))


def _s08():
    section("Appendix: the largest upward jump of J past R/Q = 10, T_H = 4..7 (and on)", "rq-linear-METRIC.json, seed-METRIC.json")
    for name in ("rq-linear", "seed"):
        for m in METRICS:
            if not have(f"{name}-{m}.json"):
                continue
            st = load(f"{name}-{m}.json")
            cells = []
            for a in sorted(st["along_r_over_q"], key=lambda a: a["group"]["mpc.horizon"]):
                h = a["group"]["mpc.horizon"]
                if h < 4:
                    continue
                up = [b for b in a["bifurcations"] if b["jump"] and b["param_before"] >= 10 and b["j_after"] > b["j_before"]]
                top = max(up, key=lambda b: b["j_after"] - b["j_before"], default=None)
                cells.append(f"{h:g}: {top['param_before']:.3g}->{top['param_after']:.3g}" if top else f"{h:g}: -")
            print(f"  {name:9s} {m:7s}: " + ", ".join(cells))


def _s09():
    section("Appendix: T_H = 1 at the most aggressive R/Q", "seed.jsonl, rq-linear.jsonl")
    for m in METRICS:
        qmin = min(q for _, q in S)
        at = {h: costs(r["summary"], m) for (h, q), r in S.items() if q == qmin}
        best_short = min(v[2] for h, v in at.items() if h <= 4)
        print(f"  log grid R/Q {qmin}: {m}: T_H 1 state {at[1.0][0]:.3f}, J {at[1.0][2]:.3f}; best J over T_H <= 4 {best_short:.3f}, "
              f"over all {min(v[2] for v in at.values()):.3f}; rank of T_H = 1 among {len(at)}: "
              f"{sorted(v[2] for v in at.values()).index(at[1.0][2]) + 1}")


def _s10():
    section("Appendix: T_H = 12 with and without warm start", "rq-linear.jsonl (T_H = 12), rq-linear-cold.jsonl")
    if have("rq-linear-cold.jsonl"):
        warm = {q: r for (h, q), r in by_hq(rows("rq-linear.jsonl")).items() if h == 12.0}
        cold = {q: r for (h, q), r in by_hq(rows("rq-linear-cold.jsonl")).items()}
        qs = sorted(set(warm) & set(cold))
        for m in METRICS:
            d = [abs(costs(cold[q]["summary"], m)[2] - costs(warm[q]["summary"], m)[2]) / costs(warm[q]["summary"], m)[2] for q in qs]
            higher = sum(costs(cold[q]["summary"], m)[2] > costs(warm[q]["summary"], m)[2] for q in qs)
            print(f"  {m:7s}: {len(qs)} R/Q; |J_cold - J_warm| / J_warm median {sorted(d)[len(d) // 2]:.2e}, max {max(d):.2e}; "
                  f"{sum(x > 0.01 for x in d)} differ by more than 1%; J_cold > J_warm at {higher}")
        print(f"  class differs at {sum(warm[q]['features']['approach']['class'] != cold[q]['features']['approach']['class'] for q in qs)} R/Q; "
              f"SQP iterations (median of per-run medians) warm {sorted(warm[q]['summary']['sqp_iterations']['median'] for q in qs)[len(qs) // 2]}, "
              f"cold {sorted(cold[q]['summary']['sqp_iterations']['median'] for q in qs)[len(qs) // 2]}")


def _s11():
    section("Fig. 4: energy spikes at repelling crossings, T_H = 4", "th4-rqN-lcs-*.json (flowguide analyze RUN --lcs ...)")
    for rq in (2, 3, 15, 25, 50, 100):
        for field in FIELDS:
            if not have(f"th4-rq{rq}-lcs-{field}.json"):
                continue
            a = load(f"th4-rq{rq}-lcs-{field}.json")["lcs"]
            al = a["repelling_alignment"]
            rep = sum(c["kind"] == "repelling" for c in a["crossings"])
            print(f"  R/Q {rq:3} {field:16s}: {len(al['spikes'])} spikes, {rep:3d} repelling crossings, "
                  f"aligned {al['aligned_fraction']:.2f} vs baseline {al['baseline_fraction']:.2f}, p {al['p_value']:.3f}")


def _s12():
    section("Fig. 5 / 6: orbits, locking and spectra", f"th4-rq2-analysis.json, {FREQ}.jsonl")
    o = load("th4-rq2-analysis.json")["orbit"]
    print(f"  T_H 4 R/Q 2: radius {o['mean_radius']:.3f}, period {o['period']}, locked {o['locked']}, peaks at "
          + ", ".join(f"{p['gyre_multiple']:.2f}" for p in o["energy_peaks"]))
    if have(f"{FREQ}.jsonl"):
        locks = {}
        for r in rows(f"{FREQ}.jsonl"):
            if "summary" in r:
                p = round(2 * math.pi / r["params"]["flow.omega"], 1)
                locks.setdefault(p, []).append(r["features"]["orbit"]["locked"])
        for p, l in sorted(locks.items()):
            print(f"  period {p:4}: 1:1 {sum(x == '1:1' for x in l) / len(l):.2f}, any p:q {sum(x is not None for x in l) / len(l):.2f} of {len(l)}")
        F = {(r["params"]["flow.omega"], r["params"]["mpc.horizon"], r["params"]["mpc.r_over_q"]): r for r in rows(f"{FREQ}.jsonl") if "summary" in r}
        h = 4.0 if any(k[1] == 4.0 for k in F) else 7.5
        q2f = min({k[2] for k in F}, key=lambda q: abs(q - 2.0))
        print(f"  T_H {h:g}, R/Q {q2f:.3g}, orbit period per gyre period: " + ", ".join(
            f"{2 * math.pi / w:.0f}: {F[(w, h, q2f)]['features']['orbit']['period']}" for w in sorted({k[0] for k in F}, reverse=True)))


def _s13():
    section("Fig. 7: fronts and knees per horizon (depth: how evident the break point is)", "seed-METRIC.json")
    for m in METRICS:
        st = load(f"seed-{m}.json")
        print(f"  {m}:")
        for f in sorted(st["fronts"], key=lambda f: f["group"]["mpc.horizon"]):
            k = f["knee"]
            print(f"    T_H {f['group']['mpc.horizon']:4}: front {len(f['front']):3d} of {f['points']}; knee "
                  + (f"R/Q {k['r_over_q']:.3g} (state {k['state_error']:.2f}, energy {k['energy']:.4f}), depth {f['knee_depth']:.3f}" if k else "none"))
        for t in st["knee_trend"]:
            sub = [d for d in t["depths"] if 1 <= d[0] <= 10 and float(d[0]).is_integer()]
            print(f"    knee depth against T_H: Spearman {t['spearman']:.2f} (all horizons), {spearman(sub):.2f} (T_H = 1..10, the seed's Fig. 7)")


def _s14():
    section("Fig. 7 / abstract: how near each horizon comes to the front of all horizons", "seed-METRIC.json")
    for m in METRICS:
        st = load(f"seed-{m}.json")
        print(f"  {m}: T_H: median distance, within 5% / 10%, median distance at R/Q < 1 / > 10")
        for n in st["near_front"]:
            n = {k: float("nan") if v is None else v for k, v in n.items()}
            print(f"    T_H {n['horizon']:4}: {n['median_distance']:.3f}, {100 * n['within_5_percent']:3.0f}% / "
                  f"{100 * n['within_10_percent']:3.0f}%, {n['median_distance_below_1']:.3f} / {n['median_distance_above_10']:.3f}")
        q5 = min({q for _, q in S}, key=lambda q: abs(q - 5.0))
        pts = [(costs(r["summary"], m)[:2], h) for (h, q), r in S.items()]
        front = [p for p, _ in pts if not any(o[0] <= p[0] and o[1] <= p[1] and o != p for o, _ in pts)]
        p4 = costs(S[(4.0, q5)]["summary"], m)[:2]
        d = max(min(p4[0] / f[0], p4[1] / f[1]) for f in front) - 1
        print(f"    T_H 4 at R/Q {q5:.3g}: state {p4[0]:.3f}, energy {p4[1]:.4f}, distance to the front of all horizons {d:.3f}")


def _s15():
    section("Fig. 7: longer horizons more efficient, more so at large R/Q: means per T_H over R/Q bands", "seed.jsonl")
    for m in METRICS:
        print(f"  {m}: T_H: mean state error / energy / J over R/Q < 1 | over R/Q > 10")
        for h in sorted({k[0] for k in S}):
            if not float(h).is_integer():
                continue
            def mean(sel, i):
                v = [costs(r["summary"], m)[i] for (hh, q), r in S.items() if hh == h and sel(q)]
                return sum(v) / len(v)
            lo, hi = (lambda q: q < 1), (lambda q: q > 10)
            print(f"    T_H {h:4}: {mean(lo, 0):7.3f} / {mean(lo, 1):7.4f} / {mean(lo, 2):7.3f} | "
                  f"{mean(hi, 0):7.3f} / {mean(hi, 1):7.4f} / {mean(hi, 2):7.3f}")


def _s16():
    section("Fig. 7: J ratio to the best horizon at equal R/Q (our earlier rule)", "seed-METRIC.json")
    for m in METRICS:
        st = load(f"seed-{m}.json")
        print(f"  {m}: " + ", ".join(f"{h['horizon']:g}: {h['median_ratio_to_best']:.2f}/{100 * h['within_5_percent']:.0f}%" for h in st["horizons"]))


def _s17():
    section("Fig. 7: the three ringed runs (T_H = 2)", "seed.jsonl")
    for q in (1.905, 14.45, 75.86):
        qq = min({k for _, k in S}, key=lambda k: abs(k - q))
        r = S[(2.0, qq)]
        print(f"  R/Q {qq:.4g}: authors state {costs(r['summary'], 'authors')[0]:.2f}, energy {costs(r['summary'], 'authors')[1]:.3f}; "
              f"squared state {costs(r['summary'], 'squared')[0]:.3f}, energy {costs(r['summary'], 'squared')[1]:.4f}; "
              f"{r['features']['approach']['class']}, radius {r['features']['orbit']['mean_radius']:.3f}")


def _s18():
    for name, label in ((FREQ, "per gyre period (T_H = 7.5, as the seed plots it; and every horizon)"),
                        ("thrust", "per thrust bound"), ("dt", "per MPC step")):
        if not have(f"{name}-squared.json"):
            continue
        section(f"Fig. 7 {label}: knees and the best state error at low energy", f"{name}-METRIC.json")
        for m in METRICS:
            st = load(f"{name}-{m}.json")
            lo = 0.1 if m == "squared" else 2.0
            for f in sorted(st["fronts"], key=lambda f: json.dumps(f["group"], sort_keys=True)):
                g = dict(f["group"])
                if name == FREQ and g["mpc.horizon"] not in (1.0, 4.0, 7.5, 10.0):
                    continue
                key = ", ".join(f"{'period' if k == 'flow.omega' else k} {2 * math.pi / v if k == 'flow.omega' else v:.3g}" for k, v in sorted(g.items()))
                k = f["knee"]
                cheap = [p["state_error"] for p in f["front"] if p["energy"] <= lo]
                print(f"  {m:7s} {key}: knee " + (f"R/Q {k['r_over_q']:.3g} (state {k['state_error']:.2f}, energy {k['energy']:.4f}, depth {f['knee_depth']:.2f})" if k else "none")
                      + f"; best state error at energy <= {lo}: {min(cheap) if cheap else float('nan'):.2f}")
            for n in st["near_front"]:
                if name != FREQ or n["horizon"] in (1.0, 4.0, 7.5, 10.0):
                    key = ", ".join(f"{k} {v:.3g}" for k, v in sorted(n["group"].items()))
                    print(f"  {m:7s} near front {key} T_H {n['horizon']:g}: median {n['median_distance']:.3f}, within 10% {100 * n['within_10_percent']:.0f}%")


def _s19():
    section("Fig. 8: thrust against flow by R/Q (T_H = 4): saturation, angle to the flow", "seed.jsonl (features.thrust)")
    for (h, q), r in sorted(S.items()):
        if h == 4.0 and (q in sorted({k for _, k in S})[::8] or abs(q - 1) < 0.05):
            t = r["features"]["thrust"]
            print(f"  R/Q {q:8.4f}: saturated {100 * t['saturated_fraction']:3.0f}%, thrusting {100 * t['thrusting_fraction']:3.0f}%, "
                  f"mean angle {t['mean_angle_to_flow']:5.1f}, along/across/against {100 * t['along_fraction']:3.0f}/"
                  f"{100 * t['across_fraction']:3.0f}/{100 * t['against_fraction']:3.0f}%")
    seq = sorted((q, r["features"]["thrust"]) for (h, q), r in S.items() if h == 4.0)
    print(f"  Spearman against R/Q: mean angle {spearman([(q, t['mean_angle_to_flow']) for q, t in seq]):.2f}, "
          f"across fraction {spearman([(q, t['across_fraction']) for q, t in seq]):.2f}, "
          f"saturated {spearman([(q, t['saturated_fraction']) for q, t in seq]):.2f}")
    sat = [(q, t["saturated_fraction"]) for q, t in seq]
    print("  R/Q with more than 10% of steps saturated: " + ", ".join(f"{q:.3g}" for q, s in sat if s > 0.1))
    # As the figure reads: |u| at the bound and at the box's corner, and the marginal heading
    # histograms of dx/dt against the flow's (total-variation distance; folded: the seed's
    # arctan(ydot / xdot)).
    for q, t in [x for i, x in enumerate(seq) if i % 8 == 0 or abs(x[0] - 1) < 0.05]:
        print(f"  R/Q {q:8.4f}: |u| >= umax {100 * t['magnitude_at_bound_fraction']:3.0f}%, at the corner "
              f"{100 * t['corner_fraction']:3.0f}%; heading TV {t['heading_distance']:.3f} (folded {t['heading_distance_folded']:.3f})")
    print(f"  Spearman against R/Q: heading TV {spearman([(q, t['heading_distance']) for q, t in seq]):.2f}, "
          f"folded {spearman([(q, t['heading_distance_folded']) for q, t in seq]):.2f}")
    for key, label in (("magnitude_at_bound_fraction", "|u| >= umax"), ("corner_fraction", "|u| at the corner")):
        big = [q for q, t in seq if t[key] > 0.1]
        print(f"  {label} at more than 10% of steps: {len(big)} of {len(seq)} R/Q, up to {max(big, default=float('nan')):.3g}")


def _s20():
    section("Fig. 8: the histogram runs (T_H = 4, R/Q = 2, 15, 100)", "th4-rqN-analysis.json histograms")
    for rq in (2, 15, 100):
        hg = load(f"th4-rq{rq}-analysis.json")["histograms"]
        e = hg["speed"]["flow"]["edges"]
        print(f"  R/Q {rq:3}: saturated {100 * hg['thrust']['saturated_fraction']:.0f}%, |v| up to {e[-1]:.3f}")


def _s21():
    section("The seed's plant: the MPC fed its own prediction", "plant-*.json (flowguide simulate --feedback ...)")
    for c in ("th4-rq2", "th4-rq3", "th4-rq15", "th4-rq100", "th2-rq1.905", "th2-rq14.45", "th2-rq75.86"):
        if not have(f"plant-{c}-plant.json"):
            continue
        a, b, k = (load(f"plant-{c}-{x}.json")["summary"] for x in ("plant", "prediction", "prediction-rk1"))
        print(f"  {c:12s}: squared J {a['j_total']:.3f} -> {b['j_total']:.3f} (plant RK4 x1: {k['j_total']:.3f}); "
              f"authors J {a['authors']['j_total']:.3f} -> {b['authors']['j_total']:.3f}; final error {a['final_error']:.3f} -> {b['final_error']:.3f}")


def _s22():
    section("Appendix: how monotone J is along R/Q, per horizon (the seed's linear grid)",
            "rq-linear.jsonl")
    # Along increasing R/Q: the steps where J falls, of all steps, and the share of J's total
    # variation TV that runs against its net change, (TV - |J_last - J_first|) / (2 TV)
    # (0: monotone; 0.5: no net change).
    hq = by_hq(rows("rq-linear.jsonl"))
    for m in METRICS:
        cells = []
        for h in sorted({h for h, _ in hq}):
            j = [costs(hq[(h, q)]["summary"], m)[2] for q in sorted(q for hh, q in hq if hh == h)]
            d = [b - a for a, b in zip(j, j[1:])]
            tv = sum(abs(x) for x in d)
            back = (tv - abs(j[-1] - j[0])) / (2 * tv) if tv > 0 else 0.0
            cells.append(f"{h:g}: {sum(x < 0 for x in d)}/{len(d)} falls, {100 * back:.0f}% back")
        print(f"  {m:7s}: " + "; ".join(cells))


# The p-values of the other rows, as the doc's Holm table lists them (rows 5, 9, 14: printed by
# their sections, row 9's derived there): the family the fronts' tests join.
OTHER_P = {
    "14 sigma |T|=5 R/Q 100": 0.009, "5 sigma |T|=15": 0.051, "14 sigma |T|=5 R/Q 25": 0.056,
    "14 sigma |T|=15 R/Q 50": 0.066, "9 sigma |T|=15": 0.109, "14 sigma |T|=5 R/Q 50": 0.142,
    "14 sigma |T|=15 R/Q 100": 0.174, "14 sigma |T|=15 R/Q 25": 0.251, "5 sigma |T|=5": 0.308,
    "14 sigma |T|=15 R/Q 2": 0.735, "14 sigma |T|=15 R/Q 3": 0.735, "14 sigma |T|=15 R/Q 15": 0.735,
}


def holm(ps):
    """Holm's step-down adjusted p-values of the dict `ps` (name -> p)."""
    order = sorted(ps, key=lambda k: ps[k])
    m, out, run = len(ps), {}, 0.0
    for i, k in enumerate(order):
        run = max(run, min(1.0, (m - i) * ps[k]))
        out[k] = run
    return out


def horizon_tests():
    """Fig. 4's second panel: spikes of the cost along each step's horizon against repelling
    crossings at T_H 4, R/Q 100 (the run keeps its plans), in the fields with crossings."""
    out_ = {}
    for field, label in (("exponent5", "sigma |T|=5"), ("exponent15", "sigma |T|=15"), ("stretch15", "stretch |T|=15"),
                         ("seedgrid-contour", "the seed's contours"), ("seedgrid-crest0", "crests on the seed's grid")):
        name = f"th4-rq100-lcs-{field}.json"
        if not have(name):
            continue
        l = load(name)["lcs"]
        h = l.get("horizon_alignment")
        if h is None or l["repelling_alignment"]["crossings"] == 0:
            continue
        for k in ("control", "total"):
            out_[f"14h {label} {k}"] = h[k]
    return out_


def seedgrid_tests():
    """Rows 5 and 14 on the seed's grid (its drawn contours; crests with no threshold): the
    settled agent against the intersections at R/Q 2, and the spikes against repelling
    crossings at each R/Q with crossings."""
    out_ = {}
    for field in ("seedgrid-contour", "seedgrid-crest0"):
        name = f"th4-rq2-lcs-{field}.json"
        if have(name):
            st = load(name)["station"]
            if st["mean_intersections"] > 0:
                out_[f"5 {field}"] = st["p_value"]
        for rq in (2, 3, 15, 25, 50, 100):
            name = f"th4-rq{rq}-lcs-{field}.json"
            if not have(name):
                continue
            al = load(name)["lcs"]["repelling_alignment"]
            if al["crossings"] > 0 and al["spikes"]:
                out_[f"14 {field} R/Q {rq}"] = al["p_value"]
    return out_


def _s23():
    section("Fig. 7: fronts and knees against random pairings (tests that can fail), with Holm "
            "over every p-value of the doc", "seed-METRIC.json, th4-rq100-lcs-*.json")
    ps, rows_ = dict(OTHER_P), []
    hz = horizon_tests()
    for k, a in hz.items():
        ps[k] = a["p_value"]
    sg = seedgrid_tests()
    ps.update(sg)
    for m in METRICS:
        st = load(f"seed-{m}.json")
        for f in sorted(st["fronts"], key=lambda f: f["group"]["mpc.horizon"]):
            h, n = f["group"]["mpc.horizon"], f["null"]
            for stat, row in (("front_fraction", 15), ("knee_depth", 16)):
                ps[f"{row} {m} T_H {h:g}"] = n[stat]["p"]
            rows_.append((m, h, n))
    adj = holm(ps)
    print(f"  {len(ps)} p-values in the family ({len(OTHER_P)} of rows 5, 9, 14; {len(hz)} of Fig. 4's second panel; "
          f"{len(sg)} of rows 5 and 14 on the seed's grid; {len(ps) - len(OTHER_P) - len(hz) - len(sg)} of the fronts); "
          f"{rows_[0][2]['draws']} random pairings per front")
    for m in METRICS:
        print(f"  {m}: T_H: on the front observed / null mean (p95), p, Holm | knee depth observed / null mean (p95), p, Holm")
        for mm, h, n in rows_:
            if mm != m:
                continue
            a, k = n["front_fraction"], n["knee_depth"]
            print(f"    T_H {h:4}: {a['observed']:.2f} / {a['null_mean']:.3f} ({a['null_p95']:.2f}), p {a['p']:.2g}, "
                  f"{adj[f'15 {m} T_H {h:g}']:.2g} | {k['observed']:.3f} / {k['null_mean']:.3f} ({k['null_p95']:.3f}), "
                  f"p {k['p']:.3g}, {adj[f'16 {m} T_H {h:g}']:.3g}")
    print("  Fig. 4's second panel (T_H 4, R/Q 100): spikes of the horizon's J_u (control) and J (total) against repelling crossings:")
    for k, a in hz.items():
        print(f"    {k[4:]}: {len(a['spikes'])} spikes, aligned {a['aligned_fraction']:.2f} against {a['baseline_fraction']:.3f}, "
              f"p {a['p_value']:.3g}, Holm {adj[k]:.3g}")
    print("  rows 5 and 14 on the seed's grid: " + (", ".join(f"{k}: p {v:.3g} -> {adj[k]:.3g}" for k, v in sg.items()) or "no test (no crossing or intersection)"))
    print("  rows 5, 9, 14 in the larger family: " + ", ".join(f"{k}: {v} -> {adj[k]:.3g}" for k, v in OTHER_P.items()))


for part in (_s00, _s01, _s02, _s03, _s04, _s05, _s06, _s07, _s08, _s09, _s10, _s11, _s12, _s13, _s14, _s15, _s16, _s17, _s18, _s19, _s20, _s21, _s22, _s23,):
    try:
        part()
    except FileNotFoundError as e:
        print(f"   (not run: {os.path.basename(e.filename)} is missing)")
    except (KeyError, IndexError, ValueError, TypeError, ZeroDivisionError) as e:
        print(f"   (not run: the files lack these rows: {type(e).__name__} {e})")

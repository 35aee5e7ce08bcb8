#!/usr/bin/env python3
"""Driver of scripts/bench-mpc: runs each case through flowguide (SQP, RTI, and SQP with every
QP solved by Clarabel) and the IPOPT reference, prints a markdown table (per-solve medians
over the 800 solves of each closed loop, the ratios, the closed-loop j_total)."""
import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile

CASES = [  # (T_H, R/Q)
    (1.0, 0.1), (1.0, 5.0), (2.0, 1.0), (2.0, 20.0), (4.0, 2.0), (4.0, 3.0),
    (4.0, 51.0), (7.0, 0.5), (7.0, 5.0), (10.0, 2.0), (10.0, 51.0),
]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "flowguide")


def ours(th, rq, mode, duration, extra=()):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "run.json")
        subprocess.run([BIN, "simulate", "--horizon", str(th), "--r-over-q", str(rq),
                        "--mode", mode, "--duration", str(duration), "--out", out, *extra],
                       check=True, stdout=subprocess.DEVNULL)
        with open(out) as f:
            return json.load(f)["summary"]


def ipopt(th, rq, duration):
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "mpc_ipopt.py"),
                        "--horizon", str(th), "--r-over-q", str(rq), "--duration", str(duration)],
                       check=True, capture_output=True, text=True)
    return json.loads(r.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="3 cases only")
    ap.add_argument("--duration", type=float, default=80.0)
    ap.add_argument("--fixture", help="write IPOPT's j_total per case here (JSON)")
    a = ap.parse_args()
    cases = CASES[3:6] if a.quick else CASES
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {cpu}")
    print(f"closed loop: {a.duration} time units, dt 0.1, plant RK4 x10, start (2,1), goal (0.5,0.5)\n")
    print("| T_H | R/Q | N | SQP ms | RTI ms | SQP, Clarabel only, ms | IPOPT ms | IPOPT/SQP | IPOPT/RTI "
          "| j_total SQP | j_total RTI | j_total IPOPT | SQP vs IPOPT |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    fixture = []
    for th, rq in cases:
        s = ours(th, rq, "sqp", a.duration)
        r = ours(th, rq, "rti", a.duration)
        c = ours(th, rq, "sqp", a.duration, ["--no-qp-shortcut"])
        i = ipopt(th, rq, a.duration)
        n = int(round(th / 0.1))
        rel = (s["j_total"] - i["j_total"]) / i["j_total"] * 100
        print(f"| {th:g} | {rq:g} | {n} | {s['solve_ms']['median']:.3f} | {r['solve_ms']['median']:.3f} "
              f"| {c['solve_ms']['median']:.3f} | {i['solve_ms']['median']:.3f} | {i['solve_ms']['median'] / s['solve_ms']['median']:.1f}x "
              f"| {i['solve_ms']['median'] / r['solve_ms']['median']:.1f}x "
              f"| {s['j_total']:.5f} | {r['j_total']:.5f} | {i['j_total']:.5f} | {rel:+.3f}% |", flush=True)
        fixture.append({"horizon": th, "r_over_q": rq, "duration": a.duration,
                        "j_total_ipopt": i["j_total"], "ipopt_statuses": i["statuses"]})
    if a.fixture:
        with open(a.fixture, "w") as f:
            json.dump({"source": "scripts/mpc_ipopt.py (CasADi 3.8.2 + IPOPT, tol 1e-8)",
                       "cases": fixture}, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()

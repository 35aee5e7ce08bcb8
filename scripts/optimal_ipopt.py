#!/usr/bin/env python3
"""Reference whole-mission optimum: the open-loop optimal control of a whole scenario in
CasADi + IPOPT, independent of flowguide (the check of `flowguide optimal`).

Same problem as `flowguide optimal`: M = duration / dt steps, multiple shooting over every
step with the plant's RK4 (`--plant-substeps`), cost dt * sum_{m<M} (Q|x_m - g|^2 + R|u_m|^2),
box thrust limit, exact Hessian (IPOPT's default). Started from the thrusts of a JSON document
with a `trajectory` of `ux`, `uy` (`flowguide simulate --out` or `flowguide optimal --out`;
its states are the thrusts rolled out through the plant), or from no thrust.

Prints one JSON object: IPOPT's status, its objective, and the metrics of its thrusts rolled
out through the plant in numpy (`j_total` and the rest, flowguide's names).
"""
import argparse
import json
import time

import casadi as ca
import numpy as np

from mpc_ipopt import gyre_np, gyre_sx, ipopt_options, rk4, scenario_args


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    scenario_args(ap)
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--init", help="start from this document's trajectory thrusts")
    args = ap.parse_args()

    M = int(round(args.duration / args.dt))
    R = args.r_over_q * args.q
    goal = np.array(args.goal)
    vs = gyre_sx(args.amplitude, args.epsilon, args.omega)
    xs, us, ts = ca.SX.sym("x", 2), ca.SX.sym("u", 2), ca.SX.sym("t")
    step = ca.Function("step", [xs, us, ts], [rk4(vs, xs, us, ts, args.dt, args.plant_substeps)])

    vn = gyre_np(args.amplitude, args.epsilon, args.omega)

    def rollout(u):
        x = np.array(args.start, dtype=float)
        xs_, se, en = [x], 0.0, 0.0
        for m in range(M):
            se += args.dt * float(np.sum((x - goal) ** 2))
            en += args.dt * float(np.sum(u[m] ** 2))
            x = rk4(vn, x, u[m], m * args.dt, args.dt, args.plant_substeps)
            xs_.append(x)
        return np.array(xs_), se, en

    if args.init:
        with open(args.init) as f:
            doc = json.load(f)
        u0 = np.array([[p["ux"], p["uy"]] for p in doc["trajectory"]], dtype=float)
        if len(u0) != M:
            raise SystemExit(f"--init {args.init}: {len(u0)} thrusts, the scenario has {M} steps")
        u0 = np.clip(u0, -args.umax, args.umax)
    else:
        u0 = np.zeros((M, 2))
    x0, _, _ = rollout(u0)

    w, lbw, ubw, w0, cons = [], [], [], [], []
    J = 0
    xk = ca.DM(args.start)
    for m in range(M):
        uk = ca.MX.sym(f"u{m}", 2)
        w.append(uk)
        lbw += [-args.umax] * 2
        ubw += [args.umax] * 2
        w0 += list(u0[m])
        J += args.dt * (args.q * ca.sumsqr(xk - goal) + R * ca.sumsqr(uk))
        xn = step(xk, uk, m * args.dt)
        xk = ca.MX.sym(f"x{m + 1}", 2)
        w.append(xk)
        lbw += [-ca.inf] * 2
        ubw += [ca.inf] * 2
        w0 += list(x0[m + 1])
        cons.append(xn - xk)
    nlp = {"x": ca.vertcat(*w), "f": J, "g": ca.vertcat(*cons)}
    solver = ca.nlpsol("whole", "ipopt", nlp, ipopt_options(args.tol))
    c0 = time.perf_counter()
    sol = solver(x0=np.array(w0), lbx=lbw, ubx=ubw, lbg=0, ubg=0)
    secs = time.perf_counter() - c0
    wv = np.array(sol["x"]).ravel()
    u = np.clip(np.array([wv[4 * m:4 * m + 2] for m in range(M)]), -args.umax, args.umax)
    xr, se, en = rollout(u)
    out = {
        "status": solver.stats()["return_status"],
        "iterations": solver.stats()["iter_count"],
        "objective": float(sol["f"]),
        "j_total": args.q * se + R * en,
        "j_state": args.q * se,
        "j_control": R * en,
        "state_error": se,
        "energy": en,
        "final": [float(xr[-1][0]), float(xr[-1][1])],
        "final_error": float(np.linalg.norm(xr[-1] - goal)),
        "solve_s": secs,
        "init": args.init or "zero thrust",
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Reference closed loop: the seed's MPC problem in CasADi + IPOPT, independent of flowguide.

Same discretization as `flowguide simulate` (and the seed's MPCTools code): multiple shooting,
one RK4 step per interval, cost dt*sum_{k<N}(Q|x_k-g|^2 + R|u_k|^2) + Qf|x_N-g|^2, box thrust
limit, exact Hessian (IPOPT's default), warm start from the previous solution shifted by one
step (primal and dual). Plant: RK4 with `plant_substeps` per step, in numpy.

Prints one JSON object: the summary metrics (same names as flowguide's) and the solve times.
"""
import argparse
import json
import math
import time

import casadi as ca
import numpy as np


def gyre_sx(A, eps, om):
    x = ca.SX.sym("x", 2)
    t = ca.SX.sym("t")
    s = ca.sin(om * t)
    a, b = eps * s, 1 - 2 * eps * s
    f = a * x[0] ** 2 + b * x[0]
    df = 2 * a * x[0] + b
    v = ca.vertcat(
        -ca.pi * A * ca.sin(ca.pi * f) * ca.cos(ca.pi * x[1]),
        ca.pi * A * ca.cos(ca.pi * f) * ca.sin(ca.pi * x[1]) * df,
    )
    return ca.Function("v", [x, t], [v])


def gyre_np(A, eps, om):
    def v(p, t):
        s = math.sin(om * t)
        a, b = eps * s, 1 - 2 * eps * s
        f = a * p[0] ** 2 + b * p[0]
        df = 2 * a * p[0] + b
        return np.array([
            -math.pi * A * math.sin(math.pi * f) * math.cos(math.pi * p[1]),
            math.pi * A * math.cos(math.pi * f) * math.sin(math.pi * p[1]) * df,
        ])
    return v


def rk4(v, x, u, t, dt, n):
    h = dt / n
    for s in range(n):
        ts = t + s * h
        k1 = v(x, ts) + u
        k2 = v(x + 0.5 * h * k1, ts + 0.5 * h) + u
        k3 = v(x + 0.5 * h * k2, ts + 0.5 * h) + u
        k4 = v(x + h * k3, ts + h) + u
        x = x + h / 6 * k1 + h / 3 * k2 + h / 3 * k3 + h / 6 * k4
    return x


def build(args):
    N = int(round(args.horizon / args.dt))
    v = gyre_sx(args.amplitude, args.epsilon, args.omega)
    x0 = ca.SX.sym("x0", 2)
    t0 = ca.SX.sym("t0")
    g = ca.DM(args.goal)
    R = args.r_over_q * args.q
    w, lbw, ubw, cons = [], [], [], []
    J = 0
    xk = x0
    for k in range(N):
        uk = ca.SX.sym(f"u{k}", 2)
        w.append(uk)
        lbw += [-args.umax] * 2
        ubw += [args.umax] * 2
        J += args.dt * (args.q * ca.sumsqr(xk - g) + R * ca.sumsqr(uk))
        xn = rk4(v, xk, uk, t0 + k * args.dt, args.dt, args.model_substeps)
        xk = ca.SX.sym(f"x{k + 1}", 2)
        w.append(xk)
        lbw += [-ca.inf] * 2
        ubw += [ca.inf] * 2
        cons.append(xn - xk)
    J += args.q_terminal * ca.sumsqr(xk - g)
    nlp = {"x": ca.vertcat(*w), "f": J, "g": ca.vertcat(*cons), "p": ca.vertcat(x0, t0)}
    opts = ipopt_options(args.tol, {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-4})
    solver = ca.nlpsol("mpc", "ipopt", nlp, opts)
    return solver, N, np.array(lbw), np.array(ubw)


def ipopt_options(tol, extra=None):
    """IPOPT quiet, to `tol`, at most 3000 iterations; `extra` options added."""
    return {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.tol": tol, "ipopt.max_iter": 3000, **(extra or {})}


def scenario_args(ap):
    """The flags of the scenario, the weights and the gyre (flowguide's names and defaults)."""
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--r-over-q", type=float, default=2.0)
    ap.add_argument("--q", type=float, default=1.0)
    ap.add_argument("--umax", type=float, default=0.1)
    ap.add_argument("--amplitude", type=float, default=0.1)
    ap.add_argument("--epsilon", type=float, default=0.25)
    ap.add_argument("--omega", type=float, default=2 * math.pi / 10)
    ap.add_argument("--duration", type=float, default=80.0)
    ap.add_argument("--start", type=float, nargs=2, default=[2.0, 1.0])
    ap.add_argument("--goal", type=float, nargs=2, default=[0.5, 0.5])
    ap.add_argument("--plant-substeps", type=int, default=10)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    scenario_args(ap)
    ap.add_argument("--horizon", type=float, default=4.0)
    ap.add_argument("--q-terminal", type=float, default=0.0)
    ap.add_argument("--model-substeps", type=int, default=1)
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--trajectory", help="also write the trajectory as JSON lines here")
    args = ap.parse_args()

    solver, N, lbw, ubw = build(args)
    v = gyre_np(args.amplitude, args.epsilon, args.omega)
    M = int(round(args.duration / args.dt))
    goal = np.array(args.goal)
    x = np.array(args.start, dtype=float)
    w0 = np.zeros(4 * N)
    for k in range(N):
        w0[4 * k + 2:4 * k + 4] = x
    lam_x, lam_g = np.zeros(4 * N), np.zeros(2 * N)
    times, statuses, traj = [], {}, []
    state_error = energy = 0.0
    for m in range(M):
        t = m * args.dt
        p = np.concatenate([x, [t]])
        c0 = time.perf_counter()
        sol = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=0, ubg=0, p=p, lam_x0=lam_x, lam_g0=lam_g)
        times.append((time.perf_counter() - c0) * 1e3)
        st = solver.stats()["return_status"]
        statuses[st] = statuses.get(st, 0) + 1
        w = np.array(sol["x"]).ravel()
        lx = np.array(sol["lam_x"]).ravel()
        lg = np.array(sol["lam_g"]).ravel()
        u = np.clip(w[0:2], -args.umax, args.umax)
        state_error += args.dt * float(np.sum((x - goal) ** 2))
        energy += args.dt * float(np.sum(u ** 2))
        if args.trajectory:
            traj.append({"t": t, "x": x[0], "y": x[1], "ux": u[0], "uy": u[1]})
        # shift the primal-dual solution by one interval
        w0 = np.concatenate([w[4:], w[-4:]])
        lam_x = np.concatenate([lx[4:], lx[-4:]])
        lam_g = np.concatenate([lg[2:], lg[-2:]])
        x = rk4(v, x, u, t, args.dt, args.plant_substeps)
    R = args.r_over_q * args.q
    out = {
        "j_total": args.q * state_error + R * energy,
        "j_state": args.q * state_error,
        "j_control": R * energy,
        "state_error": state_error,
        "energy": energy,
        "steps": M,
        "final": [float(x[0]), float(x[1])],
        "solve_ms": {
            "median": float(np.median(times)),
            "p95": float(np.percentile(times, 95)),
            "max": float(np.max(times)),
        },
        "statuses": statuses,
    }
    if args.trajectory:
        with open(args.trajectory, "w") as f:
            for r in traj:
                f.write(json.dumps(r) + "\n")
    print(json.dumps(out))


if __name__ == "__main__":
    main()

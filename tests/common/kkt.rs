//! The first-order optimality conditions of a converged MPC plan, checked independently of the
//! solver's own residual: the dynamics defects, multipliers by the backward recursion of the
//! state stationarity (`lambda_{N-1} = d f / d x_N`, `lambda_{k-1} = d f / d x_k + A_k' lambda_k`),
//! then the sign conditions of the thrust bounds.

use flowguide_core::dynamics::linearize;
use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::mpc::{MpcSettings, Plan};

/// Stationarity tolerance of the independent check (the solver's own is 1e-6).
pub const STATIONARITY_TOL: f64 = 1e-5;
/// Dynamics defect allowed at a converged plan.
pub const DEFECT_TOL: f64 = 1e-6;
/// A control this close to its bound counts as on it.
pub const ACTIVE_TOL: f64 = 1e-6;

/// Checks the conditions of `plan` in `flow` towards `goal`, with `terminal_grad` the gradient
/// of any terminal cost beyond `Q_f |x_N - g|^2` at `x_N` (zero for none); returns how many
/// control components sat on a bound and how many not.
pub fn check_kkt(
    flow: &Flow,
    s: &MpcSettings,
    goal: Vec2,
    plan: &Plan,
    terminal_grad: Vec2,
) -> (usize, usize) {
    let n = plan.u.len();
    let (x, u) = (&plan.x, &plan.u);
    let lins: Vec<_> = (0..n)
        .map(|k| {
            let t = plan.t0 + k as f64 * s.dt;
            linearize(flow, x[k], u[k], t, s.dt, s.model_substeps)
        })
        .collect();
    for k in 0..n {
        let d = [lins[k].next[0] - x[k + 1][0], lins[k].next[1] - x[k + 1][1]];
        assert!(
            d[0].abs().max(d[1].abs()) < DEFECT_TOL,
            "defect at {k}: {d:?}"
        );
    }
    let mut lambda = vec![[0.0; 2]; n];
    lambda[n - 1] = [
        2.0 * s.q_terminal * (x[n][0] - goal[0]) + terminal_grad[0],
        2.0 * s.q_terminal * (x[n][1] - goal[1]) + terminal_grad[1],
    ];
    for k in (1..n).rev() {
        let a = lins[k].a;
        for i in 0..2 {
            lambda[k - 1][i] = 2.0 * s.dt * s.q * (x[k][i] - goal[i])
                + a[0][i] * lambda[k][0]
                + a[1][i] * lambda[k][1];
        }
    }
    let (mut active, mut free) = (0, 0);
    for k in 0..n {
        let b = lins[k].b;
        for i in 0..2 {
            let g = 2.0 * s.dt * s.r() * u[k][i] + b[0][i] * lambda[k][0] + b[1][i] * lambda[k][1];
            if s.umax - u[k][i] < ACTIVE_TOL {
                active += 1;
                assert!(
                    g <= STATIONARITY_TOL,
                    "upper bound at {k},{i}: gradient {g} must be <= 0"
                );
            } else if s.umax + u[k][i] < ACTIVE_TOL {
                active += 1;
                assert!(
                    g >= -STATIONARITY_TOL,
                    "lower bound at {k},{i}: gradient {g} must be >= 0"
                );
            } else {
                free += 1;
                assert!(
                    g.abs() <= STATIONARITY_TOL,
                    "free control {k},{i}: gradient {g}"
                );
            }
        }
    }
    (active, free)
}

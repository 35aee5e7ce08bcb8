//! A converged MPC solve satisfies the first-order optimality conditions, checked here
//! independently of the solver's own residual: multipliers by the backward recursion of the
//! state stationarity, then the sign conditions of the thrust bounds, and no feasible
//! perturbation of the controls lowers the cost.

mod common;

use common::kkt::check_kkt;
use flowguide_config::Config;
use flowguide_core::dynamics::step;
use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::mpc::{plan_cost, Controller, MpcSettings, NoClock, PlanStatus};

fn rollout_cost(flow: &Flow, s: &MpcSettings, goal: Vec2, t0: f64, x0: Vec2, u: &[Vec2]) -> f64 {
    let mut x = vec![x0];
    for (k, uk) in u.iter().enumerate() {
        let next = step(
            flow,
            x[k],
            *uk,
            t0 + k as f64 * s.dt,
            s.dt,
            s.model_substeps,
        );
        x.push(next);
    }
    plan_cost(s, goal, &x, u)
}

/// States met on the way from the paper's start, where bounds are active and where not.
fn cases() -> Vec<(Vec2, f64, f64)> {
    vec![
        ([2.0, 1.0], 0.0, 2.0),    // cold start at the corner: thrust saturated
        ([1.3, 0.6], 3.7, 2.0),    // in the right gyre
        ([0.55, 0.45], 41.0, 2.0), // near the goal: thrust inside its bounds
        ([0.9, 0.2], 12.3, 20.0),
    ]
}

#[test]
fn converged_solves_satisfy_kkt_and_are_local_minima() {
    let cfg = Config::default();
    let flow = cfg.flow.model().unwrap().clone();
    let (mut active, mut free) = (0, 0);
    for (x0, t0, rq) in cases() {
        let mut s = cfg.mpc.clone();
        s.r_over_q = rq;
        let goal = cfg.scenario.goal;
        let mut ctl = Controller::new(&s, goal);
        let plan = ctl.plan(&flow, x0, t0, &NoClock);
        assert_eq!(plan.status, PlanStatus::Converged, "at {x0:?}, t={t0}");
        assert!(plan.kkt_residual <= s.kkt_tol);
        let (a, f) = check_kkt(&flow, &s, goal, &plan, [0.0; 2]);
        active += a;
        free += f;

        let j0 = rollout_cost(&flow, &s, goal, t0, x0, &plan.u);
        assert!((j0 - plan.cost).abs() < 1e-9 * j0.max(1.0));
        // Deterministic pseudo-random feasible perturbations of the controls.
        let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..30 {
            let du: Vec<Vec2> = plan
                .u
                .iter()
                .map(|u| {
                    let mut out = *u;
                    for v in out.iter_mut() {
                        seed = seed
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        let r = ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0;
                        *v = (*v + 1e-3 * r).clamp(-s.umax, s.umax);
                    }
                    out
                })
                .collect();
            let j = rollout_cost(&flow, &s, goal, t0, x0, &du);
            assert!(
                j >= j0 - 1e-9,
                "a perturbation lowered the cost: {j} < {j0}"
            );
        }
    }
    // Both branches of the bound conditions were exercised.
    assert!(active > 0 && free > 0, "active {active}, free {free}");
}

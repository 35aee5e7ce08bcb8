//! An MPC solve with the terminal value `h(x_N, p(t_N))` satisfies the first-order optimality
//! conditions of the problem with that cost, checked independently of the solver's residual
//! (multipliers by the backward recursion from `lambda_{N-1} = grad h(x_N)`, the thrust bounds'
//! sign conditions), is a local minimum of it (no feasible perturbation of the controls lowers
//! it), and is the same whether its QPs go to the active-set shortcut or to Clarabel.

mod common;

use std::sync::Arc;

use common::kkt::check_kkt;

use flowguide_core::dynamics::step;
use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::mpc::terminal::build;
use flowguide_core::mpc::{
    plan_cost, Controller, MpcSettings, NoClock, PlanStatus, TerminalKind, ValueKey, ValueTable,
};
use flowguide_core::random::SplitMix64;

/// Size of the control perturbations of the local-minimum check (model length / time).
const PERTURBATION: f64 = 1e-3;
/// Cost rounding allowed in the local-minimum check.
const COST_ROUNDING: f64 = 1e-12;
/// Agreement of the two QP paths' converged controls (both solve to `kkt_tol` = 1e-6).
const PATHS_AGREE: f64 = 1e-4;
/// The goal of the seed's case.
const GOAL: Vec2 = [0.5, 0.5];

fn settings(rq: f64) -> MpcSettings {
    let mut s = MpcSettings {
        horizon: 2.0,
        r_over_q: rq,
        ..Default::default()
    };
    s.terminal.kind = TerminalKind::Value;
    s
}

fn table(s: &MpcSettings) -> Arc<ValueTable> {
    Arc::new(build(ValueKey::new(&Flow::default(), s, GOAL), &mut |_, _| {}).unwrap())
}

fn objective(table: &ValueTable, s: &MpcSettings, t0: f64, x0: Vec2, u: &[Vec2]) -> f64 {
    let flow = Flow::default();
    let mut x = vec![x0];
    for (k, uk) in u.iter().enumerate() {
        let t = t0 + k as f64 * s.dt;
        x.push(step(&flow, x[k], *uk, t, s.dt, s.model_substeps));
    }
    let n = u.len();
    plan_cost(s, GOAL, &x, u) + table.value(x[n], t0 + n as f64 * s.dt)
}

/// States met on the seed's way, at two prices of thrust: where the thrust saturates and
/// where it does not.
fn cases() -> Vec<(Vec2, f64, f64)> {
    vec![
        ([2.0, 1.0], 0.0, 2.0),
        ([1.3, 0.6], 3.7, 2.0),
        ([0.55, 0.45], 41.0, 2.0),
        ([0.9, 0.2], 12.3, 20.0),
        ([1.6, 0.3], 7.0, 20.0),
    ]
}

#[test]
fn solves_with_the_terminal_value_satisfy_kkt_and_are_local_minima() {
    let flow = Flow::default();
    let (mut active, mut free) = (0, 0);
    let mut tables = std::collections::BTreeMap::new();
    for (x0, t0, rq) in cases() {
        let s = settings(rq);
        let table = tables
            .entry(rq.to_bits())
            .or_insert_with(|| table(&s))
            .clone();
        let mut ctl = Controller::new(&s, GOAL);
        ctl.set_terminal(Some(table.clone()));
        let plan = ctl.plan(&flow, x0, t0, &NoClock);
        assert_eq!(plan.status, PlanStatus::Converged, "at {x0:?}, t {t0}");
        let (a, f) = check_kkt(
            &Flow::default(),
            &s,
            GOAL,
            &plan,
            table
                .eval(plan.x[plan.u.len()], plan.t0 + plan.u.len() as f64 * s.dt)
                .1,
        );
        active += a;
        free += f;
        let j0 = objective(&table, &s, t0, x0, &plan.u);
        let mut rng = SplitMix64(3);
        for _ in 0..30 {
            let u: Vec<Vec2> = plan
                .u
                .iter()
                .map(|u| {
                    let mut v = *u;
                    for c in v.iter_mut() {
                        *c = (*c + PERTURBATION * (2.0 * rng.next_f64() - 1.0))
                            .clamp(-s.umax, s.umax);
                    }
                    v
                })
                .collect();
            let j = objective(&table, &s, t0, x0, &u);
            assert!(
                j >= j0 - COST_ROUNDING,
                "at {x0:?}: a perturbation lowers J: {j} < {j0}"
            );
        }

        // The same solve with every QP by Clarabel.
        let mut sc = s.clone();
        sc.qp_shortcut = false;
        let mut ctl = Controller::new(&sc, GOAL);
        ctl.set_terminal(Some(table.clone()));
        let other = ctl.plan(&flow, x0, t0, &NoClock);
        assert_eq!(other.status, PlanStatus::Converged);
        assert_eq!(other.shortcut_qps, 0);
        for (a, b) in plan.u.iter().zip(&other.u) {
            let d = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
            assert!(d <= PATHS_AGREE, "at {x0:?}: the QP paths differ by {d}");
        }
    }
    assert!(active > 0 && free > 0, "active {active}, free {free}");
}

#[test]
fn the_terminal_value_changes_the_plan_and_a_table_of_another_goal_does_not_count() {
    let flow = Flow::default();
    let s = settings(2.0);
    let table = table(&s);
    let plain = Controller::new(&s, GOAL).plan(&flow, [2.0, 1.0], 0.0, &NoClock);
    let mut ctl = Controller::new(&s, GOAL);
    ctl.set_terminal(Some(table.clone()));
    let with = ctl.plan(&flow, [2.0, 1.0], 0.0, &NoClock);
    assert_ne!(plain.u, with.u);
    let mut other = Controller::new(&s, [1.5, 0.5]);
    other.set_terminal(Some(table));
    let elsewhere = other.plan(&flow, [2.0, 1.0], 0.0, &NoClock);
    let fresh = Controller::new(&s, [1.5, 0.5]).plan(&flow, [2.0, 1.0], 0.0, &NoClock);
    assert_eq!(elsewhere, fresh);
}

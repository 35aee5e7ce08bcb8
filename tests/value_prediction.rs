//! What the terminal value table predicts is left to pay: the cost-to-go and its energy in
//! still water against the closed form of the linear-quadratic problem, and in the seed's
//! gyre against what the closed loop then spent.
//!
//! Still water (`A = 0`), `dx/dt = u`, stage cost `Q |x - g|^2 + R |u|^2`, thrust limit not
//! reached: the optimal feedback is `u = -sqrt(Q / R) (x - g)`, the cost-to-go
//! `V = sqrt(Q R) |x - g|^2` and its energy `E = int |u|^2 dt = sqrt(Q / R) |x - g|^2 / 2`.

use flowguide_core::flow::{DoubleGyre, Flow};
use flowguide_core::mpc::terminal::build;
use flowguide_core::mpc::{MpcSettings, NoClock, TerminalKind, ValueKey};
use flowguide_core::sim::{simulate_with, Scenario, TO_GO_CHECKS};

/// The grid's error on the discrete-time closed form at R/Q 100, 64 cells: the value
/// iteration reads the next value bilinearly, which overestimates a convex value between nodes
/// at every step of the slow (time constant sqrt(R / Q) = 10) approach; the error is first
/// order in the cell. Measured on 64 cells: the cost 7-12 % high, the energy 11-17 % (on 32
/// cells: 15-24 % and 16-25 %).
const STILL_WATER_REL_TOL: f64 = 0.20;
/// Halving the cell at least shrinks the largest error by this factor (measured: 0.49 for
/// the cost, 0.67 for the energy).
const REFINED_ERROR_RATIO: f64 = 0.75;
/// In the gyre, what the table predicts at the start of the seed's mission against what the
/// closed loop at T_H = 2 with the table spent (measured on the 64-cell grid at R/Q 2: cost
/// 4 % above, energy 8 % above; the table's own policy is a grid's, coarser than the MPC's).
const GYRE_COST_REL_TOL: f64 = 0.10;
const GYRE_ENERGY_REL_TOL: f64 = 0.15;

fn settings(r_over_q: f64, cells: usize) -> MpcSettings {
    let mut s = MpcSettings {
        horizon: 2.0,
        r_over_q,
        ..MpcSettings::default()
    };
    s.terminal.kind = TerminalKind::Value;
    s.terminal.cells = cells;
    s
}

/// The cost-to-go and its energy from `|x - g|^2 = d2` of the same problem in discrete time,
/// `x+ = x + dt u`, stage cost `dt (Q |x - g|^2 + R |u|^2)` (the MPC's with `dt`): `V = P d2`
/// with `P^2 = Q (R + P dt)`, the feedback `u = -k (x - g)`, `k = P / (R + P dt)`, so that
/// `|x - g|` shrinks by `1 - k dt` a step and the energy is `dt k^2 d2 / (1 - (1 - k dt)^2)`.
/// (As `dt -> 0`: `P -> sqrt(Q R)`, `E -> sqrt(Q / R) d2 / 2`, the module's closed form.)
fn discrete_lq(q: f64, r: f64, dt: f64, d2: f64) -> (f64, f64) {
    let p = 0.5 * (q * dt + (q * q * dt * dt + 4.0 * q * r).sqrt());
    let k = p / (r + p * dt);
    let a = 1.0 - k * dt;
    (p * d2, dt * k * k * d2 / (1.0 - a * a))
}

/// The largest relative errors (cost, energy) of the table on `cells` against
/// [`discrete_lq`], over a few points and times.
fn still_water_errors(cells: usize) -> (f64, f64) {
    let s = settings(100.0, cells);
    let still = Flow::DoubleGyre(DoubleGyre {
        amplitude: 0.0,
        ..DoubleGyre::default()
    });
    let goal = [1.0, 0.5];
    let table = build(ValueKey::new(&still, &s, goal), &mut |_, _| {}).unwrap();
    let (mut cost, mut energy) = (0.0f64, 0.0f64);
    for x in [[1.4, 0.5], [0.7, 0.3], [1.25, 0.75]] {
        let d2 = (x[0] - goal[0]).powi(2) + (x[1] - goal[1]).powi(2);
        let (v, e) = discrete_lq(s.q, s.r(), s.dt, d2);
        for t in [0.0, 3.3] {
            let p = table.over_holding(x, t);
            cost = cost.max((p.cost - v).abs() / v);
            energy = energy.max((p.energy - e).abs() / e);
        }
    }
    (cost, energy)
}

#[test]
fn in_still_water_the_prediction_converges_to_the_linear_quadratic_cost_to_go() {
    let coarse = still_water_errors(32);
    let fine = still_water_errors(64);
    for (what, c, f) in [("cost", coarse.0, fine.0), ("energy", coarse.1, fine.1)] {
        assert!(f <= STILL_WATER_REL_TOL, "{what}: {f} on 64 cells");
        assert!(
            f <= REFINED_ERROR_RATIO * c,
            "{what}: {c} on 32 cells, {f} on 64"
        );
    }
}

#[test]
fn in_the_gyre_the_prediction_at_the_start_is_what_the_run_then_spends() {
    let s = settings(2.0, 64);
    let sc = Scenario::default();
    let flow = Flow::default();
    let table = build(ValueKey::new(&flow, &s, sc.goal), &mut |_, _| {}).unwrap();
    let run = simulate_with(
        &flow,
        None::<&Flow>,
        &s,
        &sc,
        Some(std::sync::Arc::new(table)),
        &NoClock,
        false,
        &mut |_, _| {},
    );
    let checks = run.summary.to_go.expect("a run with a table compares");
    assert_eq!(checks.len(), TO_GO_CHECKS.len());
    // From the start, the rest of the run is the whole run.
    let first = checks[0];
    assert_eq!(first.t, sc.t0);
    assert_eq!(first.spent.cost, run.summary.j_total);
    assert_eq!(first.spent.energy, run.summary.energy);
    let rel = |p: f64, s: f64| (p - s).abs() / s;
    assert!(
        rel(first.predicted.cost, first.spent.cost) <= GYRE_COST_REL_TOL,
        "{first:?}"
    );
    assert!(
        rel(first.predicted.energy, first.spent.energy) <= GYRE_ENERGY_REL_TOL,
        "{first:?}"
    );
    // Every step carries its prediction, and what is left shrinks as the run goes.
    assert!(run.records.iter().all(|r| r.to_go.is_some()));
    for w in checks.windows(2) {
        assert!(w[1].t > w[0].t);
        assert!(w[1].spent.cost < w[0].spent.cost);
        assert!(w[1].predicted.cost < w[0].predicted.cost, "{checks:?}");
        assert!(w[1].predicted.energy > 0.0, "{checks:?}");
    }
}

#[test]
fn a_run_without_a_table_predicts_nothing() {
    let mut s = settings(2.0, 64);
    s.terminal.kind = TerminalKind::None;
    let sc = Scenario {
        duration: 2.0,
        ..Scenario::default()
    };
    let run = simulate_with(
        &Flow::default(),
        None::<&Flow>,
        &s,
        &sc,
        None,
        &NoClock,
        false,
        &mut |_, _| {},
    );
    assert!(run.summary.to_go.is_none());
    assert!(run.records.iter().all(|r| r.to_go.is_none()));
}

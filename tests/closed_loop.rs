//! The paper's closed loop: the vehicle reaches the goal and keeps station, the metrics are
//! consistent with the trajectory, and the thrust limits hold at every step.

use flowguide_config::Config;
use flowguide_core::mpc::{Mode, NoClock, Thrust};
use flowguide_core::sim::{simulate, Feedback, Run, StepStatus};

/// Distance to the goal accepted at the end of an 80-unit run (model lengths).
const FINAL_ERROR_TOL: f64 = 0.05;
/// Radius (model lengths) the settled station-keeping orbit must stay inside.
const ORBIT_RADIUS_TOL: f64 = 0.15;
/// Relative agreement of the summary with sums recomputed from the trajectory.
const SUM_TOL: f64 = 1e-12;

fn run(cfg: &Config) -> Run {
    cfg.validate().unwrap();
    simulate(
        cfg.flow.model().unwrap(),
        &cfg.mpc,
        &cfg.scenario,
        &NoClock,
        false,
        &mut |_, _| {},
    )
}

#[test]
fn paper_case_reaches_the_goal_with_consistent_metrics() {
    let cfg = Config::default();
    let r = run(&cfg);
    let s = &r.summary;
    assert_eq!(s.steps, 800);
    assert_eq!(r.records.len(), 800);
    assert!(
        s.final_error < FINAL_ERROR_TOL,
        "final error {}",
        s.final_error
    );
    assert_eq!(s.fallbacks, 0);
    assert_eq!(s.iteration_limits, 0);
    let dt = cfg.mpc.dt;
    let g = cfg.scenario.goal;
    let energy: f64 = r
        .records
        .iter()
        .map(|p| dt * (p.ux * p.ux + p.uy * p.uy))
        .sum();
    let err: f64 = r
        .records
        .iter()
        .map(|p| dt * ((p.x - g[0]).powi(2) + (p.y - g[1]).powi(2)))
        .sum();
    assert!((energy - s.energy).abs() <= SUM_TOL * energy);
    assert!((err - s.state_error).abs() <= SUM_TOL * err);
    assert_eq!(s.j_total, s.j_state + s.j_control);
    assert_eq!(s.j_control, cfg.mpc.r() * s.energy);
    // The first record is the start; the flow there is the corner's, zero.
    assert_eq!((r.records[0].x, r.records[0].y), (2.0, 1.0));
    for p in &r.records {
        assert!(p.ux.abs() <= cfg.mpc.umax && p.uy.abs() <= cfg.mpc.umax);
    }
    // It settles on an orbit around the goal for the last 20 time units.
    for p in &r.records[600..] {
        let d = (p.x - g[0]).hypot(p.y - g[1]);
        assert!(d < ORBIT_RADIUS_TOL, "left the goal ({d}) at t = {}", p.t);
    }
}

#[test]
fn round_thrust_limit_holds_and_keeps_station() {
    let mut cfg = Config::default();
    cfg.mpc.thrust = Thrust::Round;
    cfg.scenario.duration = 30.0;
    cfg.scenario.start = [0.5, 0.5];
    let r = run(&cfg);
    assert_eq!(r.summary.fallbacks, 0);
    for p in &r.records {
        let m = p.ux.hypot(p.uy);
        assert!(m <= cfg.mpc.umax * (1.0 + 1e-12), "|u| = {m}");
    }
    assert!(
        r.summary.final_error < FINAL_ERROR_TOL,
        "{}",
        r.summary.final_error
    );
}

#[test]
fn real_time_iteration_runs_without_fallbacks() {
    let mut cfg = Config::default();
    cfg.mpc.mode = Mode::Rti;
    let r = run(&cfg);
    assert_eq!(r.summary.fallbacks, 0);
    assert!(r
        .records
        .iter()
        .skip(1)
        .all(|p| p.status == StepStatus::RealTime && p.iterations == 1));
    assert!(r.summary.final_error < FINAL_ERROR_TOL);
}

#[test]
fn free_thrust_r_zero_runs_and_costs_only_state_error() {
    // R/Q = 0, the first point of the seed's Fig. 2 grid: thrust costs nothing.
    let mut cfg = Config::default();
    cfg.mpc.r_over_q = 0.0;
    cfg.scenario.duration = 30.0;
    let r = run(&cfg);
    assert_eq!(r.summary.fallbacks, 0);
    assert_eq!(r.summary.j_control, 0.0);
    assert_eq!(r.summary.j_total, r.summary.j_state);
    assert!(r.summary.energy > 0.0);
    for p in &r.records {
        assert!(p.ux.abs() <= cfg.mpc.umax && p.uy.abs() <= cfg.mpc.umax);
    }
}

#[test]
fn prediction_feedback_plans_from_the_models_own_next_state() {
    let mut cfg = Config::default();
    cfg.scenario.duration = 10.0;
    cfg.validate().unwrap();
    let told = |feedback| {
        let mut c = cfg.clone();
        c.scenario.feedback = feedback;
        simulate(
            c.flow.model().unwrap(),
            &c.mpc,
            &c.scenario,
            &NoClock,
            true,
            &mut |_, _| {},
        )
    };
    let own = told(Feedback::Prediction);
    let closed = told(Feedback::Plant);
    for w in own.records.windows(2) {
        let (prev, now) = (&w[0], &w[1]);
        let (p, q) = (
            prev.predicted.as_ref().unwrap(),
            now.predicted.as_ref().unwrap(),
        );
        assert_eq!(
            q[0], p[1],
            "t = {}: planned from the last prediction",
            now.t
        );
    }
    for r in &closed.records {
        assert_eq!(r.predicted.as_ref().unwrap()[0], [r.x, r.y], "t = {}", r.t);
    }
    // Either way the records are the plant's: its steps under the applied controls.
    for w in own.records.windows(2) {
        let x = flowguide_core::dynamics::step(
            cfg.flow.model().unwrap(),
            [w[0].x, w[0].y],
            [w[0].ux, w[0].uy],
            w[0].t,
            cfg.mpc.dt,
            cfg.scenario.plant_substeps,
        );
        assert_eq!(x, [w[1].x, w[1].y]);
    }
}

//! The paper's closed loop: the vehicle reaches the goal and keeps station, the metrics are
//! consistent with the trajectory, and the thrust limits hold at every step.

use flowguide_config::Config;
use flowguide_core::mpc::{Mode, NoClock, Thrust};
use flowguide_core::sim::{simulate, Run, StepStatus};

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

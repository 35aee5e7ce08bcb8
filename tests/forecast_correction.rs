//! The on-line correction: planning in a forecast that misses a uniform current, the
//! estimate recovers that current, and planning with it does clearly better than without.

use flowguide_config::Config;
use flowguide_core::estimate::{Corrected, CorrectionMode, CorrectionSettings};
use flowguide_core::flow::Vec2;
use flowguide_core::mpc::NoClock;
use flowguide_core::sim::{simulate_in, Run};

/// The current the forecast misses (model length / model time): a fifth of the thrust limit
/// east, a tenth south.
const MISSED: Vec2 = [0.02, -0.01];
/// How close the final estimate must come to `MISSED` (model length / model time). The
/// innovations are not exactly `MISSED - b`: the corrected model and the truth are evaluated
/// along slightly different paths within a step; 2 % of the missed current's size.
const BIAS_TOL: f64 = 5e-4;

fn run(mode: CorrectionMode) -> Run {
    let mut cfg = Config::default();
    cfg.mpc.correction = CorrectionSettings {
        mode,
        ..CorrectionSettings::default()
    };
    cfg.validate().unwrap();
    let flow = cfg.flow.model().unwrap().clone();
    // The truth: the forecast's gyre plus a uniform current.
    let truth = Corrected::uniform(&flow, MISSED);
    simulate_in(
        &flow,
        Some(&truth),
        &cfg.mpc,
        &cfg.scenario,
        &NoClock,
        false,
        &mut |_, _| {},
    )
}

#[test]
fn the_estimate_recovers_a_missed_uniform_current() {
    let r = run(CorrectionMode::Bias);
    let report = r.summary.correction.expect("correction is on");
    let b = report.bias;
    let err = (b[0] - MISSED[0]).hypot(b[1] - MISSED[1]);
    assert!(
        err < BIAS_TOL,
        "estimate {b:?} against {MISSED:?}: off by {err}"
    );
    assert_eq!(report.rejected, 0);
    // A fix at every step; the first anchors the dead reckoning, each later one is learned from.
    assert_eq!(report.accepted, r.records.len() as u64 - 1);
    // Every record holds the correction it planned with; the first is zero.
    assert_eq!(r.records[0].correction, Some([0.0, 0.0]));
    assert!(r.records.iter().all(|s| s.correction.is_some()));
}

#[test]
fn correcting_the_forecast_does_better_than_not() {
    let on = run(CorrectionMode::Bias).summary;
    let off = run(CorrectionMode::Off).summary;
    assert!(off.correction.is_none());
    assert!(
        on.j_total < off.j_total && on.state_error < off.state_error,
        "with correction J {} state error {}, without J {} state error {}",
        on.j_total,
        on.state_error,
        off.j_total,
        off.state_error
    );
}

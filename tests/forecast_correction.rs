//! The on-line correction: planning in a forecast that misses a uniform current, the
//! estimate recovers that current, and planning with it does clearly better than without.

use flowguide_config::Config;
use flowguide_core::estimate::{CorrectionMode, CorrectionSettings};
use flowguide_core::flow::{DataEnd, Domain, Flow, FlowField, Hess2, Mat2, Vec2};
use flowguide_core::mpc::NoClock;
use flowguide_core::sim::{simulate_in, Run};

/// The current the forecast misses (model length / model time): a fifth of the thrust limit
/// east, a tenth south.
const MISSED: Vec2 = [0.02, -0.01];
/// How close the final estimate must come to `MISSED` (model length / model time). The
/// innovations are not exactly `MISSED - b`: the corrected model and the truth are evaluated
/// along slightly different paths within a step; 2 % of the missed current's size.
const BIAS_TOL: f64 = 5e-4;

/// The forecast's gyre plus a uniform current.
#[derive(Clone)]
struct WithCurrent(Flow);

impl FlowField for WithCurrent {
    fn velocity(&self, p: Vec2, t: f64) -> Vec2 {
        let v = self.0.velocity(p, t);
        [v[0] + MISSED[0], v[1] + MISSED[1]]
    }
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        let (_, j) = self.0.velocity_jacobian(p, t);
        (self.velocity(p, t), j)
    }
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let (_, j, h) = self.0.velocity_jacobian_hessian(p, t);
        (self.velocity(p, t), j, h)
    }
    fn domain(&self) -> Domain {
        self.0.domain()
    }
    fn max_speed(&self) -> f64 {
        self.0.max_speed() + MISSED[0].hypot(MISSED[1])
    }
    fn cover(&mut self, _: f64, _: f64) -> Result<(), DataEnd> {
        Ok(())
    }
}

fn run(mode: CorrectionMode) -> Run {
    let mut cfg = Config::default();
    cfg.mpc.correction = CorrectionSettings {
        mode,
        ..CorrectionSettings::default()
    };
    cfg.validate().unwrap();
    let flow = cfg.flow.model().unwrap().clone();
    let truth = WithCurrent(flow.clone());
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
    assert_eq!(report.accepted, r.records.len() as u64);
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

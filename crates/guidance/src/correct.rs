//! The on-line correction of the forecast on a vehicle: each position report measures the
//! current ([`flowguide_core::estimate`]).
//!
//! An observation spans at least one control step: from an anchor report at model time `t_0`
//! to the first LOCAL_POSITION_NED report at `t_1 >= t_0 + dt` (vehicle `time_boot_ms`
//! through [`flowguide_core::frames`]), which becomes the next anchor. Spanning a step rather
//! than one report interval (0.2 s at 5 Hz) divides a position error's effect on the
//! innovation by the ratio of the two (40 at the default frames). The thrust held over the
//! span is the setpoint in force when the report at `t_1` comes (the one planned at the
//! anchor, once its answer is out); the forecast plus the current estimate, integrated over
//! `h = t_1 - t_0` by the core's one step ([`flowguide_core::dynamics::step`], the MPC's
//! substeps), predicts where the vehicle should be, and the report says where it is. Reports
//! that come slowly give longer `h`; the filter's gain `1 - exp(-h / tau)` accounts for it.
//!
//! Observations are only made while the guidance streams setpoints (otherwise the thrust is
//! not known) and are forgotten when streaming stops or the vehicle's clock goes back.
//! A report that is not finite, or whose innovation exceeds `mpc.correction.max_innovation`,
//! is counted as rejected and changes nothing; the next report is compared with it (a
//! non-finite one: with none).
//!
//! Reported with each solve as NAMED_VALUE_FLOAT `CORR_N` and `CORR_E` (the estimate, m/s,
//! NED) and in the guidance's run report.

use flowguide_core::estimate::{BiasEstimator, CorrectionReport, CorrectionSettings, Observation};
use flowguide_core::flow::{FlowField, Vec2};
use flowguide_core::mpc::MpcSettings;

/// The report the next observation starts from: where the vehicle was, and when.
#[derive(Debug, Clone, Copy)]
struct Last {
    pos: Vec2,
    t: f64,
}

/// The estimator and the report before.
#[derive(Debug, Clone)]
pub struct Correction {
    est: BiasEstimator,
    last: Option<Last>,
}

impl Correction {
    pub fn new(s: &CorrectionSettings) -> Self {
        Self {
            est: BiasEstimator::new(s),
            last: None,
        }
    }

    /// New settings (a parameter set); turning it off zeroes the estimate.
    pub fn configure(&mut self, s: &CorrectionSettings) {
        self.est.set_settings(s);
    }

    /// Forgets the report before (streaming stopped, or a reboot).
    pub fn forget(&mut self) {
        self.last = None;
    }

    /// The bias to plan with, if correction is on.
    pub fn bias(&self) -> Option<Vec2> {
        self.est.active_bias()
    }

    /// The estimate and its counts, if correction is on.
    pub fn report(&self) -> Option<CorrectionReport> {
        self.est.active_report()
    }

    /// Where the vehicle at `x` (model) at model time `t0` is at `t1`, thrusting `u`, in the
    /// forecast plus the estimate (none when correction is off): the core's one step with the
    /// MPC's substeps.
    pub fn predict<F: FlowField + ?Sized>(
        &self,
        forecast: &F,
        mpc: &MpcSettings,
        x: Vec2,
        t0: f64,
        u: Vec2,
        t1: f64,
    ) -> Vec2 {
        self.est
            .predict(forecast, x, u, t0, t1 - t0, mpc.model_substeps)
    }

    /// The report of the vehicle at `pos` (model) at model time `t`, with the thrust `u`
    /// (model velocity) in force until now. Returns what became of the observation the
    /// report made, if it made one (a report less than `mpc.dt` after the anchor makes
    /// none).
    pub fn on_report<F: FlowField + ?Sized>(
        &mut self,
        forecast: &F,
        mpc: &MpcSettings,
        pos: Vec2,
        t: f64,
        u: Vec2,
    ) -> Option<Observation> {
        if !self.est.is_on() {
            self.last = None;
            return None;
        }
        if !(pos.iter().chain(u.iter()).all(|v| v.is_finite()) && t.is_finite()) {
            // Counted as rejected; the next report starts afresh.
            self.last = None;
            return Some(self.est.observe([f64::NAN; 2], pos, 0.0));
        }
        if let Some(l) = self.last {
            if t < l.t + mpc.dt * (1.0 - 1e-9) && t >= l.t {
                return None;
            }
        }
        let seen = self.last.filter(|l| t > l.t).map(|l| {
            let predicted = self.predict(forecast, mpc, l.pos, l.t, u, t);
            self.est.observe(predicted, pos, t - l.t)
        });
        // The next observation starts here, accepted or not (a real jump costs one
        // rejection, not all the ones after it).
        self.last = Some(Last { pos, t });
        seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowguide_core::dynamics::step;
    use flowguide_core::estimate::{Corrected, CorrectionMode};
    use flowguide_core::flow::DoubleGyre;

    fn on() -> Correction {
        Correction::new(&CorrectionSettings {
            mode: CorrectionMode::Bias,
            ..CorrectionSettings::default()
        })
    }

    /// Reports of a vehicle drifting in the gyre plus a uniform current make the estimate
    /// approach that current; a NaN report and a jump do not move it.
    #[test]
    fn reports_measure_a_missed_current_and_glitches_are_refused() {
        const MISSED: Vec2 = [0.03, 0.01];
        const TOL: f64 = 1e-3;
        let g = DoubleGyre::default();
        let mpc = MpcSettings::default();
        let truth = Corrected::uniform(&g, MISSED);
        let mut c = on();
        let (mut x, u, h) = ([1.2, 0.4], [0.05, -0.02], 0.1);
        for k in 0..200 {
            let t = k as f64 * h;
            c.on_report(&g, &mpc, x, t, u);
            x = step(&truth, x, u, t, h, 4);
        }
        let b = c.bias().unwrap();
        assert!((b[0] - MISSED[0]).hypot(b[1] - MISSED[1]) < TOL, "{b:?}");
        let t = 20.0;
        assert_eq!(
            c.on_report(&g, &mpc, [f64::NAN, 0.3], t, u),
            Some(Observation::NotFinite)
        );
        c.on_report(&g, &mpc, x, t + h, u);
        assert_eq!(
            c.on_report(&g, &mpc, [x[0] + 5.0, x[1]], t + 2.0 * h, u),
            Some(Observation::TooLarge)
        );
        assert_eq!(c.bias().unwrap(), b);
        assert_eq!(c.report().unwrap().rejected, 2);
    }
}

//! The on-line correction of the forecast on a vehicle: each position report is a fix for
//! the core's estimators ([`flowguide_core::estimate`]).
//!
//! A fix spans at least one control step: from an anchor report at model time `t_0` to the
//! first LOCAL_POSITION_NED report at `t_1 >= t_0 + dt` (vehicle `time_boot_ms` through
//! [`flowguide_core::frames`]), which becomes the next anchor. Spanning a step rather than one
//! report interval (0.2 s at 5 Hz) divides a position error's effect on the innovation by the
//! ratio of the two (40 at the default frames). The span is made of pieces of held thrust:
//! when the guidance plans from a prediction between reports (sparse fixes) the thrust held
//! until then is one piece ([`Correction::held`]), and the setpoint in force when the report
//! at `t_1` comes is the last; every estimator dead-reckons the pieces through its model with
//! the MPC's substeps ([`flowguide_core::dynamics::step`]) and learns from where the report
//! says the vehicle is.
//!
//! Fixes are only made while the guidance streams setpoints (otherwise the thrust is not
//! known) and the dead reckoning is forgotten when streaming stops or the vehicle's clock goes
//! back. A report that is not finite, or whose forecast residual exceeds
//! `mpc.correction.max_innovation`, is counted as rejected and teaches nothing; the next
//! report is compared with it (a non-finite one: with none).
//!
//! Reported with each solve as NAMED_VALUE_FLOAT `CORR_N` and `CORR_E` (the velocity the
//! correction adds at the vehicle, m/s, NED) and in the guidance's run report.

use flowguide_core::estimate::{
    Correction as ModelCorrection, CorrectionReport, CorrectionSettings, Estimator, Observation,
};
use flowguide_core::flow::{DataEnd, FlowField, Vec2};
use flowguide_core::mpc::MpcSettings;

/// The report the next fix's span starts from, and how far its pieces reach.
#[derive(Debug, Clone, Copy)]
struct Last {
    /// Model time of the report.
    t: f64,
    /// Model time up to which the thrusts since are pieces of the span.
    at: f64,
}

/// The estimators and the report before.
#[derive(Debug, Clone)]
pub struct Correction {
    est: Estimator,
    last: Option<Last>,
}

impl Correction {
    pub fn new(s: &CorrectionSettings) -> Self {
        Self {
            est: Estimator::new(s),
            last: None,
        }
    }

    /// New settings (a parameter set); a change starts the estimators afresh.
    pub fn configure(&mut self, s: &CorrectionSettings) {
        self.est.set_settings(s);
    }

    /// Forgets the report before (streaming stopped, or a reboot).
    pub fn forget(&mut self) {
        self.last = None;
        self.est.forget();
    }

    /// The correction to plan in from `at` at model time `t`, if correction is on.
    pub fn correction(&self, at: Vec2, t: f64) -> Option<ModelCorrection> {
        self.est.correction(at, t)
    }

    /// The velocity the correction adds at `at` at `t`, if correction is on (model velocity).
    pub fn offset<F: FlowField + ?Sized>(&self, forecast: &F, at: Vec2, t: f64) -> Option<Vec2> {
        self.est.offset(forecast, at, t)
    }

    /// Makes `forecast`'s data resident over `[t, t_end]` and what the estimators read
    /// ([`Estimator::cover`]: the fixes they hold, at every shift the phase fit may take).
    pub fn cover<F: FlowField + ?Sized>(
        &self,
        forecast: &mut F,
        t: f64,
        t_end: f64,
    ) -> Result<(), DataEnd> {
        self.est.cover(forecast, t, t_end)
    }

    /// The estimate and its counts, if correction is on.
    pub fn report(&self) -> Option<CorrectionReport> {
        self.est.active_report()
    }

    /// Where the vehicle at `x` (model) at model time `t0` is at `t1`, thrusting `u`, in the
    /// forecast with the correction in force (none when off): the core's one step with the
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

    /// The thrust `u` (model velocity) was held until model time `t`, when another takes over
    /// before the next report: a piece of the open span.
    pub fn held<F: FlowField + ?Sized>(
        &mut self,
        forecast: &F,
        mpc: &MpcSettings,
        t: f64,
        u: Vec2,
    ) {
        if !self.est.is_on() {
            return;
        }
        if let Some(l) = &mut self.last {
            if t > l.at && u.iter().all(|v| v.is_finite()) {
                self.est
                    .advance(forecast, u, l.at, t - l.at, mpc.model_substeps);
                l.at = t;
            }
        }
    }

    /// The report of the vehicle at `pos` (model) at model time `t`, with the thrust `u`
    /// (model velocity) in force until now. Returns what became of the fix the report made,
    /// if it made one (a report less than `mpc.dt` after the anchor makes none).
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
            self.forget();
            return Some(self.est.fix(forecast, [f64::NAN; 2], t));
        }
        if let Some(l) = self.last {
            if t < l.t + mpc.dt * (1.0 - 1e-9) && t >= l.t {
                return None;
            }
            if t > l.at {
                self.est
                    .advance(forecast, u, l.at, t - l.at, mpc.model_substeps);
            } else if t < l.t {
                // The clock went back: start afresh from this report.
                self.est.forget();
            }
        }
        let seen = self.est.fix(forecast, pos, t);
        // The next fix's span starts here, accepted or not (a real jump costs one rejection,
        // not all the ones after it).
        self.last = Some(Last { t, at: t });
        match seen {
            Observation::Anchored => None,
            o => Some(o),
        }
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
        let b = c.report().unwrap().bias;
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
        assert_eq!(c.report().unwrap().bias, b);
        assert_eq!(c.report().unwrap().rejected, 2);
    }
}

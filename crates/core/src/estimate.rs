//! On-line correction of the forecast: the vehicle's own motion measures the current.
//!
//! Over a step of length `h` with thrust `u` held, the vehicle moves from `x_0` to `x_1`; the
//! planner's model (forecast plus the current correction `b`) predicted `x̂_1`. The innovation
//!
//! ```text
//! e = (x_1 - x̂_1) / h      (model length / model time)
//! ```
//!
//! is the step-mean of `v_true - v_forecast - b` along the track (the prediction uses the
//! bias uniformly: over one step the vehicle stays where it was measured). The estimate is a
//! filtered local bias: `b <- b + alpha e`, `alpha = 1 - exp(-h / tau)`, an exponential
//! average of the forecast's error with time constant `tau` that tolerates irregular report
//! intervals.
//!
//! The planner plans in the forecast plus the bias where and when it was measured, fading
//! with distance and with time ahead ([`Corrected`]):
//!
//! ```text
//! v(x, t) = v_forecast(x, t) + b w(x, t),
//! w = exp(-|x - x_0|^2 / (2 L^2)) exp(-(t - t_0) / T_d)      (t >= t_0)
//! ```
//!
//! about the vehicle's state `x_0` at the planning time `t_0`, with `L = length` and
//! `T_d = horizon_decay` (either 0: no fading in that direction, a uniform bias). The
//! Jacobian and Hessian carry the weight's exact derivatives,
//! `d(b_i w)/dx_j = -b_i w (x - x_0)_j / L^2` and
//! `d^2(b_i w)/dx_j dx_k = b_i w ((x - x_0)_j (x - x_0)_k / L^4 - delta_jk / L^2)`.
//!
//! Why a local bias and not a field estimated over the whole domain: the vehicle samples the
//! error only along its own track, one point at a time. Within about one correlation length
//! of where it was measured the error is nearly that bias; beyond it, nothing is known, and
//! the fading returns the plan to the forecast rather than carrying a local error across
//! the horizon (a Gaussian process with a squared-exponential kernel, conditioned on the
//! latest point only, has this mean). `tau` should be below the error's correlation time (it
//! forgets the error of places left behind).
//!
//! An innovation that is not finite or is larger than `max_innovation` (a glitched position, a
//! reboot, a teleport) is rejected and counted; it never enters the estimate.

use serde::{Deserialize, Serialize};

use crate::dynamics::step;
use crate::flow::{DataEnd, Domain, FlowField, Hess2, Mat2, Place, Vec2};
use crate::validate::{check_min, InvalidField};

/// Whether the planner corrects its forecast on line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CorrectionMode {
    /// Plan in the forecast as it is (the default).
    #[default]
    Off,
    /// Plan in the forecast plus the filtered local bias.
    Bias,
}

impl std::str::FromStr for CorrectionMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::validate::variant_from_str(s)
    }
}

/// The on-line correction's settings (`[mpc.correction]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CorrectionSettings {
    /// `off` or `bias`. Default `off`.
    pub mode: CorrectionMode,
    /// Time constant `tau` of the filter (model time). Default 0.25 (two and a half control
    /// steps of the seed's dt; chosen on the eddy study's tuning seeds, docs/forecast.md).
    pub time_constant: f64,
    /// Largest innovation accepted (model length / model time). Default 1 (about three
    /// times the double gyre's peak speed).
    pub max_innovation: f64,
    /// Length `L` over which the correction fades about where it was measured (model
    /// length); 0: it does not fade with distance. Default 0.
    pub length: f64,
    /// Time `T_d` over which the correction fades along the horizon (model time); 0: it does
    /// not fade. Default 0.
    pub horizon_decay: f64,
}

impl Default for CorrectionSettings {
    fn default() -> Self {
        Self {
            mode: CorrectionMode::Off,
            time_constant: 0.25,
            max_innovation: 1.0,
            length: 0.0,
            horizon_decay: 0.0,
        }
    }
}

impl CorrectionSettings {
    /// How a correction measured at `at` at model time `t` fades (its `length` and
    /// `horizon_decay`).
    pub fn fade(&self, at: Vec2, t: f64) -> Fade {
        Fade {
            at,
            t,
            length: self.length,
            decay: self.horizon_decay,
        }
    }

    /// Whether these are the defaults (runs with them are written without the table).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the fields; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_min(
            "mpc.correction.time_constant",
            self.time_constant,
            0.0,
            true,
        )?;
        check_min(
            "mpc.correction.max_innovation",
            self.max_innovation,
            0.0,
            true,
        )?;
        check_min("mpc.correction.length", self.length, 0.0, false)?;
        check_min(
            "mpc.correction.horizon_decay",
            self.horizon_decay,
            0.0,
            false,
        )?;
        Ok(())
    }
}

/// What became of one observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observation {
    /// It moved the estimate.
    Accepted,
    /// Correction is off: nothing was estimated.
    Off,
    /// A position or the interval was not finite, or the interval not positive.
    NotFinite,
    /// The innovation was larger than `max_innovation`.
    TooLarge,
}

/// The estimate and its counts, as a run reports them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CorrectionReport {
    /// The current estimate of `v_true - v_forecast` (model length / model time).
    pub bias: Vec2,
    pub accepted: u64,
    pub rejected: u64,
}

/// The filtered local bias ([module](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct BiasEstimator {
    settings: CorrectionSettings,
    report: CorrectionReport,
}

impl BiasEstimator {
    /// A zero estimate with validated settings `s`.
    pub fn new(s: &CorrectionSettings) -> Self {
        Self {
            settings: *s,
            report: CorrectionReport::default(),
        }
    }

    /// Replaces the settings (a parameter set), keeping the estimate; turning it off zeroes it.
    pub fn set_settings(&mut self, s: &CorrectionSettings) {
        self.settings = *s;
        if s.mode == CorrectionMode::Off {
            self.report.bias = [0.0, 0.0];
        }
    }

    /// Whether the planner should plan in the corrected forecast.
    pub fn is_on(&self) -> bool {
        self.settings.mode != CorrectionMode::Off
    }

    /// The estimate (zero when off).
    pub fn bias(&self) -> Vec2 {
        self.report.bias
    }

    /// The flow to plan in from the vehicle's state `at` at model time `t`: the forecast
    /// plus the estimate, fading as the settings say.
    pub fn model<'a, F: ?Sized>(&self, forecast: &'a F, at: Vec2, t: f64) -> Corrected<'a, F> {
        Corrected {
            forecast,
            bias: self.report.bias,
            fade: self.settings.fade(at, t),
        }
    }

    /// The flow a step is predicted in: the forecast plus the estimate, uniform.
    pub fn uniform<'a, F: ?Sized>(&self, forecast: &'a F) -> Corrected<'a, F> {
        Corrected::uniform(forecast, self.report.bias)
    }

    /// Where a vehicle at `x` at model time `t` is after `h`, thrusting `u`, by the model
    /// observations are checked against: the forecast plus the estimate, uniform, through
    /// the core's one step with `substeps` RK4 substeps.
    pub fn predict<F: FlowField + ?Sized>(
        &self,
        forecast: &F,
        x: Vec2,
        u: Vec2,
        t: f64,
        h: f64,
        substeps: usize,
    ) -> Vec2 {
        step(&self.uniform(forecast), x, u, t, h, substeps)
    }

    /// The estimate to plan with, if correction is on.
    pub fn active_bias(&self) -> Option<Vec2> {
        self.is_on().then_some(self.report.bias)
    }

    /// The estimate and its counts, if correction is on.
    pub fn active_report(&self) -> Option<CorrectionReport> {
        self.is_on().then_some(self.report)
    }

    /// The estimate and its counts.
    pub fn report(&self) -> CorrectionReport {
        self.report
    }

    /// Takes the observed position `actual` after an interval `h` (model time) for which the
    /// corrected model predicted `predicted`.
    pub fn observe(&mut self, predicted: Vec2, actual: Vec2, h: f64) -> Observation {
        if !self.is_on() {
            return Observation::Off;
        }
        let finite = predicted.iter().chain(actual.iter()).all(|v| v.is_finite());
        if !(finite && h > 0.0 && h.is_finite()) {
            self.report.rejected += 1;
            return Observation::NotFinite;
        }
        let e = [
            (actual[0] - predicted[0]) / h,
            (actual[1] - predicted[1]) / h,
        ];
        if e[0].hypot(e[1]) > self.settings.max_innovation {
            self.report.rejected += 1;
            return Observation::TooLarge;
        }
        let alpha = 1.0 - (-h / self.settings.time_constant).exp();
        self.report.bias[0] += alpha * e[0];
        self.report.bias[1] += alpha * e[1];
        self.report.accepted += 1;
        Observation::Accepted
    }
}

/// Where the correction was measured and how it fades (see the [module](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fade {
    pub at: Vec2,
    pub t: f64,
    /// `L` (0: no fading with distance).
    pub length: f64,
    /// `T_d` (0: no fading with time).
    pub decay: f64,
}

impl Fade {
    /// No fading: a uniform correction.
    pub const NONE: Fade = Fade {
        at: [0.0, 0.0],
        t: 0.0,
        length: 0.0,
        decay: 0.0,
    };

    /// The weight `w`, its gradient and its Hessian at `(p, t)`.
    fn weight(&self, p: Vec2, t: f64) -> (f64, Vec2, Mat2) {
        let mut w = 1.0;
        if self.decay > 0.0 {
            w *= (-(t - self.t).max(0.0) / self.decay).exp();
        }
        if self.length <= 0.0 {
            return (w, [0.0; 2], [[0.0; 2]; 2]);
        }
        let d = [p[0] - self.at[0], p[1] - self.at[1]];
        let l2 = self.length * self.length;
        w *= (-(d[0] * d[0] + d[1] * d[1]) / (2.0 * l2)).exp();
        let g = [-w * d[0] / l2, -w * d[1] / l2];
        let mut h = [[0.0; 2]; 2];
        for j in 0..2 {
            for k in 0..2 {
                let delta = if j == k { 1.0 } else { 0.0 };
                h[j][k] = w * (d[j] * d[k] / (l2 * l2) - delta / l2);
            }
        }
        (w, g, h)
    }
}

/// A forecast plus a correction `bias` faded by `fade`: what the planner plans in.
#[derive(Debug, Clone)]
pub struct Corrected<'a, F: ?Sized> {
    pub forecast: &'a F,
    pub bias: Vec2,
    pub fade: Fade,
}

impl<'a, F: ?Sized> Corrected<'a, F> {
    /// `forecast` plus `bias` everywhere.
    pub fn uniform(forecast: &'a F, bias: Vec2) -> Self {
        Self {
            forecast,
            bias,
            fade: Fade::NONE,
        }
    }
}

impl<F: FlowField + ?Sized> FlowField for Corrected<'_, F> {
    fn velocity(&self, p: Vec2, t: f64) -> Vec2 {
        let v = self.forecast.velocity(p, t);
        let (w, _, _) = self.fade.weight(p, t);
        [v[0] + self.bias[0] * w, v[1] + self.bias[1] * w]
    }
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        // Without the forecast's second derivatives (the expensive part of a gridded flow).
        let (mut v, mut j) = self.forecast.velocity_jacobian(p, t);
        let (w, g, _) = self.fade.weight(p, t);
        for i in 0..2 {
            v[i] += self.bias[i] * w;
            for a in 0..2 {
                j[i][a] += self.bias[i] * g[a];
            }
        }
        (v, j)
    }
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let (mut v, mut j, mut h) = self.forecast.velocity_jacobian_hessian(p, t);
        let (w, g, hw) = self.fade.weight(p, t);
        for i in 0..2 {
            v[i] += self.bias[i] * w;
            for a in 0..2 {
                j[i][a] += self.bias[i] * g[a];
                for b in 0..2 {
                    h[i][a][b] += self.bias[i] * hw[a][b];
                }
            }
        }
        (v, j, h)
    }
    fn domain(&self) -> Domain {
        self.forecast.domain()
    }
    fn max_speed(&self) -> f64 {
        self.forecast.max_speed() + self.bias[0].hypot(self.bias[1])
    }
    fn forcing_omega(&self) -> Option<f64> {
        self.forecast.forcing_omega()
    }
    fn eddy_centre(&self) -> Option<Vec2> {
        self.forecast.eddy_centre()
    }
    fn place(&self, p: Vec2) -> Place {
        self.forecast.place(p)
    }
    fn keep_out(&self, p: Vec2) -> Option<(f64, Vec2, Mat2)> {
        self.forecast.keep_out(p)
    }
    fn data_span(&self) -> Option<(f64, f64)> {
        self.forecast.data_span()
    }
    fn cover(&mut self, _t_from: f64, _t_to: f64) -> Result<(), DataEnd> {
        // The forecast is borrowed: its owner covers it.
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on() -> BiasEstimator {
        BiasEstimator::new(&CorrectionSettings {
            mode: CorrectionMode::Bias,
            ..CorrectionSettings::default()
        })
    }

    /// The faded correction's Jacobian and Hessian are the central differences of its
    /// velocity and Jacobian.
    #[test]
    fn faded_derivatives_match_finite_differences() {
        const H: f64 = 1e-6;
        const TOL: f64 = 1e-6;
        let g = crate::flow::DoubleGyre::default();
        let c = Corrected {
            forecast: &g,
            bias: [0.04, -0.03],
            fade: Fade {
                at: [1.0, 0.4],
                t: 2.0,
                length: 0.3,
                decay: 1.5,
            },
        };
        let (p, t) = ([1.2, 0.55], 3.1);
        let (_, j, h) = c.velocity_jacobian_hessian(p, t);
        for k in 0..2 {
            let (mut a, mut b) = (p, p);
            a[k] += H;
            b[k] -= H;
            let (va, ja) = c.velocity_jacobian(a, t);
            let (vb, jb) = c.velocity_jacobian(b, t);
            for i in 0..2 {
                assert!(((va[i] - vb[i]) / (2.0 * H) - j[i][k]).abs() < TOL);
                for l in 0..2 {
                    assert!(((ja[i][l] - jb[i][l]) / (2.0 * H) - h[i][l][k]).abs() < TOL);
                }
            }
        }
        // At the point and time it was measured the whole bias applies.
        let v = c.velocity([1.0, 0.4], 2.0);
        let vg = g.velocity([1.0, 0.4], 2.0);
        assert_eq!(v, [vg[0] + 0.04, vg[1] - 0.03]);
    }

    #[test]
    fn off_estimates_nothing() {
        let mut e = BiasEstimator::new(&CorrectionSettings::default());
        assert_eq!(e.observe([0.0, 0.0], [1.0, 0.0], 0.1), Observation::Off);
        assert_eq!(e.bias(), [0.0, 0.0]);
    }

    #[test]
    fn bad_observations_are_rejected_and_leave_the_estimate() {
        let mut e = on();
        assert_eq!(
            e.observe([0.0, 0.0], [0.001, 0.0], 0.1),
            Observation::Accepted
        );
        let b = e.bias();
        assert_eq!(
            e.observe([0.0, 0.0], [f64::NAN, 0.0], 0.1),
            Observation::NotFinite
        );
        assert_eq!(
            e.observe([0.0, 0.0], [0.0, 0.0], 0.0),
            Observation::NotFinite
        );
        assert_eq!(
            e.observe([0.0, 0.0], [5.0, 0.0], 0.1),
            Observation::TooLarge
        );
        assert_eq!(e.bias(), b);
        assert_eq!((e.report().accepted, e.report().rejected), (1, 3));
    }
}

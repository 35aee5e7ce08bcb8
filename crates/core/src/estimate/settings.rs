//! The correction's settings (`[mpc.correction]` and its tables), with their defaults and
//! checks. Units: model length, model time, model velocity.

use serde::{Deserialize, Serialize};

use super::{Candidate, Fade};
use crate::flow::Vec2;
use crate::validate::{check_min, invalid, InvalidField};

/// Whether and how the planner corrects its forecast on line ([module](super)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CorrectionMode {
    /// Plan in the forecast as it is (the default).
    #[default]
    Off,
    /// The recommended estimators with their guard: plan in whichever model has predicted
    /// the recent fixes best.
    On,
    /// The filtered local bias alone.
    Bias,
    /// The augmented-state Kalman filter alone.
    Kalman,
    /// The time shift and speed scale fit alone.
    Phase,
    /// The Gaussian-process error field alone.
    Field,
}

impl CorrectionMode {
    /// MPC_CORR's value of each mode (0 off, 1 on, 2 bias, 3 kalman, 4 phase, 5 field).
    pub const PARAM: [(CorrectionMode, u8); 6] = [
        (Self::Off, 0),
        (Self::On, 1),
        (Self::Bias, 2),
        (Self::Kalman, 3),
        (Self::Phase, 4),
        (Self::Field, 5),
    ];
}

impl std::str::FromStr for CorrectionMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::validate::variant_from_str(s)
    }
}

/// The augmented-state Kalman filter's noise settings (`[mpc.correction.kalman]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KalmanSettings {
    /// Random-walk intensity of the current error `b` (model velocity / sqrt(model time)): how
    /// fast the error the vehicle meets may change. Default 0.1.
    pub bias_noise: f64,
    /// Random-walk intensity of the position (model length / sqrt(model time)): the motion
    /// the model explains neither by the forecast nor by `b`. Default 0.002.
    pub position_noise: f64,
    /// Prior standard deviation of `b` at the first fix (model velocity). Default 0.1.
    pub initial_bias: f64,
}

impl Default for KalmanSettings {
    fn default() -> Self {
        Self {
            bias_noise: 0.1,
            position_noise: 0.002,
            initial_bias: 0.1,
        }
    }
}

/// The time shift and speed scale fit's settings (`[mpc.correction.phase]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhaseSettings {
    /// Length of the window of fixes the fit uses (model time). Default 3.
    pub window: f64,
    /// Segments (fix to fix) the window keeps however old they are: sparse fixes need a
    /// longer window to tell the fit from their noise. Default 10 (a fix every step keeps
    /// 30 in the 3-unit window; a fix every 10 steps keeps 10 time units).
    pub min_segments: usize,
    /// Largest time shift searched, either way (model time). Default 5 (half the gyre's period).
    pub max_shift: f64,
    /// Spacing of the global search over the shift (model time). Default 0.1.
    pub grid_step: f64,
    /// The global search runs every this many fixes once the window holds
    /// `search_segments` segments (a local refinement at every fix). Default 1.
    pub search_every: usize,
    /// Segments (fix to fix) the window must hold before the global search runs: fewer
    /// noisy ones fit many shifts as well as the right one. Default 4.
    pub search_segments: usize,
    /// Largest relative speed error fitted: `k` in `[1 - e, 1 + e]`. Default 0.5.
    pub max_scale_error: f64,
    /// Prior standard deviation of the shift (model time): a weak pull toward the forecast's
    /// own timing. Default 3.
    pub shift_prior: f64,
    /// Largest displacement of the forecast's features fitted, per axis (model length; 0: none
    /// fitted). Default 0.25 (a quarter of the gyre's height).
    pub max_displacement: f64,
    /// A new fit replaces the one held only when the fixes tell them apart: the drop of the
    /// window's residuals, in units of the fixes' noise (`fix_noise`), must exceed the
    /// chi-squared quantile of this probability for the fitted parameters' count (0: every
    /// fit is taken). Default 0 (measured on the tuning seeds, docs/forecast.md: at 0.95 it
    /// held back the fit of a truth 25 % faster, 1.318 against 1.024, and settled no more
    /// runs under noisy fixes).
    pub significance: f64,
}

impl Default for PhaseSettings {
    fn default() -> Self {
        Self {
            window: 3.0,
            min_segments: 10,
            max_shift: 5.0,
            grid_step: 0.1,
            search_every: 1,
            search_segments: 4,
            max_scale_error: 0.5,
            shift_prior: 3.0,
            max_displacement: 0.25,
            significance: 0.0,
        }
    }
}

/// The Gaussian-process error field's settings (`[mpc.correction.field]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FieldSettings {
    /// Correlation length of the error field (model length). Default 0.3.
    pub length: f64,
    /// Correlation time of the error field (model time). Default 2.
    pub time: f64,
    /// Prior standard deviation of the error per axis (model velocity). Default 0.06.
    pub prior_rms: f64,
    /// Standard deviation of one innovation per axis beyond the fixes' own noise (model velocity). Default 0.01.
    pub noise: f64,
    /// Innovations kept (the most recent). Default 24.
    pub points: usize,
}

impl Default for FieldSettings {
    fn default() -> Self {
        Self {
            length: 0.3,
            time: 2.0,
            prior_rms: 0.06,
            noise: 0.01,
            points: 24,
        }
    }
}

/// The guard's settings (`[mpc.correction.guard]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuardSettings {
    /// How far ahead a candidate is scored (model time): its model as it was at the fix this
    /// long ago predicts where the vehicle is now. Default 4 (the seed's horizon: how far a
    /// plan uses the model; chosen on the tuning seeds, docs/forecast.md: scored 2 ahead, a
    /// local bias that predicts the next 2 units well but plans the whole horizon badly won
    /// under small lags).
    pub lead: f64,
    /// Time constant of the forgetting of past residuals (model time). Default 2.
    pub window: f64,
    /// A candidate replaces the one in use only when its score is below `(1 - margin)` times
    /// the other's. Default 0.1.
    pub margin: f64,
    /// Fixes learned from before the guard leaves the forecast. Default 2 (chosen on the
    /// tuning seeds: with a fix every 10 steps, 5 kept a lagged forecast for 5 time units).
    pub min_fixes: usize,
    /// The evidence gate of a candidate that measures its own (the phase fit: the fraction
    /// of the forecast's residual power over its window that it explains): it may be chosen
    /// once that fraction reaches `evidence_enter`, and until it falls below
    /// `evidence_leave`. Defaults 0.9 and 0.7 (chosen on the tuning seeds, docs/forecast.md).
    pub evidence_enter: f64,
    pub evidence_leave: f64,
    /// Which estimators the guard may choose beside the forecast. Default: `phase` and
    /// `kalman` (chosen on the tuning seeds, docs/forecast.md: the Kalman filter's bias,
    /// fading with distance and scored over the horizon, plans eddies the phase fit cannot
    /// explain; the plain bias and the error field add nothing).
    pub bias: bool,
    pub kalman: bool,
    pub phase: bool,
    pub field: bool,
}

impl Default for GuardSettings {
    fn default() -> Self {
        Self {
            lead: 4.0,
            window: 2.0,
            margin: 0.1,
            min_fixes: 2,
            evidence_enter: 0.9,
            evidence_leave: 0.7,
            bias: false,
            kalman: true,
            phase: true,
            field: false,
        }
    }
}

/// The on-line correction's settings (`[mpc.correction]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CorrectionSettings {
    /// `off`, `on`, `bias`, `kalman`, `phase` or `field`. Default `off`.
    pub mode: CorrectionMode,
    /// Standard deviation of a position fix per axis (model length), for every estimator:
    /// the Kalman filter's measurement noise, the error field's innovation noise, the phase
    /// fit's noise floor. Default 0.0001 (fixes nearly exact; set it to the sensor's. Chosen
    /// on the tuning seeds, docs/forecast.md: at 0.001 the phase fit's noise floor, 4
    /// sigma^2 / h^2 a segment of h = 0.1, hid a lag of 0.25 and the first units of an
    /// omega error from the guard's evidence gate).
    pub fix_noise: f64,
    /// Time constant `tau` of the bias filter (`bias`; model time). Default 0.25 (chosen on the eddy study's tuning seeds, docs/forecast.md).
    pub time_constant: f64,
    /// Largest residual velocity of the forecast accepted (model velocity). Default 1 (about
    /// three times the double gyre's peak speed).
    pub max_innovation: f64,
    /// Length `L` over which the bias fades about where it was measured (model length);
    /// 0: it does not fade with distance. Default 0.3 (an eddy's correlation length: a bias
    /// measured in one eddy says little about the next; chosen on the tuning seeds).
    pub length: f64,
    /// Time `T_d` over which the bias fades along the horizon (model time); 0: it does not
    /// fade. Default 0.
    pub horizon_decay: f64,
    pub kalman: KalmanSettings,
    pub phase: PhaseSettings,
    pub field: FieldSettings,
    pub guard: GuardSettings,
}

impl Default for CorrectionSettings {
    fn default() -> Self {
        Self {
            mode: CorrectionMode::Off,
            fix_noise: 0.0001,
            time_constant: 0.25,
            max_innovation: 1.0,
            length: 0.3,
            horizon_decay: 0.0,
            kalman: KalmanSettings::default(),
            phase: PhaseSettings::default(),
            field: FieldSettings::default(),
            guard: GuardSettings::default(),
        }
    }
}

impl CorrectionSettings {
    /// Whether candidate `c` runs: the forecast always (the guard and the refusal of glitches
    /// compare with it), a named mode's own estimator, and in `on` the guard's choices.
    pub fn runs(&self, c: Candidate) -> bool {
        let g = &self.guard;
        match (self.mode, c) {
            (_, Candidate::Forecast) => true,
            (CorrectionMode::On, Candidate::Bias) => g.bias,
            (CorrectionMode::On, Candidate::Kalman) => g.kalman,
            (CorrectionMode::On, Candidate::Phase) => g.phase,
            (CorrectionMode::On, Candidate::Field) => g.field,
            (CorrectionMode::Bias, Candidate::Bias)
            | (CorrectionMode::Kalman, Candidate::Kalman)
            | (CorrectionMode::Phase, Candidate::Phase)
            | (CorrectionMode::Field, Candidate::Field) => true,
            _ => false,
        }
    }

    /// How a bias measured at `at` at model time `t` fades (its `length` and `horizon_decay`).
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
        let p = "mpc.correction";
        let pos = |name: &str, v: f64| check_min(&format!("{p}.{name}"), v, 0.0, true);
        let nonneg = |name: &str, v: f64| check_min(&format!("{p}.{name}"), v, 0.0, false);
        pos("time_constant", self.time_constant)?;
        nonneg("fix_noise", self.fix_noise)?;
        pos("max_innovation", self.max_innovation)?;
        nonneg("length", self.length)?;
        nonneg("horizon_decay", self.horizon_decay)?;
        let k = &self.kalman;
        nonneg("kalman.bias_noise", k.bias_noise)?;
        nonneg("kalman.position_noise", k.position_noise)?;
        pos("kalman.initial_bias", k.initial_bias)?;
        let ph = &self.phase;
        pos("phase.window", ph.window)?;
        if ph.min_segments < 2 {
            return Err(invalid(
                &format!("{p}.phase.min_segments"),
                "must be at least 2",
            ));
        }
        nonneg("phase.max_shift", ph.max_shift)?;
        pos("phase.grid_step", ph.grid_step)?;
        if ph.search_every == 0 {
            return Err(invalid(
                &format!("{p}.phase.search_every"),
                "must be at least 1",
            ));
        }
        if ph.max_shift / ph.grid_step > 10_000.0 {
            return Err(invalid(
                &format!("{p}.phase.grid_step"),
                "gives more than 10000 shifts to search",
            ));
        }
        nonneg("phase.max_scale_error", ph.max_scale_error)?;
        if ph.max_scale_error >= 1.0 {
            return Err(invalid(
                &format!("{p}.phase.max_scale_error"),
                format!("must be below 1, got {}", ph.max_scale_error),
            ));
        }
        pos("phase.shift_prior", ph.shift_prior)?;
        nonneg("phase.max_displacement", ph.max_displacement)?;
        if !(0.0..1.0).contains(&ph.significance) {
            return Err(invalid(
                &format!("{p}.phase.significance"),
                format!("must be in [0, 1), got {}", ph.significance),
            ));
        }
        let f = &self.field;
        pos("field.length", f.length)?;
        pos("field.time", f.time)?;
        pos("field.prior_rms", f.prior_rms)?;
        pos("field.noise", f.noise)?;
        if f.points == 0 || f.points > 200 {
            return Err(invalid(&format!("{p}.field.points"), "must be in 1..=200"));
        }
        let g = &self.guard;
        pos("guard.lead", g.lead)?;
        pos("guard.window", g.window)?;
        nonneg("guard.margin", g.margin)?;
        if g.margin >= 1.0 {
            return Err(invalid(
                &format!("{p}.guard.margin"),
                format!("must be below 1, got {}", g.margin),
            ));
        }
        for (name, v) in [
            ("evidence_enter", g.evidence_enter),
            ("evidence_leave", g.evidence_leave),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(invalid(
                    &format!("{p}.guard.{name}"),
                    format!("must be in [0, 1], got {v}"),
                ));
            }
        }
        if g.evidence_leave > g.evidence_enter {
            return Err(invalid(
                &format!("{p}.guard.evidence_leave"),
                format!(
                    "must not exceed evidence_enter ({}), got {}",
                    g.evidence_enter, g.evidence_leave
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A change that spoils one field.
    type Spoil = fn(&mut CorrectionSettings);

    /// A bad value of the phase fit's and the guard's settings is refused, naming its field.
    #[test]
    fn bad_values_name_their_field() {
        let cases: [(&str, Spoil); 5] = [
            ("mpc.correction.phase.min_segments", |s| {
                s.phase.min_segments = 1
            }),
            ("mpc.correction.phase.significance", |s| {
                s.phase.significance = 1.0
            }),
            ("mpc.correction.phase.significance", |s| {
                s.phase.significance = -0.1
            }),
            ("mpc.correction.phase.max_scale_error", |s| {
                s.phase.max_scale_error = 1.0
            }),
            ("mpc.correction.guard.evidence_leave", |s| {
                s.guard.evidence_leave = s.guard.evidence_enter + 0.05
            }),
        ];
        assert!(CorrectionSettings::default().validate().is_ok());
        for (field, spoil) in cases {
            let mut s = CorrectionSettings::default();
            spoil(&mut s);
            assert_eq!(s.validate().unwrap_err().field, field);
        }
    }
}

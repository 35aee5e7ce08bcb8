//! On-line correction of the forecast: the vehicle's own motion measures the current.
//!
//! The vehicle gets position fixes `z_j` at model times `t_j` (every control step, or every
//! `K` steps with dead reckoning between them, with noise or without:
//! [`crate::sensing`]). Between two fixes it holds known thrusts `u_k` over pieces `h_k`. Each
//! *candidate model* `c` of the current (the forecast, or the forecast corrected by one
//! estimator) dead-reckons the vehicle from its last fix through its model,
//!
//! ```text
//! x̂_c(t_{j+1}) = Phi_c(z_j; u_k, h_k ...)       (the core's one RK4 step per piece)
//! r_c,j+1 = z_{j+1} - x̂_c(t_{j+1})              (its one-fix-ahead residual, model length)
//! ```
//!
//! and then learns from the fix. The estimators ([`CorrectionMode`]):
//!
//! | mode | the model planned in | learns | module |
//! |---|---|---|---|
//! | `off` | `v_f(x, t)` | nothing | |
//! | `bias` | `v_f + b w(x, t)` | a filtered local bias | [`bias`] |
//! | `kalman` | `v_f + b` | `[x, b]` by an augmented-state Kalman filter (offset-free MPC) | [`kalman`] |
//! | `phase` | `k v_f(x - d, t + s)` | the forecast's time shift `s`, speed scale `k` and displacement `d` over a window | [`phase`] |
//! | `field` | `v_f + m(x, t)` | a Gaussian-process mean of the error field from the track's innovations | [`field`] |
//! | `on` | the candidate the [`guard`] selects | the guard's candidates (`guard.*`; the phase fit by default), side by side | [`guard`] |
//!
//! `on` (MPC_CORR = 1) is the recommended setting: the guard's candidates run beside the
//! forecast, and the plan uses a correction only while it explains the fixes and has not
//! predicted the vehicle's motion over a planning span worse than the forecast; otherwise
//! the forecast itself. docs/forecast.md gives the measurements behind it.
//!
//! A fix is refused (counted, learned from by nobody) when it or its interval is not finite,
//! or when the forecast's own residual velocity `|r_off| / (t_{j+1} - t_j)` exceeds
//! `max_innovation` (a glitch, a reboot, a teleport); every candidate then restarts from it.
//!
//! Units: model length, model time, model velocity; frame: the model frame (east, north).

pub mod bias;
pub mod correction;
pub mod field;
pub mod guard;
pub mod kalman;
pub mod phase;
mod settings;
mod track;

pub use correction::{Corrected, Correction, Fade, FieldMean};
pub use settings::{
    CorrectionMode, CorrectionSettings, FieldSettings, GuardSettings, KalmanSettings, PhaseSettings,
};

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::dynamics::step;
use crate::flow::{DataEnd, FlowField, Vec2};

use bias::BiasFilter;
use field::FieldFit;
use guard::Guard;
use kalman::Kalman;
use phase::PhaseFit;
use track::{Piece, Track};

/// A fix the guard scores from: where and when, and each candidate's model then.
#[derive(Debug, Clone)]
struct Past {
    z: Vec2,
    t: f64,
    models: [Option<Correction>; 5],
}

/// What became of one fix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observation {
    /// The estimators learned from it.
    Accepted,
    /// The first fix (or the first after [`Estimator::forget`]): the dead reckoning starts
    /// from it; nothing to compare with yet.
    Anchored,
    /// Correction is off: nothing was estimated.
    Off,
    /// A position or the interval was not finite, or the interval not positive.
    NotFinite,
    /// The forecast's residual velocity was larger than `max_innovation`.
    TooLarge,
}

/// The candidates, by name (the `on` guard's choices, and what a report says was planned in).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Candidate {
    /// The forecast as it is.
    Forecast,
    Bias,
    Kalman,
    Phase,
    Field,
}

impl Candidate {
    /// In the guard's order (the forecast first: it wins ties).
    pub const ALL: [Candidate; 5] = [
        Candidate::Forecast,
        Candidate::Bias,
        Candidate::Kalman,
        Candidate::Phase,
        Candidate::Field,
    ];

    /// Its place in [`Candidate::ALL`] (and in the guard's arrays).
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// The estimate and its counts, as a run reports them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CorrectionReport {
    /// The bias of the model planned in (model velocity; zero for the forecast and `field`).
    pub bias: Vec2,
    /// Fixes learned from, and refused.
    pub accepted: u64,
    pub rejected: u64,
    /// The model planned in at the end (`on`: the guard's last choice).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub selected: Option<Candidate>,
    /// The `phase` estimator's time shift `s` (model time) and speed scale `k`, when it runs.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub shift: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub scale: Option<f64>,
    /// The `phase` estimator's displacement `d` (model length), when it runs.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub displacement: Option<Vec2>,
    /// How often the guard changed its choice.
    #[serde(skip_serializing_if = "is_zero", default)]
    pub switches: u64,
    /// How long the guard held each candidate, in [`Candidate::ALL`]'s order (forecast,
    /// bias, kalman, phase, field; model time from its first fix on; `on` only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub held: Option<[f64; 5]>,
    /// How often the phase fit jumped to another shift's basin.
    #[serde(skip_serializing_if = "is_zero", default)]
    pub jumps: u64,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

/// Every estimator of a mode, the guard, and the counts ([module](self)).
#[derive(Debug, Clone)]
pub struct Estimator {
    settings: CorrectionSettings,
    forecast: Track,
    bias: Option<BiasFilter>,
    kalman: Option<Kalman>,
    phase: Option<PhaseFit>,
    field: Option<FieldFit>,
    guard: Guard,
    /// The fixes of the last `guard.lead` and the thrusts since the oldest (`on` only).
    past: VecDeque<Past>,
    pieces: VecDeque<Piece>,
    accepted: u64,
    rejected: u64,
    jumps: u64,
}

impl Estimator {
    /// Estimators for validated settings `s`, before the first fix.
    pub fn new(s: &CorrectionSettings) -> Self {
        let mut e = Self {
            settings: *s,
            forecast: Track::default(),
            bias: None,
            kalman: None,
            phase: None,
            field: None,
            guard: Guard::new(&s.guard),
            past: VecDeque::new(),
            pieces: VecDeque::new(),
            accepted: 0,
            rejected: 0,
            jumps: 0,
        };
        e.build();
        e
    }

    fn build(&mut self) {
        let s = &self.settings;
        let runs = |c: Candidate| s.runs(c);
        self.bias = runs(Candidate::Bias).then(|| BiasFilter::new(s.time_constant));
        self.kalman = runs(Candidate::Kalman).then(|| Kalman::new(&s.kalman, s.fix_noise));
        self.phase = runs(Candidate::Phase).then(|| PhaseFit::new(&s.phase, s.fix_noise));
        self.field = runs(Candidate::Field).then(|| FieldFit::new(&s.field, s.fix_noise));
        self.guard = Guard::new(&s.guard);
        self.forecast.forget();
        self.past.clear();
        self.pieces.clear();
    }

    /// Replaces the settings (a parameter set). A change of mode or of an estimator's
    /// settings starts the estimators afresh; the dead reckoning goes on from the next fix.
    pub fn set_settings(&mut self, s: &CorrectionSettings) {
        if *s != self.settings {
            self.settings = *s;
            self.build();
        }
    }

    /// Whether the planner plans in a corrected forecast.
    pub fn is_on(&self) -> bool {
        self.settings.mode != CorrectionMode::Off
    }

    /// The model planned in now.
    pub fn selected(&self) -> Candidate {
        match self.settings.mode {
            CorrectionMode::Off => Candidate::Forecast,
            CorrectionMode::Bias => Candidate::Bias,
            CorrectionMode::Kalman => Candidate::Kalman,
            CorrectionMode::Phase => Candidate::Phase,
            CorrectionMode::Field => Candidate::Field,
            CorrectionMode::On => self.guard.selected(),
        }
    }

    /// The correction of candidate `c`, planning from `at` at model time `t`.
    fn correction_of(&self, c: Candidate, at: Vec2, t: f64) -> Correction {
        let s = &self.settings;
        match c {
            Candidate::Forecast => Correction::None,
            Candidate::Bias => self
                .bias
                .as_ref()
                .map_or(Correction::None, |b| b.correction(s.fade(at, t))),
            Candidate::Kalman => self
                .kalman
                .as_ref()
                .map_or(Correction::None, |k| k.correction(s.fade(at, t))),
            Candidate::Phase => self
                .phase
                .as_ref()
                .map_or(Correction::None, PhaseFit::correction),
            Candidate::Field => self
                .field
                .as_ref()
                .map_or(Correction::None, FieldFit::correction),
        }
    }

    /// The correction to plan in from the state `at` at model time `t` (`None` when off).
    pub fn correction(&self, at: Vec2, t: f64) -> Option<Correction> {
        self.is_on()
            .then(|| self.correction_of(self.selected(), at, t))
    }

    /// The flow to plan in from `at` at `t`: the forecast with the selected correction.
    pub fn model<'a, F: ?Sized>(&self, forecast: &'a F, at: Vec2, t: f64) -> Corrected<'a, F> {
        Corrected {
            forecast,
            correction: self.correction(at, t).unwrap_or(Correction::None),
        }
    }

    /// Where the selected model dead-reckons the vehicle to be now (the last fix when there is
    /// one this step; `None` before the first fix).
    pub fn state(&self) -> Option<Vec2> {
        match self.selected() {
            Candidate::Forecast => self.forecast.state(),
            Candidate::Bias => self.bias.as_ref().and_then(|b| b.track.state()),
            Candidate::Kalman => self.kalman.as_ref().and_then(Kalman::state),
            Candidate::Phase => self.phase.as_ref().and_then(|p| p.track.state()),
            Candidate::Field => self.field.as_ref().and_then(|f| f.track.state()),
        }
    }

    /// Where a vehicle at `x` at model time `t` is after `h`, thrusting `u`, in the selected
    /// model (the forecast when off): the core's one step with `substeps` RK4 substeps.
    pub fn predict<F: FlowField + ?Sized>(
        &self,
        forecast: &F,
        x: Vec2,
        u: Vec2,
        t: f64,
        h: f64,
        substeps: usize,
    ) -> Vec2 {
        step(&self.model(forecast, x, t), x, u, t, h, substeps)
    }

    /// The model times of the forecast the estimators read while a plan made at `t` looks
    /// ahead to `t_end`: from the oldest fix they hold (the dead reckoning's anchor, the
    /// guard's past fixes, the phase fit's window) to `t_end`, widened by the phase fit's
    /// largest shift either way.
    pub fn reads(&self, t: f64, t_end: f64) -> (f64, f64) {
        let oldest = [
            self.forecast.anchor_time(),
            self.past.front().map(|p| p.t),
            self.phase.as_ref().and_then(PhaseFit::window_start),
        ]
        .into_iter()
        .flatten()
        .fold(t, f64::min);
        let shift = self.phase.as_ref().map_or(0.0, PhaseFit::max_shift);
        (oldest - shift, t_end + shift)
    }

    /// Makes `forecast`'s data resident for a plan made at `t` that looks ahead to `t_end`,
    /// and for what the estimators read ([`Self::reads`]) as far as the data go; fails only
    /// if the data do not cover `[t, t_end]` itself.
    pub fn cover<F: FlowField + ?Sized>(
        &self,
        forecast: &mut F,
        t: f64,
        t_end: f64,
    ) -> Result<(), DataEnd> {
        let (mut lo, mut hi) = if self.is_on() {
            self.reads(t, t_end)
        } else {
            (t, t_end)
        };
        if let Some((a, b)) = forecast.data_span() {
            (lo, hi) = (lo.max(a).min(t), hi.min(b).max(t_end));
        }
        forecast.cover(lo, hi)
    }

    /// The thrust `u` held from model time `t` for `h`: every candidate dead-reckons.
    pub fn advance<F: FlowField + ?Sized>(
        &mut self,
        forecast: &F,
        u: Vec2,
        t: f64,
        h: f64,
        substeps: usize,
    ) {
        self.forecast
            .advance(&Corrected::plain(forecast), u, t, h, substeps);
        if self.settings.mode == CorrectionMode::On && !self.past.is_empty() {
            self.pieces.push_back(Piece { u, t, h, substeps });
        }
        if let Some(b) = &mut self.bias {
            b.advance(forecast, u, t, h, substeps);
        }
        if let Some(k) = &mut self.kalman {
            k.advance(forecast, u, t, h, substeps);
        }
        if let Some(p) = &mut self.phase {
            p.advance(forecast, u, t, h, substeps);
        }
        if let Some(f) = &mut self.field {
            f.advance(forecast, u, t, h, substeps);
        }
    }

    /// Forgets the dead reckoning (the thrust since the last fix is not known): the next fix
    /// anchors afresh. The estimates are kept.
    pub fn forget(&mut self) {
        self.forecast.forget();
        self.past.clear();
        self.pieces.clear();
        if let Some(b) = &mut self.bias {
            b.track.forget();
        }
        if let Some(k) = &mut self.kalman {
            k.forget();
        }
        if let Some(p) = &mut self.phase {
            p.track.forget();
        }
        if let Some(f) = &mut self.field {
            f.track.forget();
        }
    }

    /// A position fix `z` at model time `t`.
    pub fn fix<F: FlowField + ?Sized>(&mut self, forecast: &F, z: Vec2, t: f64) -> Observation {
        let finite = z.iter().all(|v| v.is_finite()) && t.is_finite();
        let check = if !finite {
            Err(Observation::NotFinite)
        } else {
            match self.forecast.segment_time() {
                None => Ok(None),
                Some(h) if !(h > 0.0 && h.is_finite()) => Err(Observation::NotFinite),
                Some(h) => {
                    let x = self.forecast.state().unwrap_or(z);
                    let r = [(z[0] - x[0]) / h, (z[1] - x[1]) / h];
                    if r[0].is_finite()
                        && r[1].is_finite()
                        && r[0].hypot(r[1]) <= self.settings.max_innovation
                    {
                        Ok(Some(h))
                    } else if r[0].is_finite() && r[1].is_finite() {
                        Err(Observation::TooLarge)
                    } else {
                        Err(Observation::NotFinite)
                    }
                }
            }
        };
        match check {
            Err(why) => {
                if self.is_on() {
                    self.rejected += 1;
                }
                self.forget();
                if finite {
                    // The dead reckoning restarts from this fix.
                    self.anchor_all(z, t);
                }
                if self.is_on() {
                    why
                } else {
                    Observation::Off
                }
            }
            Ok(None) => {
                self.anchor_all(z, t);
                if self.settings.mode == CorrectionMode::On {
                    self.remember(z, t);
                }
                if self.is_on() {
                    Observation::Anchored
                } else {
                    Observation::Off
                }
            }
            Ok(Some(_)) => {
                let on = self.settings.mode == CorrectionMode::On;
                // The models as they were predict this fix before anyone learns from it.
                let lead = if on {
                    self.lead_residuals(forecast, z, t)
                } else {
                    None
                };
                self.forecast.fix(z, t);
                if let Some(b) = &mut self.bias {
                    b.fix(z, t);
                }
                if let Some(k) = &mut self.kalman {
                    k.fix(z);
                }
                if let Some(p) = &mut self.phase {
                    p.fix(forecast, z, t);
                }
                if let Some(f) = &mut self.field {
                    f.fix(forecast, z, t);
                }
                if let Some((span, residuals)) = lead {
                    let evidence = Candidate::ALL.map(|c| match c {
                        Candidate::Phase => self.phase.as_ref().map(PhaseFit::explained),
                        _ => None,
                    });
                    self.guard.observe(t, span, &residuals, &evidence);
                }
                if let Some(p) = self.phase.as_ref().filter(|p| on && p.jumped()) {
                    // The phase fit moved to another basin: its earlier models are another
                    // fit's, and its score starts again from the forecast's.
                    let now = p.correction();
                    for past in &mut self.past {
                        if let Some(m) = past.models[Candidate::Phase.index()].as_mut() {
                            *m = now.clone();
                        }
                    }
                    self.guard.restart(Candidate::Phase);
                    self.jumps += 1;
                }
                if on {
                    self.remember(z, t);
                }
                if self.is_on() {
                    self.accepted += 1;
                    Observation::Accepted
                } else {
                    Observation::Off
                }
            }
        }
    }

    /// Keeps the fix and every candidate's model now, for scoring `lead` later; drops what is
    /// older than the oldest fix within `lead` of now.
    fn remember(&mut self, z: Vec2, t: f64) {
        let models =
            Candidate::ALL.map(|c| self.settings.runs(c).then(|| self.correction_of(c, z, t)));
        self.past.push_back(Past { z, t, models });
        let lead = self.settings.guard.lead;
        while self.past.len() > 1 && self.past[1].t <= t - lead {
            self.past.pop_front();
        }
        if let Some(first) = self.past.front() {
            let t0 = first.t;
            while self.pieces.front().is_some_and(|p| p.t < t0) {
                self.pieces.pop_front();
            }
        }
    }

    /// Every candidate's prediction of the fix `z` at `t` by its model at the oldest fix kept,
    /// dead-reckoning the thrusts since (one RK4 step a piece): the span and the residuals.
    fn lead_residuals<F: FlowField + ?Sized>(
        &self,
        forecast: &F,
        z: Vec2,
        t: f64,
    ) -> Option<(f64, [Option<Vec2>; 5])> {
        let from = self.past.front()?;
        let span = t - from.t;
        if span.is_nan() || span <= 0.0 {
            return None;
        }
        let residuals = from.models.clone().map(|m| {
            m.map(|correction| {
                let model = Corrected {
                    forecast,
                    correction,
                };
                let x = self
                    .pieces
                    .iter()
                    .filter(|p| p.t >= from.t)
                    .fold(from.z, |x, p| step(&model, x, p.u, p.t, p.h, 1));
                [z[0] - x[0], z[1] - x[1]]
            })
        });
        Some((span, residuals))
    }

    fn anchor_all(&mut self, z: Vec2, t: f64) {
        self.forecast.anchor(z, t);
        if let Some(b) = &mut self.bias {
            b.track.anchor(z, t);
        }
        if let Some(k) = &mut self.kalman {
            k.anchor(z);
        }
        if let Some(p) = &mut self.phase {
            p.anchor(z, t);
        }
        if let Some(f) = &mut self.field {
            f.track.anchor(z, t);
        }
    }

    /// The velocity the selected correction adds to the forecast at `(p, t)`, planning from
    /// `p` (`None` when off): what a run records as the estimate beside the true error.
    pub fn offset<F: FlowField + ?Sized>(&self, forecast: &F, p: Vec2, t: f64) -> Option<Vec2> {
        self.correction(p, t).map(|c| c.offset(forecast, p, t))
    }

    /// The estimate and its counts, if correction is on.
    pub fn active_report(&self) -> Option<CorrectionReport> {
        self.is_on().then(|| self.report())
    }

    /// The estimate and its counts.
    pub fn report(&self) -> CorrectionReport {
        let selected = self.selected();
        let bias = match self.correction_of(selected, [0.0; 2], 0.0) {
            Correction::Bias { bias, .. } | Correction::Retimed { bias, .. } => bias,
            _ => [0.0, 0.0],
        };
        CorrectionReport {
            bias,
            accepted: self.accepted,
            rejected: self.rejected,
            selected: self.is_on().then_some(selected),
            shift: self.phase.as_ref().map(|p| p.shift()),
            scale: self.phase.as_ref().map(|p| p.scale()),
            displacement: self.phase.as_ref().map(|p| p.displacement()),
            switches: self.guard.switches(),
            held: (self.settings.mode == CorrectionMode::On)
                .then(|| Candidate::ALL.map(|c| self.guard.held(c))),
            jumps: self.jumps,
        }
    }
}

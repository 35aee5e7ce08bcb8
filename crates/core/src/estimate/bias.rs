//! The filtered local bias: the current error where the vehicle is, as an exponential average.
//!
//! A fix closes a segment of length `h` whose dead reckoning in the forecast plus the bias
//! `b` missed by `r`; the innovation `e = r / h` is the segment-mean of `v_true - v_f - b`
//! along the track, and `b <- b + (1 - exp(-h / tau)) e` (an exponential average of the
//! forecast's error with time constant `tau`, for irregular fix intervals).
//!
//! Why a local bias: the vehicle samples the error only along its own track; within about a
//! correlation length of where it was measured the error is nearly that bias, and it may fade
//! with distance and along the horizon ([`super::Fade`]). Units: model velocity.

use super::track::Track;
use super::{Corrected, Correction, Fade};
use crate::flow::{FlowField, Vec2};

/// The bias and its dead reckoning.
#[derive(Debug, Clone)]
pub struct BiasFilter {
    pub(crate) track: Track,
    b: Vec2,
    tau: f64,
}

impl BiasFilter {
    /// A zero bias with time constant `tau` (model time).
    pub fn new(tau: f64) -> Self {
        Self {
            track: Track::default(),
            b: [0.0, 0.0],
            tau,
        }
    }

    /// The bias (model velocity).
    pub fn bias(&self) -> Vec2 {
        self.b
    }

    /// The model it plans in, fading as `fade` says.
    pub fn correction(&self, fade: Fade) -> Correction {
        Correction::Bias { bias: self.b, fade }
    }

    /// Dead-reckons `u` held from `t` for `h` in the forecast plus the bias, uniform.
    pub fn advance<F: FlowField + ?Sized>(&mut self, f: &F, u: Vec2, t: f64, h: f64, n: usize) {
        let model = Corrected::uniform(f, self.b);
        self.track.advance(&model, u, t, h, n);
    }

    /// Learns from the fix `z` at `t` (when it closes a segment).
    pub fn fix(&mut self, z: Vec2, t: f64) {
        if let Some(seg) = self.track.fix(z, t) {
            self.learn(seg.residual, seg.duration);
        }
    }

    /// `b <- b + (1 - exp(-h / tau)) r / h`.
    pub(crate) fn learn(&mut self, r: Vec2, h: f64) {
        if h > 0.0 {
            let alpha = 1.0 - (-h / self.tau).exp();
            self.b[0] += alpha * r[0] / h;
            self.b[1] += alpha * r[1] / h;
        }
    }
}

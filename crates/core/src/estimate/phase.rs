//! The forecast's timing and strength, fitted on line: a forecast late by `s` with speeds
//! `1 / k` of the truth's.
//!
//! Over the fixes of the last `window` model time (segments `z_0 -> z_1` with their thrusts),
//! the fit minimises
//!
//! ```text
//! J(s, k) = (1 / n) sum_seg |z_1 - Phi_{s,k}(z_0)|^2 / h_seg^2 + lambda (s / s_prior)^2,
//! Phi_{s,k}: the dead reckoning in  k v_f(x, t + s)
//! ```
//!
//! (`lambda = 1e-4` model velocity squared: a weak pull toward the forecast's own timing), by
//! a global search over `s` in `[-s_max, s_max]` every `search_every` fixes and two damped
//! Gauss-Newton steps in `(s, k)` at every fix, with `k` kept in `[1 - e, 1 + e]`. The fit
//! integrates one RK4 step per thrust piece (the MPC's own discretisation at the seed's step).
//! No bias is added: a local bias carried over the whole horizon is what plans badly where the
//! error's correlation length is short; the guard combines estimators by choosing.
//!
//! Why: a lagged forecast's error is a structured field that changes sign along the horizon,
//! which no bias can represent; a shift of the forecast's clock represents it exactly, and the
//! guard ([`super::guard`]) keeps it out of the plan when it does not predict better.

use std::collections::VecDeque;

use super::track::{Segment, Track};
use super::{Corrected, Correction, PhaseSettings};
use crate::flow::{FlowField, Vec2};

/// Weight of the shift's prior (model velocity squared).
const PRIOR_WEIGHT: f64 = 1e-4;
/// Finite-difference steps of the Gauss-Newton Jacobian (model time, ratio).
const DS: f64 = 1e-4;
const DK: f64 = 1e-4;

/// The fit ([module](self)).
#[derive(Debug, Clone)]
pub struct PhaseFit {
    pub(crate) track: Track,
    s: PhaseSettings,
    segs: VecDeque<Segment>,
    shift: f64,
    scale: f64,
    fixes: usize,
}

impl PhaseFit {
    /// No shift, no scale error.
    pub fn new(s: &PhaseSettings) -> Self {
        Self {
            track: Track::default(),
            s: *s,
            segs: VecDeque::new(),
            shift: 0.0,
            scale: 1.0,
            fixes: 0,
        }
    }

    pub fn shift(&self) -> f64 {
        self.shift
    }

    pub fn scale(&self) -> f64 {
        self.scale
    }

    pub fn correction(&self) -> Correction {
        Correction::Retimed {
            shift: self.shift,
            scale: self.scale,
            bias: [0.0, 0.0],
        }
    }

    fn model_with<'a, F: ?Sized>(&self, f: &'a F, shift: f64, scale: f64) -> Corrected<'a, F> {
        Corrected {
            forecast: f,
            correction: Correction::Retimed {
                shift,
                scale,
                bias: [0.0, 0.0],
            },
        }
    }

    pub fn anchor<F: FlowField + ?Sized>(&mut self, _f: &F, z: Vec2, t: f64) {
        self.track.anchor(z, t);
    }

    /// Dead-reckons `u` held from `t` for `h` in the fitted model.
    pub fn advance<F: FlowField + ?Sized>(&mut self, f: &F, u: Vec2, t: f64, h: f64, n: usize) {
        let model = self.model_with(f, self.shift, self.scale);
        self.track.advance(&model, u, t, h, n);
    }

    /// Learns from the fix `z` at `t`; its one-fix-ahead residual, if it closed a segment.
    pub fn fix<F: FlowField + ?Sized>(&mut self, f: &F, z: Vec2, t: f64) -> Option<Vec2> {
        let seg = self.track.fix(z, t)?;
        let r = seg.residual;
        self.segs.push_back(seg);
        while self.segs.len() > 2 && self.segs[0].t0 < t - self.s.window {
            self.segs.pop_front();
        }
        if self.segs.len() >= 2 {
            self.refit(f);
        }
        self.fixes += 1;
        Some(r)
    }

    /// The residuals `(z_1 - Phi_{s,k}(z_0)) / h` of the window, stacked.
    fn residuals<F: FlowField + ?Sized>(&self, f: &F, shift: f64, scale: f64) -> Vec<f64> {
        let model = self.model_with(f, shift, scale);
        let mut out = Vec::with_capacity(2 * self.segs.len());
        for seg in &self.segs {
            let x = seg.predict(&model, Some(1));
            out.push((seg.z1[0] - x[0]) / seg.duration);
            out.push((seg.z1[1] - x[1]) / seg.duration);
        }
        out
    }

    fn objective(&self, r: &[f64], shift: f64) -> f64 {
        let n = (r.len() / 2).max(1) as f64;
        r.iter().map(|v| v * v).sum::<f64>() / n
            + PRIOR_WEIGHT * (shift / self.s.shift_prior).powi(2)
    }

    fn clamp(&self, shift: f64, scale: f64) -> (f64, f64) {
        let e = self.s.max_scale_error;
        (
            shift.clamp(-self.s.max_shift, self.s.max_shift),
            scale.clamp(1.0 - e, 1.0 + e),
        )
    }

    fn refit<F: FlowField + ?Sized>(&mut self, f: &F) {
        let (mut s, mut k) = (self.shift, self.scale);
        let mut best = self.objective(&self.residuals(f, s, k), s);
        if !best.is_finite() {
            return;
        }
        if self.fixes.is_multiple_of(self.s.search_every) && self.s.max_shift > 0.0 {
            let steps = (self.s.max_shift / self.s.grid_step).floor() as i64;
            for i in -steps..=steps {
                let c = i as f64 * self.s.grid_step;
                let j = self.objective(&self.residuals(f, c, k), c);
                if j < best {
                    (best, s) = (j, c);
                }
            }
        }
        for _ in 0..2 {
            let r = self.residuals(f, s, k);
            let rs = self.residuals(f, s + DS, k);
            let rk = self.residuals(f, s, k + DK);
            // Normal equations of the linearised least squares (with the prior on s).
            let n = (r.len() / 2).max(1) as f64;
            let (mut a, mut g) = ([[0.0; 2]; 2], [0.0; 2]);
            for i in 0..r.len() {
                let js = (rs[i] - r[i]) / DS;
                let jk = (rk[i] - r[i]) / DK;
                a[0][0] += js * js / n;
                a[0][1] += js * jk / n;
                a[1][1] += jk * jk / n;
                g[0] += js * r[i] / n;
                g[1] += jk * r[i] / n;
            }
            let wp = PRIOR_WEIGHT / self.s.shift_prior.powi(2);
            a[0][0] += wp;
            g[0] += wp * s;
            a[1][0] = a[0][1];
            // Levenberg damping, then the step if it lowers J.
            let mut lambda = 1e-3 * (a[0][0] + a[1][1]).max(1e-12);
            let mut moved = false;
            for _ in 0..4 {
                let (d00, d11) = (a[0][0] + lambda, a[1][1] + lambda);
                let det = d00 * d11 - a[0][1] * a[1][0];
                if !(det.is_finite() && det > 0.0) {
                    break;
                }
                let ds = -(d11 * g[0] - a[0][1] * g[1]) / det;
                let dk = -(d00 * g[1] - a[1][0] * g[0]) / det;
                let (cs, ck) = self.clamp(s + ds, k + dk);
                let j = self.objective(&self.residuals(f, cs, ck), cs);
                if j < best {
                    (best, s, k, moved) = (j, cs, ck, true);
                    break;
                }
                lambda *= 10.0;
            }
            if !moved {
                break;
            }
        }
        self.shift = s;
        self.scale = k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::step;
    use crate::flow::{DoubleGyre, Perturbation, Perturbed};

    /// A vehicle crossing the gyre in a truth one time unit ahead of the forecast: the fit
    /// finds the shift.
    #[test]
    fn finds_a_time_shift() {
        const SHIFT: f64 = 1.0;
        const TOL: f64 = 0.05;
        let g = DoubleGyre::default();
        let truth = Perturbed::new(
            g,
            &Perturbation {
                time_shift: SHIFT,
                ..Perturbation::default()
            },
        );
        let mut p = PhaseFit::new(&PhaseSettings::default());
        let (mut x, u, h) = ([1.9, 0.9], [-0.05, -0.03], 0.1);
        p.anchor(&g, x, 0.0);
        for m in 0..60 {
            let t = m as f64 * h;
            p.advance(&g, u, t, h, 4);
            x = step(&truth, x, u, t, h, 4);
            p.fix(&g, x, t + h);
        }
        assert!((p.shift() - SHIFT).abs() < TOL, "shift {}", p.shift());
        assert!((p.scale() - 1.0).abs() < TOL, "scale {}", p.scale());
    }
}

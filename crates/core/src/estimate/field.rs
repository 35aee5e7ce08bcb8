//! A spatial estimate of the error field from the track's innovations: a Gaussian-process
//! mean.
//!
//! Each segment between fixes gives one innovation of the forecast alone,
//! `e_i = (z_1 - Phi_f(z_0)) / h` (model velocity), the segment-mean of `v_true - v_f`,
//! placed at the segment's middle `(x_i, t_i)`, with variance
//! `sigma_i^2 = noise^2 + 2 fix_noise^2 / h^2` (`fix_noise`: `[mpc.correction]`'s). With the prior `m ~ GP(0, p^2 k)`,
//! `k = exp(-|x - x'|^2 / (2 L^2) - (t - t')^2 / (2 T^2))`, per axis, the posterior mean is
//!
//! ```text
//! m(x, t) = sum_i alpha_i k((x, t), (x_i, t_i)),   alpha = p^2 (p^2 K + diag(sigma_i^2))^-1 e
//! ```
//!
//! over the latest `points` innovations ([`super::FieldMean`], exact derivatives in
//! [`super::correction`]). Far from the track, and ahead in time by more than `T`, the mean
//! returns to zero: the plan returns to the forecast where nothing was measured. Settings:
//! [`super::FieldSettings`]; units: model length, time, velocity.

use std::collections::VecDeque;

use super::track::Track;
use super::{Corrected, Correction, FieldMean, FieldSettings};
use crate::flow::{FlowField, Vec2};

/// One innovation: where, when, what, how uncertain.
#[derive(Debug, Clone, Copy)]
struct Point {
    x: Vec2,
    t: f64,
    e: Vec2,
    var: f64,
}

/// The estimate ([module](self)).
#[derive(Debug, Clone)]
pub struct FieldFit {
    pub(crate) track: Track,
    s: FieldSettings,
    /// A fix's standard deviation per axis (model length).
    fix_noise: f64,
    points: VecDeque<Point>,
    mean: FieldMean,
}

impl FieldFit {
    /// The estimate from fixes of standard deviation `fix_noise` per axis (model length).
    pub fn new(s: &FieldSettings, fix_noise: f64) -> Self {
        Self {
            track: Track::default(),
            s: *s,
            fix_noise,
            points: VecDeque::new(),
            mean: FieldMean {
                centres: Vec::new(),
                alpha: Vec::new(),
                length: s.length,
                time: s.time,
            },
        }
    }

    pub fn correction(&self) -> Correction {
        Correction::Field(self.mean.clone())
    }

    /// Dead-reckons `u` held from `t` for `h` in the forecast plus the mean.
    pub fn advance<F: FlowField + ?Sized>(&mut self, f: &F, u: Vec2, t: f64, h: f64, n: usize) {
        let model = Corrected {
            forecast: f,
            correction: self.correction(),
        };
        self.track.advance(&model, u, t, h, n);
    }

    /// Learns from the fix `z` at `t` (when it closes a segment).
    pub fn fix<F: FlowField + ?Sized>(&mut self, f: &F, z: Vec2, t: f64) {
        let Some(seg) = self.track.fix(z, t) else {
            return;
        };
        let plain = seg.predict(&Corrected::plain(f), None);
        let h = seg.duration;
        let e = [(seg.z1[0] - plain[0]) / h, (seg.z1[1] - plain[1]) / h];
        if e[0].is_finite() && e[1].is_finite() {
            let (x, tm) = seg.middle();
            let var = self.s.noise.powi(2) + 2.0 * self.fix_noise.powi(2) / (h * h);
            self.points.push_back(Point { x, t: tm, e, var });
            while self.points.len() > self.s.points {
                self.points.pop_front();
            }
            self.condition();
        }
    }

    /// The posterior mean of the points kept.
    fn condition(&mut self) {
        let n = self.points.len();
        let p2 = self.s.prior_rms.powi(2);
        let (l2, t2) = (2.0 * self.s.length.powi(2), 2.0 * self.s.time.powi(2));
        let mut k = vec![0.0; n * n];
        for (i, a) in self.points.iter().enumerate() {
            for (j, b) in self.points.iter().enumerate() {
                let d = [(a.x[0] - b.x[0]), (a.x[1] - b.x[1])];
                let dt = a.t - b.t;
                k[i * n + j] = p2 * (-(d[0] * d[0] + d[1] * d[1]) / l2 - dt * dt / t2).exp();
            }
            k[i * n + i] += a.var;
        }
        let Some(chol) = cholesky(&k, n) else {
            return;
        };
        let mut alpha = vec![[0.0; 2]; n];
        for axis in 0..2 {
            let rhs: Vec<f64> = self.points.iter().map(|p| p.e[axis]).collect();
            let sol = solve(&chol, n, &rhs);
            for i in 0..n {
                alpha[i][axis] = p2 * sol[i];
            }
        }
        self.mean = FieldMean {
            centres: self.points.iter().map(|p| (p.x, p.t)).collect(),
            alpha,
            length: self.s.length,
            time: self.s.time,
        };
    }
}

/// The lower Cholesky factor of the symmetric positive definite `n x n` matrix `a` (row major).
fn cholesky(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum();
            if i == j {
                let d = a[i * n + i] - s;
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                l[i * n + i] = d.sqrt();
            } else {
                l[i * n + j] = (a[i * n + j] - s) / l[j * n + j];
            }
        }
    }
    Some(l)
}

/// Solves `L L^T x = b`.
fn solve(l: &[f64], n: usize, b: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; n];
    for i in 0..n {
        let s: f64 = (0..i).map(|k| l[i * n + k] * y[k]).sum();
        y[i] = (b[i] - s) / l[i * n + i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| l[k * n + i] * x[k]).sum();
        x[i] = (y[i] - s) / l[i * n + i];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::step;
    use crate::flow::DoubleGyre;

    /// A constant error met along a track: the mean at the vehicle approaches it.
    #[test]
    fn learns_the_error_along_the_track() {
        const ERROR: Vec2 = [0.04, 0.01];
        const TOL: f64 = 5e-3;
        const FIX_NOISE: f64 = 0.001;
        let g = DoubleGyre::default();
        let truth = Corrected::uniform(&g, ERROR);
        let mut fit = FieldFit::new(&FieldSettings::default(), FIX_NOISE);
        let (mut x, u, h) = ([1.5, 0.5], [0.0, 0.02], 0.1);
        fit.track.anchor(x, 0.0);
        let mut t = 0.0;
        for m in 0..40 {
            t = m as f64 * h;
            fit.advance(&g, u, t, h, 4);
            x = step(&truth, x, u, t, h, 4);
            fit.fix(&g, x, t + h);
        }
        let m = fit.correction().offset(&g, x, t + h);
        assert!(
            (m[0] - ERROR[0]).abs() < TOL && (m[1] - ERROR[1]).abs() < TOL,
            "{m:?}"
        );
    }

    #[test]
    fn cholesky_solves() {
        let a = [4.0, 2.0, 2.0, 3.0];
        let l = cholesky(&a, 2).unwrap();
        let x = solve(&l, 2, &[2.0, 1.0]);
        assert!((4.0 * x[0] + 2.0 * x[1] - 2.0).abs() < 1e-12);
        assert!((2.0 * x[0] + 3.0 * x[1] - 1.0).abs() < 1e-12);
    }
}

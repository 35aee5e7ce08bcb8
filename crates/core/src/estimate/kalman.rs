//! The augmented-state Kalman filter of the current error: the offset-free MPC's estimator.
//!
//! The state is the position and the current error, `s = [x, b]` (model length, model
//! velocity), with the error a random walk:
//!
//! ```text
//! x+ = Phi(x, u, t; v_f + b)            (the core's RK4 step in the forecast plus b)
//! b+ = b + w_b,        w_b ~ N(0, q_b^2 h I)
//! x+ += w_x,           w_x ~ N(0, q_x^2 h I)
//! z  = x + n,          n ~ N(0, sigma^2 I)   (a position fix)
//! ```
//!
//! Predicted by the extended filter with `F = [[A, B], [0, I]]`, `A = dPhi/dx` and
//! `B = dPhi/db = dPhi/du` (the error enters the dynamics as the thrust does), both exact from
//! [`crate::dynamics::linearize`]; updated at every fix with `H = [I 0]` in Joseph form.
//! Between fixes it dead-reckons; the planner plans from the filtered position and in
//! `v_f + b` (fading along the horizon and with distance as the bias does: `length`,
//! `horizon_decay`). Noise settings: `[mpc.correction] fix_noise` = `sigma` and
//! [`super::KalmanSettings`] (`bias_noise` = `q_b`, `position_noise` = `q_x`, `initial_bias` the prior of `b`).

use super::{Corrected, Correction, Fade, KalmanSettings};
use crate::dynamics::linearize;
use crate::flow::{FlowField, Vec2};

type M4 = [[f64; 4]; 4];

/// The filter ([module](self)).
#[derive(Debug, Clone)]
pub struct Kalman {
    s: KalmanSettings,
    /// A fix's standard deviation per axis (model length).
    fix_noise: f64,
    x: Option<Vec2>,
    b: Vec2,
    p: M4,
    started: bool,
}

impl Kalman {
    /// The filter with fixes of standard deviation `fix_noise` per axis (model length).
    pub fn new(s: &KalmanSettings, fix_noise: f64) -> Self {
        Self {
            s: *s,
            fix_noise,
            x: None,
            b: [0.0, 0.0],
            p: [[0.0; 4]; 4],
            started: false,
        }
    }

    fn r(&self) -> f64 {
        self.fix_noise.max(1e-9).powi(2)
    }

    /// Starts from the fix `z` (the error's estimate and its uncertainty kept, after the first).
    pub fn anchor(&mut self, z: Vec2) {
        self.x = Some(z);
        let r = self.r();
        if !self.started {
            let pb = self.s.initial_bias.powi(2);
            self.p = [[0.0; 4]; 4];
            self.p[2][2] = pb;
            self.p[3][3] = pb;
            self.started = true;
        }
        for i in 0..4 {
            for j in 0..4 {
                if i < 2 || j < 2 {
                    self.p[i][j] = 0.0;
                }
            }
        }
        self.p[0][0] = r;
        self.p[1][1] = r;
    }

    /// Forgets the position (the thrust since is not known).
    pub fn forget(&mut self) {
        self.x = None;
    }

    /// The filtered position.
    pub fn state(&self) -> Option<Vec2> {
        self.x
    }

    /// The error estimate (model velocity).
    pub fn bias(&self) -> Vec2 {
        self.b
    }

    /// The model it plans in: the forecast plus `b`, fading as `fade` says.
    pub fn correction(&self, fade: Fade) -> Correction {
        Correction::Bias { bias: self.b, fade }
    }

    /// The prediction over `u` held from `t` for `h`.
    pub fn advance<F: FlowField + ?Sized>(&mut self, f: &F, u: Vec2, t: f64, h: f64, n: usize) {
        let Some(x) = self.x else { return };
        let lin = linearize(&Corrected::uniform(f, self.b), x, u, t, h, n);
        let mut fm = [[0.0; 4]; 4];
        for i in 0..2 {
            for j in 0..2 {
                fm[i][j] = lin.a[i][j];
                fm[i][j + 2] = lin.b[i][j];
            }
            fm[i + 2][i + 2] = 1.0;
        }
        let mut p = mul(&mul(&fm, &self.p), &transpose(&fm));
        let (qx, qb) = (
            self.s.position_noise.powi(2) * h,
            self.s.bias_noise.powi(2) * h,
        );
        p[0][0] += qx;
        p[1][1] += qx;
        p[2][2] += qb;
        p[3][3] += qb;
        self.p = p;
        self.x = Some(lin.next);
    }

    /// The update at the fix `z` (the first fix anchors).
    pub fn fix(&mut self, z: Vec2) {
        let Some(x) = self.x else {
            self.anchor(z);
            return;
        };
        let innov = [z[0] - x[0], z[1] - x[1]];
        let r = self.r();
        let s = [
            [self.p[0][0] + r, self.p[0][1]],
            [self.p[1][0], self.p[1][1] + r],
        ];
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        if !(det.is_finite() && det > 0.0) {
            self.anchor(z);
            return;
        }
        let si = [
            [s[1][1] / det, -s[0][1] / det],
            [-s[1][0] / det, s[0][0] / det],
        ];
        // K = P H^T S^-1 (4 x 2).
        let mut k = [[0.0; 2]; 4];
        for i in 0..4 {
            for j in 0..2 {
                k[i][j] = self.p[i][0] * si[0][j] + self.p[i][1] * si[1][j];
            }
        }
        let mut state = [x[0], x[1], self.b[0], self.b[1]];
        for (i, v) in state.iter_mut().enumerate() {
            *v += k[i][0] * innov[0] + k[i][1] * innov[1];
        }
        // Joseph form: P = (I - K H) P (I - K H)^T + K R K^T.
        let mut ikh = [[0.0; 4]; 4];
        for i in 0..4 {
            ikh[i][i] = 1.0;
            ikh[i][0] -= k[i][0];
            ikh[i][1] -= k[i][1];
        }
        let mut p = mul(&mul(&ikh, &self.p), &transpose(&ikh));
        for i in 0..4 {
            for j in 0..4 {
                p[i][j] += r * (k[i][0] * k[j][0] + k[i][1] * k[j][1]);
            }
        }
        self.p = p;
        self.x = Some([state[0], state[1]]);
        self.b = [state[2], state[3]];
    }
}

fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn transpose(a: &M4) -> M4 {
    let mut t = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            t[i][j] = a[j][i];
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::step;
    use crate::flow::DoubleGyre;

    /// Fixes of a vehicle in the forecast plus a constant error: the filter's error estimate
    /// converges to it.
    #[test]
    fn learns_a_constant_error() {
        const ERROR: Vec2 = [0.03, -0.02];
        const TOL: f64 = 2e-3;
        const FIX_NOISE: f64 = 0.001;
        let g = DoubleGyre::default();
        let truth = Corrected::uniform(&g, ERROR);
        let mut k = Kalman::new(&KalmanSettings::default(), FIX_NOISE);
        let (mut x, u, h) = ([1.5, 0.5], [0.02, 0.0], 0.1);
        k.fix(x);
        for m in 0..100 {
            let t = m as f64 * h;
            k.advance(&g, u, t, h, 4);
            x = step(&truth, x, u, t, h, 4);
            k.fix(x);
        }
        let b = k.bias();
        assert!(
            (b[0] - ERROR[0]).abs() < TOL && (b[1] - ERROR[1]).abs() < TOL,
            "{b:?}"
        );
    }
}

//! The corrected forecast the planner plans in: the forecast `v_f` and one [`Correction`].
//!
//! ```text
//! None:     v = v_f(x, t)
//! Bias:     v = v_f(x, t) + b w(x, t),   w = exp(-|x - x_0|^2 / (2 L^2)) exp(-(t - t_0) / T_d)
//! Retimed:  v = k v_f(x - d, t + s) + b
//! Field:    v = v_f(x, t) + m(x, t),     m = sum_i alpha_i exp(-|x - x_i|^2 / (2 L^2) - (t - t_i)^2 / (2 T^2))
//! ```
//!
//! `Bias` fades about the vehicle's state `x_0` at the planning time `t_0` with `L = length`
//! and `T_d = horizon_decay` (either 0: no fading in that direction); `Retimed` is a forecast
//! late by `s` with speeds `1 / k` of the truth's and its features `d` from the truth's; `Field` is a Gaussian-process mean
//! ([`super::field`]). The Jacobian and Hessian carry each term's exact derivatives:
//! `d(b_i w)/dx_j = -b_i w (x - x_0)_j / L^2`,
//! `d^2(b_i w)/dx_j dx_k = b_i w ((x - x_0)_j (x - x_0)_k / L^4 - delta_jk / L^2)`, and the
//! same for each Gaussian of `m`; `Retimed`'s are the forecast's at `(x - d, t + s)`, times `k`.
//!
//! Units: model length, time, velocity; frame: the model frame.

use crate::flow::{DataEnd, Domain, FlowField, Hess2, Mat2, Place, Vec2};

/// Where a bias was measured and how it fades (see the [module](self)).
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
    /// No fading: a uniform bias.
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
        gaussian(w, [p[0] - self.at[0], p[1] - self.at[1]], self.length)
    }
}

/// `w0 exp(-|d|^2 / (2 L^2))`, its gradient and Hessian with respect to the point (`d` = the
/// point minus the centre).
fn gaussian(w0: f64, d: Vec2, length: f64) -> (f64, Vec2, Mat2) {
    let l2 = length * length;
    let w = w0 * (-(d[0] * d[0] + d[1] * d[1]) / (2.0 * l2)).exp();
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

/// A Gaussian-process mean of the error field: `m(x, t) = sum_i alpha_i k_i(x, t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldMean {
    /// Where and when each innovation was measured.
    pub centres: Vec<(Vec2, f64)>,
    /// Their weights (model velocity), per axis.
    pub alpha: Vec<Vec2>,
    /// Correlation length `L` and time `T`.
    pub length: f64,
    pub time: f64,
}

impl FieldMean {
    /// `m`, `dm/dx` and `d^2 m/dx^2` at `(p, t)`.
    fn eval(&self, p: Vec2, t: f64, order: u8) -> (Vec2, Mat2, Hess2) {
        let (mut v, mut j, mut h) = ([0.0; 2], [[0.0; 2]; 2], [[[0.0; 2]; 2]; 2]);
        let t2 = 2.0 * self.time * self.time;
        for ((c, tc), a) in self.centres.iter().zip(&self.alpha) {
            let dt = t - tc;
            let w0 = (-dt * dt / t2).exp();
            let (w, g, hw) = gaussian(w0, [p[0] - c[0], p[1] - c[1]], self.length);
            for i in 0..2 {
                v[i] += a[i] * w;
                if order >= 1 {
                    for k in 0..2 {
                        j[i][k] += a[i] * g[k];
                        if order >= 2 {
                            for l in 0..2 {
                                h[i][k][l] += a[i] * hw[k][l];
                            }
                        }
                    }
                }
            }
        }
        (v, j, h)
    }
}

/// How the planner's model departs from the forecast ([module](self)).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Correction {
    /// The forecast as it is.
    #[default]
    None,
    /// The forecast plus a bias, fading as `fade` says.
    Bias { bias: Vec2, fade: Fade },
    /// The forecast at `(x - displacement, t + shift)`, times `scale`, plus a uniform `bias`.
    Retimed {
        shift: f64,
        scale: f64,
        displacement: Vec2,
        bias: Vec2,
    },
    /// The forecast plus a Gaussian-process mean.
    Field(FieldMean),
}

impl Correction {
    /// The velocity this correction adds to `forecast` at `(p, t)`.
    pub fn offset<F: FlowField + ?Sized>(&self, forecast: &F, p: Vec2, t: f64) -> Vec2 {
        match self {
            Correction::None => [0.0, 0.0],
            Correction::Bias { bias, fade } => {
                let (w, _, _) = fade.weight(p, t);
                [bias[0] * w, bias[1] * w]
            }
            Correction::Retimed { .. } => {
                let c = Corrected {
                    forecast,
                    correction: self.clone(),
                };
                let (a, b) = (c.velocity(p, t), forecast.velocity(p, t));
                [a[0] - b[0], a[1] - b[1]]
            }
            Correction::Field(m) => m.eval(p, t, 0).0,
        }
    }
}

/// A forecast with a [`Correction`]: what the planner plans in.
#[derive(Debug, Clone)]
pub struct Corrected<'a, F: ?Sized> {
    pub forecast: &'a F,
    pub correction: Correction,
}

impl<'a, F: ?Sized> Corrected<'a, F> {
    /// `forecast` as it is.
    pub fn plain(forecast: &'a F) -> Self {
        Self {
            forecast,
            correction: Correction::None,
        }
    }

    /// `forecast` plus `bias` everywhere.
    pub fn uniform(forecast: &'a F, bias: Vec2) -> Self {
        Self {
            forecast,
            correction: Correction::Bias {
                bias,
                fade: Fade::NONE,
            },
        }
    }
}

impl<F: FlowField + ?Sized> Corrected<'_, F> {
    /// Velocity and derivatives to `order` (0, 1, 2); the forecast's Hessian only for order 2
    /// (the expensive part of a gridded flow).
    fn eval(&self, p: Vec2, t: f64, order: u8) -> (Vec2, Mat2, Hess2) {
        let base = |q: Vec2, ts: f64| match order {
            0 => (
                self.forecast.velocity(q, ts),
                [[0.0; 2]; 2],
                [[[0.0; 2]; 2]; 2],
            ),
            1 => {
                let (v, j) = self.forecast.velocity_jacobian(q, ts);
                (v, j, [[[0.0; 2]; 2]; 2])
            }
            _ => self.forecast.velocity_jacobian_hessian(q, ts),
        };
        match &self.correction {
            Correction::None => base(p, t),
            Correction::Bias { bias, fade } => {
                let (mut v, mut j, mut h) = base(p, t);
                let (w, g, hw) = fade.weight(p, t);
                for i in 0..2 {
                    v[i] += bias[i] * w;
                    for a in 0..2 {
                        j[i][a] += bias[i] * g[a];
                        for b in 0..2 {
                            h[i][a][b] += bias[i] * hw[a][b];
                        }
                    }
                }
                (v, j, h)
            }
            Correction::Retimed {
                shift,
                scale,
                displacement: d,
                bias,
            } => {
                let (mut v, mut j, mut h) = base([p[0] - d[0], p[1] - d[1]], t + shift);
                for i in 0..2 {
                    v[i] = scale * v[i] + bias[i];
                    for a in 0..2 {
                        j[i][a] *= scale;
                        for b in 0..2 {
                            h[i][a][b] *= scale;
                        }
                    }
                }
                (v, j, h)
            }
            Correction::Field(m) => {
                let (mut v, mut j, mut h) = base(p, t);
                let (mv, mj, mh) = m.eval(p, t, order);
                for i in 0..2 {
                    v[i] += mv[i];
                    for a in 0..2 {
                        j[i][a] += mj[i][a];
                        for b in 0..2 {
                            h[i][a][b] += mh[i][a][b];
                        }
                    }
                }
                (v, j, h)
            }
        }
    }
}

impl<F: FlowField + ?Sized> FlowField for Corrected<'_, F> {
    fn velocity(&self, p: Vec2, t: f64) -> Vec2 {
        self.eval(p, t, 0).0
    }
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        let (v, j, _) = self.eval(p, t, 1);
        (v, j)
    }
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        self.eval(p, t, 2)
    }
    fn domain(&self) -> Domain {
        self.forecast.domain()
    }
    fn max_speed(&self) -> f64 {
        let extra = match &self.correction {
            Correction::None => 0.0,
            Correction::Bias { bias, .. } => bias[0].hypot(bias[1]),
            Correction::Retimed { scale, bias, .. } => {
                (scale - 1.0).abs() * self.forecast.max_speed() + bias[0].hypot(bias[1])
            }
            Correction::Field(m) => m.alpha.iter().map(|a| a[0].hypot(a[1])).sum(),
        };
        self.forecast.max_speed() + extra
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
    use crate::flow::DoubleGyre;

    /// Each correction's Jacobian and Hessian are the central differences of its velocity
    /// and Jacobian.
    #[test]
    fn derivatives_match_finite_differences() {
        const H: f64 = 1e-6;
        const TOL: f64 = 1e-6;
        let g = DoubleGyre::default();
        let cases = [
            Correction::Bias {
                bias: [0.04, -0.03],
                fade: Fade {
                    at: [1.0, 0.4],
                    t: 2.0,
                    length: 0.3,
                    decay: 1.5,
                },
            },
            Correction::Retimed {
                shift: 0.7,
                scale: 1.2,
                displacement: [0.05, -0.03],
                bias: [0.01, 0.02],
            },
            Correction::Field(FieldMean {
                centres: vec![([1.1, 0.5], 2.9), ([1.4, 0.6], 3.0)],
                alpha: vec![[0.02, -0.01], [-0.03, 0.015]],
                length: 0.3,
                time: 2.0,
            }),
        ];
        for correction in cases {
            let c = Corrected {
                forecast: &g,
                correction: correction.clone(),
            };
            let (p, t) = ([1.2, 0.55], 3.1);
            let (v, j, h) = c.velocity_jacobian_hessian(p, t);
            assert_eq!(v, c.velocity(p, t));
            for k in 0..2 {
                let (mut a, mut b) = (p, p);
                a[k] += H;
                b[k] -= H;
                let (va, ja) = c.velocity_jacobian(a, t);
                let (vb, jb) = c.velocity_jacobian(b, t);
                for i in 0..2 {
                    assert!(
                        ((va[i] - vb[i]) / (2.0 * H) - j[i][k]).abs() < TOL,
                        "{correction:?}"
                    );
                    for l in 0..2 {
                        assert!(((ja[i][l] - jb[i][l]) / (2.0 * H) - h[i][l][k]).abs() < TOL);
                    }
                }
            }
            // The offset is the corrected velocity less the forecast's.
            let o = correction.offset(&g, p, t);
            let vg = g.velocity(p, t);
            assert!((v[0] - vg[0] - o[0]).abs() < 1e-15 && (v[1] - vg[1] - o[1]).abs() < 1e-15);
        }
    }

    /// At the point and time a fading bias was measured the whole bias applies.
    #[test]
    fn a_bias_applies_whole_where_it_was_measured() {
        let g = DoubleGyre::default();
        let c = Corrected {
            forecast: &g,
            correction: Correction::Bias {
                bias: [0.04, -0.03],
                fade: Fade {
                    at: [1.0, 0.4],
                    t: 2.0,
                    length: 0.3,
                    decay: 1.5,
                },
            },
        };
        let v = c.velocity([1.0, 0.4], 2.0);
        let vg = g.velocity([1.0, 0.4], 2.0);
        assert_eq!(v, [vg[0] + 0.04, vg[1] - 0.03]);
    }
}

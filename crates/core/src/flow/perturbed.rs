//! A base flow made into a different truth: features late, displaced, drifting, too weak or
//! too strong, and eddies the base lacks.
//!
//! ```text
//! v_true(x, t) = k v_base(x - d - c t, t + s) + v_eddies(x, t)
//! ```
//!
//! with `s = time_shift`, `d = displacement`, `c = drift`, `k = speed_scale`. This is how the
//! plant (the current the vehicle really drifts in) differs from the forecast the planner
//! uses, in the ways eddy-resolving forecasts are wrong: a forecast that is late by `s` model
//! times is the truth shifted by `s` (for the double gyre, a phase lag of `omega s`); its
//! features sit `d` away from where they are (a displaced eddy) or are advected at a speed
//! wrong by `c` (the displacement grows as `c t`); its speeds are `1 / k` of the truth's (an
//! amplitude error); the eddies ([`super::eddies`]) are the divergence-free part it misses.
//! Translation and scaling keep the base divergence-free; the Jacobian and Hessian are the
//! base's at the moved point, times `k`. With the defaults the velocity and its derivatives
//! are the base's, bitwise (`x - 0.0 - 0.0 t = x`, `t + 0.0 = t`, `1.0 v = v`).
//!
//! Units and frame: the base flow's (`d` model length, `c` model velocity, `k` a ratio). Land,
//! grid bounds and the data window are the base's at the moved points and shifted times: a
//! gridded base with a displacement leaves its grid near the edges (use an analytic base or
//! margin in the grid).

use serde::{Deserialize, Serialize};

use super::eddies::{EddyField, EddySettings};
use super::{DataEnd, Domain, FlowField, Hess2, Mat2, Place, Vec2};
use crate::validate::{check_min, InvalidField};

/// How the truth differs from its base flow (`[plant_flow]`'s `time_shift`, `displacement`,
/// `drift`, `speed_scale` and `eddies`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Perturbation {
    /// The truth is the base flow at `t + time_shift` (model time). Default 0.
    pub time_shift: f64,
    /// The truth's features sit `displacement` from the base's: the truth at `x` is the base
    /// at `x - displacement` (model length, `[east, north]`). Default `[0, 0]`.
    #[serde(skip_serializing_if = "is_zero2")]
    pub displacement: Vec2,
    /// The truth's features move at `drift` relative to the base's (model velocity): the
    /// displacement grows by `drift t`. Default `[0, 0]`.
    #[serde(skip_serializing_if = "is_zero2")]
    pub drift: Vec2,
    /// The truth's speeds are the base's times `speed_scale` (1.25: the forecast 20 % too
    /// weak). Default 1.
    #[serde(skip_serializing_if = "is_one")]
    pub speed_scale: f64,
    /// Eddies added to the base (none by default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eddies: Option<EddySettings>,
}

fn is_zero2(v: &Vec2) -> bool {
    *v == [0.0, 0.0]
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

impl Default for Perturbation {
    fn default() -> Self {
        Self {
            time_shift: 0.0,
            displacement: [0.0, 0.0],
            drift: [0.0, 0.0],
            speed_scale: 1.0,
            eddies: None,
        }
    }
}

impl Perturbation {
    /// Its fields' names, as a config table spells them (`[plant_flow]` sorts its keys into
    /// the perturbation's and the flow's by this list).
    pub const KEYS: [&'static str; 5] = [
        "time_shift",
        "displacement",
        "drift",
        "speed_scale",
        "eddies",
    ];

    /// Checks the fields; the error names the first bad one under `prefix` (`plant_flow`).
    pub fn validate(&self, prefix: &str) -> Result<(), InvalidField> {
        check_min(
            &format!("{prefix}.time_shift"),
            self.time_shift,
            f64::NEG_INFINITY,
            false,
        )?;
        for (name, v) in [("displacement", self.displacement), ("drift", self.drift)] {
            if !(v[0].is_finite() && v[1].is_finite()) {
                return Err(crate::validate::invalid(
                    &format!("{prefix}.{name}"),
                    format!("must be finite, got {v:?}"),
                ));
            }
        }
        check_min(
            &format!("{prefix}.speed_scale"),
            self.speed_scale,
            0.0,
            false,
        )?;
        if let Some(e) = &self.eddies {
            e.validate(&format!("{prefix}.eddies"))?;
        }
        Ok(())
    }
}

/// `base` perturbed: see the module header.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbed<F> {
    base: F,
    time_shift: f64,
    displacement: Vec2,
    drift: Vec2,
    speed_scale: f64,
    eddies: Option<EddyField>,
}

impl<F: FlowField> Perturbed<F> {
    /// `base` under the validated perturbation `p`.
    pub fn new(base: F, p: &Perturbation) -> Self {
        Self {
            base,
            time_shift: p.time_shift,
            displacement: p.displacement,
            drift: p.drift,
            speed_scale: p.speed_scale,
            eddies: p.eddies.filter(|e| e.rms > 0.0).map(|e| EddyField::new(&e)),
        }
    }

    /// The base flow.
    pub fn base(&self) -> &F {
        &self.base
    }

    /// Where the base is evaluated for the truth at `(p, t)`: `p - d - c t`.
    fn moved(&self, p: Vec2, t: f64) -> Vec2 {
        [
            p[0] - self.displacement[0] - self.drift[0] * t,
            p[1] - self.displacement[1] - self.drift[1] * t,
        ]
    }

    /// Whether the truth moves or scales the base (the batch advection then goes point by point).
    fn reshaped(&self) -> bool {
        self.displacement != [0.0, 0.0] || self.drift != [0.0, 0.0] || self.speed_scale != 1.0
    }

    /// The base's velocity and derivatives for the truth at `(p, t)`, times `k`.
    fn base_at<const ORDER: u8>(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let (q, ts) = (self.moved(p, t), t + self.time_shift);
        let mut out = match ORDER {
            0 => (self.base.velocity(q, ts), [[0.0; 2]; 2], [[[0.0; 2]; 2]; 2]),
            1 => {
                let (v, j) = self.base.velocity_jacobian(q, ts);
                (v, j, [[[0.0; 2]; 2]; 2])
            }
            _ => self.base.velocity_jacobian_hessian(q, ts),
        };
        if self.speed_scale != 1.0 {
            let k = self.speed_scale;
            for i in 0..2 {
                out.0[i] *= k;
                for a in 0..2 {
                    out.1[i][a] *= k;
                    for b in 0..2 {
                        out.2[i][a][b] *= k;
                    }
                }
            }
        }
        out
    }

    /// Adds the eddies' velocity and, to `ORDER` ([`EddyField::derivatives`]), derivatives.
    fn add<const ORDER: u8>(&self, out: &mut (Vec2, Mat2, Hess2), p: Vec2, t: f64) {
        if let Some(e) = &self.eddies {
            let (v, j, h) = e.derivatives::<ORDER>(p, t);
            for i in 0..2 {
                out.0[i] += v[i];
                if ORDER >= 1 {
                    for k in 0..2 {
                        out.1[i][k] += j[i][k];
                        if ORDER >= 2 {
                            for l in 0..2 {
                                out.2[i][k][l] += h[i][k][l];
                            }
                        }
                    }
                }
            }
        }
    }
}

impl<F: FlowField> FlowField for Perturbed<F> {
    fn velocity(&self, p: Vec2, t: f64) -> Vec2 {
        let mut out = self.base_at::<0>(p, t);
        self.add::<0>(&mut out, p, t);
        out.0
    }
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        let mut out = self.base_at::<1>(p, t);
        self.add::<1>(&mut out, p, t);
        (out.0, out.1)
    }
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let mut out = self.base_at::<2>(p, t);
        self.add::<2>(&mut out, p, t);
        out
    }
    fn domain(&self) -> Domain {
        self.base.domain()
    }
    fn max_speed(&self) -> f64 {
        self.speed_scale * self.base.max_speed()
            + self.eddies.as_ref().map_or(0.0, EddyField::max_speed)
    }
    fn advect(&self, xs: &mut [f64], ys: &mut [f64], t0: f64, duration: f64, step: f64) {
        if self.eddies.is_none() && !self.reshaped() {
            self.base
                .advect(xs, ys, t0 + self.time_shift, duration, step)
        } else {
            super::advect_pointwise(self, xs, ys, t0, duration, step)
        }
    }
    fn forcing_omega(&self) -> Option<f64> {
        self.base.forcing_omega()
    }
    fn eddy_centre(&self) -> Option<Vec2> {
        self.base.eddy_centre()
    }
    fn place(&self, p: Vec2) -> Place {
        // Land does not move with the features: the base's own place.
        self.base.place(p)
    }
    fn keep_out(&self, p: Vec2) -> Option<(f64, Vec2, Mat2)> {
        self.base.keep_out(p)
    }
    fn data_span(&self) -> Option<(f64, f64)> {
        self.base
            .data_span()
            .map(|(a, b)| (a - self.time_shift, b - self.time_shift))
    }
    fn cover(&mut self, t_from: f64, t_to: f64) -> Result<(), DataEnd> {
        self.base
            .cover(t_from + self.time_shift, t_to + self.time_shift)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::DoubleGyre;

    #[test]
    fn no_perturbation_is_the_base_bitwise_and_a_shift_is_a_phase_lag() {
        let g = DoubleGyre::default();
        let same = Perturbed::new(g, &Perturbation::default());
        for (p, t) in [([0.3, 0.7], 0.0), ([1.7, 0.2], 13.37)] {
            assert_eq!(
                same.velocity_jacobian_hessian(p, t),
                g.velocity_jacobian_hessian(p, t)
            );
        }
        let late = Perturbed::new(
            g,
            &Perturbation {
                time_shift: 1.0,
                ..Perturbation::default()
            },
        );
        assert_eq!(late.velocity([0.3, 0.7], 2.0), g.velocity([0.3, 0.7], 3.0));
    }

    /// A displaced, drifting, scaled truth is the base at the moved point times the scale,
    /// derivatives included (against central differences of the velocity).
    #[test]
    fn displaced_drifting_scaled_truth() {
        const H: f64 = 1e-6;
        const TOL: f64 = 1e-7;
        let g = DoubleGyre::default();
        let truth = Perturbed::new(
            g,
            &Perturbation {
                time_shift: 0.5,
                displacement: [0.1, -0.05],
                drift: [0.01, 0.02],
                speed_scale: 1.2,
                eddies: None,
            },
        );
        let (p, t) = ([0.9, 0.4], 3.0);
        let q = [0.9 - 0.1 - 0.03, 0.4 + 0.05 - 0.06];
        let vb = g.velocity(q, 3.5);
        let v = truth.velocity(p, t);
        assert!((v[0] - 1.2 * vb[0]).abs() < 1e-15 && (v[1] - 1.2 * vb[1]).abs() < 1e-15);
        let (_, j, h) = truth.velocity_jacobian_hessian(p, t);
        for k in 0..2 {
            let (mut a, mut b) = (p, p);
            a[k] += H;
            b[k] -= H;
            let (va, ja) = truth.velocity_jacobian(a, t);
            let (vb, jb) = truth.velocity_jacobian(b, t);
            for i in 0..2 {
                assert!(((va[i] - vb[i]) / (2.0 * H) - j[i][k]).abs() < TOL);
                for l in 0..2 {
                    assert!(((ja[i][l] - jb[i][l]) / (2.0 * H) - h[i][l][k]).abs() < TOL);
                }
            }
        }
    }

    #[test]
    fn eddies_add_to_the_base() {
        let g = DoubleGyre::default();
        let e = EddySettings {
            rms: 0.03,
            ..EddySettings::default()
        };
        let truth = Perturbed::new(
            g,
            &Perturbation {
                eddies: Some(e),
                ..Perturbation::default()
            },
        );
        let (p, t) = ([0.9, 0.4], 3.0);
        let ve = EddyField::new(&e).derivatives::<0>(p, t).0;
        let vg = g.velocity(p, t);
        assert_eq!(truth.velocity(p, t), [vg[0] + ve[0], vg[1] + ve[1]]);
    }
}

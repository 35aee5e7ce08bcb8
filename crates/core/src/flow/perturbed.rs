//! A base flow made into a different truth: shifted in time and with eddies added.
//!
//! ```text
//! v_true(x, t) = v_base(x, t + time_shift) + v_eddies(x, t)
//! ```
//!
//! This is how the plant (the current the vehicle really drifts in) differs from the forecast
//! the planner uses: a forecast that is late by `s` model times is the truth shifted by `s`
//! (for the double gyre, a phase lag of `omega s`); the eddies ([`super::eddies`]) are the
//! divergence-free part it misses. With no eddies and a zero shift the velocity and its
//! derivatives are the base's, bitwise (the `+ 0.0` of the shift and no added terms).
//!
//! Units and frame: the base flow's. Land, grid bounds and the data window are the base's, at
//! the shifted times.

use serde::{Deserialize, Serialize};

use super::eddies::{EddyField, EddySettings};
use super::{DataEnd, Domain, FlowField, Hess2, Mat2, Place, Vec2};
use crate::validate::{check_min, InvalidField};

/// How the truth differs from its base flow (`[plant_flow]`'s `time_shift` and `eddies`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Perturbation {
    /// The truth is the base flow at `t + time_shift` (model time). Default 0.
    pub time_shift: f64,
    /// Eddies added to the base (none by default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eddies: Option<EddySettings>,
}

impl Perturbation {
    /// Its fields' names, as a config table spells them (`[plant_flow]` sorts its keys into
    /// the perturbation's and the flow's by this list).
    pub const KEYS: [&'static str; 2] = ["time_shift", "eddies"];

    /// Checks the fields; the error names the first bad one under `prefix` (`plant_flow`).
    pub fn validate(&self, prefix: &str) -> Result<(), InvalidField> {
        check_min(
            &format!("{prefix}.time_shift"),
            self.time_shift,
            f64::NEG_INFINITY,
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
    eddies: Option<EddyField>,
}

impl<F: FlowField> Perturbed<F> {
    /// `base` under the validated perturbation `p`.
    pub fn new(base: F, p: &Perturbation) -> Self {
        Self {
            base,
            time_shift: p.time_shift,
            eddies: p.eddies.filter(|e| e.rms > 0.0).map(|e| EddyField::new(&e)),
        }
    }

    /// The base flow.
    pub fn base(&self) -> &F {
        &self.base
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
        let mut out = (
            self.base.velocity(p, t + self.time_shift),
            [[0.0; 2]; 2],
            [[[0.0; 2]; 2]; 2],
        );
        self.add::<0>(&mut out, p, t);
        out.0
    }
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        let (v, j) = self.base.velocity_jacobian(p, t + self.time_shift);
        let mut out = (v, j, [[[0.0; 2]; 2]; 2]);
        self.add::<1>(&mut out, p, t);
        (out.0, out.1)
    }
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let mut out = self.base.velocity_jacobian_hessian(p, t + self.time_shift);
        self.add::<2>(&mut out, p, t);
        out
    }
    fn domain(&self) -> Domain {
        self.base.domain()
    }
    fn max_speed(&self) -> f64 {
        self.base.max_speed() + self.eddies.as_ref().map_or(0.0, EddyField::max_speed)
    }
    fn advect(&self, xs: &mut [f64], ys: &mut [f64], t0: f64, duration: f64, step: f64) {
        if self.eddies.is_none() {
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
                eddies: None,
            },
        );
        assert_eq!(late.velocity([0.3, 0.7], 2.0), g.velocity([0.3, 0.7], 3.0));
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
                time_shift: 0.0,
                eddies: Some(e),
            },
        );
        let (p, t) = ([0.9, 0.4], 3.0);
        let ve = EddyField::new(&e).derivatives::<0>(p, t).0;
        let vg = g.velocity(p, t);
        assert_eq!(truth.velocity(p, t), [vg[0] + ve[0], vg[1] + ve[1]]);
    }
}

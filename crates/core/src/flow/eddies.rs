//! A seeded random eddy field: the part of a current that a forecast misses.
//!
//! Divergence-free by construction: the velocity comes from a random stream function, a sum of
//! `M` Fourier modes (random Fourier features of a Gaussian covariance),
//!
//! ```text
//! psi(x, t) = sum_k a cos(theta_k),    theta_k = k_k . x - w_k t + phi_k
//! v_x = -dpsi/dy =  sum_k a k_y sin(theta_k)
//! v_y =  dpsi/dx = -sum_k a k_x sin(theta_k)
//! ```
//!
//! with wave vectors `k_k ~ N(0, I / L^2)`, frequencies `w_k ~ N(0, 1 / T^2)` and phases
//! `phi_k ~ U[0, 2 pi)`, drawn from the seed by [`crate::random::SplitMix64`] (normals by
//! Box-Muller). As `M` grows the stream function's covariance tends to
//! `exp(-r^2 / 2 L^2) exp(-tau^2 / 2 T^2)`: `L` is the correlation length, `T` the correlation
//! time. The amplitude is `a = rms / sqrt(sum_k |k_k|^2 / 2)`, so the speed's mean square over
//! the phases is exactly `rms^2` for the drawn wave vectors.
//!
//! Units: the flow's model units (lengths, times, speeds as the base flow). Derivatives are
//! exact (sums of the modes' own derivatives); the field is smooth (C-infinity) everywhere.

use serde::{Deserialize, Serialize};

use super::{Hess2, Mat2, Vec2};
use crate::random::SplitMix64;
use crate::validate::{check_min, invalid, InvalidField};

/// The eddy field's statistics and seed (`[plant_flow.eddies]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EddySettings {
    /// Root-mean-square speed (model length / model time). Default 0 (no eddies).
    pub rms: f64,
    /// Correlation length `L` (model length). Default 0.5 (half a gyre).
    pub length: f64,
    /// Correlation time `T` (model time). Default 5 (half the gyre's period).
    pub time: f64,
    /// Number of Fourier modes `M`. Default 64.
    pub modes: usize,
    /// Seed of the draw. Default 0.
    pub seed: u64,
}

impl Default for EddySettings {
    fn default() -> Self {
        Self {
            rms: 0.0,
            length: 0.5,
            time: 5.0,
            modes: 64,
            seed: 0,
        }
    }
}

impl EddySettings {
    /// Checks the fields; the error names the first bad one under `prefix` (`plant_flow.eddies`).
    pub fn validate(&self, prefix: &str) -> Result<(), InvalidField> {
        check_min(&format!("{prefix}.rms"), self.rms, 0.0, false)?;
        check_min(&format!("{prefix}.length"), self.length, 0.0, true)?;
        check_min(&format!("{prefix}.time"), self.time, 0.0, true)?;
        if self.modes == 0 || self.modes > 10_000 {
            return Err(invalid(
                &format!("{prefix}.modes"),
                format!("must be in 1..=10000, got {}", self.modes),
            ));
        }
        Ok(())
    }
}

/// One Fourier mode: wave vector, frequency, phase.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Mode {
    k: Vec2,
    w: f64,
    phi: f64,
}

/// The drawn field: evaluate it with [`EddyField::derivatives`].
#[derive(Debug, Clone, PartialEq)]
pub struct EddyField {
    amplitude: f64,
    modes: Vec<Mode>,
}

impl EddyField {
    /// Draws the field of validated settings `s`.
    pub fn new(s: &EddySettings) -> Self {
        let mut g = SplitMix64(s.seed);
        let modes: Vec<Mode> = (0..s.modes)
            .map(|_| {
                let (kx, ky) = g.normal_pair();
                let (w, _) = g.normal_pair();
                let phi = 2.0 * std::f64::consts::PI * g.next_f64();
                Mode {
                    k: [kx / s.length, ky / s.length],
                    w: w / s.time,
                    phi,
                }
            })
            .collect();
        let k2: f64 = modes
            .iter()
            .map(|m| m.k[0] * m.k[0] + m.k[1] * m.k[1])
            .sum();
        let amplitude = if s.rms == 0.0 || k2 == 0.0 {
            0.0
        } else {
            s.rms / (0.5 * k2).sqrt()
        };
        Self { amplitude, modes }
    }

    /// An upper bound of its speed: `sum_k a |k_k|`.
    pub fn max_speed(&self) -> f64 {
        self.modes
            .iter()
            .map(|m| self.amplitude * (m.k[0] * m.k[0] + m.k[1] * m.k[1]).sqrt())
            .sum()
    }

    /// The stream function `psi(p, t)`.
    pub fn stream_function(&self, p: Vec2, t: f64) -> f64 {
        self.modes
            .iter()
            .map(|m| self.amplitude * (m.k[0] * p[0] + m.k[1] * p[1] - m.w * t + m.phi).cos())
            .sum()
    }

    /// Velocity at `(p, t)`, with `ORDER` >= 1 its Jacobian, with `ORDER` = 2 its second
    /// derivatives too (the parts not asked for are zero).
    pub fn derivatives<const ORDER: u8>(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let mut v = [0.0; 2];
        let mut j = [[0.0; 2]; 2];
        let mut h = [[[0.0; 2]; 2]; 2];
        let a = self.amplitude;
        if a == 0.0 {
            return (v, j, h);
        }
        for m in &self.modes {
            let theta = m.k[0] * p[0] + m.k[1] * p[1] - m.w * t + m.phi;
            let (s, c) = theta.sin_cos();
            // v = a s (k_y, -k_x): the mode's velocity direction.
            let d = [a * m.k[1], -a * m.k[0]];
            v[0] += d[0] * s;
            v[1] += d[1] * s;
            if ORDER >= 1 {
                for i in 0..2 {
                    for jj in 0..2 {
                        j[i][jj] += d[i] * c * m.k[jj];
                        if ORDER >= 2 {
                            for kk in 0..2 {
                                h[i][jj][kk] -= d[i] * s * m.k[jj] * m.k[kk];
                            }
                        }
                    }
                }
            }
        }
        (v, j, h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(rms: f64) -> EddyField {
        EddyField::new(&EddySettings {
            rms,
            seed: 7,
            ..EddySettings::default()
        })
    }

    /// Central differences of the stream function give the velocity, of the velocity the
    /// Jacobian, of the Jacobian the Hessian; the divergence is zero.
    #[test]
    fn derivatives_match_finite_differences_and_divergence_is_zero() {
        const H: f64 = 1e-5;
        const TOL: f64 = 1e-7;
        let f = field(0.05);
        for (p, t) in [([0.3, 0.7], 0.0), ([1.7, 0.2], 13.5), ([-0.4, 1.3], 40.0)] {
            let (v, j, h) = f.derivatives::<2>(p, t);
            let psi = |q: Vec2| f.stream_function(q, t);
            let dpsi_dx = (psi([p[0] + H, p[1]]) - psi([p[0] - H, p[1]])) / (2.0 * H);
            let dpsi_dy = (psi([p[0], p[1] + H]) - psi([p[0], p[1] - H])) / (2.0 * H);
            assert!((v[0] + dpsi_dy).abs() < TOL && (v[1] - dpsi_dx).abs() < TOL);
            assert!(
                (j[0][0] + j[1][1]).abs() < 1e-12,
                "divergence {}",
                j[0][0] + j[1][1]
            );
            for k in 0..2 {
                let mut a = p;
                let mut b = p;
                a[k] += H;
                b[k] -= H;
                let (va, ja, _) = f.derivatives::<2>(a, t);
                let (vb, jb, _) = f.derivatives::<2>(b, t);
                for i in 0..2 {
                    assert!(((va[i] - vb[i]) / (2.0 * H) - j[i][k]).abs() < TOL);
                    for l in 0..2 {
                        assert!(((ja[i][l] - jb[i][l]) / (2.0 * H) - h[i][l][k]).abs() < TOL);
                    }
                }
            }
        }
    }

    /// The mean square speed over a large patch and a long time is near `rms^2`, the same seed
    /// gives bitwise the same field, and another seed another one.
    #[test]
    fn rms_speed_and_seeding() {
        const REL_TOL: f64 = 0.15;
        let f = field(0.05);
        let (mut sum, mut n) = (0.0, 0usize);
        for i in 0..40 {
            for k in 0..40 {
                let p = [i as f64 * 0.25, k as f64 * 0.25];
                let (v, _, _) = f.derivatives::<0>(p, (i * 7 + k) as f64 * 0.9);
                sum += v[0] * v[0] + v[1] * v[1];
                n += 1;
            }
        }
        let rms = (sum / n as f64).sqrt();
        assert!((rms / 0.05 - 1.0).abs() < REL_TOL, "rms {rms}");
        assert_eq!(field(0.05), f);
        let other = EddyField::new(&EddySettings {
            rms: 0.05,
            seed: 8,
            ..EddySettings::default()
        });
        assert_ne!(
            other.derivatives::<0>([0.3, 0.3], 0.0).0,
            f.derivatives::<0>([0.3, 0.3], 0.0).0
        );
        assert_eq!(field(0.0).derivatives::<2>([0.3, 0.3], 1.0).0, [0.0, 0.0]);
    }
}

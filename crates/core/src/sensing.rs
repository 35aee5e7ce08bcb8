//! Position fixes as a vehicle gets them: with noise, and not at every step.
//!
//! At control step `m` a fix comes when `m mod K = 0` (`K = fix_every`; a glider surfacing
//! every `K` steps, dead-reckoning under water between), and is the true position plus
//! independent Gaussian noise of standard deviation `sigma` (`noise`, model length) per axis,
//! drawn from `seed` ([`crate::random::SplitMix64`], Box-Muller). With the defaults (`K = 1`,
//! `sigma = 0`) every step has the exact position, bitwise.

use serde::{Deserialize, Serialize};

use crate::flow::Vec2;
use crate::random::SplitMix64;
use crate::validate::{check_min, invalid, InvalidField};

/// How the vehicle is fixed (`[scenario.sensing]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingSettings {
    /// Standard deviation of a fix per axis (model length). Default 0 (exact).
    pub noise: f64,
    /// A fix every this many control steps. Default 1 (every step).
    pub fix_every: usize,
    /// Seed of the noise. Default 0.
    pub seed: u64,
}

impl Default for SensingSettings {
    fn default() -> Self {
        Self {
            noise: 0.0,
            fix_every: 1,
            seed: 0,
        }
    }
}

impl SensingSettings {
    /// Whether these are the defaults (exact fixes at every step).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the fields; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_min("scenario.sensing.noise", self.noise, 0.0, false)?;
        if self.fix_every == 0 || self.fix_every > 100_000 {
            return Err(invalid(
                "scenario.sensing.fix_every",
                format!("must be in 1..=100000, got {}", self.fix_every),
            ));
        }
        Ok(())
    }
}

/// The fixes of one run.
#[derive(Debug, Clone)]
pub struct Sensor {
    s: SensingSettings,
    rng: SplitMix64,
}

impl Sensor {
    pub fn new(s: &SensingSettings) -> Self {
        Self {
            s: *s,
            rng: SplitMix64(s.seed),
        }
    }

    /// The fix of the vehicle at `x` at control step `m`, if one comes then.
    pub fn fix(&mut self, m: usize, x: Vec2) -> Option<Vec2> {
        if !m.is_multiple_of(self.s.fix_every) {
            return None;
        }
        if self.s.noise == 0.0 {
            return Some(x);
        }
        let (a, b) = self.rng.normal_pair();
        Some([x[0] + self.s.noise * a, x[1] + self.s.noise * b])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fixes come every `K` steps with the noise's standard deviation (a seeded sample of
    /// 20000 fixes: the sample deviation's relative error is about 0.5 %).
    #[test]
    fn fixes_every_k_steps_with_the_noise() {
        const SIGMA: f64 = 0.01;
        const REL_TOL: f64 = 0.03;
        let mut s = Sensor::new(&SensingSettings {
            noise: SIGMA,
            fix_every: 10,
            seed: 7,
        });
        let (mut n, mut sum2) = (0usize, 0.0);
        for m in 0..200_000 {
            if let Some(z) = s.fix(m, [1.0, 0.5]) {
                assert_eq!(m % 10, 0);
                sum2 += (z[0] - 1.0).powi(2) + (z[1] - 0.5).powi(2);
                n += 2;
            }
        }
        assert_eq!(n, 2 * 20_000);
        let sd = (sum2 / n as f64).sqrt();
        assert!((sd / SIGMA - 1.0).abs() < REL_TOL, "{sd}");
        let mut exact = Sensor::new(&SensingSettings::default());
        assert_eq!(exact.fix(3, [0.1, 0.2]), Some([0.1, 0.2]));
    }
}

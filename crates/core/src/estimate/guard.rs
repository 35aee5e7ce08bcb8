//! The guard: plan in whichever model has predicted the vehicle best over a planning span.
//!
//! A plan uses its model far ahead, not for one step: a local bias predicts the next fix well
//! and the next two time units badly where the error's correlation length is short. So at
//! each fix `z` at `t` every candidate `c` (the forecast among them) is scored by its model
//! *as it was* at the fix `z_a` at `t_a`, about `lead` earlier (the oldest fix within `lead`),
//! dead-reckoning the recorded thrusts from `z_a` to `t`: `r_c = z - Phi_c(z_a)`, a true
//! prediction `t - t_a` ahead, made before the model learned from the fixes since. The
//! guard scores each with forgetting,
//!
//! ```text
//! S_c <- S_c exp(-dt / W) + |r_c|^2 / (t - t_a)      (model length^2 / model time)
//! ```
//!
//! (`W` = `window`, `dt` the time since the last fix), and plans in
//! the candidate of the lowest score; it leaves the one in use only for a score below
//! `(1 - margin)` times its own, and stays with the forecast for the first `min_fixes` fixes.
//! So the correction is used only while it predicts the vehicle's motion better than the
//! forecast does: when an estimator is wrong for the error at hand (a bias under a phase
//! lag, a shift under eddies), the plan is the forecast's or another estimator's.

use super::{Candidate, GuardSettings};
use crate::flow::Vec2;

/// The scores and the choice ([module](self)).
#[derive(Debug, Clone)]
pub struct Guard {
    s: GuardSettings,
    score: [f64; 5],
    seen: [bool; 5],
    t_last: Option<f64>,
    selected: Candidate,
    fixes: usize,
    switches: u64,
}

impl Guard {
    pub fn new(s: &GuardSettings) -> Self {
        Self {
            s: *s,
            score: [0.0; 5],
            seen: [false; 5],
            t_last: None,
            selected: Candidate::Forecast,
            fixes: 0,
            switches: 0,
        }
    }

    pub fn selected(&self) -> Candidate {
        self.selected
    }

    pub fn switches(&self) -> u64 {
        self.switches
    }

    /// The residuals of predictions `h` ahead scored at `t`, in [`Candidate::ALL`]'s order
    /// (`None`: that candidate does not run).
    pub fn observe(&mut self, t: f64, h: f64, residuals: &[Option<Vec2>; 5]) {
        let decay = self
            .t_last
            .map_or(1.0, |t0| (-(t - t0).max(0.0) / self.s.window).exp());
        self.t_last = Some(t);
        for (i, r) in residuals.iter().enumerate() {
            self.score[i] *= decay;
            if let Some(r) = r {
                if r[0].is_finite() && r[1].is_finite() && h > 0.0 {
                    self.score[i] += (r[0] * r[0] + r[1] * r[1]) / h;
                    self.seen[i] = true;
                } else {
                    self.score[i] = f64::INFINITY;
                }
            }
        }
        self.fixes += 1;
        if self.fixes < self.s.min_fixes {
            return;
        }
        let mut best = 0;
        for i in 1..5 {
            if self.seen[i] && self.score[i] < self.score[best] {
                best = i;
            }
        }
        let cur = Candidate::ALL
            .iter()
            .position(|c| *c == self.selected)
            .unwrap_or(0);
        if best != cur && self.score[best] < (1.0 - self.s.margin) * self.score[cur] {
            self.selected = Candidate::ALL[best];
            self.switches += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The candidate that predicts better is chosen after the first fixes; one only
    /// marginally better is not.
    #[test]
    fn chooses_the_better_prediction_with_a_margin() {
        let mut g = Guard::new(&GuardSettings::default());
        let res = |f: f64, b: f64| [Some([f, 0.0]), Some([b, 0.0]), None, None, None];
        for m in 0..4 {
            g.observe(0.1 * m as f64, 0.1, &res(0.01, 0.001));
            assert_eq!(g.selected(), Candidate::Forecast);
        }
        g.observe(0.4, 0.1, &res(0.01, 0.001));
        assert_eq!(g.selected(), Candidate::Bias);
        let mut g = Guard::new(&GuardSettings::default());
        for m in 0..20 {
            g.observe(0.1 * m as f64, 0.1, &res(0.01, 0.0099));
        }
        assert_eq!(g.selected(), Candidate::Forecast);
    }
}

//! The guard: plan in a correction only while it explains the fixes and predicts the vehicle
//! over a planning span no worse than the forecast.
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
//! (`W` = `window`, `dt` the time since the last fix). Those scores judge a model fitted
//! some time ago; a fit that can say how much of the forecast's error it explains (the phase
//! fit: the fraction `e` of the forecast's residual power over its window beyond the fixes'
//! noise) is also judged by that, now. The choice, after the first `min_fixes` fixes:
//!
//! - a candidate with such evidence is *admissible* while its gate is open (it opens at
//!   `e >= evidence_enter` and closes below `evidence_leave`) and its score is not above the
//!   forecast's by the margin: `(1 - margin) S_c <= S_f`;
//! - a candidate without it is admissible while its score is below the forecast's by the
//!   margin: `S_c < (1 - margin) S_f`;
//! - the plan uses the admissible candidate of the lowest score, keeping the one in use
//!   unless another's is below `(1 - margin)` times its own; with none admissible, the
//!   forecast.
//!
//! So a correction is used only while it explains the fixes and has not predicted the
//! vehicle's motion worse than the forecast: when an estimator is wrong for the error at
//! hand (a bias under a phase lag, a shift under eddies), the plan is the forecast's. When a
//! fit jumps to another basin, its earlier models are another fit's: the estimator replaces
//! them by the new one and its score restarts from the forecast's ([`Guard::restart`]).

use super::{Candidate, GuardSettings};
use crate::flow::Vec2;

/// The scores, the evidence gates and the choice ([module](self)).
#[derive(Debug, Clone)]
pub struct Guard {
    s: GuardSettings,
    score: [f64; 5],
    seen: [bool; 5],
    open: [bool; 5],
    t_last: Option<f64>,
    selected: Candidate,
    fixes: usize,
    switches: u64,
    held: [f64; 5],
}

impl Guard {
    pub fn new(s: &GuardSettings) -> Self {
        Self {
            s: *s,
            score: [0.0; 5],
            seen: [false; 5],
            open: [false; 5],
            t_last: None,
            selected: Candidate::Forecast,
            fixes: 0,
            switches: 0,
            held: [0.0; 5],
        }
    }

    pub fn selected(&self) -> Candidate {
        self.selected
    }

    pub fn switches(&self) -> u64 {
        self.switches
    }

    /// How long `c` has been the choice: the model time between fixes from the first on.
    pub fn held(&self, c: Candidate) -> f64 {
        self.held[c.index()]
    }

    /// Candidate `c`'s model changed in kind: its score starts again from the forecast's.
    pub fn restart(&mut self, c: Candidate) {
        self.score[c.index()] = self.score[Candidate::Forecast.index()];
    }

    /// The residuals of predictions `h` ahead scored at `t`, and each candidate's in-sample
    /// evidence (the fraction of the forecast's residual power it explains; `None`: it has
    /// no such measure), in [`Candidate::ALL`]'s order (`None` residuals: that candidate does
    /// not run).
    pub fn observe(
        &mut self,
        t: f64,
        h: f64,
        residuals: &[Option<Vec2>; 5],
        evidence: &[Option<f64>; 5],
    ) {
        let since = self.t_last.map_or(0.0, |t0| (t - t0).max(0.0));
        self.held[self.selected.index()] += since;
        let decay = (-since / self.s.window).exp();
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
        for (open, e) in self.open.iter_mut().zip(evidence) {
            *open = match e {
                None => true,
                Some(e) if *open => *e >= self.s.evidence_leave,
                Some(e) => *e >= self.s.evidence_enter,
            };
        }
        self.fixes += 1;
        if self.fixes < self.s.min_fixes {
            return;
        }
        let keep = 1.0 - self.s.margin;
        let forecast = self.score[0];
        // A candidate with evidence of its own needs it (its gate open) and must not predict
        // worse than the forecast by the margin; one without must predict better by it.
        let admissible = |i: usize| {
            self.seen[i]
                && self.open[i]
                && if evidence[i].is_some() {
                    keep * self.score[i] <= forecast
                } else {
                    self.score[i] < keep * forecast
                }
        };
        let cur = self.selected.index();
        let best = (1..5)
            .filter(|&i| admissible(i))
            .min_by(|&a, &b| self.score[a].total_cmp(&self.score[b]));
        let next = match best {
            None => 0,
            Some(b) if cur != 0 && admissible(cur) && self.score[b] >= keep * self.score[cur] => {
                cur
            }
            Some(b) => b,
        };
        if next != cur {
            self.selected = Candidate::ALL[next];
            self.switches += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each candidate's index is its place in `Candidate::ALL`, the guard's arrays' order.
    #[test]
    fn indices_follow_the_guard_order() {
        for (i, c) in Candidate::ALL.iter().enumerate() {
            assert_eq!(c.index(), i, "{c:?}");
        }
    }

    /// A candidate with evidence of its own is chosen while its gate is open (on a tie of
    /// scores too), left when the evidence falls below the leaving level, and vetoed when it
    /// predicts worse than the forecast by the margin.
    #[test]
    fn follows_the_evidence_gate_with_hysteresis() {
        let s = GuardSettings::default();
        let mut g = Guard::new(&s);
        let res = |f: f64, p: f64| [Some([f, 0.0]), None, None, Some([p, 0.0]), None];
        let ev = |e: f64| [None, None, None, Some(e), None];
        let between = 0.5 * (s.evidence_enter + s.evidence_leave);
        let mut t = 0.0;
        let mut step = |g: &mut Guard, f: f64, p: f64, e: f64| {
            t += 0.1;
            g.observe(t, 0.1, &res(f, p), &ev(e));
            g.selected()
        };
        for _ in 0..s.min_fixes {
            step(&mut g, 0.01, 0.01, between);
        }
        assert_eq!(g.selected(), Candidate::Forecast, "the gate has not opened");
        assert_eq!(step(&mut g, 0.01, 0.01, s.evidence_enter), Candidate::Phase);
        assert_eq!(
            step(&mut g, 0.01, 0.01, between),
            Candidate::Phase,
            "hysteresis"
        );
        assert_eq!(
            step(&mut g, 0.01, 0.01, 0.99 * s.evidence_leave),
            Candidate::Forecast
        );
        assert_eq!(step(&mut g, 0.01, 0.01, 1.0), Candidate::Phase);
        for _ in 0..20 {
            step(&mut g, 0.001, 0.01, 1.0);
        }
        assert_eq!(
            g.selected(),
            Candidate::Forecast,
            "vetoed by its predictions"
        );
    }

    /// The time each candidate was held adds up to the time since the first fix, and goes
    /// to the one chosen at each fix until the next.
    #[test]
    fn counts_how_long_each_candidate_is_held() {
        const TOL: f64 = 1e-12;
        let s = GuardSettings::default();
        let mut g = Guard::new(&s);
        let res = [Some([0.01, 0.0]), Some([0.001, 0.0]), None, None, None];
        let h = 0.1;
        let fixes = 3 * s.min_fixes;
        for m in 0..fixes {
            g.observe(h * m as f64, h, &res, &[None; 5]);
        }
        assert_eq!(g.selected(), Candidate::Bias);
        let (f, b) = (g.held(Candidate::Forecast), g.held(Candidate::Bias));
        assert!(
            (f - h * (s.min_fixes - 1) as f64).abs() < TOL,
            "forecast {f}"
        );
        assert!((f + b - h * (fixes - 1) as f64).abs() < TOL, "{f} + {b}");
    }

    /// The candidate that predicts better is chosen after the first fixes; one only
    /// marginally better is not.
    #[test]
    fn chooses_the_better_prediction_with_a_margin() {
        let s = GuardSettings::default();
        let mut g = Guard::new(&s);
        let res = |f: f64, b: f64| [Some([f, 0.0]), Some([b, 0.0]), None, None, None];
        let none = [None; 5];
        for m in 0..s.min_fixes - 1 {
            g.observe(0.1 * m as f64, 0.1, &res(0.01, 0.001), &none);
            assert_eq!(g.selected(), Candidate::Forecast);
        }
        g.observe(0.1 * s.min_fixes as f64, 0.1, &res(0.01, 0.001), &none);
        assert_eq!(g.selected(), Candidate::Bias);
        let mut g = Guard::new(&GuardSettings::default());
        for m in 0..20 {
            g.observe(0.1 * m as f64, 0.1, &res(0.01, 0.0099), &none);
        }
        assert_eq!(g.selected(), Candidate::Forecast);
    }
}

//! The forecast's timing, strength and placement, fitted on line: a forecast late by `s`,
//! with speeds `1 / k` of the truth's and its features displaced by `-d`.
//!
//! Over the fixes of the last `window` model time, and at least the last `min_segments`
//! (segments `z_0 -> z_1` with their thrusts), the fit minimises
//!
//! ```text
//! J(s, k, d) = (1 / n) sum_seg |z_1 - Phi_{s,k,d}(z_0)|^2 / h_seg^2
//!              + lambda ((s / s_prior)^2 + |d / d_max|^2),
//! Phi_{s,k,d}: the dead reckoning in  k v_f(x - d, t + s)
//! ```
//!
//! (`lambda = 1e-4` model velocity squared: a weak pull toward the forecast's own timing and
//! placement), by a global search over `s` in `[-s_max, s_max]` every `search_every` fixes
//! once the window holds `search_segments` segments, and two damped Gauss-Newton steps in `(s, k, d)` at
//! every fix, with `k` kept in
//! `[1 - e, 1 + e]` and each component of `d` in `[-d_max, d_max]` (`d_max = 0`: no
//! displacement fitted). A new fit replaces the one held only when the fixes tell them
//! apart: the likelihood ratio `sum_seg (|r_held|^2 - |r_new|^2) h_seg^2 / (2 sigma^2)`
//! must exceed the chi-squared quantile of `significance` for the fitted parameters (with
//! noisy fixes over a short track, as while keeping station, the fit otherwise follows the
//! noise). The fit integrates one RK4 step per thrust piece (the MPC's own
//! discretisation at the seed's step). No bias is added: a local bias carried over the whole
//! horizon is what plans badly where the error's correlation length is short; the guard
//! combines estimators by choosing.
//!
//! Its evidence, for the guard: the fraction of the forecast's residual power over the window
//! beyond the fixes' noise that the fit explains,
//!
//! ```text
//! e = 1 - max(P(s, k, d) - P_n, 0) / (P(0, 1, 0) - P_n),   P_n = sum_seg 4 sigma^2 / h_seg^2
//! ```
//!
//! (`P`: the residuals' summed squares, `sigma` = `[mpc.correction] fix_noise`). While the
//! forecast's own residuals over the window are within twice the noise, `P(0, 1, 0) <= 2 P_n`
//! (a late forecast near a gyre's still centre is nearly right), the window tells nothing
//! either way: `e` stays as it was (a gate once open is not closed by a still stretch).
//!
//! Why: a lagged or displaced forecast's error is a structured field that changes sign along
//! the horizon, which no bias can represent; a shift of the forecast's clock and of its
//! features represents it exactly, and the guard ([`super::guard`]) keeps it out of the plan
//! when it does not explain the fixes.

use std::collections::VecDeque;

use nalgebra::{Matrix4, Vector4};

use super::track::{Segment, Track};
use super::{Corrected, Correction, PhaseSettings};
use crate::flow::{FlowField, Vec2};

/// Weight of the priors (model velocity squared).
const PRIOR_WEIGHT: f64 = 1e-4;
/// Finite-difference steps of the Gauss-Newton Jacobian (model time, ratio, model length).
const STEPS: [f64; 4] = [1e-4, 1e-4, 1e-5, 1e-5];

/// A change of the shift in one fit that counts as a jump to another basin (model time).
const JUMP: f64 = 0.5;

/// The fitted parameters `(s, k, d_x, d_y)`.
type Params = [f64; 4];

/// The fit ([module](self)).
#[derive(Debug, Clone)]
pub struct PhaseFit {
    pub(crate) track: Track,
    s: PhaseSettings,
    /// A fix's standard deviation per axis (model length).
    fix_noise: f64,
    segs: VecDeque<Segment>,
    p: Params,
    explained: f64,
    jumped: bool,
    fixes: usize,
}

impl PhaseFit {
    /// No shift, no scale error, no displacement; fixes of standard deviation `fix_noise`
    /// per axis (model length).
    pub fn new(s: &PhaseSettings, fix_noise: f64) -> Self {
        Self {
            track: Track::default(),
            s: *s,
            fix_noise,
            segs: VecDeque::new(),
            p: [0.0, 1.0, 0.0, 0.0],
            explained: 0.0,
            jumped: false,
            fixes: 0,
        }
    }

    pub fn shift(&self) -> f64 {
        self.p[0]
    }

    pub fn scale(&self) -> f64 {
        self.p[1]
    }

    /// `d` (model length): the truth's features are where the forecast's are plus `d`.
    pub fn displacement(&self) -> Vec2 {
        [self.p[2], self.p[3]]
    }

    /// The fraction of the forecast's residual power over the window that the fit explains
    /// (0 before the first fit, never below 0).
    pub fn explained(&self) -> f64 {
        self.explained
    }

    pub fn correction(&self) -> Correction {
        Self::correction_of(&self.p)
    }

    /// Whether the last fit jumped to another shift's basin (by more than `JUMP`): its
    /// models before then belong to another fit.
    pub fn jumped(&self) -> bool {
        self.jumped
    }

    /// The earliest model time the window's segments start at (`None` while empty).
    pub fn window_start(&self) -> Option<f64> {
        self.segs.front().map(|g| g.t0)
    }

    /// The largest time shift the fit may read the forecast at (model time).
    pub fn max_shift(&self) -> f64 {
        self.s.max_shift
    }

    fn correction_of(p: &Params) -> Correction {
        Correction::Retimed {
            shift: p[0],
            scale: p[1],
            displacement: [p[2], p[3]],
            bias: [0.0, 0.0],
        }
    }

    pub fn anchor(&mut self, z: Vec2, t: f64) {
        self.track.anchor(z, t);
    }

    /// Dead-reckons `u` held from `t` for `h` in the fitted model.
    pub fn advance<F: FlowField + ?Sized>(&mut self, f: &F, u: Vec2, t: f64, h: f64, n: usize) {
        let model = Corrected {
            forecast: f,
            correction: self.correction(),
        };
        self.track.advance(&model, u, t, h, n);
    }

    /// Learns from the fix `z` at `t`.
    pub fn fix<F: FlowField + ?Sized>(&mut self, f: &F, z: Vec2, t: f64) {
        self.jumped = false;
        let Some(seg) = self.track.fix(z, t) else {
            return;
        };
        self.segs.push_back(seg);
        while self.segs.len() > self.s.min_segments && self.segs[0].t0 < t - self.s.window {
            self.segs.pop_front();
        }
        if self.segs.len() >= 2 {
            self.refit(f);
        }
        self.fixes += 1;
    }

    /// The residuals `(z_1 - Phi_p(z_0)) / h` of the window, stacked.
    fn residuals<F: FlowField + ?Sized>(&self, f: &F, p: &Params) -> Vec<f64> {
        let model = Corrected {
            forecast: f,
            correction: Self::correction_of(p),
        };
        let mut out = Vec::with_capacity(2 * self.segs.len());
        for seg in &self.segs {
            let x = seg.predict(&model, Some(1));
            out.push((seg.z1[0] - x[0]) / seg.duration);
            out.push((seg.z1[1] - x[1]) / seg.duration);
        }
        out
    }

    /// The prior's weights on `(s, k, d_x, d_y)` (none on `k`, which is bounded).
    fn prior(&self) -> [f64; 4] {
        let wd = if self.s.max_displacement > 0.0 {
            PRIOR_WEIGHT / self.s.max_displacement.powi(2)
        } else {
            0.0
        };
        [PRIOR_WEIGHT / self.s.shift_prior.powi(2), 0.0, wd, wd]
    }

    fn objective(&self, r: &[f64], p: &Params) -> f64 {
        let n = (r.len() / 2).max(1) as f64;
        let w = self.prior();
        let base = [0.0, 1.0, 0.0, 0.0];
        r.iter().map(|v| v * v).sum::<f64>() / n
            + (0..4).map(|i| w[i] * (p[i] - base[i]).powi(2)).sum::<f64>()
    }

    fn clamp(&self, p: Params) -> Params {
        let (e, d) = (self.s.max_scale_error, self.s.max_displacement);
        [
            p[0].clamp(-self.s.max_shift, self.s.max_shift),
            p[1].clamp(1.0 - e, 1.0 + e),
            p[2].clamp(-d, d),
            p[3].clamp(-d, d),
        ]
    }

    /// Whether the window's fixes tell the fit `new` from the one held, `old`: the
    /// likelihood ratio `sum_seg (|r_old|^2 - |r_new|^2) h^2 / (2 sigma^2)` beyond the
    /// chi-squared quantile of `significance` with `free` degrees of freedom (always, with
    /// exact fixes or `significance = 0`).
    fn tells_apart<F: FlowField + ?Sized>(
        &self,
        f: &F,
        old: &Params,
        new: &Params,
        free: usize,
    ) -> bool {
        if self.s.significance <= 0.0 || self.fix_noise <= 0.0 {
            return true;
        }
        let weighted = |p: &Params| -> f64 {
            let r = self.residuals(f, p);
            self.segs
                .iter()
                .zip(r.chunks(2))
                .map(|(g, v)| (v[0] * v[0] + v[1] * v[1]) * g.duration * g.duration)
                .sum::<f64>()
                / (2.0 * self.fix_noise * self.fix_noise)
        };
        let ratio = weighted(old) - weighted(new);
        ratio.is_finite() && ratio > chi_squared_quantile(self.s.significance, free)
    }

    fn refit<F: FlowField + ?Sized>(&mut self, f: &F) {
        let mut p = self.p;
        let mut best = self.objective(&self.residuals(f, &p), &p);
        if !best.is_finite() {
            return;
        }
        // A window of a few noisy segments fits many shifts as well as the right one: the
        // global search waits for `search_segments` of them, the local steps do not.
        let search = self.segs.len() >= self.s.search_segments
            && self.fixes.is_multiple_of(self.s.search_every);
        if search && self.s.max_shift > 0.0 {
            let steps = (self.s.max_shift / self.s.grid_step).floor() as i64;
            // Each shift with the current scale and displacement, and alone (the current
            // ones belong to the current shift's basin).
            let current = p;
            for i in -steps..=steps {
                let si = i as f64 * self.s.grid_step;
                for c in [
                    [si, current[1], current[2], current[3]],
                    [si, 1.0, 0.0, 0.0],
                ] {
                    let j = self.objective(&self.residuals(f, &c), &c);
                    if j < best {
                        (best, p) = (j, c);
                    }
                }
            }
        }
        let free = if self.s.max_displacement > 0.0 { 4 } else { 2 };
        let w = self.prior();
        let base = [0.0, 1.0, 0.0, 0.0];
        for _ in 0..2 {
            let r = self.residuals(f, &p);
            let n = (r.len() / 2).max(1) as f64;
            // Normal equations of the linearised least squares, with the priors.
            let mut a = Matrix4::<f64>::zeros();
            let mut g = Vector4::<f64>::zeros();
            let cols: Vec<Vec<f64>> = (0..free)
                .map(|k| {
                    let mut q = p;
                    q[k] += STEPS[k];
                    let rq = self.residuals(f, &q);
                    rq.iter().zip(&r).map(|(a, b)| (a - b) / STEPS[k]).collect()
                })
                .collect();
            for k in 0..free {
                for l in 0..free {
                    a[(k, l)] = cols[k]
                        .iter()
                        .zip(&cols[l])
                        .map(|(x, y)| x * y)
                        .sum::<f64>()
                        / n;
                }
                g[k] = cols[k].iter().zip(&r).map(|(x, y)| x * y).sum::<f64>() / n
                    + w[k] * (p[k] - base[k]);
                a[(k, k)] += w[k];
            }
            for k in free..4 {
                a[(k, k)] = 1.0;
            }
            // Levenberg damping, then the step if it lowers J.
            let mut lambda = 1e-3 * a.trace().max(1e-12);
            let mut moved = false;
            for _ in 0..4 {
                let mut d = a;
                for k in 0..free {
                    d[(k, k)] += lambda;
                }
                let Some(step) = d.cholesky().map(|c| c.solve(&(-g))) else {
                    break;
                };
                let mut c = p;
                for k in 0..free {
                    c[k] += step[k];
                }
                let c = self.clamp(c);
                let j = self.objective(&self.residuals(f, &c), &c);
                if j < best {
                    (best, p, moved) = (j, c, true);
                    break;
                }
                lambda *= 10.0;
            }
            if !moved {
                break;
            }
        }
        if !self.tells_apart(f, &self.p, &p, free) {
            p = self.p;
        }
        self.jumped = (p[0] - self.p[0]).abs() > JUMP;
        self.p = p;
        let power = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
        let j0 = power(&self.residuals(f, &base));
        let j = power(&self.residuals(f, &p));
        // The fixes' own noise in the residual velocities: 2 sigma^2 / h^2 per axis.
        let floor: f64 = self
            .segs
            .iter()
            .map(|g| 4.0 * self.fix_noise.powi(2) / (g.duration * g.duration))
            .sum();
        // With the forecast's own residuals within twice the noise (as in a gyre's still
        // centre, where a late forecast is nearly right) the window tells nothing either
        // way: the evidence stays what it was.
        if !j.is_finite() {
            self.explained = 0.0;
        } else if j0 > 2.0 * floor {
            self.explained = (1.0 - (j - floor).max(0.0) / (j0 - floor)).max(0.0);
        }
    }
}

/// The `prob` quantile of the chi-squared distribution with an even number `dof` of degrees
/// of freedom, by bisection on its CDF `1 - exp(-x/2) sum_{j < dof/2} (x/2)^j / j!`.
fn chi_squared_quantile(prob: f64, dof: usize) -> f64 {
    debug_assert!(dof.is_multiple_of(2) && dof > 0);
    let cdf = |x: f64| {
        let (mut term, mut sum) = (1.0, 1.0);
        for j in 1..dof / 2 {
            term *= x / 2.0 / j as f64;
            sum += term;
        }
        1.0 - (-x / 2.0).exp() * sum
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    while cdf(hi) < prob {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < prob {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::step;
    use crate::flow::{DoubleGyre, Perturbation, Perturbed};

    /// The fit after a vehicle crossed the gyre for 6 time units with fixes every 0.1, in
    /// the truth `p` makes of the gyre the fit knows.
    fn fitted_along_a_crossing(p: &Perturbation) -> PhaseFit {
        let g = DoubleGyre::default();
        let mut fit = PhaseFit::new(&PhaseSettings::default(), 0.0);
        let x = [1.9, 0.9];
        fit.anchor(x, 0.0);
        drive(&mut fit, &Perturbed::new(g, p), x, [-0.05, -0.03], 0.0, 60);
        fit
    }

    /// Fixes every 0.1 for `n` steps from `x` at `t0`, thrusting `u` in `truth`, learnt by
    /// `fit` against the gyre it knows; where the vehicle ends.
    fn drive<P: FlowField>(
        fit: &mut PhaseFit,
        truth: &P,
        mut x: Vec2,
        u: Vec2,
        t0: f64,
        n: usize,
    ) -> Vec2 {
        let (g, h) = (DoubleGyre::default(), 0.1);
        for m in 0..n {
            let t = t0 + m as f64 * h;
            fit.advance(&g, u, t, h, 4);
            x = step(truth, x, u, t, h, 4);
            fit.fix(&g, x, t + h);
        }
        x
    }

    /// Against the tabulated 95 % points of the chi-squared distribution (2 and 4 degrees of
    /// freedom: 5.991, 9.488) and the closed form of 2 (`-2 ln(1 - p)`).
    #[test]
    fn chi_squared_quantiles() {
        const TOL: f64 = 1e-3;
        assert!((chi_squared_quantile(0.95, 2) - 5.991).abs() < TOL);
        assert!((chi_squared_quantile(0.95, 4) - 9.488).abs() < TOL);
        assert!((chi_squared_quantile(0.5, 2) + 2.0 * 0.5f64.ln()).abs() < 1e-9);
    }

    /// A truth one time unit ahead of the forecast: the fit explains the fixes, with the
    /// shift (a displacement along x trades against it a little over a short track).
    #[test]
    fn finds_a_time_shift() {
        const SHIFT: f64 = 1.0;
        const TOL: f64 = 0.05;
        const SHIFT_TOL: f64 = 0.15;
        let p = fitted_along_a_crossing(&Perturbation {
            time_shift: SHIFT,
            ..Perturbation::default()
        });
        assert!((p.shift() - SHIFT).abs() < SHIFT_TOL, "shift {}", p.shift());
        assert!((p.scale() - 1.0).abs() < TOL, "scale {}", p.scale());
        assert!(
            p.explained() > 1.0 - TOL * TOL,
            "explained {}",
            p.explained()
        );
    }

    /// Where the fixes tell nothing (a vehicle resting at a corner of the gyre, where truth
    /// and forecast are both still at every time), the evidence stays as it was once the
    /// window holds nothing else: it read 0 there before, and closed the guard's gate.
    #[test]
    fn keeps_its_evidence_where_the_fixes_tell_nothing() {
        let g = DoubleGyre::default();
        let lag = Perturbation {
            time_shift: 1.0,
            ..Perturbation::default()
        };
        let mut fit = fitted_along_a_crossing(&lag);
        let truth = Perturbed::new(g, &lag);
        let (corner, still, h, t0) = ([0.0, 0.0], [0.0, 0.0], 0.1, 6.0);
        fit.anchor(corner, t0);
        // Past the window: only the corner's segments are left.
        let full = (1.5 * PhaseSettings::default().window / h) as usize;
        let x = drive(&mut fit, &truth, corner, still, t0, full);
        let explained = fit.explained();
        assert!(explained > 0.0, "{explained}");
        let x = drive(&mut fit, &truth, x, still, t0 + full as f64 * h, full);
        assert_eq!(x, [0.0, 0.0], "the corner is still");
        assert_eq!(fit.explained(), explained);
    }

    /// A truth whose features sit 0.1 east of the forecast's: the fit finds the
    /// displacement, and neither a shift nor a scale error.
    #[test]
    fn finds_a_displacement() {
        const D: Vec2 = [0.1, 0.0];
        const TOL: f64 = 0.01;
        let p = fitted_along_a_crossing(&Perturbation {
            displacement: D,
            ..Perturbation::default()
        });
        let d = p.displacement();
        assert!(
            (d[0] - D[0]).abs() < TOL && (d[1] - D[1]).abs() < TOL,
            "d {d:?}"
        );
        assert!(p.shift().abs() < 10.0 * TOL, "shift {}", p.shift());
        assert!((p.scale() - 1.0).abs() < TOL, "scale {}", p.scale());
    }
}

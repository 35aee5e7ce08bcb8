//! Sequential quadratic programming for the MPC problem of [`super`].
//!
//! One iteration at the iterate `(x, u)` with multipliers `lambda` (dynamics) and `nu` (thrust):
//!
//! 1. linearize every interval: `Phi_k`, `A_k`, `B_k` and the curvature
//!    `C_k = sum_i lambda_{k,i} d^2 Phi_{k,i} / dw dw` over `w_k = (x_k, u_k)`;
//! 2. KKT residual `max(|grad_w L|_inf, |c|_inf, |nu o s|_inf)`; stop below `kkt_tol`;
//! 3. QP with the exact Lagrangian Hessian `H_k = cost_k + C_k`: by the active-set shortcut
//!    ([`riccati`]) with `H_k` as is (it needs only the reduced Hessians positive definite),
//!    else by the shortcut or Clarabel with each 4x4 block made positive definite by flooring
//!    its eigenvalues at [`EIG_FLOOR`] (measured: fewer iterations than reflecting them);
//! 4. backtracking (Armijo) line search on the l1 merit `f + mu |c|_1`, `mu >= |lambda_QP|_inf`;
//! 5. `z += alpha p`, multipliers `+= alpha (QP duals - multipliers)`.
//!
//! Real-time iteration is steps 1, 3 and a full step.
//!
//! With a terminal value table ([`Sqp::set_terminal`], [`super::terminal`]) the cost has the
//! term `h(x_N, p(t_N))`, `t_N = t_0 + N dt`: its gradient joins the stage-`N` gradient, its
//! Hessian the stage-`N` block (convexified like every block), and its value the merit function,
//! so the KKT residual, both QP paths and the line search see the same cost.

use std::sync::Arc;

use nalgebra::{Matrix4, SymmetricEigen};

use super::qp::{thrust_rows, var, QpError, StageQp};
use super::terminal::ValueTable;
use super::{ipm, riccati};
use super::{Hessian, MpcSettings, Thrust};
use crate::dynamics::{linearize, linearize_with_curvature, step, Linearization, Mat4};
use crate::flow::{FlowField, Mat2, Vec2};

/// Smallest eigenvalue kept in a convexified Hessian block.
pub const EIG_FLOOR: f64 = 1e-9;
/// Active-set revisions the shortcut may try before a QP goes to Clarabel.
pub const SHORTCUT_TRIES: usize = 8;
/// Armijo sufficient-decrease constant.
const ARMIJO: f64 = 1e-4;
/// Smallest line-search step before the step is taken anyway.
const MIN_ALPHA: f64 = 1.0 / 1024.0;

/// A primal-dual point of the MPC problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Iterate {
    /// `x_0..x_N` (`x_0` is the measured state, not a variable).
    pub x: Vec<Vec2>,
    /// `u_0..u_{N-1}`.
    pub u: Vec<Vec2>,
    /// Multipliers of `c_k = Phi_k - x_{k+1}`.
    pub lambda: Vec<Vec2>,
    /// Thrust-constraint duals, `thrust_rows` per interval.
    pub nu: Vec<f64>,
}

impl Iterate {
    /// A cold start: no thrust, the drift trajectory from `x0`, zero multipliers.
    pub fn cold<F: FlowField + ?Sized>(flow: &F, s: &MpcSettings, x0: Vec2, t0: f64) -> Self {
        let n = s.intervals();
        let mut x = vec![x0; n + 1];
        for k in 0..n {
            x[k + 1] = step(
                flow,
                x[k],
                [0.0, 0.0],
                t0 + k as f64 * s.dt,
                s.dt,
                s.model_substeps,
            );
        }
        Self {
            x,
            u: vec![[0.0, 0.0]; n],
            lambda: vec![[0.0, 0.0]; n],
            nu: vec![0.0; thrust_rows(s.thrust) * n],
        }
    }

    /// The warm start for the next step: everything moved one interval earlier, the last
    /// control repeated and the last state predicted with it.
    pub fn shifted<F: FlowField + ?Sized>(&self, flow: &F, s: &MpcSettings, t0_next: f64) -> Self {
        let n = self.u.len();
        let tr = self.nu.len() / n.max(1);
        let mut out = self.clone();
        out.x.rotate_left(1);
        out.u.rotate_left(1);
        out.lambda.rotate_left(1);
        out.nu.rotate_left(tr);
        out.u[n - 1] = self.u[n - 1];
        out.lambda[n - 1] = self.lambda[n - 1];
        out.nu[(n - 1) * tr..].copy_from_slice(&self.nu[(n - 1) * tr..]);
        let t_last = t0_next + (n - 1) as f64 * s.dt;
        out.x[n] = step(
            flow,
            out.x[n - 1],
            out.u[n - 1],
            t_last,
            s.dt,
            s.model_substeps,
        );
        out
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        let f2 = |v: &[Vec2]| v.iter().all(|p| p[0].is_finite() && p[1].is_finite());
        f2(&self.x) && f2(&self.u) && f2(&self.lambda) && self.nu.iter().all(|v| v.is_finite())
    }
}

/// How an SQP solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum SqpStatus {
    /// KKT residual below tolerance.
    Converged,
    /// Iteration cap reached; the iterate is the last accepted one.
    IterationLimit,
    /// One real-time iteration was taken.
    RealTime,
    /// A QP failed; the iterate is the last accepted one.
    QpFailed(QpError),
    /// The model returned NaN or infinity.
    NonFinite,
}

/// The value an SQP solve returns.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpOutcome {
    pub status: SqpStatus,
    /// QPs solved.
    pub iterations: u32,
    /// Interior-point iterations over the QPs Clarabel solved.
    pub qp_iterations: u32,
    /// QPs answered by the active-set shortcut instead of Clarabel.
    pub shortcut_qps: u32,
    /// QPs answered by the Riccati interior point ([`super::ipm`]) instead of Clarabel.
    pub ipm_qps: u32,
    /// KKT residual at the returned iterate (for RTI: at the linearization point).
    pub kkt_residual: f64,
}

/// The SQP solver: the QP workspace and the per-interval linearizations, reused across solves.
pub struct Sqp {
    settings: MpcSettings,
    qp: StageQp,
    lin: Vec<Linearization>,
    curv: Vec<Mat4>,
    /// Convexified Hessian blocks over `w_k`, `k = 0..=N`.
    h: Vec<Mat4>,
    /// The same blocks before convexification (the exact Lagrangian Hessian).
    h_exact: Vec<Mat4>,
    /// Cost gradients over `w_k`, `k = 0..=N`.
    g: Vec<[f64; 4]>,
    /// Dynamics defects `c_k = Phi_k - x_{k+1}`.
    defect: Vec<Vec2>,
    /// The last QP's step (QP layout), dynamics duals and thrust duals.
    step: Vec<f64>,
    lam_qp: Vec<f64>,
    nu_qp: Vec<f64>,
    /// l1 penalty parameter, non-decreasing within a solve.
    mu: f64,
    /// The flow's keep-out cost `P(x_k)`, gradient and Hessian at the iterate, `k = 0..=N`
    /// (all zero unless `keeps_out`).
    keep: Vec<(f64, Vec2, Mat2)>,
    keeps_out: bool,
    /// The terminal value table, if any, and its value, gradient and Hessian at `x_N` of the
    /// iterate (zero without a table, or when the solve's goal is not the table's).
    terminal: Option<Arc<ValueTable>>,
    term: (f64, Vec2, Mat2),
    term_on: bool,
}

/// Which solver answered a QP.
enum QpPath {
    /// Clarabel, with its interior-point iteration count.
    Clarabel(u32),
    /// The active-set shortcut ([`riccati`]).
    Shortcut,
    /// The Riccati interior point ([`super::ipm`]).
    Ipm,
}

impl Sqp {
    /// A solver for `settings` (validated by the caller).
    pub fn new(settings: &MpcSettings) -> Self {
        let n = settings.intervals();
        Self {
            settings: settings.clone(),
            qp: StageQp::new(
                n,
                settings.thrust,
                settings.umax,
                settings.hessian == Hessian::GaussNewton,
                &settings.qp,
            ),
            lin: vec![
                Linearization {
                    next: [0.0; 2],
                    a: [[0.0; 2]; 2],
                    b: [[0.0; 2]; 2]
                };
                n
            ],
            curv: vec![[[0.0; 4]; 4]; n],
            h: vec![[[0.0; 4]; 4]; n + 1],
            h_exact: vec![[[0.0; 4]; 4]; n + 1],
            g: vec![[0.0; 4]; n + 1],
            defect: vec![[0.0; 2]; n],
            step: vec![0.0; 4 * n],
            lam_qp: vec![0.0; 2 * n],
            nu_qp: vec![0.0; thrust_rows(settings.thrust) * n],
            mu: 0.0,
            keep: vec![(0.0, [0.0; 2], [[0.0; 2]; 2]); n + 1],
            keeps_out: false,
            terminal: None,
            term: (0.0, [0.0; 2], [[0.0; 2]; 2]),
            term_on: false,
        }
    }

    /// Sets (or, with `None`, removes) the terminal value table. It counts in a solve only
    /// towards the goal it was built for.
    pub fn set_terminal(&mut self, table: Option<Arc<ValueTable>>) {
        self.terminal = table;
    }

    /// The terminal value table, if any.
    pub fn terminal(&self) -> Option<&Arc<ValueTable>> {
        self.terminal.as_ref()
    }

    /// The table to use towards `goal`.
    fn table_for(&self, goal: Vec2) -> Option<&ValueTable> {
        self.terminal.as_deref().filter(|t| t.goal() == goal)
    }

    /// The terminal value `h(x_N, p(t_N))` of a plan from `t0` towards `goal` (0 without a
    /// table for that goal).
    pub fn terminal_value(&self, goal: Vec2, t0: f64, x: &[Vec2]) -> f64 {
        let n = x.len() - 1;
        match self.table_for(goal) {
            Some(t) => t.value(x[n], t0 + n as f64 * self.settings.dt),
            None => 0.0,
        }
    }

    /// The settings this solver was built for.
    pub fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    /// Improves `it` in place: at most `max_iter` SQP iterations (RTI: `real_time` = one full
    /// step with no line search and no convergence test).
    pub fn solve<F: FlowField + ?Sized>(
        &mut self,
        flow: &F,
        goal: Vec2,
        t0: f64,
        it: &mut Iterate,
        max_iter: u32,
        real_time: bool,
    ) -> SqpOutcome {
        let mut out = SqpOutcome {
            status: SqpStatus::IterationLimit,
            iterations: 0,
            qp_iterations: 0,
            shortcut_qps: 0,
            ipm_qps: 0,
            kkt_residual: f64::NAN,
        };
        self.mu = 0.0;
        for _ in 0..max_iter {
            if !self.linearize(flow, goal, t0, it) {
                out.status = SqpStatus::NonFinite;
                return out;
            }
            out.kkt_residual = self.kkt_residual(goal, it);
            if !real_time && out.kkt_residual <= self.settings.kkt_tol {
                out.status = SqpStatus::Converged;
                return out;
            }
            self.build_stages(goal, it);
            let n = it.u.len();
            match self.solve_qp(it) {
                Ok(QpPath::Clarabel(iters)) => out.qp_iterations += iters,
                Ok(QpPath::Shortcut) => out.shortcut_qps += 1,
                Ok(QpPath::Ipm) => out.ipm_qps += 1,
                Err(e) => {
                    out.status = SqpStatus::QpFailed(e);
                    return out;
                }
            }
            out.iterations += 1;
            let alpha = if real_time {
                1.0
            } else {
                let (step, lam) = (
                    std::mem::take(&mut self.step),
                    std::mem::take(&mut self.lam_qp),
                );
                let alpha = self.line_search(flow, goal, t0, it, &step, &lam);
                self.step = step;
                self.lam_qp = lam;
                alpha
            };
            tracing::trace!(
                t0,
                iteration = out.iterations,
                kkt = out.kkt_residual,
                alpha,
                "SQP step"
            );
            for k in 0..n {
                for i in 0..2 {
                    it.u[k][i] += alpha * self.step[var(k, 2 + i, n).expect("u_k")];
                    it.x[k + 1][i] += alpha * self.step[var(k + 1, i, n).expect("x_k+1")];
                    it.lambda[k][i] += alpha * (self.lam_qp[2 * k + i] - it.lambda[k][i]);
                }
            }
            for (v, q) in it.nu.iter_mut().zip(&self.nu_qp) {
                *v += alpha * (q - *v);
            }
            if !it.is_finite() {
                out.status = SqpStatus::NonFinite;
                return out;
            }
            if real_time {
                out.status = SqpStatus::RealTime;
                return out;
            }
        }
        // Report the residual at the final iterate.
        if self.linearize(flow, goal, t0, it) {
            out.kkt_residual = self.kkt_residual(goal, it);
            if out.kkt_residual <= self.settings.kkt_tol {
                out.status = SqpStatus::Converged;
            }
        } else {
            out.status = SqpStatus::NonFinite;
        }
        out
    }

    /// Linearizes every interval at `it`; false if anything is not finite.
    fn linearize<F: FlowField + ?Sized>(
        &mut self,
        flow: &F,
        goal: Vec2,
        t0: f64,
        it: &Iterate,
    ) -> bool {
        let s = &self.settings;
        let mut ok = true;
        for k in 0..it.u.len() {
            let t = t0 + k as f64 * s.dt;
            let (lin, c) = match s.hessian {
                Hessian::Exact => linearize_with_curvature(
                    flow,
                    it.x[k],
                    it.u[k],
                    t,
                    s.dt,
                    s.model_substeps,
                    it.lambda[k],
                ),
                Hessian::GaussNewton => (
                    linearize(flow, it.x[k], it.u[k], t, s.dt, s.model_substeps),
                    [[0.0; 4]; 4],
                ),
            };
            ok &= lin
                .next
                .iter()
                .chain(lin.a.iter().flatten())
                .chain(lin.b.iter().flatten())
                .all(|v| v.is_finite());
            ok &= c.iter().flatten().all(|v| v.is_finite());
            self.lin[k] = lin;
            self.curv[k] = c;
        }
        self.keeps_out = false;
        for k in 1..it.x.len() {
            self.keep[k] = match flow.keep_out(it.x[k]) {
                Some(c) => {
                    self.keeps_out = true;
                    ok &= c.0.is_finite();
                    c
                }
                None => (0.0, [0.0; 2], [[0.0; 2]; 2]),
            };
        }
        let n = it.u.len();
        let t_n = t0 + n as f64 * self.settings.dt;
        let term = self.table_for(goal).map(|t| t.eval(it.x[n], t_n));
        self.term_on = term.is_some();
        self.term = term.unwrap_or((0.0, [0.0; 2], [[0.0; 2]; 2]));
        ok &= self.term.0.is_finite()
            && self.term.1.iter().all(|v| v.is_finite())
            && self.term.2.iter().flatten().all(|v| v.is_finite());
        ok
    }

    /// Cost Hessian diagonal of block `k` over `w_k = (x_k, u_k)`.
    fn cost_diag(&self, k: usize, n: usize) -> [f64; 4] {
        let s = &self.settings;
        let wx = if k == 0 {
            0.0
        } else if k == n {
            2.0 * s.q_terminal
        } else {
            2.0 * s.dt * s.q
        };
        let wu = if k < n { 2.0 * s.dt * s.r() } else { 0.0 };
        [wx, wx, wu, wu]
    }

    /// The cost gradient with respect to `u_k` and `x_k`.
    fn gradient(&self, goal: Vec2, it: &Iterate, k: usize) -> ([f64; 2], [f64; 2]) {
        let n = it.u.len();
        let d = self.cost_diag(k, n);
        let mut gx = [d[0] * (it.x[k][0] - goal[0]), d[1] * (it.x[k][1] - goal[1])];
        if self.keeps_out && k >= 1 {
            let dt = self.settings.dt;
            gx = [
                gx[0] + dt * self.keep[k].1[0],
                gx[1] + dt * self.keep[k].1[1],
            ];
        }
        if self.term_on && k == n {
            gx = [gx[0] + self.term.1[0], gx[1] + self.term.1[1]];
        }
        let gu = if k < n {
            [d[2] * it.u[k][0], d[3] * it.u[k][1]]
        } else {
            [0.0; 2]
        };
        (gx, gu)
    }

    /// Forms the QP's stage data (convexified Hessian blocks, gradients, defects).
    fn build_stages(&mut self, goal: Vec2, it: &Iterate) {
        let n = it.u.len();
        for k in 0..=n {
            let d = self.cost_diag(k, n);
            let mut h = if k < n { self.curv[k] } else { [[0.0; 4]; 4] };
            for (r, dr) in d.iter().enumerate() {
                h[r][r] += dr;
            }
            if self.keeps_out && k >= 1 {
                let dt = self.settings.dt;
                for r in 0..2 {
                    for c in 0..2 {
                        h[r][c] += dt * self.keep[k].2[r][c];
                    }
                }
            }
            if self.term_on && k == n {
                for r in 0..2 {
                    for c in 0..2 {
                        h[r][c] += self.term.2[r][c];
                    }
                }
            }
            // Only the variables that exist count: x_0 is fixed, u_N does not exist.
            let (lo, hi) = match k {
                0 => (2, 4),
                _ if k == n => (0, 2),
                _ => (0, 4),
            };
            self.h_exact[k] = h;
            self.h[k] = convexify(&h, lo, hi);
            let (gx, gu) = self.gradient(goal, it, k);
            self.g[k] = [gx[0], gx[1], gu[0], gu[1]];
        }
        for k in 0..n {
            let next = self.lin[k].next;
            self.defect[k] = [next[0] - it.x[k + 1][0], next[1] - it.x[k + 1][1]];
        }
    }

    /// Writes a structured solver's per-stage answer into `self.step` and `self.lam_qp`.
    fn take_step(&mut self, du: &[Vec2], dx_next: &[Vec2], lambda: &[Vec2]) {
        let n = du.len();
        for k in 0..n {
            for i in 0..2 {
                self.step[var(k, 2 + i, n).expect("u_k")] = du[k][i];
                self.step[var(k + 1, i, n).expect("x_k+1")] = dx_next[k][i];
                self.lam_qp[2 * k + i] = lambda[k][i];
            }
        }
    }

    /// Solves the QP: by the active-set shortcut when its guess is right (box thrust), else
    /// by the Riccati interior point, else (it did not converge) by Clarabel; with
    /// `qp_shortcut` off, by Clarabel alone. Fills `self.step`, `self.lam_qp`, `self.nu_qp`;
    /// returns the path taken.
    fn solve_qp(&mut self, it: &Iterate) -> Result<QpPath, QpError> {
        let n = it.u.len();
        if self.settings.qp_shortcut && self.settings.thrust == Thrust::Box {
            // First with the exact Hessian: the Riccati recursion needs only the reduced
            // Hessians positive definite, not each block, so where it succeeds the step is the
            // exact-Hessian SQP step (quadratic convergence); then with the convexified blocks.
            let exact_first = self.settings.hessian == Hessian::Exact;
            let tries: &[&[Mat4]] = if exact_first {
                &[&self.h_exact, &self.h]
            } else {
                &[&self.h]
            };
            let mut found = None;
            for h in tries {
                let data = riccati::StageData {
                    h,
                    g: &self.g,
                    lin: &self.lin,
                    defect: &self.defect,
                    u: &it.u,
                    umax: self.settings.umax,
                };
                found = riccati::solve(&data, SHORTCUT_TRIES);
                if found.is_some() {
                    break;
                }
            }
            if let Some(sol) = found {
                self.take_step(&sol.du, &sol.dx_next, &sol.lambda);
                for k in 0..n {
                    self.nu_qp[4 * k..4 * k + 4].copy_from_slice(&sol.nu[k]);
                }
                return Ok(QpPath::Shortcut);
            }
        }
        if self.settings.qp_shortcut {
            let data = riccati::StageData {
                h: &self.h,
                g: &self.g,
                lin: &self.lin,
                defect: &self.defect,
                u: &it.u,
                umax: self.settings.umax,
            };
            if let Some(sol) = ipm::solve(&data, self.settings.thrust) {
                self.take_step(&sol.du, &sol.dx_next, &sol.lambda);
                self.nu_qp.copy_from_slice(&sol.nu);
                return Ok(QpPath::Ipm);
            }
        }
        for k in 0..=n {
            self.qp.set_hessian_block(k, &self.h[k]);
            let g = self.qp.gradient_mut();
            for r in 0..4 {
                if let Some(v) = var(k, r, n) {
                    g[v] = self.g[k][r];
                }
            }
        }
        for k in 0..n {
            self.qp.set_dynamics(k, &self.lin[k], self.defect[k]);
        }
        self.qp.set_controls(&it.u);
        let sol = self.qp.solve()?;
        self.step.copy_from_slice(sol.step);
        self.lam_qp.copy_from_slice(sol.dyn_duals);
        self.nu_qp.copy_from_slice(sol.thrust_duals);
        Ok(QpPath::Clarabel(sol.iterations))
    }

    /// `max(|grad L|_inf, |c|_inf, |complementarity|_inf)` at `it` (after [`Self::linearize`]).
    fn kkt_residual(&self, goal: Vec2, it: &Iterate) -> f64 {
        let n = it.u.len();
        let s = &self.settings;
        let mut r: f64 = 0.0;
        for k in 0..=n {
            let (gx, gu) = self.gradient(goal, it, k);
            if k >= 1 {
                // d/dx_k: cost + A_k' lambda_k (k < N) - lambda_{k-1}
                for i in 0..2 {
                    let mut v = gx[i] - it.lambda[k - 1][i];
                    if k < n {
                        let a = &self.lin[k].a;
                        v += a[0][i] * it.lambda[k][0] + a[1][i] * it.lambda[k][1];
                    }
                    r = r.max(v.abs());
                }
            }
            if k < n {
                let b = &self.lin[k].b;
                let u = it.u[k];
                for i in 0..2 {
                    let mut v = gu[i] + b[0][i] * it.lambda[k][0] + b[1][i] * it.lambda[k][1];
                    match s.thrust {
                        Thrust::Box => {
                            let (up, lo) = (it.nu[4 * k + 2 * i], it.nu[4 * k + 2 * i + 1]);
                            v += up - lo;
                            r = r.max((up * (s.umax - u[i])).abs());
                            r = r.max((lo * (s.umax + u[i])).abs());
                        }
                        Thrust::Round => v -= it.nu[3 * k + 1 + i],
                    }
                    r = r.max(v.abs());
                }
                if s.thrust == Thrust::Round {
                    let z = &it.nu[3 * k..3 * k + 3];
                    r = r.max((z[0] * s.umax + z[1] * u[0] + z[2] * u[1]).abs());
                }
                let lin = &self.lin[k];
                r = r.max((lin.next[0] - it.x[k + 1][0]).abs());
                r = r.max((lin.next[1] - it.x[k + 1][1]).abs());
            }
        }
        r
    }

    /// The cost `f` and the l1 constraint violation `|c|_1` at `(x, u)`.
    fn cost_and_violation<F: FlowField + ?Sized>(
        &self,
        flow: &F,
        goal: Vec2,
        t0: f64,
        x: &[Vec2],
        u: &[Vec2],
    ) -> (f64, f64) {
        let s = &self.settings;
        let mut cost = super::plan_cost(s, goal, x, u);
        if self.keeps_out {
            cost += super::keep_out_cost(flow, s, x).unwrap_or(0.0);
        }
        if self.term_on {
            cost += self.terminal_value(goal, t0, x);
        }
        let mut viol = 0.0;
        for k in 0..u.len() {
            let next = step(
                flow,
                x[k],
                u[k],
                t0 + k as f64 * s.dt,
                s.dt,
                s.model_substeps,
            );
            viol += (next[0] - x[k + 1][0]).abs() + (next[1] - x[k + 1][1]).abs();
        }
        (cost, viol)
    }

    /// Backtracking on the l1 merit function; returns the accepted step length.
    fn line_search<F: FlowField + ?Sized>(
        &mut self,
        flow: &F,
        goal: Vec2,
        t0: f64,
        it: &Iterate,
        p: &[f64],
        lam_qp: &[f64],
    ) -> f64 {
        let n = it.u.len();
        let lam_max = lam_qp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        self.mu = self.mu.max(1.1 * lam_max + 1e-6);
        let mut viol0 = 0.0;
        let mut slope = 0.0;
        for k in 0..n {
            let lin = &self.lin[k];
            viol0 += (lin.next[0] - it.x[k + 1][0]).abs() + (lin.next[1] - it.x[k + 1][1]).abs();
        }
        for k in 0..=n {
            let (gx, gu) = self.gradient(goal, it, k);
            for i in 0..2 {
                if let Some(v) = var(k, i, n) {
                    slope += gx[i] * p[v];
                }
                if let Some(v) = var(k, 2 + i, n) {
                    slope += gu[i] * p[v];
                }
            }
        }
        let mut f0 = super::plan_cost(&self.settings, goal, &it.x, &it.u);
        if self.keeps_out {
            f0 += self.settings.dt * self.keep[1..].iter().map(|c| c.0).sum::<f64>();
        }
        if self.term_on {
            f0 += self.term.0;
        }
        let phi0 = f0 + self.mu * viol0;
        let dphi = slope - self.mu * viol0;
        let mut x = it.x.clone();
        let mut u = it.u.clone();
        let mut alpha = 1.0;
        loop {
            for k in 0..n {
                for i in 0..2 {
                    u[k][i] = it.u[k][i] + alpha * p[var(k, 2 + i, n).expect("u")];
                    x[k + 1][i] = it.x[k + 1][i] + alpha * p[var(k + 1, i, n).expect("x")];
                }
            }
            let (f, v) = self.cost_and_violation(flow, goal, t0, &x, &u);
            let phi = f + self.mu * v;
            if phi <= phi0 + ARMIJO * alpha * dphi.min(0.0) || alpha <= MIN_ALPHA {
                return alpha;
            }
            alpha *= 0.5;
        }
    }
}

/// The block's rows/columns `lo..hi`, made symmetric positive definite by flooring eigenvalues;
/// the rest of the 4x4 is zero.
fn convexify(h: &Mat4, lo: usize, hi: usize) -> Mat4 {
    let mut m = Matrix4::<f64>::zeros();
    for r in lo..hi {
        for c in lo..hi {
            m[(r, c)] = 0.5 * (h[r][c] + h[c][r]);
        }
    }
    // Fill the absent variables' diagonal so that the check below sees only the real block.
    for r in (0..lo).chain(hi..4) {
        m[(r, r)] = 1.0;
    }
    let min_diag = (lo..hi).map(|r| m[(r, r)]).fold(f64::INFINITY, f64::min);
    let pd = min_diag > EIG_FLOOR && m.cholesky().is_some();
    if !pd {
        let eig = SymmetricEigen::new(m);
        let mut d = eig.eigenvalues;
        for v in d.iter_mut() {
            *v = v.max(EIG_FLOOR);
        }
        m = eig.eigenvectors * Matrix4::from_diagonal(&d) * eig.eigenvectors.transpose();
    }
    let mut out = [[0.0; 4]; 4];
    for r in lo..hi {
        for c in lo..hi {
            out[r][c] = m[(r, c)];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convexify_keeps_pd_blocks_and_fixes_indefinite_ones() {
        let pd = [
            [2.0, 0.5, 0.0, 0.0],
            [0.5, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.1],
            [0.0, 0.0, 0.1, 3.0],
        ];
        assert_eq!(convexify(&pd, 0, 4), pd);
        let indefinite = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, -2.0, 0.0, 0.0],
            [0.0, 0.0, 0.5, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ];
        let c = convexify(&indefinite, 0, 4);
        assert!((c[1][1] - EIG_FLOOR).abs() < 1e-15);
        assert!((c[0][0] - 1.0).abs() < 1e-12 && (c[2][2] - 0.5).abs() < 1e-12);
        assert!((c[3][3] - EIG_FLOOR).abs() < 1e-15);
        let m = Matrix4::from_fn(|r, k| c[r][k]);
        assert!(m.cholesky().is_some());
    }

    #[test]
    fn convexify_only_touches_the_existing_variables() {
        let h = [[5.0; 4]; 4];
        let c = convexify(&h, 2, 4);
        assert_eq!(c[0], [0.0; 4]);
        assert_eq!(c[1], [0.0; 4]);
        assert!(c[2][2] > 0.0 && c[3][3] > 0.0);
    }
}

#[cfg(test)]
mod shortcut_tests {
    use super::*;
    use crate::dynamics::step;
    use crate::flow::DoubleGyre;

    /// The seed's case: its flow and MPC, from (2, 1) to (0.5, 0.5).
    struct Config {
        flow: DoubleGyre,
        mpc: MpcSettings,
        scenario: Case,
    }

    struct Case {
        start: Vec2,
        goal: Vec2,
    }

    impl Config {
        fn default() -> Self {
            Self {
                flow: DoubleGyre::default(),
                mpc: MpcSettings::default(),
                scenario: Case {
                    start: [2.0, 1.0],
                    goal: [0.5, 0.5],
                },
            }
        }
    }
    use crate::mpc::{Controller, NoClock};

    /// Agreement between the shortcut's and Clarabel's QP solutions.
    /// (Clarabel's interior-point answer sits up to ~1e-6 inside a weakly active bound,
    /// where the shortcut puts the control on it.)
    const QP_AGREE_TOL: f64 = 1e-5;

    /// The shortcut's view of the QP `sqp` last built, with the convexified Hessian.
    fn convexified<'a>(sqp: &'a Sqp, it: &'a Iterate) -> riccati::StageData<'a> {
        riccati::StageData {
            h: &sqp.h,
            g: &sqp.g,
            lin: &sqp.lin,
            defect: &sqp.defect,
            u: &it.u,
            umax: sqp.settings.umax,
        }
    }

    /// Warm starts met along the paper's closed loop (some with bounds active, some not).
    fn warm_starts(cfg: &Config) -> Vec<(f64, Iterate)> {
        let mut s = cfg.mpc.clone();
        s.qp_shortcut = false;
        let mut ctl = Controller::new(&s, cfg.scenario.goal);
        let mut x = cfg.scenario.start;
        let mut out = Vec::new();
        for m in 0..400 {
            let t = m as f64 * s.dt;
            let plan = ctl.plan(&cfg.flow, x, t, &NoClock);
            if m % 25 == 3 {
                let mut w = ctl.warm_start().unwrap().shifted(&cfg.flow, &s, t + s.dt);
                x = step(&cfg.flow, x, plan.first_control(), t, s.dt, 10);
                w.x[0] = x;
                out.push((t + s.dt, w));
                continue;
            }
            x = step(&cfg.flow, x, plan.first_control(), t, s.dt, 10);
        }
        out
    }

    #[test]
    fn shortcut_returns_clarabels_solution_when_it_accepts() {
        let cfg = Config::default();
        let mut sqp = Sqp::new(&cfg.mpc);
        let (mut accepted, mut refused) = (0, 0);
        for (t, it) in warm_starts(&cfg) {
            assert!(sqp.linearize(&cfg.flow, cfg.scenario.goal, t, &it));
            sqp.build_stages(cfg.scenario.goal, &it);
            let Some(fast) = riccati::solve(&convexified(&sqp, &it), 1) else {
                refused += 1;
                continue;
            };
            accepted += 1;
            sqp.settings.qp_shortcut = false;
            sqp.solve_qp(&it).unwrap();
            sqp.settings.qp_shortcut = true;
            let n = it.u.len();
            for k in 0..n {
                for i in 0..2 {
                    let du = sqp.step[var(k, 2 + i, n).unwrap()];
                    let dx = sqp.step[var(k + 1, i, n).unwrap()];
                    assert!((du - fast.du[k][i]).abs() < QP_AGREE_TOL, "du {k},{i}");
                    assert!((dx - fast.dx_next[k][i]).abs() < QP_AGREE_TOL, "dx {k},{i}");
                    let lam = sqp.lam_qp[2 * k + i];
                    assert!(
                        (lam - fast.lambda[k][i]).abs() < QP_AGREE_TOL,
                        "lambda {k},{i}"
                    );
                }
                for j in 0..4 {
                    let nu = sqp.nu_qp[4 * k + j];
                    assert!(
                        (nu - fast.nu[k][j]).abs() < QP_AGREE_TOL,
                        "nu {k},{j}: {nu} vs {}",
                        fast.nu[k][j]
                    );
                }
            }
        }
        assert!(accepted >= 3, "accepted {accepted}, refused {refused}");
    }

    /// Agreement of the interior point's primal and multipliers with Clarabel's on round
    /// thrust, where they differ most (measured: up to 2.1e-5, against 6e-6 for box; Clarabel's
    /// objectives above the interior point's at every QP, by up to 9.7e-6 relative for round,
    /// its cone violated by up to 7.8e-11, the interior point's by 3.5e-13).
    const ROUND_AGREE_TOL: f64 = 1e-4;
    /// Largest constraint violation allowed of the interior point's solution.
    const IPM_FEASIBLE_TOL: f64 = 1e-11;
    /// Its objective may exceed Clarabel's by at most this (absolute, cost units).
    const IPM_OBJECTIVE_SLACK: f64 = 1e-12;

    /// The interior point answers every QP met along the closed loop, box and round thrust:
    /// feasible, no worse than Clarabel's objective, and Clarabel's solution within its
    /// accuracy.
    #[test]
    fn ipm_returns_clarabels_solution() {
        for (thrust, agree) in [
            (Thrust::Box, QP_AGREE_TOL),
            (Thrust::Round, ROUND_AGREE_TOL),
        ] {
            let mut cfg = Config::default();
            cfg.mpc.thrust = thrust;
            let mut sqp = Sqp::new(&cfg.mpc);
            let starts = warm_starts(&cfg);
            assert!(starts.len() >= 10);
            for (t, it) in starts {
                assert!(sqp.linearize(&cfg.flow, cfg.scenario.goal, t, &it));
                sqp.build_stages(cfg.scenario.goal, &it);
                let ipm = ipm::solve(&convexified(&sqp, &it), thrust)
                    .unwrap_or_else(|| panic!("{thrust:?} at t = {t}: not converged"));
                sqp.settings.qp_shortcut = false;
                sqp.solve_qp(&it).unwrap();
                let n = it.u.len();
                let at = |k: usize, r: usize| sqp.step[var(k, r, n).unwrap()];
                let c_du: Vec<Vec2> = (0..n).map(|k| [at(k, 2), at(k, 3)]).collect();
                let c_dx: Vec<Vec2> = (0..n).map(|k| [at(k + 1, 0), at(k + 1, 1)]).collect();
                let d = convexified(&sqp, &it);
                let (f_ipm, v_ipm) = ipm::tests::qp_objective(&d, thrust, &ipm.du, &ipm.dx_next);
                let (f_cl, _) = ipm::tests::qp_objective(&d, thrust, &c_du, &c_dx);
                assert!(
                    v_ipm <= IPM_FEASIBLE_TOL,
                    "{thrust:?} t {t}: violation {v_ipm}"
                );
                assert!(
                    f_ipm <= f_cl + IPM_OBJECTIVE_SLACK,
                    "{thrust:?} t {t}: objective {f_ipm} against Clarabel's {f_cl}"
                );
                for k in 0..n {
                    for i in 0..2 {
                        let lam = sqp.lam_qp[2 * k + i];
                        assert!((c_du[k][i] - ipm.du[k][i]).abs() < agree, "du {k},{i}");
                        assert!((c_dx[k][i] - ipm.dx_next[k][i]).abs() < agree, "dx {k},{i}");
                        assert!((lam - ipm.lambda[k][i]).abs() < agree, "lambda {k},{i}");
                    }
                }
                for (j, nu) in ipm.nu.iter().enumerate() {
                    assert!((sqp.nu_qp[j] - nu).abs() < agree, "nu {j}");
                }
            }
        }
    }

    #[test]
    fn shortcut_refuses_a_wrong_active_set_then_revises_it() {
        let cfg = Config::default();
        let mut sqp = Sqp::new(&cfg.mpc);
        // A cold start at the corner: zero thrust, so nothing is guessed active, but the
        // QP's solution saturates the thrust: the guess must be refused.
        let it = Iterate::cold(&cfg.flow, &cfg.mpc, [1.5, 0.8], 0.0);
        assert!(sqp.linearize(&cfg.flow, cfg.scenario.goal, 0.0, &it));
        sqp.build_stages(cfg.scenario.goal, &it);
        let data = convexified(&sqp, &it);
        assert!(riccati::solve(&data, 1).is_none());
        // Active-set revisions find the QP's solution, Clarabel's.
        let fast = riccati::solve(&data, SHORTCUT_TRIES).expect("revisions converge");
        sqp.settings.qp_shortcut = false;
        sqp.solve_qp(&it).unwrap();
        let n = it.u.len();
        for k in 0..n {
            for i in 0..2 {
                let du = sqp.step[var(k, 2 + i, n).unwrap()];
                assert!(
                    (du - fast.du[k][i]).abs() < QP_AGREE_TOL,
                    "du {k},{i}: {du} vs {} (u {:?})",
                    fast.du[k][i],
                    it.u[k]
                );
            }
        }
    }
}

//! The SQP subproblem: a sparse multiple-shooting QP solved by Clarabel.
//!
//! Variables `p = [du_0, dx_1, du_1, dx_2, ..., du_{N-1}, dx_N]` (4N), so that the pair
//! `w_k = (x_k, u_k)` occupies the contiguous slots `4k-2 .. 4k+2` (clipped to `0 .. 4N`):
//! the Hessian of the Lagrangian is block-diagonal in these 4x4 blocks (2x2 at both ends).
//!
//! ```text
//! minimize    1/2 p' H p + g' p
//! subject to  A_k dx_k + B_k du_k - dx_{k+1} = -c_k          k = 0..N-1   (ZeroCone, 2N rows)
//!             box:   du_k <= umax - u_k, -du_k <= umax + u_k               (Nonnegative, 4N)
//!             round: (umax, u_k + du_k) in SOC(3)                          (N cones of 3)
//! ```
//!
//! In Clarabel's form `A p + s = b, s in K`; its duals `z` satisfy `H p + g + A' z = 0`, so the
//! equality duals are the multipliers of the dynamics constraints `c_k = Phi_k - x_{k+1}`.
//! The sparsity of `H` and `A` is fixed at construction; every solve overwrites the nonzero
//! values in place (`update_P`, `update_A`, `update_q`, `update_b`).
//!
//! Clarabel's settings that matter are [`QpSettings`] (`[mpc.qp]`); the rest are fixed here.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};

use super::Thrust;
use crate::dynamics::{Linearization, Mat4};
use crate::flow::Vec2;
use crate::validate::{check_min, invalid, InvalidField};

/// Clarabel's settings for the MPC's QPs (`[mpc.qp]` in the config file).
///
/// | setting | default | meaning |
/// |---|---|---|
/// | `max_iter` | 100 | interior-point iteration cap per QP (Clarabel's own default is 200) |
/// | `tol_gap_abs` | 1e-8 (Clarabel's) | absolute duality-gap tolerance |
/// | `tol_gap_rel` | 1e-8 (Clarabel's) | relative duality-gap tolerance |
/// | `tol_feas` | 1e-8 (Clarabel's) | primal and dual feasibility tolerance |
/// | `tol_infeas_abs` | 1e-8 (Clarabel's) | absolute primal / dual infeasibility tolerance |
/// | `tol_infeas_rel` | 1e-8 (Clarabel's) | relative primal / dual infeasibility tolerance |
/// | `equilibrate` | true (Clarabel's) | rescale the data; the scaling is computed once, from the first QP |
///
/// Fixed, not settings: no presolve and no dropping of structural zeros (the in-place updates
/// need the sparsity fixed), no iterative refinement, no printing, and no time limit (the core
/// reads no clock).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QpSettings {
    /// Interior-point iteration cap per QP. Default 100.
    pub max_iter: u32,
    /// Absolute duality-gap tolerance. Default Clarabel's, 1e-8.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance. Default Clarabel's, 1e-8.
    pub tol_gap_rel: f64,
    /// Primal and dual feasibility tolerance. Default Clarabel's, 1e-8.
    pub tol_feas: f64,
    /// Absolute infeasibility tolerance. Default Clarabel's, 1e-8.
    pub tol_infeas_abs: f64,
    /// Relative infeasibility tolerance. Default Clarabel's, 1e-8.
    pub tol_infeas_rel: f64,
    /// Equilibrate the data. Default Clarabel's, true.
    pub equilibrate: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        let c = DefaultSettings::<f64>::default();
        Self {
            max_iter: 100,
            tol_gap_abs: c.tol_gap_abs,
            tol_gap_rel: c.tol_gap_rel,
            tol_feas: c.tol_feas,
            tol_infeas_abs: c.tol_infeas_abs,
            tol_infeas_rel: c.tol_infeas_rel,
            equilibrate: c.equilibrate_enable,
        }
    }
}

impl QpSettings {
    /// Whether these are the defaults.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every field; the error names the first bad one (`mpc.qp.max_iter`).
    pub fn validate(&self) -> Result<(), InvalidField> {
        if self.max_iter == 0 {
            return Err(invalid("mpc.qp.max_iter", "must be >= 1"));
        }
        for (field, v) in [
            ("mpc.qp.tol_gap_abs", self.tol_gap_abs),
            ("mpc.qp.tol_gap_rel", self.tol_gap_rel),
            ("mpc.qp.tol_feas", self.tol_feas),
            ("mpc.qp.tol_infeas_abs", self.tol_infeas_abs),
            ("mpc.qp.tol_infeas_rel", self.tol_infeas_rel),
        ] {
            check_min(field, v, 0.0, true)?;
        }
        Ok(())
    }

    /// Clarabel's settings: these, and the fixed ones.
    fn clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .iterative_refinement_enable(false)
            .equilibrate_enable(self.equilibrate)
            .max_iter(self.max_iter)
            .tol_gap_abs(self.tol_gap_abs)
            .tol_gap_rel(self.tol_gap_rel)
            .tol_feas(self.tol_feas)
            .tol_infeas_abs(self.tol_infeas_abs)
            .tol_infeas_rel(self.tol_infeas_rel)
            .build()
            .expect("Clarabel accepts these settings (it checks only the KKT solver's)")
    }
}

/// How Clarabel ended a QP it did not solve: its `SolverStatus` other than `Solved` and
/// `AlmostSolved`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum QpFailure {
    #[error("primal infeasible")]
    PrimalInfeasible,
    #[error("dual infeasible")]
    DualInfeasible,
    #[error("primal infeasible (reduced accuracy)")]
    AlmostPrimalInfeasible,
    #[error("dual infeasible (reduced accuracy)")]
    AlmostDualInfeasible,
    #[error("iteration limit (mpc.qp.max_iter)")]
    MaxIterations,
    #[error("time limit")]
    MaxTime,
    #[error("numerical error")]
    NumericalError,
    #[error("insufficient progress")]
    InsufficientProgress,
    #[error("terminated by a callback")]
    CallbackTerminated,
    #[error("not run")]
    Unsolved,
}

impl QpFailure {
    /// The failure a status means, or `None` for a solution.
    pub fn of(status: SolverStatus) -> Option<Self> {
        use SolverStatus as S;
        Some(match status {
            S::Solved | S::AlmostSolved => return None,
            S::PrimalInfeasible => Self::PrimalInfeasible,
            S::DualInfeasible => Self::DualInfeasible,
            S::AlmostPrimalInfeasible => Self::AlmostPrimalInfeasible,
            S::AlmostDualInfeasible => Self::AlmostDualInfeasible,
            S::MaxIterations => Self::MaxIterations,
            S::MaxTime => Self::MaxTime,
            S::NumericalError => Self::NumericalError,
            S::InsufficientProgress => Self::InsufficientProgress,
            S::CallbackTerminated => Self::CallbackTerminated,
            S::Unsolved => Self::Unsolved,
        })
    }
}

/// A part of the QP's data or answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum QpData {
    #[error("hessian")]
    Hessian,
    #[error("gradient")]
    Gradient,
    #[error("jacobian")]
    Jacobian,
    #[error("rhs")]
    Rhs,
    #[error("solution")]
    Solution,
}

/// Why a QP could not be solved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum QpError {
    /// Clarabel refused the problem (its message).
    #[error("QP solver setup failed: {0}")]
    Setup(String),
    /// Clarabel refused an in-place data update (its message).
    #[error("QP data update refused: {0}")]
    Update(String),
    /// Clarabel ran and did not solve the QP.
    #[error("QP not solved: {0}")]
    NotSolved(QpFailure),
    /// NaN or infinity in the data or in Clarabel's answer.
    #[error("QP data is not finite ({0})")]
    NonFinite(QpData),
}

/// What one QP solve returned (borrowed from the solver's buffers).
pub struct QpSolution<'a> {
    /// The step `p` (4N).
    pub step: &'a [f64],
    /// Multipliers of the dynamics constraints (2N, stage-major).
    pub dyn_duals: &'a [f64],
    /// Duals of the thrust constraints (4N for box, 3N for round).
    pub thrust_duals: &'a [f64],
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Index of the variable `w_r` of block `k` (`r < 2`: `x_k`, `r >= 2`: `u_k`), if it exists.
#[inline]
pub fn var(k: usize, r: usize, n: usize) -> Option<usize> {
    let has = if r < 2 { k >= 1 && k <= n } else { k < n };
    has.then(|| 4 * k + r - 2)
}

/// Rows of thrust constraints per stage.
pub fn thrust_rows(thrust: Thrust) -> usize {
    match thrust {
        Thrust::Box => 4,
        Thrust::Round => 3,
    }
}

/// The multiple-shooting QP with fixed sparsity and an in-place-updated Clarabel solver.
pub struct StageQp {
    n: usize,
    thrust: Thrust,
    umax: f64,
    p_pattern: CscMatrix<f64>,
    a_pattern: CscMatrix<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// `p_pos[k][r][c]`: slot in `P.nzval` of entry `(w_r, w_c)` of block `k`, `r <= c`.
    p_pos: Vec<[[usize; 4]; 4]>,
    /// `a_pos[k][i][r]`: slot in `A.nzval` of `d c_{k,i} / d w_r` (`[A_k | B_k]`).
    a_pos: Vec<[[usize; 4]; 2]>,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
}

const NO_SLOT: usize = usize::MAX;

/// One structural nonzero of `A` while building it: `(column, row, dynamics slot, value)`,
/// the slot `(k, i, r)` naming `d c_{k,i} / d w_r` for entries updated every solve.
type AEntry = (usize, usize, Option<(usize, usize, usize)>, f64);

impl StageQp {
    /// Builds the sparsity pattern for `n` intervals; `diagonal_hessian` keeps only the
    /// diagonal of each Hessian block (Gauss-Newton), which gives Clarabel a sparser KKT system.
    /// `settings` are validated.
    pub fn new(
        n: usize,
        thrust: Thrust,
        umax: f64,
        diagonal_hessian: bool,
        settings: &QpSettings,
    ) -> Self {
        let nv = 4 * n;
        let tr = thrust_rows(thrust);
        let m = 2 * n + tr * n;

        // P: upper triangle of each block, column by column.
        let mut p_pos = vec![[[NO_SLOT; 4]; 4]; n + 1];
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        for col in 0..nv {
            let k = (col + 2) / 4; // block holding this variable
            let c = col + 2 - 4 * k;
            let first = if diagonal_hessian { c } else { 0 };
            for r in first..=c {
                if let Some(row) = var(k, r, n) {
                    p_pos[k][r][c] = rowval.len();
                    rowval.push(row);
                }
            }
            colptr.push(rowval.len());
        }
        let p_pattern = CscMatrix::new(nv, nv, colptr, rowval.clone(), vec![0.0; rowval.len()]);

        // A: dynamics rows, then thrust rows, column by column with rows increasing.
        let mut a_pos = vec![[[NO_SLOT; 4]; 2]; n];
        let mut entries: Vec<AEntry> = Vec::new();
        for k in 0..n {
            for i in 0..2 {
                for r in 0..4 {
                    if let Some(col) = var(k, r, n) {
                        entries.push((col, 2 * k + i, Some((k, i, r)), 0.0));
                    }
                }
                // -dx_{k+1}
                let col = var(k + 1, i, n).expect("x_{k+1} exists");
                entries.push((col, 2 * k + i, None, -1.0));
            }
            for i in 0..2 {
                let col = 4 * k + i;
                match thrust {
                    Thrust::Box => {
                        entries.push((col, 2 * n + 4 * k + 2 * i, None, 1.0));
                        entries.push((col, 2 * n + 4 * k + 2 * i + 1, None, -1.0));
                    }
                    Thrust::Round => entries.push((col, 2 * n + 3 * k + 1 + i, None, -1.0)),
                }
            }
        }
        entries.sort_by_key(|e| (e.0, e.1));
        let mut colptr = vec![0usize; nv + 1];
        let mut rowval = Vec::with_capacity(entries.len());
        let mut nzval = Vec::with_capacity(entries.len());
        for (slot, (col, row, tag, val)) in entries.iter().enumerate() {
            colptr[col + 1] += 1;
            rowval.push(*row);
            nzval.push(*val);
            if let Some((k, i, r)) = tag {
                a_pos[*k][*i][*r] = slot;
            }
        }
        for c in 0..nv {
            colptr[c + 1] += colptr[c];
        }
        let a_pattern = CscMatrix::new(m, nv, colptr, rowval, nzval.clone());

        let mut cones = vec![SupportedConeT::ZeroConeT(2 * n)];
        match thrust {
            Thrust::Box => cones.push(SupportedConeT::NonnegativeConeT(4 * n)),
            Thrust::Round => cones.extend((0..n).map(|_| SupportedConeT::SecondOrderConeT(3))),
        }

        Self {
            n,
            thrust,
            umax,
            p_nz: vec![0.0; p_pattern.nzval.len()],
            p_pattern,
            a_nz: nzval,
            a_pattern,
            cones,
            p_pos,
            a_pos,
            q: vec![0.0; nv],
            b: vec![0.0; m],
            settings: settings.clarabel(),
            solver: None,
        }
    }

    /// Sets Hessian block `k` (only the entries whose variables exist are read).
    pub fn set_hessian_block(&mut self, k: usize, h: &Mat4) {
        for r in 0..4 {
            for c in r..4 {
                let slot = self.p_pos[k][r][c];
                if slot != NO_SLOT {
                    self.p_nz[slot] = h[r][c];
                }
            }
        }
    }

    /// Sets the linearized dynamics of interval `k` and its defect `c_k = Phi_k - x_{k+1}`.
    pub fn set_dynamics(&mut self, k: usize, lin: &Linearization, defect: Vec2) {
        for i in 0..2 {
            for r in 0..4 {
                let slot = self.a_pos[k][i][r];
                if slot != NO_SLOT {
                    self.a_nz[slot] = if r < 2 { lin.a[i][r] } else { lin.b[i][r - 2] };
                }
            }
            self.b[2 * k + i] = -defect[i];
        }
    }

    /// Sets the current controls (the thrust constraints' right-hand side).
    pub fn set_controls(&mut self, u: &[Vec2]) {
        let base = 2 * self.n;
        for (k, uk) in u.iter().enumerate() {
            match self.thrust {
                Thrust::Box => {
                    for i in 0..2 {
                        self.b[base + 4 * k + 2 * i] = self.umax - uk[i];
                        self.b[base + 4 * k + 2 * i + 1] = self.umax + uk[i];
                    }
                }
                Thrust::Round => {
                    self.b[base + 3 * k] = self.umax;
                    self.b[base + 3 * k + 1] = uk[0];
                    self.b[base + 3 * k + 2] = uk[1];
                }
            }
        }
    }

    /// The linear cost term `g` (4N), to be filled by the caller.
    pub fn gradient_mut(&mut self) -> &mut [f64] {
        &mut self.q
    }

    /// Solves the QP with the data set so far.
    pub fn solve(&mut self) -> Result<QpSolution<'_>, QpError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        for (what, ok) in [
            (QpData::Hessian, finite(&self.p_nz)),
            (QpData::Gradient, finite(&self.q)),
            (QpData::Jacobian, finite(&self.a_nz)),
            (QpData::Rhs, finite(&self.b)),
        ] {
            if !ok {
                return Err(QpError::NonFinite(what));
            }
        }
        match self.solver.as_mut() {
            Some(s) => {
                let up = |e: clarabel::solver::DataUpdateError| QpError::Update(e.to_string());
                s.update_P(&self.p_nz).map_err(up)?;
                s.update_q(&self.q).map_err(up)?;
                s.update_A(&self.a_nz).map_err(up)?;
                s.update_b(&self.b).map_err(up)?;
            }
            None => {
                // The first solve sets the solver up with real data, so that Clarabel's
                // equilibration (kept for all later in-place updates) fits the problem.
                let mut p = self.p_pattern.clone();
                p.nzval.copy_from_slice(&self.p_nz);
                let mut a = self.a_pattern.clone();
                a.nzval.copy_from_slice(&self.a_nz);
                let settings = self.settings.clone();
                let s = DefaultSolver::new(&p, &self.q, &a, &self.b, &self.cones, settings)
                    .map_err(|e| QpError::Setup(e.to_string()))?;
                self.solver = Some(s);
            }
        }
        let s = self.solver.as_mut().expect("set up above");
        s.solve();
        let sol = &s.solution;
        if let Some(failure) = QpFailure::of(sol.status) {
            return Err(QpError::NotSolved(failure));
        }
        if !finite(&sol.x) || !finite(&sol.z) {
            return Err(QpError::NonFinite(QpData::Solution));
        }
        let m_dyn = 2 * self.n;
        Ok(QpSolution {
            step: &sol.x,
            dyn_duals: &sol.z[..m_dyn],
            thrust_duals: &sol.z[m_dyn..],
            iterations: sol.iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_indices_are_contiguous_and_cover_every_variable() {
        let n = 5;
        let mut seen = vec![0; 4 * n];
        for k in 0..=n {
            for r in 0..4 {
                if let Some(v) = var(k, r, n) {
                    seen[v] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
        assert_eq!(var(0, 0, n), None);
        assert_eq!(var(0, 2, n), Some(0));
        assert_eq!(var(n, 1, n), Some(4 * n - 1));
        assert_eq!(var(n, 2, n), None);
    }

    /// A QP whose answer is known: no coupling to the past, identity dynamics.
    #[test]
    fn solves_a_hand_checked_qp() {
        // N = 1: variables du_0 (2), dx_1 (2). Minimize 1/2 |dx_1|^2 + 1/2 eps |du_0|^2
        // s.t. B du_0 - dx_1 = -c with B = I and defect c = (1, 0), i.e. dx_1 = du_0 + (1, 0),
        // and |du| <= 0.1 (u = 0).
        let mut qp = StageQp::new(1, Thrust::Box, 0.1, false, &QpSettings::default());
        let eps = 1e-3;
        let mut h0 = [[0.0; 4]; 4];
        h0[2][2] = eps;
        h0[3][3] = eps;
        qp.set_hessian_block(0, &h0);
        let mut h1 = [[0.0; 4]; 4];
        h1[0][0] = 1.0;
        h1[1][1] = 1.0;
        qp.set_hessian_block(1, &h1);
        let lin = Linearization {
            next: [0.0; 2],
            a: [[1.0, 0.0], [0.0, 1.0]],
            b: [[1.0, 0.0], [0.0, 1.0]],
        };
        qp.set_dynamics(0, &lin, [1.0, 0.0]);
        qp.set_controls(&[[0.0, 0.0]]);
        let sol = qp.solve().unwrap();
        // Minimizing |dx|^2 pushes du_x to its bound -0.1, leaving dx_x = 0.9.
        assert!((sol.step[0] + 0.1).abs() < 1e-6, "{:?}", sol.step);
        assert!(sol.step[1].abs() < 1e-6);
        assert!((sol.step[2] - 0.9).abs() < 1e-6);
        assert!(sol.step[3].abs() < 1e-6);
        // Stationarity in dx_1: dx + lambda * (-1) = 0 => lambda = dx.
        assert!((sol.dyn_duals[0] - 0.9).abs() < 1e-6);
    }
}

//! Nonlinear model predictive control of a vehicle in a current.
//!
//! # The problem (the seed paper's, discretized as its MPCTools code does)
//!
//! With `N = round(T_H / dt)` intervals, `t_k = t_now + k dt` and the measured state `x_0`:
//!
//! ```text
//! minimize    J = dt * sum_{k=0}^{N-1} [ Q |x_k - g|^2 + R |u_k|^2 ] + Q_f |x_N - g|^2
//! over        u_0..u_{N-1}, x_1..x_N
//! subject to  x_{k+1} = Phi(x_k, u_k, t_k)          (multiple shooting, RK4, `model_substeps`)
//!             |u_{k,x}|, |u_{k,y}| <= umax          (thrust = "box", the seed's)
//!          or |u_k|_2 <= umax                       (thrust = "round", a second-order cone)
//! ```
//!
//! Model frame and units: x east, y north, model lengths and times (see [`crate::flow`]).
//!
//! A flow with land ([`FlowField::keep_out`], a gridded file) adds its cost of being near
//! the coast to the state cost: `J += dt * sum_{k=1}^{N} P(x_k)`, with its exact gradient and
//! Hessian in the SQP (a smooth penalty, not a constraint: the QP keeps its shape and the
//! active-set shortcut applies unchanged).
//!
//! # The solver
//!
//! [`sqp::Sqp`] is a sequential quadratic programming method. Its QPs go first to the
//! active-set shortcut ([`riccati`]: a Riccati recursion with a guessed, then revised, set of
//! active thrust bounds, accepted only when it meets the QP's KKT conditions; box thrust),
//! then to the Riccati interior point ([`ipm`]: one Riccati recursion per Newton system, box
//! and round thrust), and only if that has not converged to Clarabel ([`qp::StageQp`]:
//! sparse multiple-shooting form, sparsity fixed at construction, data overwritten in place). Hessian: the exact Hessian of the Lagrangian, block-diagonal over
//! `(x_k, u_k)`, each 4x4 block convexified by flooring its eigenvalues. Globalization: a
//! backtracking line search on the l1 exact-penalty merit function. Stopping: the KKT residual
//! (stationarity, dynamics defect, complementarity; infinity norms) below `kkt_tol`, or
//! `max_iterations`. The real-time-iteration mode takes one full QP step per control step.
//!
//! With `[mpc.terminal] kind = "value"` the SQP adds the relative value function
//! `h(x_N, p(t_N))` of [`terminal`] to `J` (with its exact gradient and Hessian at the last
//! stage): the cost-to-go of the rest of the mission in a time-periodic flow, so that a short
//! horizon plans like a long one.
//!
//! [`controller::Controller`] is the receding-horizon loop around it: warm start from the
//! previous plan shifted by one step, and a fallback to that shifted plan when a solve fails.
//!
//! Outcomes are values: a plan's [`PlanStatus`], a fallback's [`FallbackReason`] (the
//! [`SolveFailure`] and the [`Substitute`] used), a QP's [`QpError`] with Clarabel's status as a
//! [`QpFailure`].

pub mod controller;
pub mod ipm;
pub mod qp;
pub mod riccati;
pub mod sqp;
pub mod terminal;

use serde::{Deserialize, Serialize};

use crate::estimate::CorrectionSettings;
use crate::flow::{FlowField, Vec2};
use crate::validate::{check_min, invalid, variant_from_str, InvalidField};

pub use controller::{Clock, Controller, NoClock};
pub use qp::{QpData, QpError, QpFailure, QpSettings};
pub use sqp::{Iterate, Sqp, SqpOutcome, SqpStatus};
pub use terminal::{TerminalKind, TerminalSettings, ValueKey, ValueTable};

/// The shape of the thrust limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Thrust {
    /// `|u_x| <= umax` and `|u_y| <= umax` (the seed paper's).
    Box,
    /// `|u|_2 <= umax`: a real thruster's round limit, as a second-order cone.
    Round,
}

impl std::str::FromStr for Thrust {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        variant_from_str(s)
    }
}

/// How much optimization each control step gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// SQP iterated to the KKT tolerance (or the iteration cap) at every step.
    Sqp,
    /// Real-time iteration: one QP per step from the shifted previous plan (the first step,
    /// with no plan to shift, is solved to convergence).
    Rti,
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        variant_from_str(s)
    }
}

/// The Hessian of the SQP subproblems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Hessian {
    /// The exact Hessian of the Lagrangian (cost plus dynamics curvature), convexified.
    Exact,
    /// The cost Hessian alone (Gauss-Newton): a diagonal QP Hessian, cheaper QPs, slower SQP
    /// convergence far from the goal at small R.
    GaussNewton,
}

impl std::str::FromStr for Hessian {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        variant_from_str(s)
    }
}

/// The MPC's parameters. Defaults: the seed paper's (`T_H = 4`, `dt = 0.1`, `Q = 1`,
/// `R/Q = 2` as in the first panel of its Fig. 2, `umax = 0.1`, box thrust, no terminal cost).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcSettings {
    /// Prediction horizon `T_H` (model time). Default 4.
    pub horizon: f64,
    /// Control step `dt` (model time). Default 0.1.
    pub dt: f64,
    /// State-error weight `Q` (1 / (length^2 time)). Default 1.
    pub q: f64,
    /// `R / Q`, the relative price of actuation. Default 2.
    pub r_over_q: f64,
    /// Terminal weight `Q_f` (1 / length^2). Default 0.
    pub q_terminal: f64,
    /// Thrust limit `umax` (model length / model time). Default 0.1.
    pub umax: f64,
    /// Shape of the thrust limit. Default `box`.
    pub thrust: Thrust,
    /// `sqp` (converged) or `rti` (one QP per step). Default `sqp`.
    pub mode: Mode,
    /// RK4 substeps per interval in the prediction model. Default 1 (the seed's code).
    pub model_substeps: usize,
    /// `exact` or `gauss-newton` QP Hessian. Default `exact`.
    pub hessian: Hessian,
    /// Solve each QP by the structured solvers before Clarabel: the active-set shortcut
    /// ([`riccati`], box thrust), which returns the QP's solution when the guessed active set
    /// is right, then the Riccati interior point ([`ipm`], box and round); Clarabel answers
    /// only what neither does. Off: Clarabel alone. Default true.
    pub qp_shortcut: bool,
    /// SQP iteration cap per solve. Default 100.
    pub max_iterations: u32,
    /// KKT-residual tolerance of a converged solve (infinity norm). Default 1e-6.
    pub kkt_tol: f64,
    /// Clarabel's settings (`[mpc.qp]`). Defaults: see [`QpSettings`]. Serialised only when
    /// they differ from the defaults, so run documents of default settings read as before.
    #[serde(skip_serializing_if = "QpSettings::is_default")]
    pub qp: QpSettings,
    /// Start each solve from the previous plan shifted by one step (the seed's `saveguess`).
    /// `false`: every solve starts cold from the drift trajectory, as the first one does (the
    /// seed's appendix compares both at T_H = 12). Default true.
    pub warm_start: bool,
    /// On-line correction of the forecast (`[mpc.correction]`). Default off; serialised only
    /// when not the defaults.
    #[serde(skip_serializing_if = "CorrectionSettings::is_default")]
    pub correction: CorrectionSettings,
    /// The terminal cost-to-go (`[mpc.terminal]`, see [`terminal`]). Default `kind = "none"`;
    /// serialised only when not the defaults. With `kind = "value"` the caller hands the
    /// controller its [`ValueTable`] ([`Controller::set_terminal`]).
    #[serde(skip_serializing_if = "TerminalSettings::is_default")]
    pub terminal: TerminalSettings,
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self {
            horizon: 4.0,
            dt: 0.1,
            q: 1.0,
            r_over_q: 2.0,
            q_terminal: 0.0,
            umax: 0.1,
            thrust: Thrust::Box,
            mode: Mode::Sqp,
            model_substeps: 1,
            hessian: Hessian::Exact,
            qp_shortcut: true,
            max_iterations: 100,
            kkt_tol: 1e-6,
            qp: QpSettings::default(),
            warm_start: true,
            correction: CorrectionSettings::default(),
            terminal: TerminalSettings::default(),
        }
    }
}

/// The largest horizon length accepted, in intervals (memory and time stay bounded).
pub const MAX_INTERVALS: usize = 5000;

impl MpcSettings {
    /// `R = (R/Q) Q`.
    pub fn r(&self) -> f64 {
        self.r_over_q * self.q
    }

    /// `N = round(T_H / dt)`.
    pub fn intervals(&self) -> usize {
        (self.horizon / self.dt).round() as usize
    }

    /// The model time a plan made at `t` looks ahead to: `t + N dt`.
    pub fn horizon_end(&self, t: f64) -> f64 {
        t + self.intervals() as f64 * self.dt
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_min("mpc.dt", self.dt, 0.0, true)?;
        check_min("mpc.horizon", self.horizon, 0.0, true)?;
        if self.horizon < self.dt * (1.0 - 1e-9) {
            return Err(invalid(
                "mpc.horizon",
                format!(
                    "must be at least one step (mpc.dt = {}), got {}",
                    self.dt, self.horizon
                ),
            ));
        }
        if self.intervals() > MAX_INTERVALS {
            return Err(invalid(
                "mpc.horizon",
                format!(
                    "horizon / dt must be <= {MAX_INTERVALS}, got {}",
                    self.intervals()
                ),
            ));
        }
        check_min("mpc.q", self.q, 0.0, true)?;
        // R = 0 (free thrust) is the first point of the seed's Fig. 2 grid.
        check_min("mpc.r_over_q", self.r_over_q, 0.0, false)?;
        check_min("mpc.q_terminal", self.q_terminal, 0.0, false)?;
        check_min("mpc.umax", self.umax, 0.0, true)?;
        if self.model_substeps == 0 || self.model_substeps > 1000 {
            return Err(invalid("mpc.model_substeps", "must be in 1..=1000"));
        }
        if self.max_iterations == 0 {
            return Err(invalid("mpc.max_iterations", "must be >= 1"));
        }
        check_min("mpc.kkt_tol", self.kkt_tol, 0.0, true)?;
        self.correction.validate()?;
        self.terminal.validate()?;
        self.qp.validate()
    }
}

/// How a plan came about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "reason")]
pub enum PlanStatus {
    /// SQP reached the KKT tolerance.
    Converged,
    /// SQP stopped at the iteration cap; the plan is its last (merit-decreasing) iterate.
    IterationLimit,
    /// One real-time iteration (a single QP step, not iterated to convergence).
    RealTime,
    /// The solve failed; the plan is the previous one shifted by a step (or zero thrust).
    Fallback(FallbackReason),
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum SolveFailure {
    /// The measured state or the time is NaN or infinite.
    #[error("measured state or time is not finite")]
    NonFiniteMeasurement,
    /// The model (flow, dynamics) returned NaN or infinity, or an SQP iterate became one.
    #[error("the model returned a non-finite value")]
    NonFiniteModel,
    /// A QP of the SQP could not be solved.
    #[error(transparent)]
    Qp(QpError),
}

/// What a fallback plan is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Substitute {
    /// The previous plan shifted by one step.
    ShiftedPlan,
    /// There was no previous plan: zero thrust.
    ZeroThrust,
}

/// Why a plan is a fallback, and what it falls back to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FallbackReason {
    pub failure: SolveFailure,
    pub substitute: Substitute,
}

impl std::fmt::Display for FallbackReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let used = match self.substitute {
            Substitute::ShiftedPlan => "using the previous plan shifted by one step",
            Substitute::ZeroThrust => "no previous plan, zero thrust",
        };
        write!(f, "{}; {used}", self.failure)
    }
}

/// The outcome of one MPC solve: the predicted trajectory and how it was obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Model time of `x[0]`.
    pub t0: f64,
    /// Predicted states `x_0..x_N` (`x_0` = the measured state).
    pub x: Vec<Vec2>,
    /// Planned controls `u_0..u_{N-1}`.
    pub u: Vec<Vec2>,
    /// How the plan came about.
    pub status: PlanStatus,
    /// SQP iterations (QPs solved) in this solve.
    pub iterations: u32,
    /// Interior-point iterations summed over the QPs Clarabel solved.
    pub qp_iterations: u32,
    /// QPs answered by the active-set shortcut.
    pub shortcut_qps: u32,
    /// QPs answered by the Riccati interior point.
    pub ipm_qps: u32,
    /// KKT residual of the returned plan (infinity norm; NaN if unknown).
    pub kkt_residual: f64,
    /// Predicted cost `J` of the plan.
    pub cost: f64,
    /// Solve time (seconds), as measured by the clock the caller passed in.
    pub solve_time_s: f64,
}

impl Plan {
    /// The control to apply now.
    pub fn first_control(&self) -> Vec2 {
        self.u[0]
    }
}

/// A plan's cost `J` for the given settings and goal.
pub fn plan_cost(s: &MpcSettings, goal: Vec2, x: &[Vec2], u: &[Vec2]) -> f64 {
    let sq = |p: Vec2| (p[0] - goal[0]).powi(2) + (p[1] - goal[1]).powi(2);
    let n = u.len();
    let mut j = 0.0;
    for k in 0..n {
        j += s.dt * (s.q * sq(x[k]) + s.r() * (u[k][0].powi(2) + u[k][1].powi(2)));
    }
    j + s.q_terminal * sq(x[n])
}

/// The flow's keep-out cost along a plan, `dt * sum_{k>=1} P(x_k)` (`None` for a flow with
/// nothing to keep out of).
pub fn keep_out_cost<F: FlowField + ?Sized>(flow: &F, s: &MpcSettings, x: &[Vec2]) -> Option<f64> {
    let mut any = false;
    let mut j = 0.0;
    for p in x.iter().skip(1) {
        if let Some((c, _, _)) = flow.keep_out(*p) {
            any = true;
            j += s.dt * c;
        }
    }
    any.then_some(j)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_round() {
        let s = MpcSettings {
            horizon: 4.0,
            dt: 0.1,
            ..Default::default()
        };
        assert_eq!(s.intervals(), 40);
        let s = MpcSettings {
            horizon: 0.3,
            dt: 0.1,
            ..Default::default()
        };
        assert_eq!(s.intervals(), 3);
    }

    #[test]
    fn variants_parse_by_their_config_names() {
        assert_eq!("round".parse::<Thrust>(), Ok(Thrust::Round));
        assert_eq!("rti".parse::<Mode>(), Ok(Mode::Rti));
        assert_eq!("gauss-newton".parse::<Hessian>(), Ok(Hessian::GaussNewton));
        let e = "square".parse::<Thrust>().unwrap_err();
        assert!(e.contains("box") && e.contains("round"), "{e}");
    }

    #[test]
    fn validation_names_fields() {
        let bad = |f: fn(&mut MpcSettings)| {
            let mut s = MpcSettings::default();
            f(&mut s);
            s.validate().unwrap_err().field
        };
        assert_eq!(bad(|s| s.dt = 0.0), "mpc.dt");
        assert_eq!(bad(|s| s.horizon = 0.05), "mpc.horizon");
        assert_eq!(bad(|s| s.umax = 0.0), "mpc.umax");
        assert_eq!(bad(|s| s.r_over_q = f64::NAN), "mpc.r_over_q");
        assert_eq!(bad(|s| s.r_over_q = -1.0), "mpc.r_over_q");
        assert_eq!(bad(|s| s.model_substeps = 0), "mpc.model_substeps");
        assert_eq!(bad(|s| s.qp.max_iter = 0), "mpc.qp.max_iter");
        assert_eq!(bad(|s| s.qp.tol_gap_rel = 0.0), "mpc.qp.tol_gap_rel");
        assert_eq!(bad(|s| s.qp.tol_feas = f64::NAN), "mpc.qp.tol_feas");
    }
}

//! The receding-horizon controller: one [`Plan`] per control step.
//!
//! Warm start: the previous step's primal-dual solution shifted by one interval
//! ([`Iterate::shifted`]). With no previous plan (the first step, or after a reset) or with
//! `MpcSettings::warm_start` off, the solve starts cold from the drift trajectory and is
//! iterated to convergence in either mode. The shifted plan is kept either way: it is the
//! fallback when a solve fails.
//!
//! NaN quarantine: a non-finite measured state or time, a non-finite model evaluation or a
//! failed QP never panics and never reaches the vehicle: the controller returns the previous
//! plan shifted by one step (or, with none, zero thrust) with [`PlanStatus::Fallback`] naming
//! the [`SolveFailure`] and the [`Substitute`], and logs it.
//!
//! Time is never read here: solve times come from the [`Clock`] the caller passes in.

use super::sqp::{Iterate, Sqp, SqpStatus};
use super::{
    plan_cost, FallbackReason, Mode, MpcSettings, Plan, PlanStatus, SolveFailure, Substitute,
    Thrust,
};
use crate::flow::{FlowField, Vec2};

/// A source of elapsed time in seconds (the caller's; the core never reads a clock).
pub trait Clock {
    /// Seconds since an arbitrary fixed origin.
    fn now_s(&self) -> f64;
}

/// A clock that always says 0: reproducible outputs, solve times reported as zero.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoClock;

impl Clock for NoClock {
    fn now_s(&self) -> f64 {
        0.0
    }
}

/// The MPC loop state: the solver workspace and the last plan.
pub struct Controller {
    sqp: Sqp,
    goal: Vec2,
    last: Option<Iterate>,
}

impl Controller {
    /// A controller for validated `settings`, steering to `goal`.
    pub fn new(settings: &MpcSettings, goal: Vec2) -> Self {
        Self {
            sqp: Sqp::new(settings),
            goal,
            last: None,
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &MpcSettings {
        self.sqp.settings()
    }

    /// Sets (or removes) the terminal value table ([`super::terminal`]); it counts only while
    /// the goal is the one it was built for.
    pub fn set_terminal(&mut self, table: Option<std::sync::Arc<super::ValueTable>>) {
        self.sqp.set_terminal(table);
    }

    /// The current goal.
    pub fn goal(&self) -> Vec2 {
        self.goal
    }

    /// Changes the goal; the next solve starts from the shifted plan as usual.
    pub fn set_goal(&mut self, goal: Vec2) {
        self.goal = goal;
    }

    /// The primal-dual solution the next solve will start from (shifted), if any.
    pub fn warm_start(&self) -> Option<&Iterate> {
        self.last.as_ref()
    }

    /// Makes `it` the solution the next solve starts from (e.g. a persisted plan after a
    /// restart). It must have this controller's horizon length.
    pub fn set_warm_start(&mut self, it: Iterate) {
        assert_eq!(
            it.u.len(),
            self.settings().intervals(),
            "warm start of the wrong length"
        );
        self.last = Some(it);
    }

    /// Forgets the previous plan: the next solve is a cold start.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Plans from the measured state `x0` at model time `t`.
    pub fn plan<F: FlowField + ?Sized>(
        &mut self,
        flow: &F,
        x0: Vec2,
        t: f64,
        clock: &dyn Clock,
    ) -> Plan {
        let started = clock.now_s();
        let s = self.sqp.settings().clone();
        let shifted = self.last.as_ref().map(|it| it.shifted(flow, &s, t));
        if !(x0[0].is_finite() && x0[1].is_finite() && t.is_finite()) {
            let failure = SolveFailure::NonFiniteMeasurement;
            return self.fallback(shifted, t, failure, started, clock);
        }
        let warm = shifted.as_ref().filter(|_| s.warm_start);
        let real_time = s.mode == Mode::Rti && warm.is_some();
        let mut it = match warm {
            Some(w) => {
                let mut w = w.clone();
                w.x[0] = x0;
                w
            }
            None => Iterate::cold(flow, &s, x0, t),
        };
        let max_iter = if real_time { 1 } else { s.max_iterations };
        let out = self
            .sqp
            .solve(flow, self.goal, t, &mut it, max_iter, real_time);
        let status = match out.status {
            SqpStatus::Converged => PlanStatus::Converged,
            SqpStatus::IterationLimit => {
                tracing::debug!(t, kkt = out.kkt_residual, "MPC solve hit the iteration cap");
                PlanStatus::IterationLimit
            }
            SqpStatus::RealTime => PlanStatus::RealTime,
            SqpStatus::QpFailed(e) => {
                return self.fallback(shifted, t, SolveFailure::Qp(e), started, clock);
            }
            SqpStatus::NonFinite => {
                let failure = SolveFailure::NonFiniteModel;
                return self.fallback(shifted, t, failure, started, clock);
            }
        };
        let plan = Plan {
            t0: t,
            x: it.x.clone(),
            u: it.u.iter().map(|&u| clamp(u, &s)).collect(),
            status,
            iterations: out.iterations,
            qp_iterations: out.qp_iterations,
            shortcut_qps: out.shortcut_qps,
            ipm_qps: out.ipm_qps,
            kkt_residual: out.kkt_residual,
            cost: plan_cost(&s, self.goal, &it.x, &it.u)
                + super::keep_out_cost(flow, &s, &it.x).unwrap_or(0.0),
            solve_time_s: clock.now_s() - started,
        };
        self.last = Some(it);
        plan
    }

    /// The previous plan shifted by one step (`guess`), or zero thrust without one.
    fn fallback(
        &mut self,
        guess: Option<Iterate>,
        t: f64,
        failure: SolveFailure,
        started: f64,
        clock: &dyn Clock,
    ) -> Plan {
        let s = self.sqp.settings();
        let n = s.intervals();
        let had_previous = guess.is_some();
        let mut it = guess.unwrap_or_else(|| Iterate {
            x: vec![[f64::NAN; 2]; n + 1],
            u: vec![[0.0; 2]; n],
            lambda: vec![[0.0; 2]; n],
            nu: vec![0.0; super::qp::thrust_rows(s.thrust) * n],
        });
        if !it.u.iter().all(|u| u[0].is_finite() && u[1].is_finite()) {
            it.u.iter_mut().for_each(|u| *u = [0.0, 0.0]);
        }
        tracing::warn!(t, reason = %failure, had_previous, "MPC fallback");
        let reason = FallbackReason {
            failure,
            substitute: if had_previous {
                Substitute::ShiftedPlan
            } else {
                Substitute::ZeroThrust
            },
        };
        let plan = Plan {
            t0: t,
            x: it.x.clone(),
            u: it.u.iter().map(|&u| clamp(u, s)).collect(),
            status: PlanStatus::Fallback(reason),
            iterations: 0,
            qp_iterations: 0,
            shortcut_qps: 0,
            ipm_qps: 0,
            kkt_residual: f64::NAN,
            cost: f64::NAN,
            solve_time_s: clock.now_s() - started,
        };
        self.last = it.is_finite().then_some(it);
        plan
    }
}

/// Projects a control onto the thrust limit (removes interior-point round-off only).
fn clamp(u: Vec2, s: &MpcSettings) -> Vec2 {
    match s.thrust {
        Thrust::Box => [u[0].clamp(-s.umax, s.umax), u[1].clamp(-s.umax, s.umax)],
        Thrust::Round => {
            let m = u[0].hypot(u[1]);
            if m > s.umax {
                [u[0] * s.umax / m, u[1] * s.umax / m]
            } else {
                u
            }
        }
    }
}

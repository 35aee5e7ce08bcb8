//! The MPC step schedule: when a solve is due, the controller's custody while a solve runs,
//! deadlines, and the setpoint in force.
//!
//! The *vehicle's* clock drives the control: every LOCAL_POSITION_NED carries `time_boot_ms`
//! (`tau`, vehicle s), the model time is `t = t0 + tau / T_s`, and a step is due every
//! `dt T_s` vehicle seconds, on a fixed grid from the first step (reports come at exact
//! multiples of their period; 1 ms of slack absorbs the rounding). A step is also due at once
//! when the goal or the parameters changed (the controller is rebuilt for new parameters).
//!
//! A solve runs off the I/O loop ([`SolveJob`]), holding the controller; while it runs no
//! other step starts, and the previous setpoint is held (zero-order hold, as in the model).
//! The setpoint's `time_boot_ms` is the report it was planned from, so the vehicle can measure
//! the latency.
//!
//! Deadlines: a step whose report comes a whole step (or more) after it was due misses that
//! many; an answer that comes back after the next step was due misses one.

use flowguide_core::estimate::{Corrected, Correction};
use flowguide_core::flow::{FlowField, Vec2};
use flowguide_core::frames::ModelFrame;
use std::sync::Arc;

use flowguide_core::mpc::terminal::ToGo;
use flowguide_core::mpc::{Clock, Controller, Plan, PlanStatus, ValueTable};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::named_value;
use flowguide_mavlink::setpoint::VELOCITY_ONLY;

use crate::config::GuidanceConfig;
use crate::ids::VEHICLE_COMP;
use crate::stats::GuidanceStats;

/// Reports come at exact multiples of their period; allow for millisecond rounding (vehicle s).
const DUE_SLACK_S: f64 = 1e-3;

/// One MPC solve, taken out of the guidance so it can run off the I/O loop.
pub struct SolveJob<F> {
    ctl: Controller,
    flow: F,
    x0: Vec2,
    t: f64,
    planned_at_ms: u32,
    goal: Vec2,
    /// The forecast's correction to plan with, if correction is on.
    correction: Option<Correction>,
    /// The terminal value table towards `goal`, if in hand ([`crate::tables`]).
    table: Option<Arc<ValueTable>>,
}

/// A finished [`SolveJob`].
pub struct Solved {
    ctl: Controller,
    plan: Plan,
    planned_at_ms: u32,
    goal: Vec2,
    bias: Option<Vec2>,
    /// The table's prediction from the job's state beyond holding station at the goal.
    to_go: Option<ToGo>,
}

impl<F: FlowField> SolveJob<F> {
    /// The job's state and model time (what a correction is planned from).
    pub fn origin(&self) -> (Vec2, f64) {
        (self.x0, self.t)
    }

    /// Plans in the forecast with `correction` (if given).
    pub fn corrected(mut self, correction: Option<Correction>) -> Self {
        self.correction = correction;
        self
    }

    /// Plans with the terminal value `table` (`None`: without a terminal cost).
    pub fn with_table(mut self, table: Option<Arc<ValueTable>>) -> Self {
        self.table = table;
        self
    }

    /// The goal it plans towards.
    pub fn goal(&self) -> Vec2 {
        self.goal
    }

    /// Solves (the only expensive call of the guidance).
    pub fn run(mut self, clock: &dyn Clock) -> Solved {
        let to_go = self
            .table
            .as_ref()
            .filter(|v| v.goal() == self.goal)
            .map(|v| v.over_holding(self.x0, self.t));
        self.ctl.set_terminal(self.table.take());
        let bias = self
            .correction
            .as_ref()
            .map(|c| c.offset(&self.flow, self.x0, self.t));
        let plan = match self.correction.take() {
            Some(correction) => {
                let model = Corrected {
                    forecast: &self.flow,
                    correction,
                };
                self.ctl.plan(&model, self.x0, self.t, clock)
            }
            None => self.ctl.plan(&self.flow, self.x0, self.t, clock),
        };
        Solved {
            ctl: self.ctl,
            plan,
            planned_at_ms: self.planned_at_ms,
            goal: self.goal,
            bias,
            to_go,
        }
    }
}

/// A control to hold (model velocity), and the report it was planned from.
#[derive(Debug, Clone, Copy)]
pub struct Setpoint {
    pub u: Vec2,
    pub planned_at_ms: u32,
}

impl Setpoint {
    /// No thrust, stamped `time_boot_ms`.
    pub fn stop(time_boot_ms: u32) -> Self {
        Self {
            u: [0.0, 0.0],
            planned_at_ms: time_boot_ms,
        }
    }

    /// The velocity setpoint to vehicle `sys` (NED, velocity only).
    pub fn message(&self, frames: &ModelFrame, sys: u8) -> MavMessage {
        let v = frames.model_velocity_to_ned(self.u);
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: self.planned_at_ms,
            vx: v.north as f32,
            vy: v.east as f32,
            type_mask: PositionTargetTypemask::from_bits_truncate(VELOCITY_ONLY),
            target_system: sys,
            target_component: VEHICLE_COMP,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            ..Default::default()
        })
    }
}

/// The schedule's state.
pub struct Schedule {
    /// The controller, or `None` while a [`SolveJob`] has it.
    ctl: Option<Controller>,
    /// The controller must be reset when it comes back from a job.
    ctl_stale: bool,
    /// The parameters changed: rebuild the controller at the next step.
    cfg_changed: bool,
    /// Vehicle time (s) the next step is due, on the grid.
    next_due_s: Option<f64>,
    setpoint: Option<Setpoint>,
}

impl Schedule {
    pub fn new(cfg: &GuidanceConfig) -> Self {
        Self {
            ctl: Some(Controller::new(&cfg.mpc, cfg.goal)),
            ctl_stale: false,
            cfg_changed: false,
            next_due_s: None,
            setpoint: None,
        }
    }

    /// The parameters changed: the next report replans with a rebuilt controller.
    pub fn config_changed(&mut self) {
        self.cfg_changed = true;
    }

    /// Forgets the due time, the setpoint and the controller's warm start (streaming stopped,
    /// or the vehicle's clock went back).
    pub fn reset(&mut self) {
        self.next_due_s = None;
        self.setpoint = None;
        match self.ctl.as_mut() {
            Some(c) => c.reset(),
            None => self.ctl_stale = true,
        }
    }

    /// The setpoint in force.
    pub fn setpoint(&self) -> Option<Setpoint> {
        self.setpoint
    }

    /// Vehicle time (s) the next step is due, if one is scheduled and the controller is free
    /// to solve it.
    pub fn free_due(&self) -> Option<f64> {
        self.next_due_s.filter(|_| self.ctl.is_some())
    }

    /// No thrust from now (vehicle `time_boot_ms`) until the next plan.
    pub fn stop(&mut self, time_boot_ms: u32) -> Setpoint {
        let sp = Setpoint::stop(time_boot_ms);
        self.setpoint = Some(sp);
        sp
    }

    /// The solve due at the report of vehicle `pos` (model) at `time_boot_ms`, if any (and if
    /// the controller is not busy with one), planning in the forecast (its data made resident
    /// for the horizon and for what `correction` reads).
    #[allow(clippy::too_many_arguments)]
    pub fn due<F: FlowField + Clone>(
        &mut self,
        cfg: &GuidanceConfig,
        flow: &mut F,
        correction: &crate::correct::Correction,
        pos: Vec2,
        goal: Vec2,
        time_boot_ms: u32,
        stats: &mut GuidanceStats,
    ) -> Option<SolveJob<F>> {
        let tau = time_boot_ms as f64 / 1000.0;
        let interval = cfg.mpc.dt * cfg.frames.time_scale_s;
        let due = self.next_due_s.is_none_or(|t| tau + DUE_SLACK_S >= t);
        let replan = self.cfg_changed || self.ctl.as_ref().is_some_and(|c| c.goal() != goal);
        if !(due || replan) {
            return None;
        }
        let model_t = cfg.frames.model_time(tau);
        if let Err(e) = correction.cover(flow, model_t, cfg.mpc.horizon_end(model_t)) {
            // No current data for the horizon: no plan, no thrust.
            if self.setpoint.is_none_or(|s| s.u != [0.0, 0.0]) {
                tracing::error!(tau, error = %e, "the current's data end: guidance stops");
            }
            self.setpoint = Some(Setpoint::stop(time_boot_ms));
            return None;
        }
        let Some(mut ctl) = self.ctl.take() else {
            // The previous solve is still running: this step waits for it.
            return None;
        };
        if let Some(t) = self.next_due_s.filter(|_| !replan) {
            let late = ((tau + DUE_SLACK_S - t) / interval).floor();
            if late >= 1.0 {
                stats.missed_deadlines += late as u64;
                tracing::warn!(tau, missed = late, "MPC deadline missed");
            }
        }
        if self.cfg_changed {
            ctl = Controller::new(&cfg.mpc, goal);
            self.cfg_changed = false;
        }
        ctl.set_goal(goal);
        // The schedule: every `interval` from the first step, not from whenever a report came.
        self.next_due_s = Some(match self.next_due_s.filter(|_| !replan) {
            Some(t) => {
                t + interval * ((tau + DUE_SLACK_S - t) / interval).floor().max(0.0) + interval
            }
            None => tau + interval,
        });
        Some(SolveJob {
            ctl,
            flow: flow.clone(),
            x0: pos,
            t: model_t,
            planned_at_ms: time_boot_ms,
            goal,
            correction: None,
            table: None,
        })
    }

    /// Takes the controller back from a finished job, counts the solve, and, if `streaming`,
    /// makes its first control the setpoint: the plan's report (NAMED_VALUE_FLOAT MPC_MS,
    /// MPC_J, GOAL_DIST, MPC_MISS, CORR_N / CORR_E when correcting, TOGO_J / TOGO_E with a
    /// value table, [`crate::tables`]) then the setpoint to vehicle `sys`. `tau_s` is the latest
    /// vehicle time heard.
    pub fn on_solved(
        &mut self,
        s: Solved,
        cfg: &GuidanceConfig,
        tau_s: f64,
        streaming: bool,
        sys: u8,
        stats: &mut GuidanceStats,
    ) -> Vec<MavMessage> {
        let mut ctl = s.ctl;
        if std::mem::take(&mut self.ctl_stale) {
            ctl.reset();
        }
        self.ctl = Some(ctl);
        let plan = s.plan;
        let ms = plan.solve_time_s * 1e3;
        stats.solves += 1;
        stats.last_solve_ms = ms;
        stats.max_solve_ms = stats.max_solve_ms.max(ms);
        if matches!(plan.status, PlanStatus::Fallback(_)) {
            stats.fallbacks += 1;
        }
        let interval = cfg.mpc.dt * cfg.frames.time_scale_s;
        let planned_s = s.planned_at_ms as f64 / 1000.0;
        if tau_s >= planned_s + interval {
            // The answer came after the next step was due.
            stats.missed_deadlines += 1;
            tracing::warn!(planned_s, heard_s = tau_s, "MPC answer late");
        }
        if !streaming {
            return Vec::new();
        }
        let sp = Setpoint {
            u: plan.first_control(),
            planned_at_ms: s.planned_at_ms,
        };
        self.setpoint = Some(sp);
        let x = plan.x.first().copied().unwrap_or(s.goal);
        let dist = cfg.frames.len_scale_m * (x[0] - s.goal[0]).hypot(x[1] - s.goal[1]);
        let ms_boot = s.planned_at_ms;
        stats.setpoints_sent += 1;
        let mut out = vec![
            named_value(ms_boot, "MPC_MS", ms),
            named_value(ms_boot, "MPC_J", plan.cost),
            named_value(ms_boot, "GOAL_DIST", dist),
            named_value(ms_boot, "MPC_MISS", stats.missed_deadlines as f64),
        ];
        if let Some(b) = s.bias {
            let v = cfg.frames.model_velocity_to_ned(b);
            out.push(named_value(ms_boot, "CORR_N", v.north));
            out.push(named_value(ms_boot, "CORR_E", v.east));
        }
        if let Some(p) = s.to_go {
            out.push(named_value(ms_boot, "TOGO_J", p.cost));
            out.push(named_value(ms_boot, "TOGO_E", p.energy));
        }
        out.push(sp.message(&cfg.frames, sys));
        out
    }
}

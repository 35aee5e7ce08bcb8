//! The guidance state machine: MAVLink frames in, MAVLink messages out, the MPC in between.
//!
//! It is the companion computer (system 1, component 191). It has no sockets and no clock of
//! its own: the caller passes each received [`Frame`], the wall time (for protocol timeouts
//! only) and a [`Clock`] for solve times. The *vehicle's* clock drives the control: every
//! LOCAL_POSITION_NED carries `time_boot_ms`, the model time is `t = t0 + tau / T_s`, and an
//! MPC step is due every `dt T_s` seconds of vehicle time.
//!
//! On each position report, while the vehicle is armed in GUIDED and a goal is active (a
//! started mission, or a DO_REPOSITION station): if a step is due, plan from the reported
//! state at the report's model time and send the first control as a velocity setpoint;
//! otherwise re-send the current setpoint (so setpoints flow at the report rate, 5 Hz by
//! default, and never lapse into the vehicle's timeout). The setpoint's `time_boot_ms` is the
//! report it was planned from, so the vehicle can measure the latency.
//!
//! Latency: the setpoint takes effect one transport + solve delay after the report it was
//! planned from; during that delay the previous setpoint is held (zero-order hold, as in the
//! model). The delay is measured by the vehicle and reported; it is a small fraction of `dt`.
//!
//! A step that could not run on time (the report that triggers it is already a whole step
//! past the due time, e.g. because reports were late) counts as a missed deadline.

use flowguide_core::flow::{FlowField, Place, Vec2};
use flowguide_core::frames::Ned;
use flowguide_core::mpc::{Clock, Controller, PlanStatus};
use flowguide_mavlink::codec::{Auth, Frame};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::{command_ack, named_value, statustext, text_of};
use flowguide_mavlink::route::{is_for, Target};
use flowguide_mavlink::setpoint::VELOCITY_ONLY;

use crate::config::GuidanceConfig;
use crate::mission::{MissionItem, MissionState};
use crate::params::{self, PARAMS};
use crate::store::Store;

/// The vehicle this guidance serves.
pub const VEHICLE_SYS: u8 = 1;
/// The vehicle's autopilot component.
pub const VEHICLE_COMP: u8 = 1;
/// This guidance's component id (MAV_COMP_ID_ONBOARD_COMPUTER).
pub const GUIDANCE_COMP: u8 = 191;
/// ArduPilot Rover's GUIDED mode number.
pub const MODE_GUIDED: u32 = 15;
/// Seconds (wall) before an unanswered MISSION_REQUEST_INT is sent again.
pub const MISSION_RESEND_S: f64 = 1.0;
/// Resends before an upload is given up.
pub const MISSION_RETRIES: u32 = 5;
/// A position report this much (vehicle s) older than the last one means the vehicle's clock
/// went back: it rebooted (or a new vehicle took its place).
pub const CLOCK_BACK_S: f64 = 1.0;
/// Seconds (wall) without a vehicle HEARTBEAT before the guidance declares the link lost
/// (as a GCS failsafe would; the vehicle sends one a second of vehicle time).
pub const VEHICLE_LOST_S: f64 = 3.0;

/// One MPC solve, taken out of the guidance so it can run off the I/O loop.
pub struct SolveJob<F> {
    ctl: Controller,
    flow: F,
    x0: Vec2,
    t: f64,
    planned_at_ms: u32,
    goal: Vec2,
}

/// A finished [`SolveJob`].
pub struct Solved {
    ctl: Controller,
    plan: flowguide_core::mpc::Plan,
    planned_at_ms: u32,
    goal: Vec2,
}

impl<F: FlowField> SolveJob<F> {
    /// Solves (the only expensive call of the guidance).
    pub fn run(mut self, clock: &dyn Clock) -> Solved {
        let plan = self.ctl.plan(&self.flow, self.x0, self.t, clock);
        Solved {
            ctl: self.ctl,
            plan,
            planned_at_ms: self.planned_at_ms,
            goal: self.goal,
        }
    }
}

/// Counters a run reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct GuidanceStats {
    pub solves: u64,
    pub missed_deadlines: u64,
    pub fallbacks: u64,
    pub setpoints_sent: u64,
    pub last_solve_ms: f64,
    pub max_solve_ms: f64,
    /// Times the vehicle's heartbeat was lost (and, if it came back, restored).
    pub link_losses: u64,
    /// Times the vehicle's clock went back (a reboot) and the guidance re-synchronised.
    pub clock_resets: u64,
    /// Writes refused because their sender is not a trusted ground station.
    pub untrusted_refused: u64,
    /// Writes refused because they were not signed, on a link that signs.
    pub unsigned_refused: u64,
}

#[derive(Debug, Clone, PartialEq)]
enum Phase {
    Idle(String),
    Streaming,
}

struct Upload {
    from: (u8, u8),
    count: u16,
    items: Vec<MissionItem>,
    sent_at: f64,
    retries: u32,
}

#[derive(Debug, Clone, Copy)]
struct Setpoint {
    u: Vec2,
    planned_at_ms: u32,
}

/// The guidance state.
pub struct Guidance<F: FlowField> {
    flow: F,
    cfg: GuidanceConfig,
    cfg_changed: bool,
    /// The controller, or `None` while a [`SolveJob`] has it.
    ctl: Option<Controller>,
    /// The controller must be rebuilt (or reset) when it comes back from a job.
    ctl_stale: bool,
    /// Latest vehicle time heard (s).
    tau_s: f64,
    store: Option<Store>,
    armed: bool,
    mode: Option<u32>,
    mission: MissionState,
    reposition: Option<Vec2>,
    upload: Option<Upload>,
    phase: Phase,
    next_due_s: Option<f64>,
    setpoint: Option<Setpoint>,
    last_current_report_s: f64,
    /// Wall time of the vehicle's last HEARTBEAT, and whether the link counts as lost.
    last_heartbeat: Option<f64>,
    vehicle_lost: bool,
    stats: GuidanceStats,
    /// The vehicle's system id, which is also this component's.
    sys: u8,
}

impl<F: FlowField + Clone> Guidance<F> {
    /// A guidance for the validated `cfg`, with the parameters and mission persisted in
    /// `store` (if any) applied over it.
    pub fn new(
        flow: F,
        cfg: &GuidanceConfig,
        store: Option<Store>,
    ) -> Result<Self, crate::store::StoreError> {
        let (cfg, mission) = match &store {
            Some(s) => (s.load_params(cfg)?, s.load_mission()?),
            None => (cfg.clone(), MissionState::default()),
        };
        Ok(Self {
            flow,
            ctl: Some(Controller::new(&cfg.mpc, cfg.goal)),
            ctl_stale: false,
            tau_s: 0.0,
            cfg,
            cfg_changed: false,
            store,
            armed: false,
            mode: None,
            mission,
            reposition: None,
            upload: None,
            phase: Phase::Idle("waiting for the vehicle".into()),
            next_due_s: None,
            setpoint: None,
            last_current_report_s: f64::NEG_INFINITY,
            last_heartbeat: None,
            vehicle_lost: false,
            stats: GuidanceStats::default(),
            sys: VEHICLE_SYS,
        })
    }

    /// This guidance for the vehicle with system id `sys` (default [`VEHICLE_SYS`]): it
    /// follows that vehicle's telemetry, answers requests to `(sys, GUIDANCE_COMP)` and sends
    /// as that system.
    pub fn for_vehicle(mut self, sys: u8) -> Self {
        self.sys = sys;
        self
    }

    /// The vehicle's system id.
    pub fn vehicle_sys(&self) -> u8 {
        self.sys
    }

    /// The configuration in force (parameters applied).
    pub fn config(&self) -> &GuidanceConfig {
        &self.cfg
    }

    /// The mission as it stands.
    pub fn mission(&self) -> &MissionState {
        &self.mission
    }

    /// Counters so far.
    pub fn stats(&self) -> GuidanceStats {
        self.stats
    }

    /// Whether setpoints are being streamed.
    pub fn streaming(&self) -> bool {
        self.phase == Phase::Streaming
    }

    /// The HEARTBEAT this component sends once a second.
    pub fn heartbeat(&self) -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        })
    }

    /// Handles one received frame: messages to send, and an MPC solve to run if one is due.
    /// Run the job (on any thread) and hand the result to [`Guidance::on_solved`]; until then
    /// the current setpoint keeps being re-sent on every position report.
    pub fn on_frame(&mut self, f: &Frame, now: f64) -> (Vec<MavMessage>, Option<SolveJob<F>>) {
        let mut out = Vec::new();
        let mut job = None;
        let from_vehicle = f.sys() == self.sys && f.comp() == VEHICLE_COMP;
        match &f.msg {
            MavMessage::HEARTBEAT(h) if from_vehicle => {
                if self.vehicle_lost {
                    self.vehicle_lost = false;
                    let gap = now - self.last_heartbeat.unwrap_or(now);
                    tracing::info!(gap_s = gap, "vehicle link restored");
                    out.push(statustext(
                        MavSeverity::MAV_SEVERITY_INFO,
                        &format!("vehicle link restored after {gap:.1} s"),
                    ));
                }
                self.last_heartbeat = Some(now);
                self.armed = h
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                self.mode = Some(h.custom_mode);
            }
            MavMessage::LOCAL_POSITION_NED(p) if from_vehicle => {
                let n = Ned {
                    north: p.x as f64,
                    east: p.y as f64,
                };
                let pos = self.cfg.frames.ned_to_model(n);
                job = self.on_position(pos, p.time_boot_ms, &mut out);
            }
            msg if is_for(msg, self.sys, GUIDANCE_COMP) => {
                self.on_request(f, now, &mut out);
            }
            _ => {}
        }
        (out, job)
    }

    /// [`Guidance::on_frame`] with any solve run at once on this thread (tests, simple loops).
    pub fn on_frame_inline(&mut self, f: &Frame, now: f64, clock: &dyn Clock) -> Vec<MavMessage> {
        let (mut out, job) = self.on_frame(f, now);
        if let Some(job) = job {
            out.extend(self.on_solved(job.run(clock)));
        }
        out
    }

    /// Protocol timeouts and the heartbeat watch: call a few times a second with the wall time.
    pub fn on_timer(&mut self, now: f64) -> Vec<MavMessage> {
        let mut out = Vec::new();
        if let Some(t) = self.last_heartbeat {
            if !self.vehicle_lost && now - t > VEHICLE_LOST_S {
                self.vehicle_lost = true;
                self.stats.link_losses += 1;
                tracing::warn!(silent_s = now - t, "vehicle heartbeat lost");
                // Likely lost too, but sent: a GCS on another path may hear it.
                out.push(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "vehicle heartbeat lost: guidance waits",
                ));
            }
        }
        let Some(up) = &mut self.upload else {
            return out;
        };
        if now - up.sent_at < MISSION_RESEND_S {
            return out;
        }
        if up.retries >= MISSION_RETRIES {
            let from = up.from;
            self.upload = None;
            out.push(mission_ack(
                from,
                MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
            ));
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                "mission upload timed out",
            ));
            return out;
        }
        up.retries += 1;
        up.sent_at = now;
        out.push(request_item(up.from, up.items.len() as u16));
        out
    }

    fn goal(&self) -> Option<Vec2> {
        self.reposition.or_else(|| self.mission.goal())
    }

    fn persist_mission(&self, out: &mut Vec<MavMessage>) {
        if let Some(s) = &self.store {
            report_store_error(s.save_mission(&self.mission), "mission", out);
        }
    }

    fn mission_current(&self) -> MavMessage {
        let state = if self.mission.items.is_empty() {
            MissionState_::MISSION_STATE_NO_MISSION
        } else if self.mission.finished {
            MissionState_::MISSION_STATE_COMPLETE
        } else if self.mission.active {
            MissionState_::MISSION_STATE_ACTIVE
        } else {
            MissionState_::MISSION_STATE_NOT_STARTED
        };
        MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq: self.mission.current as u16,
            total: self.mission.items.len() as u16,
            mission_state: state,
            ..Default::default()
        })
    }

    fn on_position(
        &mut self,
        pos: Vec2,
        time_boot_ms: u32,
        out: &mut Vec<MavMessage>,
    ) -> Option<SolveJob<F>> {
        let tau = time_boot_ms as f64 / 1000.0;
        if tau + CLOCK_BACK_S < self.tau_s {
            // The vehicle rebooted: every vehicle-time mark is from its previous life.
            self.stats.clock_resets += 1;
            tracing::warn!(from = self.tau_s, to = tau, "vehicle clock went back");
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!(
                    "vehicle clock went back from {:.1} s to {tau:.1} s (reboot?): re-synchronised",
                    self.tau_s
                ),
            ));
            self.next_due_s = None;
            self.setpoint = None;
            self.last_current_report_s = f64::NEG_INFINITY;
            self.mission.arrived_at = None;
            match self.ctl.as_mut() {
                Some(c) => c.reset(),
                None => self.ctl_stale = true,
            }
        }
        self.tau_s = tau;
        let frames = self.cfg.frames.clone();
        let pr = self.mission.progress(pos, tau, &frames);
        for &seq in &pr.reached {
            out.push(MavMessage::MISSION_ITEM_REACHED(
                MISSION_ITEM_REACHED_DATA { seq: seq as u16 },
            ));
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("reached mission item {seq}"),
            ));
        }
        if pr.completed {
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                "mission complete: keeping station",
            ));
        }
        if !pr.reached.is_empty() || pr.advanced || pr.completed {
            self.persist_mission(out);
            out.push(self.mission_current());
            self.last_current_report_s = tau;
        } else if !self.mission.items.is_empty() && tau - self.last_current_report_s >= 1.0 {
            out.push(self.mission_current());
            self.last_current_report_s = tau;
        }

        let goal = self.goal();
        let phase = match (self.armed, self.mode, goal) {
            (false, _, _) => Phase::Idle("vehicle disarmed".into()),
            (true, m, _) if m != Some(MODE_GUIDED) => Phase::Idle("vehicle not in GUIDED".into()),
            (true, _, None) => Phase::Idle("no mission or goal".into()),
            _ => Phase::Streaming,
        };
        if phase != self.phase {
            let text = match &phase {
                Phase::Idle(why) => format!("guidance idle: {why}"),
                Phase::Streaming => {
                    let g = goal.expect("streaming has a goal");
                    format!("guidance active: goal ({:.3}, {:.3})", g[0], g[1])
                }
            };
            tracing::info!(tau, %text, "guidance state change");
            out.push(statustext(MavSeverity::MAV_SEVERITY_INFO, &text));
            if self.phase == Phase::Streaming && self.armed && self.mode == Some(MODE_GUIDED) {
                // Goal withdrawn: stop thrusting now rather than at the vehicle's timeout.
                out.push(self.setpoint_msg(Setpoint {
                    u: [0.0, 0.0],
                    planned_at_ms: time_boot_ms,
                }));
            }
            if phase != Phase::Streaming {
                self.next_due_s = None;
                self.setpoint = None;
                match self.ctl.as_mut() {
                    Some(c) => c.reset(),
                    None => self.ctl_stale = true,
                }
            }
            self.phase = phase;
        }
        let goal = goal.filter(|_| self.phase == Phase::Streaming)?;
        let job = self.due_job(pos, goal, time_boot_ms);
        if let Some(sp) = self.setpoint {
            self.stats.setpoints_sent += 1;
            out.push(self.setpoint_msg(sp));
        }
        job
    }

    /// The solve due at this report, if any (and if the controller is not busy with one).
    fn due_job(&mut self, pos: Vec2, goal: Vec2, time_boot_ms: u32) -> Option<SolveJob<F>> {
        let tau = time_boot_ms as f64 / 1000.0;
        let interval = self.cfg.mpc.dt * self.cfg.frames.time_scale_s;
        let model_t = self.cfg.frames.model_time(tau);
        // Reports come at exact multiples of their period; allow for millisecond rounding.
        let slack = 1e-3;
        let due = self.next_due_s.is_none_or(|t| tau + slack >= t);
        let replan = self.cfg_changed || self.ctl.as_ref().is_some_and(|c| c.goal() != goal);
        if !(due || replan) {
            return None;
        }
        let reach = self.cfg.mpc.intervals() as f64 * self.cfg.mpc.dt;
        if let Err(e) = self.flow.cover(model_t, model_t + reach) {
            // No current data for the horizon: no plan, no thrust.
            if self.setpoint.is_some_and(|s| s.u != [0.0, 0.0]) || self.setpoint.is_none() {
                tracing::error!(tau, error = %e, "the current's data end: guidance stops");
            }
            self.setpoint = Some(Setpoint {
                u: [0.0, 0.0],
                planned_at_ms: time_boot_ms,
            });
            return None;
        }
        let Some(mut ctl) = self.ctl.take() else {
            // The previous solve is still running: this step waits for it.
            return None;
        };
        if let Some(t) = self.next_due_s.filter(|_| !replan) {
            let late = ((tau + slack - t) / interval).floor();
            if late >= 1.0 {
                self.stats.missed_deadlines += late as u64;
                tracing::warn!(tau, missed = late, "MPC deadline missed");
            }
        }
        if self.cfg_changed {
            ctl = Controller::new(&self.cfg.mpc, goal);
            self.cfg_changed = false;
        }
        ctl.set_goal(goal);
        // The schedule: every `interval` from the first step, not from whenever a report came.
        self.next_due_s = Some(match self.next_due_s.filter(|_| !replan) {
            Some(t) => t + interval * ((tau + slack - t) / interval).floor().max(0.0) + interval,
            None => tau + interval,
        });
        Some(SolveJob {
            ctl,
            flow: self.flow.clone(),
            x0: pos,
            t: model_t,
            planned_at_ms: time_boot_ms,
            goal,
        })
    }

    /// Takes back the controller from a finished job and streams its plan.
    pub fn on_solved(&mut self, s: Solved) -> Vec<MavMessage> {
        let mut out = Vec::new();
        let mut ctl = s.ctl;
        if std::mem::take(&mut self.ctl_stale) {
            ctl.reset();
        }
        self.ctl = Some(ctl);
        let plan = s.plan;
        let ms = plan.solve_time_s * 1e3;
        self.stats.solves += 1;
        self.stats.last_solve_ms = ms;
        self.stats.max_solve_ms = self.stats.max_solve_ms.max(ms);
        if matches!(plan.status, PlanStatus::Fallback(_)) {
            self.stats.fallbacks += 1;
        }
        let interval = self.cfg.mpc.dt * self.cfg.frames.time_scale_s;
        let planned_s = s.planned_at_ms as f64 / 1000.0;
        if self.tau_s >= planned_s + interval {
            // The answer came after the next step was due.
            self.stats.missed_deadlines += 1;
            tracing::warn!(planned_s, heard_s = self.tau_s, "MPC answer late");
        }
        if self.phase != Phase::Streaming {
            return out;
        }
        self.setpoint = Some(Setpoint {
            u: plan.first_control(),
            planned_at_ms: s.planned_at_ms,
        });
        let x = plan.x.first().copied().unwrap_or(s.goal);
        let dist = self.cfg.frames.len_scale_m * (x[0] - s.goal[0]).hypot(x[1] - s.goal[1]);
        let ms_boot = s.planned_at_ms;
        out.push(named_value(ms_boot, "MPC_MS", ms));
        out.push(named_value(ms_boot, "MPC_J", plan.cost));
        out.push(named_value(ms_boot, "GOAL_DIST", dist));
        out.push(named_value(
            ms_boot,
            "MPC_MISS",
            self.stats.missed_deadlines as f64,
        ));
        if let Some(sp) = self.setpoint {
            self.stats.setpoints_sent += 1;
            out.push(self.setpoint_msg(sp));
        }
        out
    }

    fn setpoint_msg(&self, sp: Setpoint) -> MavMessage {
        let v = self.cfg.frames.model_velocity_to_ned(sp.u);
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: sp.planned_at_ms,
            vx: v.north as f32,
            vy: v.east as f32,
            type_mask: PositionTargetTypemask::from_bits_truncate(VELOCITY_ONLY),
            target_system: self.sys,
            target_component: VEHICLE_COMP,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            ..Default::default()
        })
    }

    // MISSION_REQUEST and MISSION_SET_CURRENT are deprecated but still sent by older GCSs.
    /// Refuses a write from a sender outside `guidance.trusted_gcs`, or an unsigned one when
    /// the link signs: true if refused (the refusal, where the protocol has one, is in `out`).
    #[allow(deprecated)]
    fn refuse_untrusted(&mut self, f: &Frame, out: &mut Vec<MavMessage>) -> bool {
        let from = (f.sys(), f.comp());
        let trusted = self.cfg.guidance.trusted_gcs.contains(&from.0);
        let authentic = self.cfg.guidance.signing.is_none() || f.auth == Auth::Signed;
        if trusted && authentic {
            return false;
        }
        let refusal = match &f.msg {
            MavMessage::PARAM_SET(s) => {
                // The parameter protocol answers a refused write with the unchanged value.
                params::index_of(&text_of(&s.param_id[..])).map(|i| self.param_value(i))
            }
            MavMessage::MISSION_COUNT(_)
            | MavMessage::MISSION_ITEM_INT(_)
            | MavMessage::MISSION_CLEAR_ALL(_) => {
                Some(mission_ack(from, MavMissionResult::MAV_MISSION_DENIED))
            }
            MavMessage::MISSION_SET_CURRENT(_) => Some(self.mission_current()),
            MavMessage::COMMAND_LONG(c) if c.target_component == GUIDANCE_COMP => {
                Some(command_ack(from, c.command, MavResult::MAV_RESULT_DENIED))
            }
            MavMessage::COMMAND_INT(c) if c.target_component == GUIDANCE_COMP => {
                Some(command_ack(from, c.command, MavResult::MAV_RESULT_DENIED))
            }
            // Broadcast commands: not ours to refuse aloud.
            MavMessage::COMMAND_LONG(_) | MavMessage::COMMAND_INT(_) => None,
            _ => return false,
        };
        let msg = mavlink::Message::message_name(&f.msg);
        if authentic {
            self.stats.untrusted_refused += 1;
            tracing::warn!(
                sys = from.0,
                comp = from.1,
                msg,
                "write from an untrusted system refused"
            );
        } else {
            self.stats.unsigned_refused += 1;
            tracing::warn!(sys = from.0, comp = from.1, msg, "unsigned write refused");
        }
        out.extend(refusal);
        true
    }

    #[allow(deprecated)]
    fn on_request(&mut self, f: &Frame, now: f64, out: &mut Vec<MavMessage>) {
        let from = (f.sys(), f.comp());
        if !is_command(&f.msg) && Target::of(&f.msg).component == 0 {
            // A parameter or mission message to every component is the autopilot's to answer.
            // DroneKit sends all of them so and takes any component's PARAM_VALUE, MISSION_COUNT
            // or MISSION_ACK for the vehicle's; commands to component 0 are sorted out below.
            return;
        }
        if self.refuse_untrusted(f, out) {
            return;
        }
        match &f.msg {
            MavMessage::PARAM_REQUEST_LIST(_) => {
                for i in 0..PARAMS.len() {
                    out.push(self.param_value(i));
                }
            }
            MavMessage::PARAM_REQUEST_READ(r) => {
                let i = if r.param_index >= 0 {
                    Some(r.param_index as usize).filter(|&i| i < PARAMS.len())
                } else {
                    params::index_of(&text_of(&r.param_id[..]))
                };
                if let Some(i) = i {
                    out.push(self.param_value(i));
                }
            }
            MavMessage::PARAM_SET(s) => self.on_param_set(s, out),
            MavMessage::MISSION_COUNT(c) => self.on_mission_count(from, c, now, out),
            MavMessage::MISSION_ITEM_INT(it) => self.on_mission_item(from, it, now, out),
            MavMessage::MISSION_REQUEST_LIST(r) => {
                let count = if r.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
                    self.mission.items.len() as u16
                } else {
                    0
                };
                out.push(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                    count,
                    target_system: from.0,
                    target_component: from.1,
                    mission_type: r.mission_type,
                    opaque_id: 0,
                }));
            }
            MavMessage::MISSION_REQUEST_INT(r) => self.send_item(from, r.seq, out),
            MavMessage::MISSION_REQUEST(r) => self.send_item(from, r.seq, out),
            MavMessage::MISSION_CLEAR_ALL(c) => {
                if c.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
                    out.push(mission_ack(from, MavMissionResult::MAV_MISSION_UNSUPPORTED));
                    return;
                }
                self.mission = MissionState::default();
                self.persist_mission(out);
                out.push(mission_ack(from, MavMissionResult::MAV_MISSION_ACCEPTED));
                out.push(statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    "mission cleared",
                ));
            }
            MavMessage::MISSION_SET_CURRENT(s) => {
                if (s.seq as usize) < self.mission.items.len() {
                    self.set_current(s.seq as usize);
                    self.persist_mission(out);
                }
                out.push(self.mission_current());
            }
            MavMessage::COMMAND_LONG(c)
                if c.target_component == GUIDANCE_COMP || c.target_component == 0 =>
            {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                let explicit = c.target_component == GUIDANCE_COMP;
                let latlon = (c.param5 as f64, c.param6 as f64);
                self.on_command(from, c.command, p, latlon, explicit, out);
            }
            MavMessage::COMMAND_INT(c)
                if c.target_component == GUIDANCE_COMP || c.target_component == 0 =>
            {
                let p = [c.param1, c.param2, c.param3, c.param4, 0.0, 0.0, c.z];
                let explicit = c.target_component == GUIDANCE_COMP;
                let latlon = (c.x as f64 * 1e-7, c.y as f64 * 1e-7);
                self.on_command(from, c.command, p, latlon, explicit, out);
            }
            _ => {}
        }
    }

    fn param_value(&self, i: usize) -> MavMessage {
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: params::get(&self.cfg, i) as f32,
            param_count: PARAMS.len() as u16,
            param_index: i as u16,
            param_id: PARAMS[i].name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    }

    fn on_param_set(&mut self, s: &PARAM_SET_DATA, out: &mut Vec<MavMessage>) {
        let name = text_of(&s.param_id[..]);
        let Some(i) = params::index_of(&name) else {
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("unknown parameter {name}"),
            ));
            return;
        };
        match params::set(&self.cfg, i, s.param_value as f64) {
            Ok(c) => {
                self.cfg = c;
                self.cfg_changed = true;
                if let Some(st) = &self.store {
                    report_store_error(st.save_params(&self.cfg), "params", out);
                }
                tracing::info!(param = %name, value = s.param_value, "parameter set");
            }
            Err(why) => {
                tracing::warn!(param = %name, value = s.param_value, %why, "parameter refused");
                out.push(statustext(MavSeverity::MAV_SEVERITY_WARNING, &why));
            }
        }
        out.push(self.param_value(i));
    }

    fn on_mission_count(
        &mut self,
        from: (u8, u8),
        c: &MISSION_COUNT_DATA,
        now: f64,
        out: &mut Vec<MavMessage>,
    ) {
        if c.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            out.push(mission_ack(from, MavMissionResult::MAV_MISSION_UNSUPPORTED));
            return;
        }
        if c.count == 0 {
            self.mission = MissionState::default();
            self.persist_mission(out);
            out.push(mission_ack(from, MavMissionResult::MAV_MISSION_ACCEPTED));
            return;
        }
        self.upload = Some(Upload {
            from,
            count: c.count,
            items: Vec::with_capacity(c.count as usize),
            sent_at: now,
            retries: 0,
        });
        out.push(request_item(from, 0));
    }

    fn on_mission_item(
        &mut self,
        from: (u8, u8),
        it: &MISSION_ITEM_INT_DATA,
        now: f64,
        out: &mut Vec<MavMessage>,
    ) {
        let Some(up) = self.upload.as_mut().filter(|u| u.from == from) else {
            // The uploader missed our final ACK and sent the last item again: ACK again.
            if !self.mission.items.is_empty() && it.seq as usize + 1 == self.mission.items.len() {
                out.push(mission_ack(from, MavMissionResult::MAV_MISSION_ACCEPTED));
            }
            return;
        };
        if it.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            self.upload = None;
            out.push(mission_ack(from, MavMissionResult::MAV_MISSION_UNSUPPORTED));
            return;
        }
        let want = up.items.len() as u16;
        if it.seq != want {
            if it.seq > want {
                out.push(request_item(from, want));
            }
            return;
        }
        let domain = self.flow.domain();
        let radius = self.cfg.guidance.waypoint_radius_m;
        let item = MissionItem::from_wire(it, &self.cfg.frames, &domain, radius).and_then(|item| {
            // Inside the domain but on land (or in a hole of the grid): x (latitude) refused.
            match self.flow.place(item.target) {
                Place::Water => Ok(item),
                _ => Err(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X),
            }
        });
        match item {
            Err(result) => {
                self.upload = None;
                tracing::warn!(seq = it.seq, ?result, "mission item refused");
                out.push(mission_ack(from, result));
                out.push(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("mission item {} refused: {result:?}", it.seq),
                ));
            }
            Ok(item) => {
                up.items.push(item);
                up.sent_at = now;
                up.retries = 0;
                if up.items.len() < up.count as usize {
                    out.push(request_item(from, up.items.len() as u16));
                    return;
                }
                let up = self.upload.take().expect("upload in progress");
                let n = up.items.len();
                self.mission = MissionState {
                    items: up.items,
                    ..Default::default()
                };
                self.persist_mission(out);
                out.push(mission_ack(from, MavMissionResult::MAV_MISSION_ACCEPTED));
                out.push(statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!("mission of {n} items received"),
                ));
                out.push(self.mission_current());
            }
        }
    }

    fn send_item(&self, to: (u8, u8), seq: u16, out: &mut Vec<MavMessage>) {
        match self.mission.items.get(seq as usize) {
            Some(item) => {
                let cur = self.mission.current == seq as usize;
                out.push(MavMessage::MISSION_ITEM_INT(item.to_wire(seq, cur, to)));
            }
            None => out.push(mission_ack(
                to,
                MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
            )),
        }
    }

    fn set_current(&mut self, seq: usize) {
        self.mission.current = seq;
        self.mission.arrived_at = None;
        self.mission.reported = false;
        self.mission.finished = false;
    }

    fn on_command(
        &mut self,
        from: (u8, u8),
        cmd: MavCmd,
        p: [f32; 7],
        latlon: (f64, f64),
        explicit: bool,
        out: &mut Vec<MavMessage>,
    ) {
        let result = match cmd {
            MavCmd::MAV_CMD_MISSION_START => {
                if self.mission.items.is_empty() {
                    out.push(statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "no mission to start",
                    ));
                    MavResult::MAV_RESULT_DENIED
                } else {
                    let first = if p[0].is_finite()
                        && p[0] >= 0.0
                        && (p[0] as usize) < self.mission.items.len()
                    {
                        p[0] as usize
                    } else {
                        0
                    };
                    self.set_current(first);
                    self.mission.active = true;
                    self.reposition = None;
                    self.persist_mission(out);
                    out.push(statustext(
                        MavSeverity::MAV_SEVERITY_INFO,
                        &format!("mission started at item {first}"),
                    ));
                    out.push(self.mission_current());
                    MavResult::MAV_RESULT_ACCEPTED
                }
            }
            MavCmd::MAV_CMD_DO_REPOSITION => {
                let (lat, lon) = latlon;
                let g = self.cfg.frames.global_to_model(lat, lon);
                if !(g[0].is_finite()
                    && g[1].is_finite()
                    && self.flow.domain().contains(g)
                    && self.flow.place(g) == Place::Water)
                {
                    out.push(statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "reposition outside the flow domain",
                    ));
                    MavResult::MAV_RESULT_DENIED
                } else {
                    self.reposition = Some(g);
                    if self.mission.active {
                        self.mission.active = false;
                        self.persist_mission(out);
                    }
                    out.push(statustext(
                        MavSeverity::MAV_SEVERITY_INFO,
                        &format!("station-keeping at ({:.3}, {:.3})", g[0], g[1]),
                    ));
                    MavResult::MAV_RESULT_ACCEPTED
                }
            }
            _ if explicit => MavResult::MAV_RESULT_UNSUPPORTED,
            // Broadcast commands the guidance does not own are the autopilot's to answer.
            _ => return,
        };
        out.push(command_ack(from, cmd, result));
    }
}

use flowguide_mavlink::dialect::MissionState as MissionState_;

/// Logs a failed save and tells the ground station (the state in memory stays in force).
fn report_store_error(
    r: Result<(), crate::store::StoreError>,
    what: &str,
    out: &mut Vec<MavMessage>,
) {
    if let Err(e) = r {
        tracing::error!(error = %e, what, "cannot persist");
        out.push(statustext(
            MavSeverity::MAV_SEVERITY_ERROR,
            &format!("cannot save {what}"),
        ));
    }
}

fn is_command(msg: &MavMessage) -> bool {
    matches!(
        msg,
        MavMessage::COMMAND_LONG(_) | MavMessage::COMMAND_INT(_)
    )
}

fn mission_ack(to: (u8, u8), result: MavMissionResult) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: to.0,
        target_component: to.1,
        mavtype: result,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

fn request_item(to: (u8, u8), seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: to.0,
        target_component: to.1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

//! The guidance state machine: MAVLink frames in, effects out, the MPC in between.
//!
//! It is the companion computer (system 1, component 191). It has no sockets, no files and no
//! clock of its own: the caller passes each received [`Frame`](flowguide_mavlink::codec::Frame)
//! and the wall time (for protocol timeouts only), and every handler returns the
//! [`Effect`]s for its runner to perform (messages to send, state to persist, solves to run;
//! [`crate::effect`]). The jobs are modules of their own: who a frame is for and who may send
//! it ([`crate::dispatch`], [`crate::authorize`]), the parameters ([`crate::params`]), the
//! mission protocol ([`crate::mission`]), commands ([`crate::command`]), the MPC step schedule
//! ([`crate::schedule`]) and the vehicle's link health ([`crate::health`]). This module holds
//! the state and the supervision on each position report.
//!
//! On each position report: the vehicle's clock is checked (a reboot re-synchronises), the
//! mission's progress is reported (its own: MISSION_ITEM_REACHED, MISSION_CURRENT on change and
//! at 1 Hz of vehicle time; the vehicle's, flown in GUIDED: [`crate::mirror`]), and the phase
//! follows from the vehicle and the goal ([`crate::phase`], [`Guidance::goal`]). While
//! streaming: if a step is due, the report's state is handed to a solve, and the
//! current setpoint is re-sent either way (so setpoints flow at the report rate, 5 Hz by
//! default, and never lapse into the vehicle's timeout). Leaving streaming while the vehicle
//! is still armed in GUIDED sends a zero setpoint at once rather than waiting for the
//! vehicle's timeout.

use flowguide_core::flow::{FlowField, Vec2};
use flowguide_core::frames::Ned;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::statustext;
use flowguide_mission::Geo;

use crate::boot::Boot;
use crate::config::GuidanceConfig;
use crate::correct::Correction;
use crate::effect::{Effect, Push, StateChange};
use crate::health::Health;
use crate::ids::{MODE_AUTO, MODE_GUIDED, VEHICLE_SYS};
use crate::mirror::Mirror;
use crate::mission::{MissionState, RefusedItem};
use crate::pace::{Anchor, Pace, Tick};
use crate::phase::{IdleReason, Phase};
use crate::rates::Rates;
use crate::saved::SavedMission;
use crate::schedule::{Schedule, Setpoint, SolveJob, Solved};
use crate::stats::GuidanceStats;
use crate::tables::Tables;
use crate::targets::Targets;

/// The guidance state. The job modules reach its parts through the crate.
pub struct Guidance<F: FlowField> {
    pub(crate) flow: F,
    pub(crate) cfg: GuidanceConfig,
    pub(crate) mission: MissionState,
    /// The DO_REPOSITION station (model), which supersedes the mission while set.
    pub(crate) reposition: Option<Vec2>,
    pub(crate) schedule: Schedule,
    pub(crate) health: Health,
    phase: Phase,
    /// Vehicle time (s) of the last MISSION_CURRENT sent.
    pub(crate) last_current_report_s: f64,
    pub(crate) stats: GuidanceStats,
    /// The vehicle's system id, which is also this component's.
    pub(crate) sys: u8,
    /// The vehicle's mission, mirrored.
    pub(crate) mirror: Mirror,
    /// Goals from the vehicle's position targets.
    pub(crate) targets: Targets,
    /// The telemetry asked for on this link.
    pub(crate) rates: Rates,
    /// The vehicle's boot instant.
    pub(crate) boot: Boot,
    /// The forecast's on-line correction.
    pub(crate) correction: Correction,
    /// The vehicle's clock between reports, for steps planned without their report.
    pub(crate) pace: Pace,
    /// The terminal cost-to-go's tables, one per goal.
    pub(crate) tables: Tables,
}

impl<F: FlowField + Clone> Guidance<F> {
    /// A guidance for the validated `cfg`, with no mission (a persisted one is restored by
    /// [`crate::store::Store::restore`]).
    pub fn new(flow: F, cfg: &GuidanceConfig) -> Self {
        Self {
            flow,
            cfg: cfg.clone(),
            mission: MissionState::default(),
            reposition: None,
            schedule: Schedule::new(cfg),
            health: Health::default(),
            phase: Phase::Idle(IdleReason::WaitingForVehicle),
            last_current_report_s: f64::NEG_INFINITY,
            stats: GuidanceStats::default(),
            correction: Correction::new(&cfg.mpc.correction),
            sys: VEHICLE_SYS,
            mirror: Mirror::new(VEHICLE_SYS),
            targets: Targets::default(),
            rates: Rates::new(VEHICLE_SYS, cfg.guidance.report_rate_hz),
            boot: Boot::default(),
            pace: Pace::default(),
            tables: Tables::default(),
        }
    }

    /// This guidance with value tables built in the forecast `model` (the flow it plans in),
    /// for `[mpc.terminal] kind = "value"` ([`crate::tables`]).
    pub fn with_value_tables(mut self, model: flowguide_core::flow::Flow) -> Self {
        self.tables = Tables::new(model);
        self
    }

    /// A value table the runner read or built for an [`Effect::Table`] (`Err`: why it could
    /// not: the MPC plans on without a terminal cost towards that goal, and the ground station
    /// is told).
    pub fn on_table(
        &mut self,
        table: Result<
            std::sync::Arc<flowguide_core::mpc::ValueTable>,
            flowguide_io::value_table::ValueFileError,
        >,
    ) -> Vec<Effect<F>> {
        match table {
            Ok(t) => {
                tracing::info!(goal = ?t.goal(), "value table in hand");
                self.tables.insert(t);
                Vec::new()
            }
            Err(e) => {
                tracing::error!(error = %e, "no value table: planning without a terminal cost");
                vec![Effect::Send(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "no value table: planning without",
                ))]
            }
        }
    }

    /// This guidance carrying on with `saved` (a mission persisted by an earlier run), its
    /// items checked again against the frames and the flow in force.
    pub fn with_mission(mut self, saved: SavedMission) -> Result<Self, RefusedItem> {
        let geo = Geo {
            frames: &self.cfg.frames,
            domain: self.flow.domain(),
        };
        self.mission = MissionState::restore(saved, &geo, &self.flow)?;
        Ok(self)
    }

    /// This guidance for the vehicle with system id `sys` (default [`VEHICLE_SYS`]): it
    /// follows that vehicle's telemetry, answers requests to `(sys, GUIDANCE_COMP)` and sends
    /// as that system.
    pub fn for_vehicle(mut self, sys: u8) -> Self {
        self.sys = sys;
        self.mirror = Mirror::new(sys);
        self.rates = Rates::new(sys, self.cfg.guidance.report_rate_hz);
        self
    }

    /// The vehicle's mission as mirrored.
    pub fn mirror(&self) -> &Mirror {
        &self.mirror
    }

    /// The telemetry asked for on this link.
    pub fn rates(&self) -> &Rates {
        &self.rates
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
        GuidanceStats {
            correction: self.correction.report(),
            ..self.stats
        }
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

    /// The wall period (s) to call [`Guidance::on_timer`] at ([`Pace::timer_period_s`]).
    pub fn timer_period_s(&self) -> f64 {
        self.pace.timer_period_s()
    }

    /// Protocol timeouts and the heartbeat watch: call a few times a second with the wall time
    /// (every [`Guidance::timer_period_s`]).
    pub fn on_timer(&mut self, now: f64) -> Vec<Effect<F>> {
        let mut out = Vec::new();
        if let Some(m) = self.health.on_timer(now, &mut self.stats) {
            out.send(m);
        }
        let mut msgs = Vec::new();
        self.mission.on_timer(now, &mut msgs);
        self.mirror.on_timer(now, &mut msgs);
        self.rates.on_timer(now, &mut msgs);
        msgs.into_iter().for_each(|m| out.send(m));
        if self.phase == Phase::Streaming
            && !self.health.lost()
            && self.cfg.guidance.predict_max_s > 0.0
        {
            self.on_pace(now, &mut out);
        }
        out
    }

    /// Between position reports, while streaming ([`crate::pace`]): re-sends the setpoint,
    /// plans a step whose report is late from a predicted state, or stops the thrust when
    /// predictions ran out.
    fn on_pace(&mut self, now: f64, out: &mut Vec<Effect<F>>) {
        let g = &self.cfg.guidance;
        let due = self.schedule.free_due();
        let ms = |tau: f64| (tau * 1e3).round().clamp(0.0, u32::MAX as f64) as u32;
        match self.pace.on_timer(
            now,
            due,
            g.report_rate_hz,
            g.predict_max_s,
            self.cfg.mpc.dt * self.cfg.frames.time_scale_s,
        ) {
            Tick::Wait => {}
            Tick::Resend { tau } => self.stream(None, tau, out),
            Tick::Stop { tau } => {
                self.stats.report_stops += 1;
                let text = format!(
                    "no position report for {:.0} s: thrust stopped",
                    self.cfg.guidance.predict_max_s
                );
                tracing::warn!(tau, "{text}");
                out.send(statustext(MavSeverity::MAV_SEVERITY_WARNING, &text));
                let held = self.schedule.setpoint().map_or([0.0, 0.0], |s| s.u);
                let t = self.cfg.frames.model_time(tau);
                self.correction.held(&self.flow, &self.cfg.mpc, t, held);
                let sp = self.schedule.stop(ms(tau));
                out.send(sp.message(&self.cfg.frames, self.sys));
                self.pace.sent(tau);
            }
            Tick::Predict { tau, anchor } => {
                let Ok(goal) = self.goal() else { return };
                let fr = &self.cfg.frames;
                let (t0, t1) = (fr.model_time(anchor.tau), fr.model_time(tau));
                if self.correction.cover(&mut self.flow, t0, t1).is_err() {
                    return;
                }
                let held = self.schedule.setpoint().map_or([0.0, 0.0], |s| s.u);
                let x =
                    self.correction
                        .predict(&self.flow, &self.cfg.mpc, anchor.pos, t0, held, t1);
                if !x.iter().all(|v| v.is_finite()) {
                    return;
                }
                let job = self.schedule.due(
                    &self.cfg,
                    &mut self.flow,
                    &self.correction,
                    x,
                    goal,
                    ms(tau),
                    &mut self.stats,
                );
                self.pace.planned_from(Anchor { pos: x, tau });
                // The thrust changes within the span of the correction's fix: the thrust
                // held so far is one piece of the span, the new one the next.
                self.correction.held(&self.flow, &self.cfg.mpc, t1, held);
                if job.is_some() {
                    self.stats.predicted_steps += 1;
                    tracing::debug!(tau, from = anchor.tau, "step planned from a prediction");
                }
                self.stream(job, tau, out);
            }
        }
    }

    /// Sends the setpoint in force (stamped as planned; `tau` is the vehicle time now), then
    /// hands `job` (planning in the forecast plus the correction) to the runner. Last: a
    /// runner that solves at once hands the answer back after these messages.
    fn stream(&mut self, job: Option<SolveJob<F>>, tau: f64, out: &mut Vec<Effect<F>>) {
        let job = job.map(|j| {
            let (x0, t) = j.origin();
            let c = self.correction.correction(x0, t);
            let (table, ask) = self.tables.lookup(&self.cfg.mpc, j.goal());
            if let Some(key) = ask {
                out.push(Effect::Table(Box::new(key)));
            }
            j.corrected(c).with_table(table)
        });
        if let Some(sp) = self.schedule.setpoint() {
            self.stats.setpoints_sent += 1;
            out.send(sp.message(&self.cfg.frames, self.sys));
            self.pace.sent(tau);
        }
        if let Some(job) = job {
            out.push(Effect::Solve(Box::new(job)));
        }
    }

    /// Takes back the controller from a finished solve and streams its plan.
    pub fn on_solved(&mut self, s: Solved) -> Vec<Effect<F>> {
        let streaming = self.phase == Phase::Streaming;
        let tau_s = self.health.tau_s();
        self.schedule
            .on_solved(s, &self.cfg, tau_s, streaming, self.sys, &mut self.stats)
            .into_iter()
            .map(Effect::Send)
            .collect()
    }

    /// A [`Effect::Persist`] of `change` failed with `error`: the state in memory stays in
    /// force, and the ground station is told.
    pub fn on_save_failed(
        &self,
        change: &StateChange,
        error: &dyn std::fmt::Display,
    ) -> MavMessage {
        let what = change.what();
        tracing::error!(error = %error, what, "cannot persist");
        statustext(
            MavSeverity::MAV_SEVERITY_ERROR,
            &format!("cannot save {what}"),
        )
    }

    /// The goal of the moment, or why there is none. In GUIDED: a goto the vehicle reported,
    /// else a station or a started mission of the guidance's own (component 191), else the
    /// vehicle's mission, mirrored. In AUTO: the point of the NAV_GUIDED_ENABLE item the
    /// vehicle is at.
    pub fn goal(&self) -> Result<Vec2, IdleReason> {
        match self.health.mode() {
            None => Err(IdleReason::WaitingForVehicle),
            Some(MODE_GUIDED) => match self
                .targets
                .goto
                .or(self.reposition)
                .or_else(|| self.mission.goal())
            {
                Some(g) => Ok(g),
                None => self.mirror.guided_goal(),
            },
            Some(MODE_AUTO) => self
                .mirror
                .handover_goal()
                .or_else(|| {
                    self.mirror
                        .vehicle_seq()
                        .and_then(|s| self.targets.handover(s))
                })
                .ok_or(IdleReason::AutopilotFlies),
            Some(_) => Err(IdleReason::NotGuided),
        }
    }

    /// Whether the guidance flies the vehicle's own (mirrored) mission now.
    fn flies_mirror(&self) -> bool {
        self.health.armed()
            && self.health.guided()
            && self.targets.goto.is_none()
            && self.reposition.is_none()
            && self.mission.goal().is_none()
    }

    /// A position report from the vehicle, heard at wall time `now`.
    pub(crate) fn on_position(
        &mut self,
        p: &LOCAL_POSITION_NED_DATA,
        now: f64,
        out: &mut Vec<Effect<F>>,
    ) {
        let pos = self.cfg.frames.ned_to_model(Ned {
            north: p.x as f64,
            east: p.y as f64,
        });
        let time_boot_ms = p.time_boot_ms;
        let tau = time_boot_ms as f64 / 1000.0;
        if let Some(back) = self.health.on_report(tau, &mut self.stats) {
            // The vehicle rebooted: every vehicle-time mark is from its previous life.
            out.send(back.message());
            self.resync(now, out);
        }
        self.rates.on_report(tau);
        self.pace.on_report(pos, tau, now);
        if self.flies_mirror() {
            let mut msgs = Vec::new();
            let radius = self.cfg.guidance.waypoint_radius_m;
            self.mirror
                .progress(pos, tau, now, &self.cfg.frames, radius, &mut msgs);
            msgs.into_iter().for_each(|m| out.send(m));
        }

        let radius = self.cfg.guidance.waypoint_radius_m;
        let pr = self.mission.progress(pos, tau, &self.cfg.frames, radius);
        pr.messages().into_iter().for_each(|m| out.send(m));
        if pr.changed() {
            out.persist(StateChange::Mission(self.mission.saved()));
            out.send(self.mission.current_message());
            self.last_current_report_s = tau;
        } else if !self.mission.items().is_empty() && tau - self.last_current_report_s >= 1.0 {
            out.send(self.mission.current_message());
            self.last_current_report_s = tau;
        }

        let goal = self.goal();
        let (armed, guided) = (self.health.armed(), self.health.guided());
        let phase = Phase::of(armed, goal);
        let goal = goal.ok();
        if phase != self.phase {
            let text = phase.announcement(goal);
            tracing::info!(tau, %text, "guidance state change");
            out.send(statustext(MavSeverity::MAV_SEVERITY_INFO, &text));
            if self.phase == Phase::Streaming && armed && guided {
                // Goal withdrawn: stop thrusting now rather than at the vehicle's timeout.
                out.send(Setpoint::stop(time_boot_ms).message(&self.cfg.frames, self.sys));
            }
            if phase != Phase::Streaming {
                self.schedule.reset();
                self.correction.forget();
            }
            self.phase = phase;
        }
        let Some(goal) = goal.filter(|_| self.phase == Phase::Streaming) else {
            return;
        };
        // The thrust held since the last report: the setpoint in force before this one's solve.
        let held = self.schedule.setpoint().map_or([0.0, 0.0], |s| s.u);
        let model_t = self.cfg.frames.model_time(tau);
        self.correction
            .on_report(&self.flow, &self.cfg.mpc, pos, model_t, held);
        let job = self.schedule.due(
            &self.cfg,
            &mut self.flow,
            &self.correction,
            pos,
            goal,
            time_boot_ms,
            &mut self.stats,
        );
        self.stream(job, tau, out);
    }
}

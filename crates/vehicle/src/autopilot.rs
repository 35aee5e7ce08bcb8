//! The autopilot's MAVLink side, sans-I/O: frames addressed to the vehicle in (with the link
//! they came in on and the wall time), messages out with the links they go to; time moves by
//! [`Autopilot::step`], one physics step of vehicle time. Sockets, routing between links, the
//! clock, faults and the tlog are the runner's ([`crate::runner`]).
//!
//! Identity: system [`SYS`] (or the one given), component [`COMP`], an ArduPilot Rover boat
//! ([`crate::telemetry`]). Replies go back on the link the request came in on, to its sender;
//! events (mode and arming changes, MISSION_ITEM_REACHED, STATUSTEXT, parameter changes, a new
//! position target) go to every link; telemetry goes to each link at that link's rates
//! ([`crate::streams`]).
//!
//! | message in | answer |
//! |---|---|
//! | COMMAND_LONG / COMMAND_INT | COMMAND_ACK ([`crate::commands`]) |
//! | SET_MODE | the mode, COMMAND_ACK DO_SET_MODE |
//! | SET_POSITION_TARGET_LOCAL_NED | frame LOCAL_NED (1, from the EKF origin) or LOCAL_OFFSET_NED (7, from the boat): a position target, or with a velocity-only mask a velocity setpoint; only in a guided mode, never acknowledged |
//! | SET_POSITION_TARGET_GLOBAL_INT | frames 0, 3, 5, 6, 10, 11: the same in lat / lon |
//! | MISSION_* | the mission protocol ([`flowguide_mission::server`]); MISSION_ITEM(_INT) with current = 2 is a GUIDED position target (MISSION_ACK ACCEPTED, ERROR outside a guided mode), current = 3 is acknowledged and ignored; MISSION_SET_CURRENT is echoed by MISSION_CURRENT with the seq asked for; MISSION_CLEAR_ALL while AUTO flies the mission is ERROR |
//! | PARAM_REQUEST_LIST / _READ / PARAM_SET | PARAM_VALUE (REAL32; a set is announced on every link with index 65535; unknown names get nothing) ([`crate::params`]) |
//! | REQUEST_DATA_STREAM | the group rates of this link |
//! | FILE_TRANSFER_PROTOCOL | a NAK ([`flowguide_mavlink::ftp`]) |
//! | TIMESYNC (tc1 = 0) | TIMESYNC with tc1 = vehicle time (ns) |
//! | AUTOPILOT_VERSION_REQUEST | AUTOPILOT_VERSION |
//!
//! In AUTO inside a NAV_GUIDED_ENABLE item with a point, the item's point goes once a second
//! (vehicle time) as SET_POSITION_TARGET_GLOBAL_INT to the first onboard controller heard, as
//! ArduPilot tells its companion where the hand-over ends.

// MISSION_ITEM and MISSION_REQUEST are deprecated in MAVLink, but ArduPilot speaks them and
// DroneKit knows nothing else.
#![allow(deprecated)]

use flowguide_core::flow::FlowField;
use flowguide_core::frames::Ned;
use flowguide_mavlink::codec::Frame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::ftp;
use flowguide_mavlink::out::{command_ack, mission_ack, statustext, text_of};
use flowguide_mavlink::setpoint::{gives_position, is_velocity_only};
use flowguide_mission::{Change, Ctx, Home, MissionItem, WireItem};

use crate::commands::{self, Command};
use crate::config::VehicleConfig;
use crate::event::Event;
use crate::modes::Mode;
use crate::outbox::{Dest, LinkSet, Out};
use crate::params::{self, Id};
use crate::sensing::FIX_MESSAGES;
use crate::state::{SetpointOutcome, VehicleState};
use crate::streams::{groups_of_stream, LinkStreams};
use crate::telemetry::{self, Extras};

/// Vehicle system id unless told otherwise.
pub const SYS: u8 = 1;
/// Vehicle component id (the autopilot).
pub const COMP: u8 = 1;

/// How late setpoints arrive, measured from the report each was planned from.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Lag {
    /// The last new setpoint's lag (vehicle s).
    pub last_s: f64,
    /// The largest (vehicle s).
    pub max_s: f64,
    /// Setpoints later than `late_after_s`.
    pub late: u64,
    last_planned_ms: Option<u32>,
}

/// The autopilot.
pub struct Autopilot<F: FlowField> {
    /// The vehicle's own copy of the current (a gridded flow's window of frames follows the
    /// vehicle's time).
    flow: F,
    /// The current's data have ended: the vehicle holds still (said once, STATUSTEXT).
    data_ended: bool,
    /// The vehicle.
    pub v: VehicleState,
    streams: Vec<LinkStreams>,
    params: Vec<Id>,
    sys: u8,
    start_unix_us: u64,
    h_us: u64,
    /// Frames the runner could not decode (SYS_STATUS.errors_comm).
    pub errors_comm: u64,
    /// The link of the upload under way.
    mission_link: usize,
    /// The first onboard controller heard: (system, component, link).
    companion: Option<(u8, u8, usize)>,
    guided_target_sent_us: Option<u64>,
    plan_changed: bool,
    pub lag: Lag,
    late_after_s: f64,
}

impl<F: FlowField> Autopilot<F> {
    /// An autopilot with `links` links, booted at Unix time `start_unix_us`, holding `items`
    /// (home excluded); setpoints later than `late_after_s` count as late.
    pub fn new(
        flow: F,
        cfg: &VehicleConfig,
        links: usize,
        sys: u8,
        start_unix_us: u64,
        items: Vec<MissionItem>,
        late_after_s: f64,
    ) -> Self {
        Self {
            v: VehicleState::new(cfg, flow.domain(), items),
            flow,
            data_ended: false,
            streams: vec![LinkStreams::new(&cfg.vehicle); links],
            params: params::table(links),
            sys,
            start_unix_us,
            h_us: (cfg.vehicle.physics_step_s * 1e6).round() as u64,
            errors_comm: 0,
            mission_link: 0,
            companion: None,
            guided_target_sent_us: None,
            plan_changed: false,
            lag: Lag::default(),
            late_after_s,
        }
    }

    /// Vehicle time (µs).
    pub fn tau_us(&self) -> u64 {
        self.v.boat.tau_us
    }

    /// The physics step (µs).
    pub fn step_us(&self) -> u64 {
        self.h_us
    }

    /// The items to persist, once after each change of the stored plan.
    pub fn take_plan_change(&mut self) -> Option<Vec<WireItem>> {
        std::mem::take(&mut self.plan_changed).then(|| {
            self.v
                .mission
                .items()
                .iter()
                .map(|i| i.wire.clone())
                .collect()
        })
    }

    /// The rate table of link `link`.
    pub fn streams(&self, link: usize) -> &LinkStreams {
        &self.streams[link]
    }

    fn extras(&self) -> Extras {
        Extras {
            start_unix_us: self.start_unix_us,
            errors_comm: self.errors_comm,
            sp_lag_s: self.lag.last_s,
            sys: self.sys,
        }
    }

    fn announce(&self, events: Vec<Event>, out: &mut Vec<Out>) {
        let x = self.extras();
        for e in events {
            let msgs = match e {
                Event::Reached(seq) => vec![MavMessage::MISSION_ITEM_REACHED(
                    MISSION_ITEM_REACHED_DATA { seq },
                )],
                Event::Current => telemetry::messages(42, &self.v, &self.flow, &x),
                Event::Text(sev, text) => vec![statustext(sev, &text)],
                Event::SetpointTimeout => {
                    tracing::warn!(tau = self.v.boat.tau_s(), "setpoint timeout");
                    vec![statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "setpoint timeout: thrust stopped",
                    )]
                }
                Event::Home => [242, 49]
                    .iter()
                    .flat_map(|&id| telemetry::messages(id, &self.v, &self.flow, &x))
                    .collect(),
                Event::Target(d) => vec![telemetry::position_target(&self.v, d)],
            };
            out.extend(msgs.into_iter().map(Out::all));
        }
    }

    /// One physics step of vehicle time: what falls due, on the links it is due on.
    pub fn step(&mut self) -> Vec<Out> {
        let mut out = Vec::new();
        let t = self.v.boat.model_time();
        let span = self.h_us as f64 * 1e-6 / self.v.boat.frames.time_scale_s;
        match self.flow.cover(t, t + span) {
            Ok(()) => self.v.step(&self.flow, self.h_us),
            Err(e) => {
                // No current to drift in: time goes on, the vehicle holds still and says why.
                self.v.boat.tau_us += self.h_us;
                if !std::mem::replace(&mut self.data_ended, true) {
                    tracing::error!(tau = self.v.boat.tau_s(), error = %e, "the current's data ended");
                    out.push(Out::all(statustext(
                        MavSeverity::MAV_SEVERITY_ERROR,
                        "current data ended: vehicle stopped",
                    )));
                }
            }
        }
        let events = self.v.take_events();
        self.announce(events, &mut out);
        self.guided_enable_target(&mut out);
        let tau = self.v.boat.tau_us;
        if self.v.gps.advance(tau) && self.v.gps.intermittent() {
            // A glider's fix goes out when it is taken ([`crate::sensing`]).
            for s in &mut self.streams {
                s.due_now(&FIX_MESSAGES, tau);
            }
        }
        let mut due: Vec<(u32, LinkSet)> = Vec::new();
        for (link, s) in self.streams.iter_mut().enumerate() {
            for id in s.take_due(tau) {
                match due.iter_mut().find(|(m, _)| *m == id) {
                    Some((_, set)) => set.insert(link),
                    None => {
                        let mut set = LinkSet::default();
                        set.insert(link);
                        due.push((id, set));
                    }
                }
            }
        }
        if due.iter().any(|(id, _)| FIX_MESSAGES.contains(id)) {
            self.v.gps.note_sent();
        }
        let x = self.extras();
        for (id, set) in due {
            for msg in telemetry::messages(id, &self.v, &self.flow, &x) {
                out.push(Out {
                    dest: Dest::Links(set),
                    msg,
                });
            }
        }
        out
    }

    /// Protocol timeouts (wall time; the runner calls it on its clock's ticks, apart from the
    /// vehicle-time [`Autopilot::step`]): the mission upload's resends and abandonment.
    pub fn on_timer(&mut self, wall_s: f64) -> Vec<Out> {
        let mut msgs = Vec::new();
        self.v.mission.on_timer(wall_s, &mut msgs);
        self.replies(self.mission_link, msgs)
    }

    /// Replies for `link`; STATUSTEXT goes to every link.
    fn replies(&self, link: usize, msgs: Vec<MavMessage>) -> Vec<Out> {
        msgs.into_iter()
            .map(|m| match m {
                MavMessage::STATUSTEXT(_) => Out::all(m),
                m => Out::to(link, m),
            })
            .collect()
    }

    fn guided_enable_target(&mut self, out: &mut Vec<Out>) {
        let tau = self.v.boat.tau_us;
        let (Some((sys, comp, link)), Some(d)) = (self.companion, self.guided_enable_point())
        else {
            self.guided_target_sent_us = None;
            return;
        };
        if self
            .guided_target_sent_us
            .is_some_and(|t| tau < t + 1_000_000)
        {
            return;
        }
        self.guided_target_sent_us = Some(tau);
        let (lat, lon) = self.v.boat.frames.ned_to_global(d);
        out.push(Out::to(
            link,
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
                time_boot_ms: (tau / 1000) as u32,
                target_system: sys,
                target_component: comp,
                coordinate_frame: relative_alt_int(),
                type_mask: PositionTargetTypemask::from_bits_truncate(0x0DF8),
                lat_int: flowguide_core::frames::deg_e7(lat),
                lon_int: flowguide_core::frames::deg_e7(lon),
                ..Default::default()
            }),
        ));
    }

    fn guided_enable_point(&self) -> Option<Ned> {
        (self.v.mode == Mode::Auto && self.v.auto.in_guided())
            .then(|| self.v.auto.destination())
            .flatten()
    }

    /// Handles one frame addressed to the vehicle (or broadcast), received on `link`: routed by
    /// message kind to its handler (the table in the module's header); what no handler takes
    /// goes to the mission server.
    pub fn on_frame(&mut self, link: usize, f: &Frame, wall_s: f64) -> Vec<Out> {
        let from = (f.sys(), f.comp());
        let mut out = Vec::new();
        match &f.msg {
            MavMessage::HEARTBEAT(h) => self.on_heartbeat(link, from, h),
            MavMessage::SET_MODE(m) if m.target_system == self.sys => {
                self.on_set_mode(link, from, m, &mut out)
            }
            MavMessage::COMMAND_LONG(c) => {
                out.extend(self.run_command(link, from, &Command::of_long(c)));
            }
            MavMessage::COMMAND_INT(c) => {
                out.extend(self.run_command(link, from, &Command::of_int(c)));
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => self.on_local_target(s),
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(s) => self.on_global_target(s),
            MavMessage::PARAM_REQUEST_LIST(_) => self.on_param_request_list(link, &mut out),
            MavMessage::PARAM_REQUEST_READ(r) => self.on_param_request_read(link, r, &mut out),
            MavMessage::PARAM_SET(s) => self.on_param_set(s, &mut out),
            MavMessage::REQUEST_DATA_STREAM(r) => self.on_request_data_stream(link, r),
            MavMessage::FILE_TRANSFER_PROTOCOL(p) => {
                out.extend(ftp::nak(p, from).map(|m| Out::to(link, m)));
            }
            MavMessage::TIMESYNC(t) if t.tc1 == 0 => self.on_timesync(link, from, t, &mut out),
            MavMessage::AUTOPILOT_VERSION_REQUEST(_) => {
                out.push(Out::to(link, telemetry::autopilot_version(self.sys)));
            }
            MavMessage::MISSION_ITEM_INT(it) if it.current >= 2 => {
                let item = MissionItem::from_int(it, &self.v.geo());
                out.push(Out::to(link, self.guided_goto(from, it.current, item)));
            }
            MavMessage::MISSION_ITEM(it) if it.current >= 2 => {
                let item = MissionItem::from_float(it, &self.v.geo());
                out.push(Out::to(link, self.guided_goto(from, it.current, item)));
            }
            MavMessage::MISSION_SET_CURRENT(s) => self.on_mission_set_current(link, s, &mut out),
            MavMessage::MISSION_CLEAR_ALL(c) if self.flies_mission(c.mission_type) => {
                out.push(Out::to(
                    link,
                    mission_ack(from, MavMissionResult::MAV_MISSION_ERROR),
                ));
            }
            msg => out.extend(self.on_mission(link, from, msg, wall_s)),
        }
        // What the frame set off (a new position target) is told now, before the next frame.
        let events = self.v.take_events();
        self.announce(events, &mut out);
        out
    }

    /// The first onboard controller heard (on `link`) becomes the companion.
    fn on_heartbeat(&mut self, link: usize, from: (u8, u8), h: &HEARTBEAT_DATA) {
        if h.mavtype == MavType::MAV_TYPE_ONBOARD_CONTROLLER && self.companion.is_none() {
            self.companion = Some((from.0, from.1, link));
        }
    }

    /// SET_MODE: the mode, acknowledged as DO_SET_MODE, then what the change announces.
    fn on_set_mode(&mut self, link: usize, from: (u8, u8), m: &SET_MODE_DATA, out: &mut Vec<Out>) {
        let (r, more) = self.command(link, |ctx, out| commands::set_mode(ctx, m.custom_mode, out));
        out.push(Out::to(
            link,
            command_ack(from, MavCmd::MAV_CMD_DO_SET_MODE, r),
        ));
        out.extend(more);
    }

    /// PARAM_REQUEST_LIST: the banner, then every parameter.
    fn on_param_request_list(&self, link: usize, out: &mut Vec<Out>) {
        for line in telemetry::banner() {
            out.push(Out::to(
                link,
                statustext(MavSeverity::MAV_SEVERITY_INFO, &line),
            ));
        }
        for i in 0..self.params.len() {
            out.push(Out::to(link, self.param_value(i, i as u16)));
        }
    }

    /// PARAM_REQUEST_READ: the parameter by index (if non-negative) or name; nothing for an
    /// unknown one.
    fn on_param_request_read(&self, link: usize, r: &PARAM_REQUEST_READ_DATA, out: &mut Vec<Out>) {
        let i = if r.param_index >= 0 {
            Some(r.param_index as usize).filter(|&i| i < self.params.len())
        } else {
            self.param_index(&text_of(&r.param_id[..]))
        };
        if let Some(i) = i {
            out.push(Out::to(link, self.param_value(i, i as u16)));
        }
    }

    /// PARAM_SET: the value set (or refused, with a warning), announced on every link with
    /// index 65535; nothing for an unknown name.
    fn on_param_set(&mut self, s: &PARAM_SET_DATA, out: &mut Vec<Out>) {
        let name = text_of(&s.param_id[..]);
        let Some(i) = self.param_index(&name) else {
            return;
        };
        let tau = self.v.boat.tau_us;
        let r = self.params[i].set(
            s.param_value as f64,
            &mut self.v.params,
            &mut self.streams,
            tau,
        );
        let note = match r {
            Ok(note) => {
                tracing::info!(param = %name, value = s.param_value, "parameter set");
                note
            }
            Err(why) => Some(why),
        };
        if let Some(text) = note {
            out.push(Out::all(statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                &text,
            )));
        }
        out.push(Out::all(self.param_value(i, u16::MAX)));
    }

    /// REQUEST_DATA_STREAM: the stream's groups on `link` stopped or set to the rate asked
    /// (at most [`params::MAX_STREAM_HZ`]).
    fn on_request_data_stream(&mut self, link: usize, r: &REQUEST_DATA_STREAM_DATA) {
        let hz = match r.start_stop {
            0 => Some(0.0),
            1 => Some((r.req_message_rate as f64).min(params::MAX_STREAM_HZ)),
            _ => None,
        };
        if let Some(hz) = hz {
            let tau = self.v.boat.tau_us;
            for g in groups_of_stream(r.req_stream_id as u8) {
                self.streams[link].set_group(g, hz, tau);
            }
        }
    }

    /// A TIMESYNC request (tc1 = 0): answered with tc1 = vehicle time (ns).
    fn on_timesync(&self, link: usize, from: (u8, u8), t: &TIMESYNC_DATA, out: &mut Vec<Out>) {
        out.push(Out::to(
            link,
            MavMessage::TIMESYNC(TIMESYNC_DATA {
                tc1: (self.v.boat.tau_us * 1000) as i64,
                ts1: t.ts1,
                target_system: from.0,
                target_component: from.1,
            }),
        ));
    }

    /// MISSION_SET_CURRENT: echoed by MISSION_CURRENT with the seq asked for, if it is an
    /// item of the mission.
    fn on_mission_set_current(
        &mut self,
        link: usize,
        s: &MISSION_SET_CURRENT_DATA,
        out: &mut Vec<Out>,
    ) {
        let n = self.v.mission.items().len();
        if !self.v.auto.set_current(s.seq, n) {
            return;
        }
        let (_, total, state, auto) = self.v.mission_progress();
        out.push(Out::to(
            link,
            MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
                seq: s.seq,
                total,
                mission_state: state,
                mission_mode: auto as u8,
                mission_id: self.v.mission.plan_id(),
                ..Default::default()
            }),
        ));
    }

    /// Whether AUTO is flying the mission of `mission_type` (a MISSION_CLEAR_ALL of it is
    /// then an error).
    fn flies_mission(&self, mission_type: MavMissionType) -> bool {
        self.v.mode == Mode::Auto
            && self.v.auto.run == crate::auto::Run::Running
            && mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION
    }

    fn on_mission(
        &mut self,
        link: usize,
        from: (u8, u8),
        msg: &MavMessage,
        wall_s: f64,
    ) -> Vec<Out> {
        let (hlat, hlon) = self.v.boat.frames.ned_to_global(self.v.home);
        let ctx = Ctx {
            geo: flowguide_mission::Geo {
                frames: &self.v.boat.frames,
                domain: self.v.domain,
            },
            current: self.v.auto.current,
            home: Home {
                lat_e7: flowguide_core::frames::deg_e7(hlat),
                lon_e7: flowguide_core::frames::deg_e7(hlon),
                alt_m: self.v.alt_amsl_m as f32,
            },
            accept: None,
        };
        let mut msgs = Vec::new();
        let change = self.v.mission.handle(from, msg, wall_s, &ctx, &mut msgs);
        if self.v.mission.uploader() == Some(from) {
            self.mission_link = link;
        }
        if let Some(c) = change {
            let n = self.v.mission.items().len();
            tracing::info!(items = n, change = ?c, "mission stored");
            self.plan_changed = true;
            let mut events = Vec::new();
            self.v.auto.plan_changed(n, &mut events);
            if c == Change::Cleared {
                events.push(Event::info("Mission cleared"));
            }
            let mut out = self.replies(link, msgs);
            self.announce(events, &mut out);
            return out;
        }
        self.replies(link, msgs)
    }

    /// MISSION_ITEM(_INT) with current = 2 (go there, in a guided mode) or 3 (an altitude: a
    /// boat has none to change).
    fn guided_goto(
        &mut self,
        from: (u8, u8),
        current: u8,
        item: Result<MissionItem, MavMissionResult>,
    ) -> MavMessage {
        use MavMissionResult::*;
        let result = match item {
            Err(code) => code,
            Ok(_) if current == 3 => MAV_MISSION_ACCEPTED,
            Ok(MissionItem {
                target: Some(t), ..
            }) if self.v.in_guided_mode() => {
                let dest = self.v.boat.frames.model_to_ned(t);
                if self.v.set_target(dest) {
                    MAV_MISSION_ACCEPTED
                } else {
                    MAV_MISSION_ERROR
                }
            }
            Ok(_) => MAV_MISSION_ERROR,
        };
        mission_ack(from, result)
    }

    fn command(
        &mut self,
        link: usize,
        f: impl FnOnce(&mut commands::Ctx<F>, &mut Vec<Out>) -> MavResult,
    ) -> (MavResult, Vec<Out>) {
        let extras = self.extras();
        let mut ctx = commands::Ctx {
            link,
            v: &mut self.v,
            streams: &mut self.streams,
            flow: &self.flow,
            extras,
        };
        let mut out = Vec::new();
        let r = f(&mut ctx, &mut out);
        let events = self.v.take_events();
        self.announce(events, &mut out);
        (r, out)
    }

    fn run_command(&mut self, link: usize, from: (u8, u8), c: &Command) -> Vec<Out> {
        let (r, more) = self.command(link, |ctx, out| {
            let (r, more) = commands::handle(c, ctx);
            out.extend(more);
            r
        });
        let mut out = vec![Out::to(link, command_ack(from, c.command, r))];
        out.extend(more);
        out
    }

    fn note_setpoint(&mut self, outcome: SetpointOutcome, time_boot_ms: u32) {
        if outcome != SetpointOutcome::Applied || self.lag.last_planned_ms == Some(time_boot_ms) {
            return;
        }
        self.lag.last_planned_ms = Some(time_boot_ms);
        let lag = self.v.boat.tau_s() - time_boot_ms as f64 * 1e-3;
        self.lag.last_s = lag;
        self.lag.max_s = self.lag.max_s.max(lag);
        if lag > self.late_after_s {
            self.lag.late += 1;
        }
    }

    fn on_local_target(&mut self, s: &SET_POSITION_TARGET_LOCAL_NED_DATA) {
        let mask = s.type_mask.bits();
        let offset = match s.coordinate_frame {
            MavFrame::MAV_FRAME_LOCAL_NED => false,
            MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => true,
            _ => {
                self.v.setpoints.ignored += 1;
                return;
            }
        };
        let base = if offset {
            self.v.boat.ned()
        } else {
            Ned {
                north: 0.0,
                east: 0.0,
            }
        };
        let dest = Ned {
            north: base.north + s.x as f64,
            east: base.east + s.y as f64,
        };
        self.apply_target(mask, Some(dest), (s.vx, s.vy), s.time_boot_ms);
    }

    #[allow(deprecated)]
    fn on_global_target(&mut self, s: &SET_POSITION_TARGET_GLOBAL_INT_DATA) {
        use MavFrame::*;
        let mask = s.type_mask.bits();
        let global = matches!(
            s.coordinate_frame,
            MAV_FRAME_GLOBAL
                | MAV_FRAME_GLOBAL_RELATIVE_ALT
                | MAV_FRAME_GLOBAL_INT
                | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
                | MAV_FRAME_GLOBAL_TERRAIN_ALT
                | MAV_FRAME_GLOBAL_TERRAIN_ALT_INT
        );
        if !global {
            self.v.setpoints.ignored += 1;
            return;
        }
        let dest = commands::valid_latlon(s.lat_int, s.lon_int).then(|| {
            self.v
                .boat
                .frames
                .global_to_ned(s.lat_int as f64 * 1e-7, s.lon_int as f64 * 1e-7)
        });
        self.apply_target(mask, dest, (s.vx, s.vy), s.time_boot_ms);
    }

    /// A position target in force: its point `dest` (`None`: not a valid one) if `mask` gives
    /// a position, else its velocity `(vx, vy)` (NED m/s) if the mask is velocity-only; anything
    /// else is ignored and counted.
    fn apply_target(
        &mut self,
        mask: u16,
        dest: Option<Ned>,
        (vx, vy): (f32, f32),
        time_boot_ms: u32,
    ) {
        if gives_position(mask) {
            if !dest.is_some_and(|d| self.v.set_target(d)) {
                self.v.setpoints.ignored += 1;
            }
        } else if is_velocity_only(mask) {
            let v = Ned {
                north: vx as f64,
                east: vy as f64,
            };
            let o = self.v.offer_velocity(v);
            self.note_setpoint(o, time_boot_ms);
        } else {
            self.v.setpoints.ignored += 1;
        }
    }

    fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name() == name)
    }

    fn param_value(&self, i: usize, index: u16) -> MavMessage {
        let id = self.params[i];
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: id.get(&self.v.params, &self.streams) as f32,
            param_count: self.params.len() as u16,
            param_index: index,
            param_id: id.name().as_str().into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    }
}

#[allow(deprecated)]
fn relative_alt_int() -> MavFrame {
    MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
}

//! The vehicle's MAVLink side: links, routing, command handling, telemetry, the clock.
//!
//! Vehicle time advances in fixed physics steps, `speedup` times faster than the wall clock;
//! every telemetry rate, timeout and timestamp is in vehicle time. Telemetry is scheduled at
//! exact multiples of each message's interval, so a 5 Hz report lands on every 0.2 s of
//! vehicle time.
//!
//! Identity: system 1, component 1, HEARTBEAT type SURFACE_BOAT, autopilot ARDUPILOTMEGA,
//! base_mode CUSTOM_MODE_ENABLED (| SAFETY_ARMED when armed), custom_mode the Rover mode.
//!
//! Links: `gcs` links (several) and one `companion` link. Frames are routed between them by
//! the rules of [`flowguide::link::route`]; frames addressed to the vehicle are handled here.
//!
//! Faults ([`crate::faults`]), when set, act on the companion link only: datagrams to and from
//! the guidance are dropped or held back in vehicle time; ground-station links stay clean.

use std::collections::BTreeMap;
use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, Instant};

use flowguide_core::flow::FlowField;
use flowguide_core::frames::{deg_e7, Ned};
use flowguide_io::clock::unix_us;
use flowguide_mavlink::codec::{decode, DecodeStats, Frame};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::{command_ack, named_value, statustext, text_of, Identity};
use flowguide_mavlink::route::{is_for, Routes};
use flowguide_mavlink::setpoint::{is_velocity_only, VELOCITY_ONLY};
use flowguide_mavlink::tlog::TlogWriter;
use flowguide_mavlink::udp::UdpLink;
use tokio::sync::mpsc;

use crate::config::VehicleConfig as Config;
use crate::faults::{Direction, FaultCounts, FaultSettings, Faults};
use crate::physics::{mode_name, SetpointOutcome, Vehicle};

/// Vehicle system id unless [`RunOptions::sys`] says otherwise.
pub const SYS: u8 = 1;
/// Vehicle component id (the autopilot).
pub const COMP: u8 = 1;

/// The vehicle's own parameters: GUID_TIMEOUT (setpoint timeout, vehicle s, settable for this
/// run), SIM_SPEEDUP and SIM_UMAX_MS (speed limit per axis, m/s), read-only. The guidance's
/// parameters are component 191's.
const VEHICLE_PARAMS: [&str; 3] = ["GUID_TIMEOUT", "SIM_SPEEDUP", "SIM_UMAX_MS"];

/// Physics steps one clock tick may run; beyond that vehicle time slips (see `run`).
const MAX_CATCH_UP_STEPS: u64 = 10;

/// Message ids with a stream.
const STREAMS: &[(u32, f64)] = &[
    (0, 1.0),   // HEARTBEAT
    (1, 1.0),   // SYS_STATUS
    (2, 1.0),   // SYSTEM_TIME
    (49, 0.2),  // GPS_GLOBAL_ORIGIN
    (242, 0.2), // HOME_POSITION
    (32, 5.0),  // LOCAL_POSITION_NED
    (33, 5.0),  // GLOBAL_POSITION_INT
    (251, 5.0), // NAMED_VALUE_FLOAT: ENERGY, FLOW_N, FLOW_E, SP_LAG
    (85, 1.0),  // POSITION_TARGET_LOCAL_NED
];

/// Counters of one run.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct VehicleReport {
    /// Vehicle time at the end (s).
    pub tau_s: f64,
    pub energy: f64,
    pub frames_in: u64,
    pub frames_dropped: u64,
    pub forwarded: u64,
    pub setpoints_applied: u64,
    pub setpoints_not_finite: u64,
    pub setpoints_ignored: u64,
    pub setpoint_timeouts: u64,
    /// Largest vehicle-time delay from the report a setpoint was planned from to its arrival (s).
    pub max_setpoint_lag_s: f64,
    /// Setpoints whose lag exceeded `late_after_s`.
    pub late_setpoints: u64,
    /// Vehicle time given up because the host could not keep up with the speedup (s).
    pub slipped_s: f64,
    /// What the injected faults did.
    pub faults: FaultCounts,
}

/// The links a vehicle talks on.
pub struct Links {
    pub gcs: Vec<UdpLink>,
    pub companion: Option<UdpLink>,
}

/// Options beyond the config.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// A setpoint arriving later than this after the report it was planned from counts as
    /// late (vehicle s). Default: one MPC step, `mpc.dt * T_s`.
    pub late_after_s: f64,
    /// Faults on the companion link (default none).
    pub faults: FaultSettings,
    /// This vehicle's system id (default [`SYS`]).
    pub sys: u8,
}

/// A datagram held back by the link's latency.
enum Held {
    /// To be received from link `.0`.
    In(usize, Vec<u8>),
    /// To be sent on link `.0`.
    Out(usize, Vec<u8>),
}

struct Node<'a, F: FlowField> {
    /// The vehicle's own copy of the current (its data window follows the vehicle's time).
    flow: F,
    /// The current's data have ended (reported once; the vehicle holds still).
    data_ended: bool,
    cfg: &'a Config,
    v: Vehicle,
    id: Identity,
    /// This vehicle's system id.
    sys: u8,
    routes: Routes,
    links: Vec<Arc<UdpLink>>,
    intervals_us: BTreeMap<u32, Option<u64>>,
    next_due_us: BTreeMap<u32, u64>,
    tlog: Option<TlogWriter>,
    start_unix_us: u64,
    stats: DecodeStats,
    report: VehicleReport,
    last_planned_ms: Option<u32>,
    last_lag_s: f64,
    late_after_s: f64,
    /// Index of the companion link in `links`, if there is one.
    companion: Option<usize>,
    faults: Option<Faults>,
    /// Held datagrams by (release vehicle time in µs, sequence).
    held: BTreeMap<(u64, u64), Held>,
    held_seq: u64,
}

fn interval_us(hz: f64) -> u64 {
    (1e6 / hz).round().max(1.0) as u64
}

impl<'a, F: FlowField> Node<'a, F> {
    fn default_interval(&self, id: u32) -> Option<u64> {
        let s = &self.cfg.vehicle;
        match id {
            32 | 33 => Some(interval_us(s.position_rate_hz)),
            251 => Some(interval_us(s.named_value_rate_hz)),
            _ => STREAMS
                .iter()
                .find(|(m, _)| *m == id)
                .map(|(_, hz)| interval_us(*hz)),
        }
    }

    async fn send_all(&mut self, msg: &MavMessage) {
        let bytes = self.id.frame(msg);
        self.log(&bytes);
        for i in 0..self.links.len() {
            self.send_raw(i, &bytes).await;
        }
    }

    async fn send_to(&mut self, link: usize, msg: &MavMessage) {
        let bytes = self.id.frame(msg);
        self.log(&bytes);
        self.send_raw(link, &bytes).await;
    }

    /// The fate of a datagram crossing `link` now: `None` dropped, `Some(0)` at once, else its
    /// release time (vehicle µs).
    fn fate(&mut self, link: usize, dir: Direction) -> Option<u64> {
        let tau_us = self.v.tau_us;
        match self.faults.as_mut() {
            Some(f) if Some(link) == self.companion => f.fate(dir, tau_us as f64 * 1e-6).map(|d| {
                if d > 0.0 {
                    tau_us + (d * 1e6).round() as u64
                } else {
                    0
                }
            }),
            _ => Some(0),
        }
    }

    fn hold(&mut self, release_us: u64, h: Held) {
        self.held_seq += 1;
        self.held.insert((release_us, self.held_seq), h);
    }

    /// Sends `bytes` on `link` through its faults.
    async fn send_raw(&mut self, link: usize, bytes: &[u8]) {
        match self.fate(link, Direction::Out) {
            None => {}
            Some(0) => self.send_now(link, bytes).await,
            Some(t) => self.hold(t, Held::Out(link, bytes.to_vec())),
        }
    }

    async fn send_now(&self, link: usize, bytes: &[u8]) {
        if let Err(e) = self.links[link].send(bytes).await {
            tracing::warn!(link = %self.links[link].endpoint, error = %e, "send failed");
        }
    }

    /// A datagram received on `link`, through its faults.
    async fn receive(&mut self, link: usize, bytes: Vec<u8>) {
        match self.fate(link, Direction::In) {
            None => {}
            Some(0) => self.on_datagram(link, &bytes).await,
            Some(t) => self.hold(t, Held::In(link, bytes)),
        }
    }

    /// Delivers the held datagrams whose time has come.
    async fn release_held(&mut self) {
        while let Some(entry) = self.held.first_entry() {
            if entry.key().0 > self.v.tau_us {
                break;
            }
            match entry.remove() {
                Held::In(link, bytes) => self.on_datagram(link, &bytes).await,
                Held::Out(link, bytes) => self.send_now(link, &bytes).await,
            }
        }
    }

    fn log(&mut self, bytes: &[u8]) {
        if let Some(t) = self.tlog.as_mut() {
            let ts = self.start_unix_us + self.v.tau_us;
            if let Err(e) = t.write(ts, bytes) {
                tracing::error!(error = %e, "tlog write failed; logging stops");
                self.tlog = None;
            }
        }
    }

    fn telemetry(&self, id: u32) -> Vec<MavMessage> {
        let v = &self.v;
        let f = &self.cfg.frames;
        let ms = (v.tau_us / 1000) as u32;
        let ned = f.model_to_ned(v.pos);
        // Flow evaluations only for the messages that report them (this runs per message).
        let ground_velocity = || {
            let w = self.flow.velocity(v.pos, v.model_time());
            let u = v.thrust();
            f.model_velocity_to_ned([w[0] + u[0], w[1] + u[1]])
        };
        let origin = (
            deg_e7(f.origin_lat),
            deg_e7(f.origin_lon),
            (f.origin_alt_m * 1e3) as i32,
        );
        match id {
            0 => vec![self.heartbeat()],
            1 => vec![MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                // No sensors simulated; none unhealthy (so no GCS reports a failed fence etc.).
                onboard_control_sensors_present: MavSysStatusSensor::empty(),
                onboard_control_sensors_enabled: MavSysStatusSensor::empty(),
                onboard_control_sensors_health: MavSysStatusSensor::all(),
                voltage_battery: u16::MAX,
                current_battery: -1,
                battery_remaining: -1,
                drop_rate_comm: 0,
                errors_comm: self.stats.dropped().min(u16::MAX as u64) as u16,
                ..Default::default()
            })],
            2 => vec![MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
                time_unix_usec: self.start_unix_us + v.tau_us,
                time_boot_ms: ms,
            })],
            49 => vec![MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
                latitude: origin.0,
                longitude: origin.1,
                altitude: origin.2,
                time_usec: v.tau_us,
            })],
            242 => vec![MavMessage::HOME_POSITION(HOME_POSITION_DATA {
                latitude: origin.0,
                longitude: origin.1,
                altitude: origin.2,
                q: [1.0, 0.0, 0.0, 0.0],
                time_usec: v.tau_us,
                ..Default::default()
            })],
            32 => {
                let vel = ground_velocity();
                vec![MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                    time_boot_ms: ms,
                    x: ned.north as f32,
                    y: ned.east as f32,
                    z: 0.0,
                    vx: vel.north as f32,
                    vy: vel.east as f32,
                    vz: 0.0,
                })]
            }
            33 => {
                let vel = ground_velocity();
                let (lat, lon) = f.ned_to_global(ned);
                let hdg = vel.east.atan2(vel.north).to_degrees().rem_euclid(360.0);
                vec![MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                    time_boot_ms: ms,
                    lat: deg_e7(lat),
                    lon: deg_e7(lon),
                    alt: origin.2,
                    relative_alt: 0,
                    vx: (vel.north * 100.0).round() as i16,
                    vy: (vel.east * 100.0).round() as i16,
                    vz: 0,
                    hdg: (hdg * 100.0).round() as u16,
                })]
            }
            251 => {
                let flow = v.flow_ned(&self.flow);
                vec![
                    named_value(ms, "ENERGY", v.energy),
                    named_value(ms, "FLOW_N", flow.north),
                    named_value(ms, "FLOW_E", flow.east),
                    named_value(ms, "SP_LAG", self.last_lag_s),
                ]
            }
            85 => {
                let u = f.model_velocity_to_ned(v.thrust());
                vec![MavMessage::POSITION_TARGET_LOCAL_NED(
                    POSITION_TARGET_LOCAL_NED_DATA {
                        time_boot_ms: ms,
                        vx: u.north as f32,
                        vy: u.east as f32,
                        type_mask: PositionTargetTypemask::from_bits_truncate(VELOCITY_ONLY),
                        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
                        ..Default::default()
                    },
                )]
            }
            _ => vec![],
        }
    }

    fn param_value(&self, i: usize) -> MavMessage {
        let value = match VEHICLE_PARAMS[i] {
            "GUID_TIMEOUT" => self.v.timeout_us as f64 * 1e-6,
            "SIM_SPEEDUP" => self.cfg.vehicle.speedup,
            _ => self.v.umax * self.cfg.frames.speed_scale(),
        };
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value as f32,
            param_count: VEHICLE_PARAMS.len() as u16,
            param_index: i as u16,
            param_id: VEHICLE_PARAMS[i].into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    }

    fn heartbeat(&self) -> MavMessage {
        let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if self.v.armed {
            base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        if self.v.mode == crate::physics::MODE_GUIDED {
            base |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
        }
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: self.v.mode,
            mavtype: MavType::MAV_TYPE_SURFACE_BOAT,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: base,
            system_status: if self.v.armed {
                MavState::MAV_STATE_ACTIVE
            } else {
                MavState::MAV_STATE_STANDBY
            },
            mavlink_version: 3,
        })
    }

    /// Advances vehicle time to `target_us` in physics steps, sending what falls due.
    async fn advance(&mut self, target_us: u64) {
        let h = (self.cfg.vehicle.physics_step_s * 1e6).round() as u64;
        while self.v.tau_us + h <= target_us {
            self.release_held().await;
            let t = self.v.model_time();
            let span = h as f64 * 1e-6 / self.cfg.frames.time_scale_s;
            if let Err(e) = self.flow.cover(t, t + span) {
                // No current to drift in: the vehicle holds still and says why, once.
                self.v.tau_us += h;
                if !std::mem::replace(&mut self.data_ended, true) {
                    tracing::error!(tau = self.v.tau_s(), error = %e, "the current's data ended");
                    let m = statustext(
                        MavSeverity::MAV_SEVERITY_ERROR,
                        "current data ended: vehicle stopped",
                    );
                    self.send_all(&m).await;
                }
                continue;
            }
            if self.v.step(&self.flow, h) {
                self.report.setpoint_timeouts += 1;
                tracing::warn!(tau = self.v.tau_s(), "setpoint timeout");
                let m = statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "setpoint timeout: thrust stopped",
                );
                self.send_all(&m).await;
            }
            let due: Vec<u32> = self
                .next_due_us
                .iter()
                .filter(|(_, &t)| t <= self.v.tau_us)
                .map(|(&id, _)| id)
                .collect();
            for id in due {
                if let Some(Some(iv)) = self.intervals_us.get(&id).copied() {
                    // Next multiple of the interval after now.
                    self.next_due_us.insert(id, (self.v.tau_us / iv + 1) * iv);
                } else {
                    self.next_due_us.remove(&id);
                    continue;
                }
                for m in self.telemetry(id) {
                    self.send_all(&m).await;
                }
            }
        }
    }

    fn set_interval(&mut self, id: u32, iv: Option<u64>) {
        self.intervals_us.insert(id, iv);
        match iv {
            Some(iv) => {
                self.next_due_us.insert(id, (self.v.tau_us / iv + 1) * iv);
            }
            None => {
                self.next_due_us.remove(&id);
            }
        }
    }

    async fn on_datagram(&mut self, link: usize, bytes: &[u8]) {
        let frames = decode(bytes, &mut self.stats);
        for f in frames {
            self.report.frames_in += 1;
            self.log(&f.raw);
            if !(f.sys() == self.sys && f.comp() == COMP) {
                self.routes.learn(link, f.sys(), f.comp());
            }
            for to in self.routes.forward_to(link, &f.msg, self.links.len()) {
                self.report.forwarded += 1;
                self.send_raw(to, &f.raw).await;
            }
            if is_for(&f.msg, self.sys, COMP) {
                self.handle(link, &f).await;
            }
        }
    }

    async fn ack(&mut self, link: usize, to: (u8, u8), command: MavCmd, result: MavResult) {
        self.send_to(link, &command_ack(to, command, result)).await;
    }

    async fn set_mode(&mut self, link: usize, mode: u32) -> MavResult {
        if self.v.set_mode(mode) {
            let text = format!("mode {}", mode_name(mode));
            tracing::info!(mode = mode_name(mode), "mode change");
            self.send_all(&statustext(MavSeverity::MAV_SEVERITY_INFO, &text))
                .await;
            self.send_to(link, &self.heartbeat()).await;
            MavResult::MAV_RESULT_ACCEPTED
        } else {
            self.send_to(
                link,
                &statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("unsupported mode {mode}"),
                ),
            )
            .await;
            MavResult::MAV_RESULT_DENIED
        }
    }

    // SET_MODE is deprecated but still what pymavlink's set_mode() and MAVProxy send.
    #[allow(deprecated)]
    async fn handle(&mut self, link: usize, f: &Frame) {
        let from = (f.sys(), f.comp());
        match &f.msg {
            MavMessage::SET_MODE(m) if m.target_system == self.sys => {
                let r = self.set_mode(link, m.custom_mode).await;
                self.ack(link, from, MavCmd::MAV_CMD_DO_SET_MODE, r).await;
            }
            MavMessage::COMMAND_LONG(c) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                self.command(link, from, c.command, p, c.target_component)
                    .await;
            }
            MavMessage::COMMAND_INT(c) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ];
                self.command(link, from, c.command, p, c.target_component)
                    .await;
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => self.on_setpoint(s).await,
            MavMessage::PARAM_REQUEST_LIST(_) => {
                for i in 0..VEHICLE_PARAMS.len() {
                    self.send_to(link, &self.param_value(i)).await;
                }
            }
            MavMessage::PARAM_REQUEST_READ(r) => {
                let name = text_of(&r.param_id[..]);
                let i = if r.param_index >= 0 {
                    Some(r.param_index as usize).filter(|&i| i < VEHICLE_PARAMS.len())
                } else {
                    VEHICLE_PARAMS.iter().position(|&p| p == name)
                };
                if let Some(i) = i {
                    self.send_to(link, &self.param_value(i)).await;
                }
            }
            MavMessage::PARAM_SET(s) => {
                let name = text_of(&s.param_id[..]);
                let Some(i) = VEHICLE_PARAMS.iter().position(|&p| p == name) else {
                    return;
                };
                let v = s.param_value as f64;
                let refusal = match name.as_str() {
                    "GUID_TIMEOUT" if v.is_finite() && v > 0.0 && v <= 3600.0 => {
                        self.v.timeout_us = (v * 1e6).round() as u64;
                        None
                    }
                    "GUID_TIMEOUT" => Some("GUID_TIMEOUT must be in (0, 3600] s".to_string()),
                    other => Some(format!("{other} is read-only")),
                };
                if let Some(why) = refusal {
                    self.send_to(link, &statustext(MavSeverity::MAV_SEVERITY_WARNING, &why))
                        .await;
                }
                self.send_to(link, &self.param_value(i)).await;
            }
            _ => {}
        }
    }

    async fn on_setpoint(&mut self, s: &SET_POSITION_TARGET_LOCAL_NED_DATA) {
        if s.coordinate_frame != MavFrame::MAV_FRAME_LOCAL_NED
            || !is_velocity_only(s.type_mask.bits())
        {
            self.report.setpoints_ignored += 1;
            return;
        }
        let v = Ned {
            north: s.vx as f64,
            east: s.vy as f64,
        };
        match self.v.offer_setpoint(v) {
            SetpointOutcome::Applied => {
                self.report.setpoints_applied += 1;
                if self.last_planned_ms != Some(s.time_boot_ms) {
                    self.last_planned_ms = Some(s.time_boot_ms);
                    let lag = self.v.tau_s() - s.time_boot_ms as f64 * 1e-3;
                    self.last_lag_s = lag;
                    self.report.max_setpoint_lag_s = self.report.max_setpoint_lag_s.max(lag);
                    if lag > self.late_after_s {
                        self.report.late_setpoints += 1;
                    }
                }
            }
            SetpointOutcome::NotFinite => self.report.setpoints_not_finite += 1,
            SetpointOutcome::NotGuided => self.report.setpoints_ignored += 1,
        }
    }

    async fn command(
        &mut self,
        link: usize,
        from: (u8, u8),
        cmd: MavCmd,
        p: [f32; 7],
        target_comp: u8,
    ) {
        use MavCmd::*;
        let r = match cmd {
            MAV_CMD_DO_SET_MODE => {
                if p[0] as u32 & MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as u32 == 0 {
                    MavResult::MAV_RESULT_DENIED
                } else {
                    self.set_mode(link, p[1] as u32).await
                }
            }
            MAV_CMD_COMPONENT_ARM_DISARM => {
                let arm = p[0] == 1.0;
                if p[0] != 0.0 && p[0] != 1.0 {
                    MavResult::MAV_RESULT_DENIED
                } else {
                    self.v.set_armed(arm);
                    let text = if arm { "armed" } else { "disarmed" };
                    tracing::info!(armed = arm, "arming");
                    self.send_all(&statustext(MavSeverity::MAV_SEVERITY_INFO, text))
                        .await;
                    self.send_to(link, &self.heartbeat()).await;
                    MavResult::MAV_RESULT_ACCEPTED
                }
            }
            MAV_CMD_SET_MESSAGE_INTERVAL => {
                let id = p[0] as u32;
                match self.default_interval(id) {
                    None => MavResult::MAV_RESULT_DENIED,
                    Some(default) => {
                        let iv = match p[1] {
                            -1.0 => None,
                            0.0 => Some(default),
                            x if x.is_finite() && x >= 1000.0 => Some(x.round() as u64),
                            _ => {
                                return self
                                    .ack(link, from, cmd, MavResult::MAV_RESULT_DENIED)
                                    .await
                            }
                        };
                        self.set_interval(id, iv);
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                }
            }
            MAV_CMD_REQUEST_MESSAGE => {
                let msgs = self.telemetry(p[0] as u32);
                if msgs.is_empty() {
                    MavResult::MAV_RESULT_DENIED
                } else {
                    for m in msgs {
                        self.send_to(link, &m).await;
                    }
                    MavResult::MAV_RESULT_ACCEPTED
                }
            }
            // The guidance's commands, when broadcast to the system: the guidance answers.
            MAV_CMD_MISSION_START | MAV_CMD_DO_REPOSITION if target_comp == 0 => return,
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        };
        self.ack(link, from, cmd, r).await;
    }
}

/// Runs the vehicle until `shutdown` resolves; returns its counters.
pub async fn run<F: FlowField + Sync + Clone>(
    flow: &F,
    cfg: &Config,
    links: Links,
    tlog: Option<TlogWriter>,
    options: RunOptions,
    shutdown: impl Future<Output = ()>,
) -> VehicleReport {
    let mut all: Vec<Arc<UdpLink>> = links.gcs.into_iter().map(Arc::new).collect();
    let companion = links.companion.map(|c| {
        all.push(Arc::new(c));
        all.len() - 1
    });
    let (tx, mut rx) = mpsc::channel::<(usize, Vec<u8>)>(4096);
    let mut readers = Vec::new();
    for (i, l) in all.iter().enumerate() {
        let (l, tx) = (l.clone(), tx.clone());
        readers.push(tokio::spawn(async move {
            let mut buf = vec![0u8; 65_536];
            loop {
                match l.recv(&mut buf).await {
                    Ok(n) => {
                        if tx.send((i, buf[..n].to_vec())).await.is_err() {
                            break;
                        }
                    }
                    Err(e) => {
                        tracing::error!(link = %l.endpoint, error = %e, "receive failed");
                        tokio::time::sleep(Duration::from_millis(50)).await;
                    }
                }
            }
        }));
    }
    drop(tx);
    let v = Vehicle::new(
        cfg.frames.clone(),
        cfg.umax,
        cfg.vehicle.setpoint_timeout_s,
        cfg.start,
    );
    let mut node = Node {
        flow: flow.clone(),
        data_ended: false,
        cfg,
        v,
        id: Identity::new(options.sys, COMP),
        sys: options.sys,
        routes: Routes::default(),
        links: all,
        intervals_us: BTreeMap::new(),
        next_due_us: BTreeMap::new(),
        tlog,
        start_unix_us: unix_us(),
        stats: DecodeStats::default(),
        report: VehicleReport::default(),
        last_planned_ms: None,
        last_lag_s: 0.0,
        late_after_s: options.late_after_s,
        companion,
        faults: options
            .faults
            .any()
            .then(|| Faults::new(options.faults.clone())),
        held: BTreeMap::new(),
        held_seq: 0,
    };
    for &(id, _) in STREAMS {
        let iv = node.default_interval(id);
        node.set_interval(id, iv);
    }
    // Boot: everything due at time 0 goes out at once.
    for &(id, _) in STREAMS {
        node.next_due_us.insert(id, 0);
    }
    let speedup = cfg.vehicle.speedup;
    let h_us = (cfg.vehicle.physics_step_s * 1e6).round() as u64;
    let max_catch_up_us = MAX_CATCH_UP_STEPS * h_us;
    let wall0 = Instant::now();
    // Vehicle time given up because the host fell behind (µs).
    let mut slipped_us: u64 = 0;
    let mut tick = tokio::time::interval(Duration::from_millis(1));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    tokio::pin!(shutdown);
    tracing::info!(speedup, links = node.links.len(), "vehicle running");
    loop {
        tokio::select! {
            // Frames first: whatever has arrived is applied before vehicle time moves on.
            biased;
            _ = &mut shutdown => break,
            Some((link, bytes)) = rx.recv() => node.receive(link, bytes).await,
            _ = tick.tick() => {
                while let Ok((link, bytes)) = rx.try_recv() {
                    node.receive(link, bytes).await;
                }
                let mut target = (wall0.elapsed().as_secs_f64() * speedup * 1e6) as u64 - slipped_us;
                if target > node.v.tau_us + max_catch_up_us {
                    // Fell behind (host busy): slow vehicle time down rather than race ahead of
                    // the companion, as a lock-stepped SITL would; the slip is reported.
                    let behind = target - node.v.tau_us - max_catch_up_us;
                    slipped_us += behind;
                    target -= behind;
                }
                node.advance(target).await;
            }
        }
    }
    for r in readers {
        r.abort();
    }
    if let Some(t) = node.tlog.as_mut() {
        if let Err(e) = t.flush() {
            tracing::error!(error = %e, "tlog flush failed");
        }
    }
    node.report.tau_s = node.v.tau_s();
    node.report.slipped_s = slipped_us as f64 * 1e-6;
    node.report.energy = node.v.energy;
    node.report.frames_dropped = node.stats.dropped();
    node.report.faults = node.faults.as_ref().map(|f| f.counts).unwrap_or_default();
    tracing::info!(report = ?node.report, "vehicle stopped");
    node.report
}

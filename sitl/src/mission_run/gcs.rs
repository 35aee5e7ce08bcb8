//! The runner's ground-station role (system 255, component 190, as QGroundControl and
//! MAVProxy are): the messages it sends, built once here and used by the test benches too
//! ([`Command`], [`mission_count`]); and its client over UDP (`Gcs`): it waits for the
//! heartbeats, uploads the mission to the vehicle (the mission protocol with a resend after
//! each second of silence), sets the pilot's mode, arms, and watches the mission for its
//! duration of vehicle time, noting what a ground station shows (STATUSTEXT,
//! MISSION_ITEM_REACHED, MISSION_CURRENT).
//!
//! Commands are COMMAND_LONG answered by COMMAND_ACK, sent again (up to 5 times) after a
//! second without an answer. Modes are ArduPilot Rover's custom mode numbers, sent with
//! MAV_MODE_FLAG_CUSTOM_MODE_ENABLED as ArduPilot's ground stations do. With the vehicle's
//! signing key every frame sent is signed (link id 0). Timeouts are wall time; the vehicle's
//! time is read from its position reports (`vehicle_ms`).

use std::time::Duration;

use flowguide_config::Config;
use flowguide_guidance::ids::GUIDANCE_COMP;
use flowguide_io::clock::unix_us;
use flowguide_mavlink::codec::{decode, DecodeStats, Frame};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::{command_long, text_of, Identity};
use flowguide_mavlink::signing::{sign, timestamp_from_unix_us, Key, SigningState};
use flowguide_mavlink::udp::UdpLink;
use flowguide_vehicle::autopilot as node;
use serde::Serialize;
use tokio::sync::mpsc;

use super::file::MissionFile;
use super::{io, Pilot, RunError};

/// Ground-station identity of the runner.
pub const GCS_SYS: u8 = 255;
pub const GCS_COMP: u8 = 190;

/// A COMMAND_LONG of a ground station: the command and its seven parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub cmd: MavCmd,
    pub params: [f32; 7],
}

impl Command {
    /// MAV_CMD_DO_SET_MODE to the custom (Rover) mode `mode`, with
    /// MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.
    pub fn set_mode(mode: u32) -> Self {
        let custom = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
        Command {
            cmd: MavCmd::MAV_CMD_DO_SET_MODE,
            params: [custom, mode as f32, 0., 0., 0., 0., 0.],
        }
    }

    /// MAV_CMD_COMPONENT_ARM_DISARM: arm.
    pub fn arm() -> Self {
        Command {
            cmd: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            params: [1., 0., 0., 0., 0., 0., 0.],
        }
    }

    /// The COMMAND_LONG to `target` (system, component).
    pub fn to(self, target: (u8, u8)) -> MavMessage {
        command_long(target, self.cmd, self.params)
    }
}

/// MISSION_COUNT: a mission (MAV_MISSION_TYPE_MISSION) of `count` items for `target`.
pub fn mission_count(target: (u8, u8), count: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count,
        target_system: target.0,
        target_component: target.1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

/// A MISSION_CURRENT as heard by the runner's ground station.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MissionProgress {
    /// The current item.
    pub seq: u16,
    /// Items in the mission.
    pub total: u16,
    /// MAV_MISSION_STATE: 1 not started, 2 active, 3 paused, 4 complete.
    pub state: u8,
}

/// The vehicle time (ms) a frame tells: LOCAL_POSITION_NED's, or with inexact fixes (when
/// position reports are sparse) the TRUE_VE value's that goes with every named-value report.
fn vehicle_ms(f: &Frame) -> Option<u32> {
    if f.comp() != node::COMP {
        return None;
    }
    match &f.msg {
        MavMessage::LOCAL_POSITION_NED(p) => Some(p.time_boot_ms),
        MavMessage::NAMED_VALUE_FLOAT(v) if text_of(&v.name[..]) == "TRUE_VE" => {
            Some(v.time_boot_ms)
        }
        _ => None,
    }
}

/// The runner's ground station on its UDP link, and what it heard.
pub(super) struct Gcs {
    link: std::sync::Arc<UdpLink>,
    rx: mpsc::Receiver<Frame>,
    id: Identity,
    /// With the vehicle's key: every frame sent is signed (link id 0).
    signing: Option<(Key, SigningState)>,
    /// (item seq, vehicle time s) of each MISSION_ITEM_REACHED heard.
    pub(super) reached: Vec<(u16, f64)>,
    /// The vehicle's last MISSION_CURRENT heard.
    pub(super) current: Option<MissionProgress>,
    pub(super) statustext: Vec<String>,
    /// The vehicle time last reported (s).
    tau_s: f64,
}

impl Gcs {
    /// The ground station on `link`, signing with `key` if given; the task reading the link
    /// (abort it when done).
    pub(super) fn start(link: UdpLink, key: Option<Key>) -> (Self, tokio::task::JoinHandle<()>) {
        let link = std::sync::Arc::new(link);
        let (tx, rx) = mpsc::channel(8192);
        let reader = {
            let link = link.clone();
            tokio::spawn(async move {
                let mut buf = vec![0u8; 65_536];
                let mut st = DecodeStats::default();
                while let Ok(n) = link.recv(&mut buf).await {
                    for f in decode(&buf[..n], &mut st) {
                        if tx.send(f).await.is_err() {
                            return;
                        }
                    }
                }
            })
        };
        let gcs = Gcs {
            link,
            rx,
            id: Identity::new(GCS_SYS, GCS_COMP),
            signing: key.map(|k| (k, SigningState::default())),
            reached: Vec::new(),
            current: None,
            statustext: Vec::new(),
            tau_s: 0.0,
        };
        (gcs, reader)
    }

    async fn send(&mut self, msg: &MavMessage) -> Result<(), RunError> {
        let mut b = self.id.frame(msg);
        if let Some((key, st)) = self.signing.as_mut() {
            let ts = st.next_outgoing(timestamp_from_unix_us(unix_us()));
            sign(&mut b, key, 0, ts);
        }
        self.link.send(&b).await.map_err(io("runner link"))?;
        Ok(())
    }

    fn note(&mut self, f: &Frame) {
        match &f.msg {
            MavMessage::STATUSTEXT(s) => {
                let t = format!("[{}:{}] {}", f.sys(), f.comp(), text_of(&s.text[..]));
                tracing::info!(text = %t, "statustext");
                self.statustext.push(t);
            }
            // From the vehicle in AUTO, from the guidance flying the vehicle's mission in GUIDED.
            MavMessage::MISSION_ITEM_REACHED(r) if f.sys() == node::SYS => {
                self.reached.push((r.seq, self.tau_s))
            }
            MavMessage::MISSION_CURRENT(c) if f.sys() == node::SYS && f.comp() == node::COMP => {
                self.current = Some(MissionProgress {
                    seq: c.seq,
                    total: c.total,
                    state: c.mission_state as u8,
                })
            }
            _ => {
                if let Some(ms) = vehicle_ms(f) {
                    self.tau_s = ms as f64 * 1e-3;
                }
            }
        }
    }

    /// The next frame satisfying `want`, within `timeout` (wall).
    async fn wait<T>(
        &mut self,
        timeout: Duration,
        what: &str,
        mut want: impl FnMut(&Frame) -> Option<T>,
    ) -> Result<T, RunError> {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let f = tokio::time::timeout_at(deadline, self.rx.recv())
                .await
                .map_err(|_| RunError::Protocol(format!("timed out waiting for {what}")))?
                .ok_or_else(|| RunError::Protocol("runner link closed".into()))?;
            self.note(&f);
            if let Some(t) = want(&f) {
                return Ok(t);
            }
        }
    }

    /// Sends `c` to component `comp` of the vehicle until it is acknowledged (5 tries, a second
    /// each); refused unless ACCEPTED.
    async fn command(&mut self, comp: u8, c: Command) -> Result<(), RunError> {
        let cmd = c.cmd;
        for _attempt in 0..5 {
            self.send(&c.to((1, comp))).await?;
            let r = self
                .wait(Duration::from_secs(1), "COMMAND_ACK", |f| match &f.msg {
                    MavMessage::COMMAND_ACK(a) if a.command == cmd && f.comp() == comp => {
                        Some(a.result)
                    }
                    _ => None,
                })
                .await;
            match r {
                Ok(MavResult::MAV_RESULT_ACCEPTED) => return Ok(()),
                Ok(other) => return Err(RunError::Protocol(format!("{cmd:?} answered {other:?}"))),
                Err(_) => continue,
            }
        }
        Err(RunError::Protocol(format!(
            "{cmd:?} was never acknowledged"
        )))
    }

    /// Uploads `items` to the component they are addressed to. A lost message is sent again
    /// after a second of silence (MISSION_COUNT, or the item last sent), as a ground station
    /// does. The vehicle asks with MISSION_REQUEST, the guidance with MISSION_REQUEST_INT.
    async fn upload(&mut self, items: &[MISSION_ITEM_INT_DATA]) -> Result<(), RunError> {
        const RESENDS: u32 = 10;
        let comp = items.first().map_or(GUIDANCE_COMP, |i| i.target_component);
        let mut last = mission_count((1, comp), items.len() as u16);
        let mut silent = 0;
        self.send(&last).await?;
        loop {
            enum Next {
                Item(u16),
                Ack(MavMissionResult),
            }
            let n = self
                .wait(Duration::from_secs(1), "the mission upload", |f| {
                    match &f.msg {
                        MavMessage::MISSION_REQUEST_INT(r) if f.comp() == comp => {
                            Some(Next::Item(r.seq))
                        }
                        #[allow(deprecated)]
                        MavMessage::MISSION_REQUEST(r) if f.comp() == comp => {
                            Some(Next::Item(r.seq))
                        }
                        MavMessage::MISSION_ACK(a) if f.comp() == comp => {
                            Some(Next::Ack(a.mavtype))
                        }
                        _ => None,
                    }
                })
                .await;
            let n = match n {
                Ok(n) => n,
                Err(e) if silent >= RESENDS => return Err(e),
                Err(_) => {
                    silent += 1;
                    self.send(&last).await?;
                    continue;
                }
            };
            silent = 0;
            match n {
                Next::Item(seq) => {
                    let it = items.get(seq as usize).ok_or_else(|| {
                        RunError::Protocol(format!("component {comp} asked for item {seq}"))
                    })?;
                    last = MavMessage::MISSION_ITEM_INT(it.clone());
                    self.send(&last).await?;
                }
                Next::Ack(MavMissionResult::MAV_MISSION_ACCEPTED) => return Ok(()),
                Next::Ack(r) => return Err(RunError::Protocol(format!("mission refused: {r:?}"))),
            }
        }
    }
}

/// The ground station's part: waits for the heartbeats, uploads the mission to the vehicle,
/// sets the pilot's mode, arms (and waits for the guidance to fly the mission it mirrored),
/// then watches for the mission's duration of vehicle time.
pub(super) async fn fly(
    gcs: &mut Gcs,
    cfg: &Config,
    mission: &MissionFile,
    progress: bool,
    pilot: Pilot,
    label: &str,
) -> Result<(), RunError> {
    let boot = Duration::from_secs(10);
    gcs.wait(boot, "the vehicle's heartbeat", |f| {
        matches!(f.msg, MavMessage::HEARTBEAT(_) if f.comp() == node::COMP).then_some(())
    })
    .await?;
    if pilot == Pilot::Guidance {
        gcs.wait(boot, "the guidance's heartbeat", |f| {
            matches!(f.msg, MavMessage::HEARTBEAT(_) if f.comp() == GUIDANCE_COMP).then_some(())
        })
        .await?;
    }
    gcs.upload(&mission.wire(cfg)).await?;
    gcs.command(node::COMP, Command::set_mode(pilot.mode()))
        .await?;
    gcs.command(node::COMP, Command::arm()).await?;
    if pilot == Pilot::Guidance {
        // The guidance reads the new plan from the vehicle, then streams: its first plan's
        // report (sent with every solve, so a lost one is made good by the next) starts the
        // clock. A lossy companion link can cost it several of the mirror's 1 s resends.
        gcs.wait(
            Duration::from_secs(60),
            "the guidance's first plan (it mirrors the vehicle's mission)",
            |f| match &f.msg {
                MavMessage::NAMED_VALUE_FLOAT(v)
                    if f.comp() == GUIDANCE_COMP && text_of(&v.name[..]) == "MPC_MS" =>
                {
                    Some(())
                }
                _ => None,
            },
        )
        .await?;
    }
    let start_s = gcs.tau_s;
    let span_s = cfg.frames.vehicle_time(cfg.frames.t0 + mission.duration);
    // One MPC step beyond the end, so the last tick's report and energy are in the log.
    let end_s = start_s + span_s + 2.0 * cfg.mpc.dt * cfg.frames.time_scale_s;
    let bar = if progress {
        indicatif::ProgressBar::new(span_s.ceil() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix}{bar:40} {pos}/{len} vehicle s  {msg}")
            .expect("valid template"),
    );
    bar.set_prefix(label.to_string());
    let wall_limit = Duration::from_secs_f64((span_s / cfg.vehicle.speedup) * 3.0 + 30.0);
    let mut last_msg = String::new();
    gcs.wait(wall_limit, "the end of the mission", |f| {
        if let MavMessage::NAMED_VALUE_FLOAT(v) = &f.msg {
            if text_of(&v.name[..]) == "GOAL_DIST" {
                last_msg = format!("goal {:.1} m", v.value);
            }
        }
        let tau = vehicle_ms(f)? as f64 * 1e-3;
        bar.set_position((tau - start_s).clamp(0.0, span_s) as u64);
        bar.set_message(last_msg.clone());
        (tau >= end_s).then_some(())
    })
    .await?;
    bar.finish_and_clear();
    Ok(())
}

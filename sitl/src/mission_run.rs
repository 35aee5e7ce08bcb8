//! One command, one whole SITL mission: the bundled vehicle, the guidance and a ground-station
//! role in one process, talking MAVLink over local UDP exactly as separate processes would.
//!
//! 1. The vehicle starts with its GCS links (the user's, default `udpout:127.0.0.1:14550`, so
//!    QGroundControl / MAVProxy / pymavlink can watch, plus the runner's own) and a companion
//!    link; the guidance connects to the companion link with a fresh state directory.
//! 2. The runner (system 255, component 190) waits for the heartbeats and flies the mission
//!    as a ground station does: it uploads it to the vehicle (component 1, home at item 0,
//!    the mission protocol with resends), sets its [`Pilot`]'s mode and arms. In GUIDED the
//!    guidance mirrors the vehicle's mission and flies it (the run's clock starts at its first
//!    plan); in AUTO (the baseline, no guidance started) the vehicle flies it by itself. Then
//!    it watches for `duration` model time units of vehicle time.
//! 3. It stops both, reads the vehicle's `.tlog` and scores the run exactly as
//!    `flowguide simulate` scores its own (see [`score`]), with each item's arrival; [`run`]
//!    runs `flowguide simulate` from the same start state and model time for the reference,
//!    and writes `summary.json`, `track.png`, `vehicle.tlog` and `guidance.tlog`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use flowguide_config::{Config, LoadedFlow};
use flowguide_core::flow::{Flow, FlowField, Perturbed, Vec2};
use flowguide_core::frames::Ned;
use flowguide_core::metrics::{metrics, Sample};
use flowguide_core::mpc::NoClock;
use flowguide_core::sim::{StepRecord, StepStatus, Summary};
use flowguide_core::validate::{check_min, InvalidField};
use flowguide_guidance::ids::{GUIDANCE_COMP, MODE_GUIDED};
use flowguide_guidance::store::Store;
use flowguide_guidance::{GuidanceStats, Signing, SigningSettings};
use flowguide_io::clock::unix_us;
use flowguide_mavlink::codec::{decode, DecodeStats, Frame};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::{command_long, text_of, Identity};
use flowguide_mavlink::signing::{sign, timestamp_from_unix_us, Key, SigningState};
use flowguide_mavlink::tlog::{self, TlogWriter};
use flowguide_mavlink::udp::{Endpoint, UdpLink};
use flowguide_plot::draw::trajectory_png;
use flowguide_vehicle::autopilot as node;
use flowguide_vehicle::faults::FaultSettings;
use flowguide_vehicle::modes::Mode;
use flowguide_vehicle::signing::SigningOptions;
use flowguide_vehicle::{Links, RunOptions, VehicleReport};
use serde::{Deserialize, Serialize};
use tokio::sync::{mpsc, watch};

/// Ground-station identity of the runner.
pub const GCS_SYS: u8 = 255;
pub const GCS_COMP: u8 = 190;
/// The vehicle's sequence number of a mission file's first item (item 0 is home).
const FIRST_SEQ: u16 = 1;

/// One mission item as written in a mission file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ItemSpec {
    /// `waypoint`, `loiter_time` or `loiter_unlim`.
    pub command: String,
    /// The point in the model frame `[x east, y north]` (model units) ...
    pub model: Option<Vec2>,
    /// ... or in LOCAL_NED metres `[north, east]` ...
    pub ned_m: Option<[f64; 2]>,
    /// ... or as `[lat, lon]` degrees.
    pub latlon: Option<[f64; 2]>,
    /// Acceptance radius (m); 0 or absent = the guidance's default.
    #[serde(default)]
    pub radius_m: f64,
    /// Station-keeping time of `loiter_time` (vehicle s).
    #[serde(default)]
    pub hold_s: f64,
}

/// A mission file (`config/missions/*.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionFile {
    /// Model time units to fly after MISSION_START.
    pub duration: f64,
    /// The items, in order.
    pub item: Vec<ItemSpec>,
}

impl MissionFile {
    /// Parses a mission TOML.
    pub fn from_toml_str(text: &str) -> Result<Self, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    /// Checks every item against the config's flow (its domain, its land); the error names
    /// the first bad field.
    pub fn validate(&self, cfg: &Config) -> Result<(), InvalidField> {
        let bad = |field: String, reason: &str| InvalidField {
            field,
            reason: reason.to_string(),
        };
        check_min("duration", self.duration, 0.0, true)?;
        let flow = cfg
            .load_flow()
            .map_err(|e| bad("flow.file".into(), &e.to_string()))?
            .flow;
        if self.item.is_empty() {
            return Err(bad("item".into(), "a mission needs at least one item"));
        }
        for (i, it) in self.item.iter().enumerate() {
            let f = |name: &str| format!("item[{i}].{name}");
            if !matches!(
                it.command.as_str(),
                "waypoint" | "loiter_time" | "loiter_unlim"
            ) {
                return Err(bad(
                    f("command"),
                    "must be waypoint, loiter_time or loiter_unlim",
                ));
            }
            let given = [it.model.is_some(), it.ned_m.is_some(), it.latlon.is_some()];
            if given.iter().filter(|&&g| g).count() != 1 {
                return Err(bad(f("model"), "give exactly one of model, ned_m, latlon"));
            }
            check_min(&f("radius_m"), it.radius_m, 0.0, false)?;
            check_min(&f("hold_s"), it.hold_s, 0.0, false)?;
            let p = self.target(i, cfg);
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(bad(f("model"), "the point is not finite"));
            }
            flowguide_config::flow::check_water(&flow, &f("model"), p)?;
        }
        Ok(())
    }

    /// Item `i`'s point in the model frame.
    pub fn target(&self, i: usize, cfg: &Config) -> Vec2 {
        let it = &self.item[i];
        let fr = &cfg.frames;
        if let Some(p) = it.model {
            p
        } else if let Some([n, e]) = it.ned_m {
            fr.ned_to_model(Ned { north: n, east: e })
        } else if let Some([lat, lon]) = it.latlon {
            fr.global_to_model(lat, lon)
        } else {
            [f64::NAN, f64::NAN]
        }
    }

    /// Item `i`'s acceptance radius (m): its `radius_m`, or the guidance's default.
    pub fn radius_m(&self, i: usize, cfg: &Config) -> f64 {
        match self.item[i].radius_m {
            r if r > 0.0 => r,
            _ => cfg.guidance.waypoint_radius_m,
        }
    }

    /// The mission as a ground station uploads it to the vehicle: home (`scenario.start`) at
    /// item 0, as ArduPilot stores it, then the file's items as MISSION_ITEM_INTs (local NED
    /// unless given as lat/lon) from 1.
    pub fn wire(&self, cfg: &Config) -> Vec<MISSION_ITEM_INT_DATA> {
        let (lat, lon) = cfg.frames.model_to_global(cfg.scenario.start);
        let home = MISSION_ITEM_INT_DATA {
            x: (lat * 1e7).round() as i32,
            y: (lon * 1e7).round() as i32,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            target_system: 1,
            target_component: node::COMP,
            frame: global_int_frame(),
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            current: 1,
            ..Default::default()
        };
        std::iter::once(home)
            .chain((0..self.item.len()).map(|i| MISSION_ITEM_INT_DATA {
                seq: FIRST_SEQ + i as u16,
                target_component: node::COMP,
                ..self.item_wire(i, cfg)
            }))
            .collect()
    }

    /// Item `i` as MISSION_ITEM_INT (local NED unless given as lat/lon).
    fn item_wire(&self, i: usize, cfg: &Config) -> MISSION_ITEM_INT_DATA {
        let it = &self.item[i];
        let command = match it.command.as_str() {
            "waypoint" => MavCmd::MAV_CMD_NAV_WAYPOINT,
            "loiter_time" => MavCmd::MAV_CMD_NAV_LOITER_TIME,
            _ => MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
        };
        let (frame, x, y) = match it.latlon {
            Some([lat, lon]) => (
                global_int_frame(),
                (lat * 1e7).round() as i32,
                (lon * 1e7).round() as i32,
            ),
            None => {
                let n = cfg.frames.model_to_ned(self.target(i, cfg));
                (
                    MavFrame::MAV_FRAME_LOCAL_NED,
                    (n.north * 1e4).round() as i32,
                    (n.east * 1e4).round() as i32,
                )
            }
        };
        MISSION_ITEM_INT_DATA {
            param1: if command == MavCmd::MAV_CMD_NAV_LOITER_TIME {
                it.hold_s as f32
            } else {
                0.0
            },
            param2: if command == MavCmd::MAV_CMD_NAV_WAYPOINT {
                it.radius_m as f32
            } else {
                0.0
            },
            x,
            y,
            command,
            target_system: 1,
            frame,
            autocontinue: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            ..Default::default()
        }
    }
}

#[allow(deprecated)]
fn global_int_frame() -> MavFrame {
    MavFrame::MAV_FRAME_GLOBAL_INT
}

/// How the runner is set up.
#[derive(Debug, Clone)]
pub struct RunnerOptions {
    /// Extra GCS links of the vehicle (default `udpout:127.0.0.1:14550`).
    pub gcs: Vec<Endpoint>,
    /// Output directory (tlogs, summary, PNG, the guidance's state).
    pub out_dir: PathBuf,
    /// Show a progress bar.
    pub progress: bool,
    /// Faults on the link between the vehicle and the guidance.
    pub faults: FaultSettings,
    /// The vehicle's signing ([`crate::args::vehicle_signing`]); with a key, the guidance and
    /// the runner's ground station sign on it too.
    pub signing: SigningOptions,
}

/// Who flies the mission: the autopilot alone (the baseline a user has without flowguide) or
/// the guidance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Pilot {
    /// The mission uploaded to the vehicle (component 1, home at item 0) as a ground station
    /// uploads it, the vehicle armed in AUTO: its own navigation, straight at each point at
    /// WP_SPEED, ignoring the current. No guidance runs.
    Auto,
    /// The same upload to the vehicle (component 1), the vehicle armed in GUIDED: the guidance
    /// mirrors the vehicle's mission (downloads it from component 1), flies it with velocity
    /// setpoints and keeps the vehicle's current item in step, as it does for any ground
    /// station's mission.
    Guidance,
}

impl Pilot {
    /// The name in tables and file names.
    pub fn name(self) -> &'static str {
        match self {
            Pilot::Auto => "auto",
            Pilot::Guidance => "guidance",
        }
    }

    /// The vehicle's mode while it flies.
    pub fn mode(self) -> u32 {
        match self {
            Pilot::Auto => Mode::Auto.number(),
            Pilot::Guidance => MODE_GUIDED,
        }
    }
}

/// Why a mission run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    #[error("mission run: {0}")]
    Protocol(String),
    #[error("{0}")]
    Other(String),
}

fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> RunError {
    let context = context.into();
    move |source| RunError::Io { context, source }
}

/// The scores of a flown mission, as `flowguide simulate` scores a run.
#[derive(Debug, Clone, Serialize)]
pub struct Score {
    /// Model time of the first step (with the guidance: the report the first setpoint was
    /// planned from; in AUTO: the first report after arming).
    pub t_start: f64,
    /// Position there.
    pub start: Vec2,
    pub summary: Summary,
    /// Each mission item's arrival, in turn (see [`score`]).
    pub arrivals: Vec<Arrival>,
}

/// Everything a mission run reports (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct MissionSummary {
    pub mission: Score,
    /// `flowguide simulate` from the same start state and model time (when every item has the
    /// same point, so that the two runs steer to the same goal).
    pub reference: Option<Summary>,
    /// `mission.j_total / reference.j_total`.
    pub j_total_ratio: Option<f64>,
    pub guidance: GuidanceStats,
    pub vehicle: VehicleReport,
    /// (the vehicle's item seq, home being 0; vehicle time s) of each MISSION_ITEM_REACHED
    /// heard, from the vehicle in AUTO or the guidance in GUIDED (one datagram each: a lossy
    /// link can lose one).
    pub reached: Vec<(u16, f64)>,
    /// The mission's progress as a ground station reads it: the last MISSION_CURRENT heard
    /// (sent once a second and on every change, so a lost one is made good by the next).
    pub mission_current: Option<MissionProgress>,
    pub statustext: Vec<String>,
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

/// Whether, and when, the boat reached a mission item's point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum Arrival {
    /// First within the item's acceptance radius `after_s` vehicle seconds after the start.
    Arrived { after_s: f64 },
    /// Never within it before the run's end; the closest it came (m).
    NotArrived { closest_m: f64 },
}

impl Arrival {
    /// Whether the boat got there.
    pub fn arrived(&self) -> bool {
        matches!(self, Arrival::Arrived { .. })
    }
}

/// The arrivals at `targets` (model) in turn, within `radii_m`, on the track `pos` (model,
/// by vehicle ms) from `from_ms` to `to_ms`: item `k` counts from the report where item `k - 1`
/// was reached (where its search began, if it never was).
fn arrivals(
    pos: &BTreeMap<u32, Vec2>,
    (from_ms, to_ms): (u32, u32),
    targets: &[Vec2],
    radii_m: &[f64],
    len_scale_m: f64,
) -> Vec<Arrival> {
    let mut since = from_ms;
    targets
        .iter()
        .zip(radii_m)
        .map(|(g, &r)| {
            let mut closest_m = f64::INFINITY;
            for (&ms, p) in pos.range(since..=to_ms) {
                let d = len_scale_m * (p[0] - g[0]).hypot(p[1] - g[1]);
                if d <= r {
                    since = ms;
                    return Arrival::Arrived {
                        after_s: (ms - from_ms) as f64 * 1e-3,
                    };
                }
                closest_m = closest_m.min(d);
            }
            Arrival::NotArrived { closest_m }
        })
        .collect()
}

/// Scores a run from the vehicle's tlog: the tick states `x_m` (LOCAL_POSITION_NED at the vehicle
/// times `tau_0 + m dt T_s`; with inexact fixes, `[vehicle.sensing]`, the vehicle's true position
/// and velocity from its TRUE_N / TRUE_E / TRUE_VN / TRUE_VE values), the thrust `u_m`, the goal
/// in force (the pilot's MISSION_CURRENT as the vehicle saw it), and each step's energy from the
/// vehicle's own ENERGY integral (its increment over the step), summed by [`metrics`] as
/// `flowguide simulate` sums its own. With the guidance, `tau_0` is the report the first setpoint
/// was planned from and `u_m` that setpoint; in AUTO, `tau_0` is the first report after the
/// vehicle acknowledged arming and `u_m` the velocity over the ground minus the current. Arrivals
/// are the first reports within each item's radius ([`MissionFile::radius_m`]), counted from
/// `tau_0`. `truth` is the current the vehicle drifted in ([`load_plant`], loaded once for the
/// run).
pub fn score(
    cfg: &Config,
    flow: &Flow,
    truth: &Perturbed<Flow>,
    mission: &MissionFile,
    frames: &[(u64, Frame)],
    pilot: Pilot,
) -> Result<(Score, Vec<StepRecord>), RunError> {
    let fr = &cfg.frames;
    let duration = mission.duration;
    let targets: Vec<Vec2> = (0..mission.item.len())
        .map(|i| mission.target(i, cfg))
        .collect();
    // The vehicle drifted in the truth; the guidance planned in the forecast `flow`.
    let mut truth = truth.clone();
    let mut forecast = cfg.plant_flow.is_some().then(|| flow.clone());
    // The guidance's correction estimate as it reported it: [north, east] m/s.
    let mut correction: BTreeMap<u32, [f64; 2]> = BTreeMap::new();
    let mut pos: BTreeMap<u32, Vec2> = BTreeMap::new();
    let mut vel: BTreeMap<u32, Vec2> = BTreeMap::new();
    let mut energy: BTreeMap<u32, f64> = BTreeMap::new();
    let mut setpoints: BTreeMap<u32, Vec2> = BTreeMap::new();
    let mut goal_at: BTreeMap<u32, usize> = BTreeMap::new();
    let mut current = 0usize;
    let mut last_ms = 0u32;
    let (mut arm_acked, mut armed_ms) = (false, None);
    // With inexact fixes the position reports are what the guidance saw, not where the
    // vehicle was: the track is the vehicle's TRUE_* values.
    let from_truth = !cfg.vehicle.sensing.exact();
    let mut true_state: BTreeMap<u32, [f64; 4]> = BTreeMap::new();
    for (_, f) in frames {
        let vehicle = f.sys() == node::SYS && f.comp() == node::COMP;
        // A state of the track: (ms, position NED m, velocity over the ground NED m/s).
        let state = match &f.msg {
            MavMessage::LOCAL_POSITION_NED(p) if vehicle && !from_truth => Some((
                p.time_boot_ms,
                [p.x as f64, p.y as f64, p.vx as f64, p.vy as f64],
            )),
            MavMessage::NAMED_VALUE_FLOAT(v) if vehicle && from_truth => {
                let slot = match text_of(&v.name[..]).as_str() {
                    "TRUE_N" => Some(0),
                    "TRUE_E" => Some(1),
                    "TRUE_VN" => Some(2),
                    "TRUE_VE" => Some(3),
                    _ => None,
                };
                slot.and_then(|k| {
                    let s = true_state.entry(v.time_boot_ms).or_insert([f64::NAN; 4]);
                    s[k] = v.value as f64;
                    s.iter()
                        .all(|x| !x.is_nan())
                        .then_some((v.time_boot_ms, *s))
                })
            }
            _ => None,
        };
        if let Some((ms, [n, e, vn, ve])) = state {
            pos.insert(ms, fr.ned_to_model(Ned { north: n, east: e }));
            vel.insert(
                ms,
                fr.ned_velocity_to_model(Ned {
                    north: vn,
                    east: ve,
                }),
            );
            goal_at.insert(ms, current);
            last_ms = ms;
            if arm_acked && armed_ms.is_none() {
                armed_ms = Some(ms);
            }
        }
        match &f.msg {
            MavMessage::COMMAND_ACK(a)
                if vehicle
                    && a.command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM
                    && a.result == MavResult::MAV_RESULT_ACCEPTED =>
            {
                arm_acked = true;
            }
            MavMessage::NAMED_VALUE_FLOAT(v) if vehicle && text_of(&v.name[..]) == "ENERGY" => {
                energy.insert(v.time_boot_ms, v.value as f64);
            }
            MavMessage::MISSION_CURRENT(c) if vehicle => {
                current = c.seq.saturating_sub(FIRST_SEQ) as usize;
                goal_at.insert(last_ms, current);
            }
            MavMessage::NAMED_VALUE_FLOAT(v)
                if f.comp() == GUIDANCE_COMP && text_of(&v.name[..]).starts_with("CORR_") =>
            {
                let c = correction.entry(v.time_boot_ms).or_insert([f64::NAN; 2]);
                match text_of(&v.name[..]).as_str() {
                    "CORR_N" => c[0] = v.value as f64,
                    "CORR_E" => c[1] = v.value as f64,
                    _ => {}
                }
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) if f.comp() == GUIDANCE_COMP => {
                let u = fr.ned_velocity_to_model(Ned {
                    north: s.vx as f64,
                    east: s.vy as f64,
                });
                setpoints.entry(s.time_boot_ms).or_insert(u);
            }
            _ => {}
        }
    }
    let tau0_ms = match pilot {
        Pilot::Guidance => setpoints
            .iter()
            .find(|(_, u)| u[0] != 0.0 || u[1] != 0.0)
            .map(|(&ms, _)| ms)
            .ok_or_else(|| RunError::Protocol("the vehicle received no setpoint".into()))?,
        Pilot::Auto => armed_ms.ok_or_else(|| {
            RunError::Protocol("the vehicle never reported a position after arming".into())
        })?,
    };
    let step_ms = (cfg.mpc.dt * fr.time_scale_s * 1e3).round() as u32;
    let m_total = (duration / cfg.mpc.dt).round() as usize;
    let at = |map: &BTreeMap<u32, Vec2>, ms: u32| -> Option<Vec2> {
        if let Some(p) = map.get(&ms) {
            return Some(*p);
        }
        let (&a, pa) = map.range(..ms).next_back()?;
        let (&b, pb) = map.range(ms..).next()?;
        let w = (ms - a) as f64 / (b - a) as f64;
        Some([pa[0] + w * (pb[0] - pa[0]), pa[1] + w * (pb[1] - pa[1])])
    };
    let scalar = |map: &BTreeMap<u32, f64>, ms: u32| -> Option<f64> {
        let (&a, &va) = map.range(..=ms).next_back()?;
        let Some((&b, &vb)) = map.range(ms..).next() else {
            return (a == ms).then_some(va);
        };
        if a == b {
            return Some(va);
        }
        Some(va + (ms - a) as f64 / (b - a) as f64 * (vb - va))
    };
    let end_ms = tau0_ms + m_total as u32 * step_ms;
    let short = || RunError::Protocol("the vehicle's log ends before the mission's end".into());
    // The ENERGY integral at `ms`: zero before its first report, none after its last.
    let energy_at = |ms: u32| {
        scalar(&energy, ms)
            .or_else(|| energy.range(ms..).next().map(|_| 0.0))
            .ok_or_else(short)
    };
    let goal_in_force = |ms: u32| {
        let item = goal_at
            .range(..=ms)
            .next_back()
            .map(|(_, &c)| c)
            .unwrap_or(0);
        targets[item.min(targets.len() - 1)]
    };
    let mut records = Vec::with_capacity(m_total);
    let mut samples = Vec::with_capacity(m_total);
    let mut u_held = [0.0, 0.0];
    let mut e_prev = energy_at(tau0_ms)?;
    for m in 0..m_total {
        let ms = tau0_ms + m as u32 * step_ms;
        let x = at(&pos, ms).ok_or_else(short)?;
        if let Some(u) = setpoints.get(&ms) {
            u_held = *u;
        }
        let t = fr.model_time(ms as f64 * 1e-3);
        let v = match truth.cover(t, t) {
            Ok(()) => truth.velocity(x, t),
            Err(_) => [f64::NAN; 2],
        };
        let fv = forecast.as_mut().map(|f| match f.cover(t, t) {
            Ok(()) => f.velocity(x, t),
            Err(_) => [f64::NAN; 2],
        });
        let corr = correction.range(..=ms).next_back().map(|(_, c)| {
            fr.ned_velocity_to_model(Ned {
                north: c[0],
                east: c[1],
            })
        });
        let u = match pilot {
            Pilot::Guidance => u_held,
            Pilot::Auto => {
                let g = at(&vel, ms).ok_or_else(short)?;
                [g[0] - v[0], g[1] - v[1]]
            }
        };
        let e_next = energy_at(ms + step_ms)?;
        samples.push(Sample {
            x,
            goal: goal_in_force(ms),
            u,
            energy: e_next - e_prev,
        });
        e_prev = e_next;
        records.push(StepRecord {
            t,
            x: x[0],
            y: x[1],
            ux: u[0],
            uy: u[1],
            vx: v[0],
            vy: v[1],
            forecast: fv,
            correction: corr,
            iterations: 0,
            solve_ms: 0.0,
            status: StepStatus::Mavlink,
            predicted: None,
            predicted_controls: None,
        });
    }
    let final_state = at(&pos, end_ms).ok_or_else(short)?;
    let met = metrics(&samples, final_state, goal_in_force(end_ms), &cfg.mpc);
    let start = at(&pos, tau0_ms).ok_or_else(short)?;
    let summary = Summary::of_metrics(&met, m_total, final_state);
    let radii: Vec<f64> = (0..targets.len())
        .map(|i| mission.radius_m(i, cfg))
        .collect();
    Ok((
        Score {
            t_start: fr.model_time(tau0_ms as f64 * 1e-3),
            start,
            summary,
            arrivals: arrivals(&pos, (tau0_ms, end_ms), &targets, &radii, fr.len_scale_m),
        },
        records,
    ))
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

struct Gcs {
    link: std::sync::Arc<UdpLink>,
    rx: mpsc::Receiver<Frame>,
    id: Identity,
    /// With the vehicle's key: every frame sent is signed (link id 0).
    signing: Option<(Key, SigningState)>,
    reached: Vec<(u16, f64)>,
    current: Option<MissionProgress>,
    statustext: Vec<String>,
    tau_s: f64,
}

impl Gcs {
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

    async fn command(&mut self, comp: u8, cmd: MavCmd, p: [f32; 7]) -> Result<(), RunError> {
        for _attempt in 0..5 {
            self.send(&command_long((1, comp), cmd, p)).await?;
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
        let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: items.len() as u16,
            target_system: 1,
            target_component: comp,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        });
        let mut last = count;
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

/// A flown mission, before it is scored: what the runner's ground station heard, the run
/// reports, and the vehicle's `.tlog` read back.
#[derive(Debug, Clone)]
pub struct Flight {
    /// The vehicle's `.tlog` (every frame it sent and received, in order).
    pub frames: Vec<(u64, Frame)>,
    pub vehicle: VehicleReport,
    /// The guidance's counters (none in AUTO: no guidance runs).
    pub guidance: Option<GuidanceStats>,
    /// (the vehicle's item seq, home being 0; vehicle time s) of each MISSION_ITEM_REACHED
    /// heard, from the vehicle or the guidance.
    pub reached: Vec<(u16, f64)>,
    /// The last MISSION_CURRENT of the vehicle heard.
    pub mission_current: Option<MissionProgress>,
    pub statustext: Vec<String>,
}

/// Refuses what the runner's own ground station cannot fly.
pub fn check_runnable(cfg: &Config) -> Result<(), RunError> {
    let vehicle_key = cfg
        .vehicle
        .signing
        .as_ref()
        .and_then(|s| s.key_file.as_deref());
    if let Some(g) = &cfg.guidance.signing {
        // Its built-in ground station and the guidance sign on the vehicle's key.
        if vehicle_key != Some(g.key_file.as_str()) {
            return Err(RunError::Other(
                "invalid `guidance.signing.key_file`: flowguide-mission signs everything on \
                 the vehicle's key; set `vehicle.signing.key_file` to the same file"
                    .into(),
            ));
        }
    }
    Ok(())
}

/// The config's forecast with its epoch, loaded once for a run and handed to each part of it
/// (a gridded file is opened once, not per part).
pub fn load_flow(cfg: &Config) -> Result<LoadedFlow, RunError> {
    cfg.load_flow().map_err(|e| RunError::Other(e.to_string()))
}

/// The current the vehicle drifts in: `[plant_flow]` beside the `forecast` (read about its
/// epoch), or the forecast itself (bitwise) when the config has none.
pub fn load_plant(cfg: &Config, forecast: &LoadedFlow) -> Result<Perturbed<Flow>, RunError> {
    cfg.load_vehicle_flow(forecast)
        .map_err(|e| RunError::Other(e.to_string()))
}

/// Flies `mission` with `cfg` (validated) and writes the outputs into `opts.out_dir`.
pub async fn run(
    cfg: &Config,
    mission: &MissionFile,
    opts: &RunnerOptions,
) -> Result<MissionSummary, RunError> {
    check_runnable(cfg)?;
    let forecast = load_flow(cfg)?;
    let truth = load_plant(cfg, &forecast)?;
    let flow = forecast.flow;
    let flight = fly_mission(cfg, &flow, &truth, mission, opts, Pilot::Guidance, "").await?;
    let targets: Vec<Vec2> = (0..mission.item.len())
        .map(|i| mission.target(i, cfg))
        .collect();
    let (score, records) = score(cfg, &flow, &truth, mission, &flight.frames, Pilot::Guidance)?;
    let same_goal = targets.iter().all(|t| t == &targets[0]);
    let reference = same_goal.then(|| {
        let mut rc = cfg.clone();
        rc.scenario.start = score.start;
        rc.scenario.t0 = score.t_start;
        rc.scenario.goal = targets[0];
        rc.scenario.duration = mission.duration;
        // Offline, in the same forecast and truth as the vehicle's ([plant_flow]).
        rc.run_closed_loop(&NoClock, false, &mut |_, _| {})
            .map(|cl| cl.run.summary)
            .map_err(|e| RunError::Other(e.to_string()))
    });
    let reference = reference.transpose()?;
    let j_total_ratio = reference
        .as_ref()
        .map(|r| score.summary.j_total / r.j_total);
    let png = trajectory_png(&flow, &cfg.mpc, &cfg.scenario, &records)
        .map_err(|e| RunError::Other(e.to_string()))?;
    write(&opts.out_dir.join("track.png"), &png)?;
    let track = serde_json::to_vec(&records).expect("records serialize");
    write(&opts.out_dir.join("track.json"), &track)?;
    let summary = MissionSummary {
        mission: score,
        reference,
        j_total_ratio,
        guidance: flight.guidance.unwrap_or_default(),
        vehicle: flight.vehicle,
        reached: flight.reached,
        mission_current: flight.mission_current,
        statustext: flight.statustext,
    };
    let json = serde_json::to_vec_pretty(&summary).expect("summary serializes");
    write(&opts.out_dir.join("summary.json"), &json)?;
    Ok(summary)
}

/// Starts the vehicle (and with [`Pilot::Guidance`] the guidance) in this process, flies
/// `mission` with `pilot` for its duration, stops them and reads the vehicle's `.tlog` back.
/// The vehicle drifts in `truth` ([`load_plant`]), the guidance plans in `flow`. Writes
/// `vehicle.tlog` (and `guidance.tlog`) into `opts.out_dir`; `label` prefixes the progress
/// bar.
pub async fn fly_mission(
    cfg: &Config,
    flow: &Flow,
    truth: &Perturbed<Flow>,
    mission: &MissionFile,
    opts: &RunnerOptions,
    pilot: Pilot,
    label: &str,
) -> Result<Flight, RunError> {
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(io(format!("cannot create {}", out.display())))?;
    let state_dir = out.join("state");
    if state_dir.exists() {
        std::fs::remove_dir_all(&state_dir).map_err(io("cannot reset the state directory"))?;
    }
    let runner = UdpLink::bind(local("udpin:127.0.0.1:0"))
        .await
        .map_err(io("runner link"))?;
    let runner_port = runner.local_addr().map_err(io("runner link"))?.port();
    let companion_port = free_udp_port().map_err(io("companion link"))?;
    let gcs_eps: Vec<Endpoint> = opts
        .gcs
        .iter()
        .cloned()
        .chain([local(&format!("udpout:127.0.0.1:{runner_port}"))])
        .collect();
    let vehicle_tlog = out.join("vehicle.tlog");
    let vt = TlogWriter::create(&vehicle_tlog).map_err(io("cannot create vehicle.tlog"))?;
    let (stop_tx, stop_rx) = watch::channel(false);
    let stopped = |mut rx: watch::Receiver<bool>| async move {
        let _ = rx.wait_for(|&s| s).await;
    };

    // Vehicle and guidance each get a thread and a runtime of their own, as separate
    // processes would, so neither's work delays the other's clock.
    let vcfg = cfg.clone();
    let vflow = truth.clone();
    let vfaults = opts.faults.clone();
    let vsigning = opts.signing.clone();
    let vstop = stopped(stop_rx.clone());
    let (gcs_eps, comp_port) = (gcs_eps, companion_port);
    let vehicle = std::thread::spawn(move || {
        own_runtime().block_on(async move {
            let mut gcs_links = Vec::new();
            for e in gcs_eps {
                gcs_links.push(UdpLink::bind(e).await.map_err(io("vehicle link"))?);
            }
            let companion = UdpLink::bind(local(&format!("udpin:127.0.0.1:{comp_port}")))
                .await
                .map_err(io("vehicle link"))?;
            let links = Links {
                gcs: gcs_links,
                companion: Some(companion),
            };
            // No state directory: every run starts without a stored mission.
            let options = RunOptions {
                late_after_s: vcfg.mpc.dt * vcfg.frames.time_scale_s,
                faults: vfaults,
                signing: vsigning,
                ..Default::default()
            };
            let vehicle = vcfg.vehicle_config();
            flowguide_vehicle::run(&vflow, &vehicle, links, Some(vt), options, vstop)
                .await
                .map_err(|e| RunError::Other(e.to_string()))
        })
    });

    let guidance = if pilot == Pilot::Guidance {
        let gt = TlogWriter::create(&out.join("guidance.tlog"))
            .map_err(io("cannot create guidance.tlog"))?;
        let store = Store::open(&state_dir).map_err(|e| RunError::Other(e.to_string()))?;
        // With the vehicle's key the guidance signs on it and wants the vehicle signed.
        let mut gcfg = cfg.clone();
        let signing = match &opts.signing.key {
            Some(key) => {
                let settings = gcfg.guidance.signing.get_or_insert(SigningSettings {
                    key_file: String::new(),
                    link_id: 0,
                    accept_unsigned_vehicle: false,
                });
                Some(Signing {
                    key: key.clone(),
                    link_id: settings.link_id,
                    state: store
                        .load_signing()
                        .map_err(|e| RunError::Other(e.to_string()))?,
                })
            }
            None => None,
        };
        let g = store
            .restore(flow.clone(), &gcfg.guidance_config())
            .map_err(|e| RunError::Other(e.to_string()))?;
        let gstop = stopped(stop_rx.clone());
        Some(std::thread::spawn(move || {
            own_runtime().block_on(async move {
                let glink = UdpLink::bind(local(&format!("udpout:127.0.0.1:{companion_port}")))
                    .await
                    .map_err(|e| RunError::Other(format!("guidance link: {e}")))?;
                flowguide_guidance::run(g, Some(store), glink, Some(gt), signing, gstop)
                    .await
                    .map_err(|e| RunError::Other(e.to_string()))
            })
        }))
    } else {
        None
    };

    let link = std::sync::Arc::new(runner);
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
    let mut gcs = Gcs {
        link,
        rx,
        id: Identity::new(GCS_SYS, GCS_COMP),
        signing: opts
            .signing
            .key
            .clone()
            .map(|k| (k, SigningState::default())),
        reached: Vec::new(),
        current: None,
        statustext: Vec::new(),
        tau_s: 0.0,
    };
    let flown = fly(&mut gcs, cfg, mission, opts.progress, pilot, label).await;
    let _ = stop_tx.send(true);
    reader.abort();
    let vehicle = join(vehicle, "vehicle")??;
    let guidance = match guidance {
        Some(h) => Some(join(h, "guidance")??.guidance),
        None => None,
    };
    flown?;
    let (frames, _) = tlog::read(&vehicle_tlog).map_err(io("cannot read vehicle.tlog"))?;
    Ok(Flight {
        frames,
        vehicle,
        guidance,
        reached: gcs.reached,
        mission_current: gcs.current,
        statustext: gcs.statustext,
    })
}

fn local(p: &str) -> Endpoint {
    p.parse().expect("literal endpoint")
}

fn own_runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a current-thread runtime builds")
}

/// A UDP port free right now on 127.0.0.1 (the vehicle binds it a moment later).
fn free_udp_port() -> std::io::Result<u16> {
    Ok(std::net::UdpSocket::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

fn join<T>(h: std::thread::JoinHandle<T>, what: &str) -> Result<T, RunError> {
    h.join()
        .map_err(|_| RunError::Other(format!("the {what} thread panicked")))
}

/// Writes `bytes` to `path` atomically.
pub(crate) fn write(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    flowguide_io::fsio::write_atomic(path, bytes)
        .map_err(io(format!("cannot write {}", path.display())))
}

/// The ground station's part: waits for the heartbeats, uploads the mission to the vehicle,
/// sets the pilot's mode, arms (and waits for the guidance to fly the mission it mirrored),
/// then watches for the mission's duration of vehicle time.
async fn fly(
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
    let custom = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
    gcs.command(
        node::COMP,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [custom, pilot.mode() as f32, 0., 0., 0., 0., 0.],
    )
    .await?;
    gcs.command(
        node::COMP,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1., 0., 0., 0., 0., 0., 0.],
    )
    .await?;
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

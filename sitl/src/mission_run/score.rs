//! Scoring a flown mission from the vehicle's `.tlog`, as `flowguide simulate` scores its own
//! runs: the tick states, thrust, goal in force and energy increments read back from the
//! vehicle's reports and summed by the core's one metrics function ([`score`]); each item's
//! arrival ([`Arrival`]).
//!
//! Positions are read in LOCAL_NED (m, m/s) and converted to the model frame by `[frames]`
//! (`x = east / L`, `y = north / L`, vehicle time `tau = T_s (t - t0)`); a step is `dt T_s`
//! vehicle seconds, states between reports are interpolated linearly in vehicle ms. Distances
//! to items are in metres (`L |x - g|`).

use std::collections::BTreeMap;

use flowguide_config::Config;
use flowguide_core::flow::{Flow, FlowField, Perturbed, Vec2};
use flowguide_core::frames::Ned;
use flowguide_core::metrics::{metrics, Sample};
use flowguide_core::mpc::ValueTable;
use flowguide_core::sim::{to_go_checks, StepRecord, StepStatus, Summary};
use flowguide_guidance::ids::GUIDANCE_COMP;
use flowguide_mavlink::codec::Frame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::text_of;
use flowguide_vehicle::autopilot as node;
use serde::Serialize;

use super::file::{MissionFile, FIRST_SEQ};
use super::{Pilot, RunError};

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
/// `tau_0`. `truth` is the current the vehicle drifted in ([`super::load_plant`], loaded once
/// for the run). With the terminal value `table` (`[mpc.terminal] kind = "value"`) each tick
/// towards its goal holds the table's prediction to the mission's end, and the summary compares
/// them with what was spent ([`Summary::to_go`]).
pub fn score(
    cfg: &Config,
    flow: &Flow,
    truth: &Perturbed<Flow>,
    mission: &MissionFile,
    frames: &[(u64, Frame)],
    pilot: Pilot,
    table: Option<&ValueTable>,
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
        records.push(StepRecord::new(t, x, u, v, StepStatus::Mavlink).with_flows(fv, corr));
    }
    let final_state = at(&pos, end_ms).ok_or_else(short)?;
    let met = metrics(&samples, final_state, goal_in_force(end_ms), &cfg.mpc);
    let start = at(&pos, tau0_ms).ok_or_else(short)?;
    let mut summary = Summary::of_metrics(&met, m_total, final_state);
    if let Some(v) = table {
        // The table's prediction from each tick's state (on the legs towards its goal) to the
        // mission's end, against what the rest of the flight spent.
        let t_end = fr.model_time(end_ms as f64 * 1e-3);
        for (r, s) in records.iter_mut().zip(&samples) {
            if s.goal == v.goal() {
                r.to_go = Some(v.to_go([r.x, r.y], r.t, t_end));
            }
        }
        summary.to_go = Some(to_go_checks(&records, &samples, final_state, &cfg.mpc));
    }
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

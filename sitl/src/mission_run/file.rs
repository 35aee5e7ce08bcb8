//! The mission file (`config/missions/*.toml`, also read by `gcs/fly_mission.py`): its
//! schema, its checks against the config's flow, and the mission as a ground station uploads
//! it to the vehicle.
//!
//! An item's point is given in exactly one frame: `model` (`[x east, y north]`, model units),
//! `ned_m` (LOCAL_NED `[north, east]` metres from the origin of `[frames]`) or `latlon`
//! (`[lat, lon]` degrees); all go through the one conversion of `flowguide_core::frames`.
//! `radius_m` is the acceptance radius (m; 0 = the guidance's `waypoint_radius_m`), `hold_s`
//! the station-keeping time of `loiter_time` (vehicle seconds). On the wire item 0 is home
//! (`scenario.start`, GLOBAL_INT), as ArduPilot stores it; the file's items follow from
//! sequence number 1 as MISSION_ITEM_INT, in LOCAL_NED (x north, y east in 1e-4 m) unless
//! given as lat/lon (GLOBAL_INT, 1e-7 degrees).

use flowguide_config::Config;
use flowguide_core::flow::Vec2;
use flowguide_core::frames::Ned;
use flowguide_core::validate::{check_min, InvalidField};
use flowguide_mavlink::dialect::*;
use flowguide_vehicle::autopilot as node;
use serde::{Deserialize, Serialize};

/// The vehicle's sequence number of a mission file's first item (item 0 is home).
pub const FIRST_SEQ: u16 = 1;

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

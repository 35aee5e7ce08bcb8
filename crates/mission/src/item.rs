//! One mission item: its wire fields (stored as received, so a download returns what was
//! uploaded), what its command asks for, and where its point is in the model frame.
//!
//! Commands: `NAV_WAYPOINT` 16 (param1 hold s, param2 acceptance radius m, 0 = the flier's
//! default), `NAV_LOITER_UNLIM` 17, `NAV_LOITER_TIME` 19 (param1 s from arrival),
//! `NAV_RETURN_TO_LAUNCH` 20, `NAV_GUIDED_ENABLE` 92 (param1 > 0.5 hands control to a companion;
//! the point, if any, is where that ends), `DO_CHANGE_SPEED` 178 (param2 m/s; <= 0 keeps the
//! speed). Any other command is `MAV_MISSION_UNSUPPORTED`.
//!
//! Frames of items with a point: `GLOBAL` 0, `MISSION` 2, `GLOBAL_INT` 5 (absolute),
//! `GLOBAL_RELATIVE_ALT` 3 and `_INT` 6 (x, y = latitude, longitude in degrees x 1e7 in
//! MISSION_ITEM_INT, degrees in MISSION_ITEM; z ignored: the vehicle floats) and `LOCAL_NED` 1
//! (x north, y east: metres x 1e4 in MISSION_ITEM_INT, metres in MISSION_ITEM). Others are
//! `MAV_MISSION_UNSUPPORTED_FRAME`. Items without a point take any frame.
//!
//! Checks, in order, with ArduPilot's codes: the command; param1..4 ([`check_params`]): finite,
//! or NaN where the command's MAVLink definition gives NaN a meaning ([`nan_allowed`]: param4 of
//! NAV_WAYPOINT and NAV_LOITER_UNLIM, the yaw, "NaN to use the current system yaw heading
//! mode", and of NAV_LOITER_TIME, the exit track, "NaN to use the current system default xtrack
//! behaviour"; a boat has no heading to hold nor a loiter circle to leave, so NaN there means
//! what 0 means); anything else not finite is `INVALID_PARAM1..4`; the command's own
//! ranges (negative hold or radius: `INVALID_PARAM1` / `INVALID_PARAM2`); the frame; z finite
//! and below 83 km (`INVALID_PARAM7`); latitude in [-90, 90] and the point north / south of the
//! flow domain (`INVALID_PARAM5_X`); longitude in [-180, 180] and east / west of the domain
//! (`INVALID_PARAM6_Y`). MAVLink's x is latitude / north, the model's y.

// MISSION_ITEM and MISSION_REQUEST are deprecated in MAVLink, but ArduPilot speaks them and
// DroneKit knows nothing else.
#![allow(deprecated)]

use flowguide_core::flow::{Domain, Vec2};
use flowguide_core::frames::{ModelFrame, Ned};
use flowguide_mavlink::dialect::{
    MavCmd, MavFrame, MavMissionResult, MavMissionType, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA,
};
use flowguide_mavlink::numbers;
use serde::{Deserialize, Serialize};

use MavMissionResult::*;

/// |z| at or beyond this (m) is `INVALID_PARAM7` (ArduPilot's LOCATION_ALT_MAX_M).
pub const ALT_MAX_M: f32 = 83_000.0;

/// What an item asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cmd {
    /// Go to the point; stay `hold_s` there; reached within `radius_m` (None: the default).
    Waypoint { hold_s: f64, radius_m: Option<f64> },
    /// Go to the point and keep station there for good.
    LoiterUnlim,
    /// Go to the point and keep station there `hold_s` from arrival.
    LoiterTime { hold_s: f64 },
    /// Go home.
    ReturnToLaunch,
    /// `on`: a companion computer steers until the point (if any) is reached; off: nothing.
    GuidedEnable { on: bool },
    /// Fly the following legs at `speed_ms` (None: unchanged).
    ChangeSpeed { speed_ms: Option<f64> },
}

/// The wire fields of an item, as received (and as persisted: JSON has no NaN, so a NaN
/// parameter, meaningful where [`nan_allowed`], is written `null` and read back as NaN).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireItem {
    pub command: u16,
    pub frame: u8,
    #[serde(deserialize_with = "params_or_nan")]
    pub params: [f32; 4],
    pub x: i32,
    pub y: i32,
    pub z: f32,
    pub autocontinue: u8,
}

/// param1..4 as persisted: a number, or `null` for NaN (what serde_json writes for it).
fn params_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f32; 4], D::Error> {
    let p: [Option<f32>; 4] = Deserialize::deserialize(d)?;
    Ok(p.map(|v| v.unwrap_or(f32::NAN)))
}

/// Where the model frame is and what it covers: the context of every point check.
#[derive(Debug, Clone, Copy)]
pub struct Geo<'a> {
    pub frames: &'a ModelFrame,
    pub domain: Domain,
}

/// A checked item.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionItem {
    pub wire: WireItem,
    pub cmd: Cmd,
    /// The point (model frame), for items that have one.
    pub target: Option<Vec2>,
}

/// Global frames, and MAV_FRAME_MISSION (an item in it is read as global, as ArduPilot does).
fn is_global(frame: u8) -> bool {
    numbers::frame(frame).is_some_and(|f| numbers::is_global(f) || f == MavFrame::MAV_FRAME_MISSION)
}

fn is_local(frame: u8) -> bool {
    frame == MavFrame::MAV_FRAME_LOCAL_NED as u8
}

const INVALID_PARAMS: [MavMissionResult; 4] = [
    MAV_MISSION_INVALID_PARAM1,
    MAV_MISSION_INVALID_PARAM2,
    MAV_MISSION_INVALID_PARAM3,
    MAV_MISSION_INVALID_PARAM4,
];

/// Whether the MAVLink definition (`common.xml`) of mission command `command` gives NaN a
/// meaning in parameter `index` (1..=4): the yaw of NAV_WAYPOINT and NAV_LOITER_UNLIM and the
/// exit track of NAV_LOITER_TIME (param4). Nowhere else among the supported commands.
pub fn nan_allowed(command: MavCmd, index: usize) -> bool {
    use MavCmd::*;
    index == 4
        && matches!(
            command,
            MAV_CMD_NAV_WAYPOINT | MAV_CMD_NAV_LOITER_UNLIM | MAV_CMD_NAV_LOITER_TIME
        )
}

/// param1..4 of an item of `command`: each finite, or NaN where [`nan_allowed`]; infinities
/// never. The error is `INVALID_PARAMn` of the first that is not.
pub fn check_params(command: MavCmd, params: &[f32; 4]) -> Result<(), MavMissionResult> {
    for (i, v) in params.iter().enumerate() {
        let meaningful_nan = v.is_nan() && nan_allowed(command, i + 1);
        if !(v.is_finite() || meaningful_nan) {
            return Err(INVALID_PARAMS[i]);
        }
    }
    Ok(())
}

impl WireItem {
    /// The fields of a MISSION_ITEM_INT.
    pub fn of_int(d: &MISSION_ITEM_INT_DATA) -> Self {
        Self {
            command: d.command as u16,
            frame: d.frame as u8,
            params: [d.param1, d.param2, d.param3, d.param4],
            x: d.x,
            y: d.y,
            z: d.z,
            autocontinue: d.autocontinue,
        }
    }

    /// The fields of a legacy MISSION_ITEM (x, y as floats: degrees, or metres in LOCAL_NED),
    /// scaled as MISSION_ITEM_INT carries them. A coordinate that does not fit is
    /// `INVALID_PARAM5_X` / `INVALID_PARAM6_Y`.
    pub fn of_float(d: &MISSION_ITEM_DATA) -> Result<Self, MavMissionResult> {
        let frame = d.frame as u8;
        let scale = if is_local(frame) { 1e4 } else { 1e7 };
        let fix = |v: f32, bad| {
            let s = (v as f64 * scale).round();
            if s.is_finite() && s.abs() <= i32::MAX as f64 {
                Ok(s as i32)
            } else {
                Err(bad)
            }
        };
        Ok(Self {
            command: d.command as u16,
            frame,
            params: [d.param1, d.param2, d.param3, d.param4],
            x: fix(d.x, MAV_MISSION_INVALID_PARAM5_X)?,
            y: fix(d.y, MAV_MISSION_INVALID_PARAM6_Y)?,
            z: d.z,
            autocontinue: d.autocontinue,
        })
    }

    /// As MISSION_ITEM_INT number `seq` to `to` = (system, component).
    pub fn to_int(&self, seq: u16, current: bool, to: (u8, u8)) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            param1: self.params[0],
            param2: self.params[1],
            param3: self.params[2],
            param4: self.params[3],
            x: self.x,
            y: self.y,
            z: self.z,
            seq,
            command: numbers::command(self.command).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT),
            target_system: to.0,
            target_component: to.1,
            frame: numbers::frame(self.frame).unwrap_or(MavFrame::MAV_FRAME_GLOBAL),
            current: current as u8,
            autocontinue: self.autocontinue,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }
    }

    /// As a legacy MISSION_ITEM (x, y back to degrees, or metres in LOCAL_NED).
    pub fn to_float(&self, seq: u16, current: bool, to: (u8, u8)) -> MISSION_ITEM_DATA {
        let i = self.to_int(seq, current, to);
        let scale = if is_local(self.frame) { 1e-4 } else { 1e-7 };
        MISSION_ITEM_DATA {
            param1: i.param1,
            param2: i.param2,
            param3: i.param3,
            param4: i.param4,
            x: (self.x as f64 * scale) as f32,
            y: (self.y as f64 * scale) as f32,
            z: i.z,
            seq,
            command: i.command,
            target_system: to.0,
            target_component: to.1,
            frame: i.frame,
            current: i.current,
            autocontinue: i.autocontinue,
            mission_type: i.mission_type,
        }
    }

    /// Checks the coordinates alone (frame, z, latitude and longitude ranges), as for a home
    /// placeholder at seq 0 whose content is not used.
    pub fn check_coordinates(&self) -> Result<(), MavMissionResult> {
        if !(is_global(self.frame) || is_local(self.frame)) {
            return Err(MAV_MISSION_UNSUPPORTED_FRAME);
        }
        if !self.z.is_finite() || self.z.abs() >= ALT_MAX_M {
            return Err(MAV_MISSION_INVALID_PARAM7);
        }
        if is_global(self.frame) {
            if !numbers::valid_lat_e7(self.x) {
                return Err(MAV_MISSION_INVALID_PARAM5_X);
            }
            if !numbers::valid_lon_e7(self.y) {
                return Err(MAV_MISSION_INVALID_PARAM6_Y);
            }
        }
        Ok(())
    }

    /// The point in the model frame, checked against the flow domain.
    fn point(&self, geo: &Geo) -> Result<Vec2, MavMissionResult> {
        self.check_coordinates()?;
        let p = if is_global(self.frame) {
            geo.frames
                .global_to_model(self.x as f64 * 1e-7, self.y as f64 * 1e-7)
        } else {
            geo.frames.ned_to_model(Ned {
                north: self.x as f64 * 1e-4,
                east: self.y as f64 * 1e-4,
            })
        };
        let d = &geo.domain;
        if !(p[1] >= d.y_min && p[1] <= d.y_max) {
            return Err(MAV_MISSION_INVALID_PARAM5_X);
        }
        if !(p[0] >= d.x_min && p[0] <= d.x_max) {
            return Err(MAV_MISSION_INVALID_PARAM6_Y);
        }
        Ok(p)
    }
}

impl MissionItem {
    /// Checks a received MISSION_ITEM_INT; the error is the MISSION_ACK result to answer with.
    pub fn from_int(d: &MISSION_ITEM_INT_DATA, geo: &Geo) -> Result<Self, MavMissionResult> {
        Self::from_wire(WireItem::of_int(d), geo)
    }

    /// Checks a received legacy MISSION_ITEM.
    pub fn from_float(d: &MISSION_ITEM_DATA, geo: &Geo) -> Result<Self, MavMissionResult> {
        Self::from_wire(WireItem::of_float(d)?, geo)
    }

    /// Checks wire fields (received, or read back from storage).
    pub fn from_wire(wire: WireItem, geo: &Geo) -> Result<Self, MavMissionResult> {
        use MavCmd::*;
        let command = numbers::command(wire.command).ok_or(MAV_MISSION_UNSUPPORTED)?;
        let p = wire.params;
        check_params(command, &p)?;
        let non_negative = |v: f32, bad| if v >= 0.0 { Ok(v as f64) } else { Err(bad) };
        let (cmd, located) = match command {
            MAV_CMD_NAV_WAYPOINT => {
                let hold_s = non_negative(p[0], MAV_MISSION_INVALID_PARAM1)?;
                let radius = non_negative(p[1], MAV_MISSION_INVALID_PARAM2)?;
                let radius_m = (radius > 0.0).then_some(radius);
                (Cmd::Waypoint { hold_s, radius_m }, true)
            }
            MAV_CMD_NAV_LOITER_UNLIM => (Cmd::LoiterUnlim, true),
            MAV_CMD_NAV_LOITER_TIME => {
                let hold_s = non_negative(p[0], MAV_MISSION_INVALID_PARAM1)?;
                (Cmd::LoiterTime { hold_s }, true)
            }
            MAV_CMD_NAV_RETURN_TO_LAUNCH => (Cmd::ReturnToLaunch, false),
            MAV_CMD_NAV_GUIDED_ENABLE => {
                let on = p[0] > 0.5;
                (Cmd::GuidedEnable { on }, on && (wire.x != 0 || wire.y != 0))
            }
            MAV_CMD_DO_CHANGE_SPEED => {
                let speed_ms = (p[1] > 0.0).then_some(p[1] as f64);
                (Cmd::ChangeSpeed { speed_ms }, false)
            }
            _ => return Err(MAV_MISSION_UNSUPPORTED),
        };
        let target = if located {
            Some(wire.point(geo)?)
        } else {
            None
        };
        Ok(Self { wire, cmd, target })
    }

    /// Acceptance radius (m): the item's own, else `default_m`.
    pub fn radius_m(&self, default_m: f64) -> f64 {
        match self.cmd {
            Cmd::Waypoint {
                radius_m: Some(r), ..
            } => r,
            _ => default_m,
        }
    }

    /// Whether the item moves the vehicle (a NAV command), as opposed to a DO command that
    /// takes effect at once.
    pub fn is_nav(&self) -> bool {
        !matches!(self.cmd, Cmd::ChangeSpeed { .. })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowguide_core::flow::{DoubleGyre, FlowField};

    fn wire(cmd: MavCmd, frame: MavFrame, x: i32, y: i32) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            command: cmd,
            frame,
            x,
            y,
            ..Default::default()
        }
    }

    fn check(d: &MISSION_ITEM_INT_DATA) -> Result<MissionItem, MavMissionResult> {
        let f = ModelFrame::default();
        let geo = Geo {
            frames: &f,
            domain: DoubleGyre::default().domain(),
        };
        MissionItem::from_int(d, &geo)
    }

    #[test]
    #[allow(deprecated)]
    fn points_convert_and_bad_items_get_their_code() {
        let f = ModelFrame::default();
        let (lat, lon) = f.model_to_global([0.5, 0.5]);
        let w = wire(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_GLOBAL_INT,
            (lat * 1e7).round() as i32,
            (lon * 1e7).round() as i32,
        );
        let it = check(&w).unwrap();
        // 1e-7 degree is about 1.1 cm, 1.1e-4 model units at L = 100 m.
        const E7_TOL: f64 = 2e-4;
        let t = it.target.unwrap();
        assert!((t[0] - 0.5).abs() < E7_TOL && (t[1] - 0.5).abs() < E7_TOL);
        assert_eq!(it.wire.to_int(0, false, (255, 190)).x, w.x);
        // Local NED: 50 m north, 150 m east = model (1.5, 0.5).
        let l = wire(
            MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
            MavFrame::MAV_FRAME_LOCAL_NED,
            500_000,
            1_500_000,
        );
        assert_eq!(check(&l).unwrap().target, Some([1.5, 0.5]));
        let code = |d: MISSION_ITEM_INT_DATA| check(&d).unwrap_err();
        let local = MavFrame::MAV_FRAME_LOCAL_NED;
        assert_eq!(
            code(wire(MavCmd::MAV_CMD_NAV_WAYPOINT, local, 2_000_000, 0)),
            MAV_MISSION_INVALID_PARAM5_X
        );
        assert_eq!(
            code(wire(MavCmd::MAV_CMD_NAV_WAYPOINT, local, 0, -10_000)),
            MAV_MISSION_INVALID_PARAM6_Y
        );
        assert_eq!(
            code(wire(MavCmd::MAV_CMD_NAV_LAND, local, 0, 0)),
            MAV_MISSION_UNSUPPORTED
        );
        assert_eq!(
            code(wire(
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_BODY_FRD,
                0,
                0
            )),
            MAV_MISSION_UNSUPPORTED_FRAME
        );
        let mut nan = wire(MavCmd::MAV_CMD_NAV_LOITER_TIME, local, 0, 0);
        nan.param1 = f32::NAN;
        assert_eq!(code(nan), MAV_MISSION_INVALID_PARAM1);
        let mut neg = wire(MavCmd::MAV_CMD_NAV_WAYPOINT, local, 0, 0);
        neg.param2 = -1.0;
        assert_eq!(code(neg), MAV_MISSION_INVALID_PARAM2);
        let mut high = wire(MavCmd::MAV_CMD_NAV_WAYPOINT, local, 0, 0);
        high.z = 1e5;
        assert_eq!(code(high), MAV_MISSION_INVALID_PARAM7);
        // A waypoint's yaw may be NaN ("keep the heading"), but not infinite.
        let mut yaw = wire(MavCmd::MAV_CMD_NAV_WAYPOINT, local, 0, 0);
        yaw.param4 = f32::NAN;
        assert!(check(&yaw).is_ok());
        yaw.param4 = f32::INFINITY;
        assert_eq!(code(yaw), MAV_MISSION_INVALID_PARAM4);
        // Latitude beyond the pole.
        assert_eq!(
            code(wire(
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_GLOBAL,
                950_000_000,
                0
            )),
            MAV_MISSION_INVALID_PARAM5_X
        );
    }

    #[test]
    fn a_nan_parameter_survives_persisting() {
        let w = WireItem {
            command: MavCmd::MAV_CMD_NAV_WAYPOINT as u16,
            frame: MavFrame::MAV_FRAME_LOCAL_NED as u8,
            params: [1.0, 2.0, 0.0, f32::NAN],
            x: 500_000,
            y: -3,
            z: 0.5,
            autocontinue: 1,
        };
        let back: WireItem = serde_json::from_str(&serde_json::to_string(&w).unwrap()).unwrap();
        assert!(back.params[3].is_nan());
        assert_eq!(back.params[..3], w.params[..3]);
        assert_eq!(
            (back.command, back.frame, back.x, back.y),
            (w.command, w.frame, w.x, w.y)
        );
        assert_eq!((back.z, back.autocontinue), (w.z, w.autocontinue));
    }

    #[test]
    fn commands_without_a_point_and_the_legacy_float_form() {
        let mut speed = wire(
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            MavFrame::MAV_FRAME_MISSION,
            0,
            0,
        );
        speed.param2 = 0.1;
        let it = check(&speed).unwrap();
        assert_eq!(it.target, None);
        assert!(!it.is_nav());
        assert!(matches!(it.cmd, Cmd::ChangeSpeed { speed_ms: Some(s) } if (s - 0.1).abs() < 1e-6));
        let mut off = wire(
            MavCmd::MAV_CMD_NAV_GUIDED_ENABLE,
            MavFrame::MAV_FRAME_MISSION,
            0,
            0,
        );
        assert_eq!(check(&off).unwrap().cmd, Cmd::GuidedEnable { on: false });
        off.param1 = 1.0;
        let on = check(&off).unwrap();
        assert_eq!((on.cmd, on.target), (Cmd::GuidedEnable { on: true }, None));
        // MISSION_ITEM carries degrees; it scales to 1e7 and back.
        let f = ModelFrame::default();
        let (lat, lon) = f.model_to_global([1.0, 0.5]);
        let fl = MISSION_ITEM_DATA {
            x: lat as f32,
            y: lon as f32,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            ..Default::default()
        };
        let w = WireItem::of_float(&fl).unwrap();
        // An f32 holds a longitude of about 149 to 1e-5 degrees (about a metre).
        const F32_DEG_TOL: i32 = 200;
        assert!((w.x - (lat * 1e7).round() as i32).abs() < F32_DEG_TOL);
        assert_eq!(w.to_float(3, true, (255, 0)).x, fl.x);
        let bad = MISSION_ITEM_DATA {
            y: f32::INFINITY,
            ..fl
        };
        assert_eq!(
            WireItem::of_float(&bad).unwrap_err(),
            MAV_MISSION_INVALID_PARAM6_Y
        );
    }
}

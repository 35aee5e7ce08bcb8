//! Mission items, their execution, and how it is reported (MISSION_CURRENT, and
//! MISSION_ITEM_REACHED with a STATUSTEXT per item reached).
//!
//! Items (mission_type 0): `NAV_WAYPOINT` (go to the point; reached within param2 metres, or
//! the default radius if param2 is 0), `NAV_LOITER_TIME` (keep station at the point for param1
//! seconds of vehicle time, counted from arrival, then go on), `NAV_LOITER_UNLIM` (keep station
//! there until told otherwise). After the last item the vehicle keeps station at its point.
//!
//! Frames: `MAV_FRAME_GLOBAL_INT`, `GLOBAL_RELATIVE_ALT_INT` (and their float-frame numbers
//! `GLOBAL`, `GLOBAL_RELATIVE_ALT`, read the same way; lat/lon in degrees x 1e7) and
//! `MAV_FRAME_LOCAL_NED` (x north, y east, metres x 1e4). An item is stored as received, so a
//! download returns what was uploaded, and converted to the model frame once.
//!
//! MAVLink's x is latitude / north, i.e. the model's y: a point north or south of the flow
//! domain is `MAV_MISSION_INVALID_PARAM5_X`, east or west of it `MAV_MISSION_INVALID_PARAM6_Y`.

use flowguide_mavlink::dialect::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MavSeverity,
    MissionState as WireMissionState, MISSION_CURRENT_DATA, MISSION_ITEM_INT_DATA,
    MISSION_ITEM_REACHED_DATA,
};
use flowguide_mavlink::numbers;
use flowguide_mavlink::out::statustext;
use serde::{Deserialize, Serialize};

use flowguide_core::flow::{Domain, Vec2};
use flowguide_core::frames::{ModelFrame, Ned};

/// What an item asks for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Nav {
    Waypoint { radius_m: f64 },
    LoiterTime { hold_s: f64, radius_m: f64 },
    LoiterUnlim { radius_m: f64 },
}

/// One mission item: the wire fields as received, and the model-frame target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionItem {
    pub command: u16,
    pub frame: u8,
    pub params: [f32; 4],
    pub x: i32,
    pub y: i32,
    pub z: f32,
    pub autocontinue: u8,
    /// The point in the model frame.
    pub target: Vec2,
    pub nav: Nav,
}

impl MissionItem {
    /// Checks a received item; the error is the MISSION_ACK result to answer with.
    pub fn from_wire(
        d: &MISSION_ITEM_INT_DATA,
        frames: &ModelFrame,
        domain: &Domain,
        default_radius_m: f64,
    ) -> Result<Self, MavMissionResult> {
        use MavMissionResult::*;
        if matches!(
            d.command,
            MavCmd::MAV_CMD_NAV_WAYPOINT
                | MavCmd::MAV_CMD_NAV_LOITER_TIME
                | MavCmd::MAV_CMD_NAV_LOITER_UNLIM
        ) {
            // NaN only where MAVLink defines it (the shared mission model's rule).
            flowguide_mission::item::check_params(
                d.command,
                &[d.param1, d.param2, d.param3, d.param4],
            )?;
        }
        let target = if numbers::is_global(d.frame) {
            frames.global_to_model(d.x as f64 * 1e-7, d.y as f64 * 1e-7)
        } else if d.frame == MavFrame::MAV_FRAME_LOCAL_NED {
            frames.ned_to_model(Ned {
                north: d.x as f64 * 1e-4,
                east: d.y as f64 * 1e-4,
            })
        } else {
            return Err(MAV_MISSION_UNSUPPORTED_FRAME);
        };
        let radius = |p: f32, bad: MavMissionResult| -> Result<f64, MavMissionResult> {
            match p {
                p if !p.is_finite() || p < 0.0 => Err(bad),
                0.0 => Ok(default_radius_m),
                p => Ok(p as f64),
            }
        };
        let nav = match d.command {
            MavCmd::MAV_CMD_NAV_WAYPOINT => Nav::Waypoint {
                radius_m: radius(d.param2, MAV_MISSION_INVALID_PARAM2)?,
            },
            MavCmd::MAV_CMD_NAV_LOITER_TIME => {
                if !d.param1.is_finite() || d.param1 < 0.0 {
                    return Err(MAV_MISSION_INVALID_PARAM1);
                }
                Nav::LoiterTime {
                    hold_s: d.param1 as f64,
                    radius_m: default_radius_m,
                }
            }
            MavCmd::MAV_CMD_NAV_LOITER_UNLIM => Nav::LoiterUnlim {
                radius_m: default_radius_m,
            },
            _ => return Err(MAV_MISSION_UNSUPPORTED),
        };
        if !(target[1] >= domain.y_min && target[1] <= domain.y_max) {
            return Err(MAV_MISSION_INVALID_PARAM5_X);
        }
        if !(target[0] >= domain.x_min && target[0] <= domain.x_max) {
            return Err(MAV_MISSION_INVALID_PARAM6_Y);
        }
        Ok(Self {
            command: d.command as u16,
            frame: d.frame as u8,
            params: [d.param1, d.param2, d.param3, d.param4],
            x: d.x,
            y: d.y,
            z: d.z,
            autocontinue: d.autocontinue,
            target,
            nav,
        })
    }

    /// The item as sent back on a download.
    pub fn to_wire(&self, seq: u16, current: bool, to: (u8, u8)) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            param1: self.params[0],
            param2: self.params[1],
            param3: self.params[2],
            param4: self.params[3],
            x: self.x,
            y: self.y,
            z: self.z,
            seq,
            command: numbers::command(self.command)
                .expect("a stored item's command was checked at upload"),
            target_system: to.0,
            target_component: to.1,
            frame: numbers::frame(self.frame).expect("a stored item's frame was checked at upload"),
            current: current as u8,
            autocontinue: self.autocontinue,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }
    }

    /// Acceptance radius (m).
    pub fn radius_m(&self) -> f64 {
        match self.nav {
            Nav::Waypoint { radius_m }
            | Nav::LoiterTime { radius_m, .. }
            | Nav::LoiterUnlim { radius_m } => radius_m,
        }
    }
}

/// Where a mission stands; persisted so a restarted guidance carries on.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MissionState {
    pub items: Vec<MissionItem>,
    /// Index of the item being flown.
    pub current: usize,
    /// Started (MISSION_START) and not superseded by a reposition.
    pub active: bool,
    /// Vehicle time (s) at which the current item's point was first reached.
    pub arrived_at: Option<f64>,
    /// The current item has been reported reached (loiter items report on arrival).
    pub reported: bool,
    /// The last item is done (reported once).
    pub finished: bool,
}

/// What one progress check found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Progress {
    /// Items reached now (MISSION_ITEM_REACHED to send).
    pub reached: Vec<usize>,
    /// The current item changed.
    pub advanced: bool,
    /// The last item finished (not for LOITER_UNLIM, which never finishes).
    pub completed: bool,
}

impl Progress {
    /// Whether anything changed (the mission is then persisted and MISSION_CURRENT sent).
    pub fn changed(&self) -> bool {
        !self.reached.is_empty() || self.advanced || self.completed
    }

    /// What the ground station is told: MISSION_ITEM_REACHED and a STATUSTEXT per item
    /// reached, and a STATUSTEXT when the mission completes.
    pub fn messages(&self) -> Vec<MavMessage> {
        let mut out = Vec::new();
        for &seq in &self.reached {
            out.push(MavMessage::MISSION_ITEM_REACHED(
                MISSION_ITEM_REACHED_DATA { seq: seq as u16 },
            ));
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("reached mission item {seq}"),
            ));
        }
        if self.completed {
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                "mission complete: keeping station",
            ));
        }
        out
    }
}

impl MissionState {
    /// Makes item `seq` the current one, not yet reached.
    pub fn set_current(&mut self, seq: usize) {
        self.current = seq;
        self.arrived_at = None;
        self.reported = false;
        self.finished = false;
    }

    /// MISSION_CURRENT: the current item, the count and the mission's state.
    pub fn current_message(&self) -> MavMessage {
        let state = if self.items.is_empty() {
            WireMissionState::MISSION_STATE_NO_MISSION
        } else if self.finished {
            WireMissionState::MISSION_STATE_COMPLETE
        } else if self.active {
            WireMissionState::MISSION_STATE_ACTIVE
        } else {
            WireMissionState::MISSION_STATE_NOT_STARTED
        };
        MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq: self.current as u16,
            total: self.items.len() as u16,
            mission_state: state,
            ..Default::default()
        })
    }

    /// The point to steer to, if a mission is active.
    pub fn goal(&self) -> Option<Vec2> {
        self.active
            .then(|| self.items.get(self.current).map(|i| i.target))
            .flatten()
    }

    /// Advances the mission given the vehicle at `pos` (model) at vehicle time `tau_s`.
    pub fn progress(&mut self, pos: Vec2, tau_s: f64, frames: &ModelFrame) -> Progress {
        let mut p = Progress::default();
        if !self.active {
            return p;
        }
        let Some(item) = self.items.get(self.current) else {
            return p;
        };
        let d = frames.len_scale_m * ((pos[0] - item.target[0]).hypot(pos[1] - item.target[1]));
        if self.arrived_at.is_none() && d <= item.radius_m() {
            self.arrived_at = Some(tau_s);
        }
        let Some(arrived) = self.arrived_at else {
            return p;
        };
        let done = match item.nav {
            Nav::Waypoint { .. } => true,
            Nav::LoiterTime { hold_s, .. } => tau_s - arrived >= hold_s,
            Nav::LoiterUnlim { .. } => false,
        };
        if !self.reported && (done || matches!(item.nav, Nav::LoiterUnlim { .. })) {
            p.reached.push(self.current);
            self.reported = true;
        }
        if done {
            if self.current + 1 < self.items.len() {
                self.current += 1;
                self.arrived_at = None;
                self.reported = false;
                p.advanced = true;
            } else if !self.finished {
                self.finished = true;
                p.completed = true;
            }
        }
        p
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

    #[test]
    #[allow(deprecated)]
    fn items_convert_and_bad_ones_get_the_right_answer() {
        let f = ModelFrame::default();
        let dom = DoubleGyre::default().domain();
        let (lat, lon) = f.model_to_global([0.5, 0.5]);
        let w = wire(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_GLOBAL_INT,
            (lat * 1e7).round() as i32,
            (lon * 1e7).round() as i32,
        );
        let it = MissionItem::from_wire(&w, &f, &dom, 5.0).unwrap();
        // 1e-7 degree is about 1.1 cm, 1.1e-4 model units at L = 100 m.
        const E7_TOL: f64 = 2e-4;
        assert!((it.target[0] - 0.5).abs() < E7_TOL && (it.target[1] - 0.5).abs() < E7_TOL);
        assert_eq!(it.to_wire(0, false, (255, 190)).x, w.x);
        // Local NED: 50 m north, 150 m east = model (1.5, 0.5).
        let l = wire(
            MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
            MavFrame::MAV_FRAME_LOCAL_NED,
            500_000,
            1_500_000,
        );
        let it = MissionItem::from_wire(&l, &f, &dom, 5.0).unwrap();
        assert_eq!(it.target, [1.5, 0.5]);
        let north = wire(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_LOCAL_NED,
            2_000_000,
            0,
        );
        assert_eq!(
            MissionItem::from_wire(&north, &f, &dom, 5.0),
            Err(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X)
        );
        let east = wire(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_LOCAL_NED,
            0,
            -10_000,
        );
        assert_eq!(
            MissionItem::from_wire(&east, &f, &dom, 5.0),
            Err(MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y)
        );
        let land = wire(
            MavCmd::MAV_CMD_NAV_LAND,
            MavFrame::MAV_FRAME_LOCAL_NED,
            0,
            0,
        );
        assert_eq!(
            MissionItem::from_wire(&land, &f, &dom, 5.0),
            Err(MavMissionResult::MAV_MISSION_UNSUPPORTED)
        );
        let body = wire(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_BODY_FRD,
            0,
            0,
        );
        assert_eq!(
            MissionItem::from_wire(&body, &f, &dom, 5.0),
            Err(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME)
        );
        let mut nan = wire(
            MavCmd::MAV_CMD_NAV_LOITER_TIME,
            MavFrame::MAV_FRAME_LOCAL_NED,
            0,
            0,
        );
        nan.param1 = f32::NAN;
        assert_eq!(
            MissionItem::from_wire(&nan, &f, &dom, 5.0),
            Err(MavMissionResult::MAV_MISSION_INVALID_PARAM1)
        );
    }

    #[test]
    fn waypoint_then_timed_loiter_then_unlimited() {
        let f = ModelFrame::default();
        let dom = DoubleGyre::default().domain();
        let mk = |cmd, n, e, p1| {
            let mut w = wire(cmd, MavFrame::MAV_FRAME_LOCAL_NED, n, e);
            w.param1 = p1;
            MissionItem::from_wire(&w, &f, &dom, 5.0).unwrap()
        };
        let mut m = MissionState {
            items: vec![
                mk(MavCmd::MAV_CMD_NAV_WAYPOINT, 500_000, 500_000, 0.0),
                mk(MavCmd::MAV_CMD_NAV_LOITER_TIME, 500_000, 1_000_000, 30.0),
                mk(MavCmd::MAV_CMD_NAV_LOITER_UNLIM, 500_000, 1_500_000, 0.0),
            ],
            active: true,
            ..Default::default()
        };
        assert_eq!(m.goal(), Some([0.5, 0.5]));
        assert_eq!(m.progress([0.9, 0.9], 0.0, &f), Progress::default());
        let p = m.progress([0.52, 0.5], 1.0, &f); // 2 m away: reached
        assert_eq!((p.reached, p.advanced), (vec![0], true));
        m.progress([1.0, 0.5], 10.0, &f); // arrive at the loiter
        assert!(m.progress([1.0, 0.5], 39.0, &f).reached.is_empty());
        let p = m.progress([1.0, 0.5], 40.0, &f);
        assert_eq!((p.reached, p.advanced), (vec![1], true));
        let p = m.progress([1.5, 0.5], 50.0, &f);
        assert_eq!(
            (p.reached, p.advanced, p.completed),
            (vec![2], false, false)
        );
        assert!(
            m.progress([1.5, 0.5], 60.0, &f).reached.is_empty(),
            "reported once"
        );
        assert_eq!(m.goal(), Some([1.5, 0.5]));
    }
}

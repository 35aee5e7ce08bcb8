//! Position targets the vehicle reports, turned into the guidance's goals.
//!
//! * **Goto** (GUIDED): a ground station's SET_POSITION_TARGET_GLOBAL_INT / _LOCAL_NED with a
//!   position, COMMAND_INT DO_REPOSITION, or MISSION_ITEM(_INT) with current = 2 (DroneKit's
//!   `simple_goto`) go to the autopilot, never to the guidance; the autopilot reports the point
//!   it then steers to as POSITION_TARGET_GLOBAL_INT (ArduPilot: EXT_STAT stream). Heard in
//!   GUIDED with the position bits of its type_mask clear, a point other than the last one
//!   heard becomes the guidance's station-keeping goal: it flies there flow-aware (its velocity
//!   setpoints then replace the autopilot's own target) and keeps station. The goal holds until
//!   another goto, or until the vehicle leaves GUIDED. A point outside the flow domain or on
//!   land is not taken (STATUSTEXT says so, once per point).
//! * **Hand-over** (AUTO inside NAV_GUIDED_ENABLE): ArduPilot sends the item's point as
//!   SET_POSITION_TARGET_GLOBAL_INT to its companion; it is the goal while the vehicle is in
//!   AUTO at the item it was heard at (the mirrored mission gives the same point; this covers
//!   an autopilot whose mission is not mirrored yet).
//!
//! Points: lat / lon in degrees x 1e7 (altitude ignored: the vehicle floats), converted once by
//! `flowguide_core::frames::ModelFrame`.

use flowguide_core::flow::Vec2;
use flowguide_core::frames::ModelFrame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::statustext;
use flowguide_mavlink::setpoint::gives_position;

/// The goals that come from the vehicle's position targets.
#[derive(Debug, Clone, Default)]
pub struct Targets {
    /// The goto goal in force (GUIDED).
    pub goto: Option<Vec2>,
    /// The last goto point heard (lat, lon e7), to tell a new one.
    last_heard: Option<(i32, i32)>,
    /// The hand-over point, and the mission item it was heard at.
    handover: Option<(Vec2, u16)>,
}

impl Targets {
    /// The vehicle left GUIDED (or rebooted): the goto is over.
    pub fn clear_goto(&mut self) {
        self.goto = None;
        self.last_heard = None;
    }

    /// POSITION_TARGET_GLOBAL_INT from the vehicle while it is in GUIDED. `usable` says why a
    /// point (model frame) cannot be flown to, if it cannot.
    pub fn on_reported(
        &mut self,
        t: &POSITION_TARGET_GLOBAL_INT_DATA,
        frames: &ModelFrame,
        usable: &dyn Fn(Vec2) -> Result<(), &'static str>,
        out: &mut Vec<MavMessage>,
    ) {
        if !gives_position(t.type_mask.bits()) {
            return;
        }
        let key = (t.lat_int, t.lon_int);
        if self.last_heard == Some(key) {
            return;
        }
        self.last_heard = Some(key);
        let p = frames.global_to_model(t.lat_int as f64 * 1e-7, t.lon_int as f64 * 1e-7);
        match usable(p) {
            Ok(()) => {
                tracing::info!(x = p[0], y = p[1], "goto from the vehicle's target");
                self.goto = Some(p);
                out.push(statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!(
                        "guidance: goto, station-keeping at ({:.3}, {:.3})",
                        p[0], p[1]
                    ),
                ));
            }
            Err(why) => out.push(statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("guidance: goto ({:.3}, {:.3}) not flown: {why}", p[0], p[1]),
            )),
        }
    }

    /// SET_POSITION_TARGET_GLOBAL_INT from the vehicle to this guidance (the hand-over point
    /// of a NAV_GUIDED_ENABLE item), heard while the vehicle is at mission item `seq`.
    pub fn on_handover(
        &mut self,
        t: &SET_POSITION_TARGET_GLOBAL_INT_DATA,
        seq: u16,
        frames: &ModelFrame,
        usable: &dyn Fn(Vec2) -> Result<(), &'static str>,
    ) {
        if !gives_position(t.type_mask.bits()) {
            return;
        }
        let p = frames.global_to_model(t.lat_int as f64 * 1e-7, t.lon_int as f64 * 1e-7);
        if usable(p).is_ok() {
            self.handover = Some((p, seq));
        }
    }

    /// The hand-over point, if it was heard at item `seq`.
    pub fn handover(&self, seq: u16) -> Option<Vec2> {
        self.handover.filter(|h| h.1 == seq).map(|h| h.0)
    }
}

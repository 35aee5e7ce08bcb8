//! What the guidance is doing: idle (and why), or streaming setpoints towards a goal.
//!
//! It streams while the vehicle is armed and a goal is active (in GUIDED: a goto, a started
//! mission or a DO_REPOSITION station of its own, or the vehicle's mission; in AUTO: a
//! NAV_GUIDED_ENABLE hand-over); each change is announced in a STATUSTEXT ("guidance idle:
//! vehicle disarmed", "guidance active: goal (x, y)" with the goal in model units).

use std::fmt;

use flowguide_core::flow::Vec2;
use flowguide_mavlink::dialect::MavMissionResult;
use flowguide_mission::server::result_name;

/// Why the guidance is idle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IdleReason {
    /// Nothing heard from the vehicle yet.
    WaitingForVehicle,
    Disarmed,
    NotGuided,
    /// In AUTO outside a NAV_GUIDED_ENABLE item: the autopilot flies.
    AutopilotFlies,
    /// No started mission and no station to keep.
    NoGoal,
    /// The vehicle's mission is being read (it changed, or was never read).
    ReadingMission,
    /// Mission item `seq` of the vehicle's mission cannot be flown (its check's code).
    ItemNotFlown {
        seq: u16,
        code: MavMissionResult,
    },
    /// Mission item `seq` has no point to fly to.
    ItemWithoutPoint {
        seq: u16,
    },
}

impl fmt::Display for IdleReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IdleReason::WaitingForVehicle => f.write_str("waiting for the vehicle"),
            IdleReason::Disarmed => f.write_str("vehicle disarmed"),
            IdleReason::NotGuided => f.write_str("vehicle not in GUIDED"),
            IdleReason::AutopilotFlies => f.write_str("vehicle in AUTO: the autopilot flies"),
            IdleReason::NoGoal => f.write_str("no mission or goal"),
            IdleReason::ReadingMission => f.write_str("reading the vehicle's mission"),
            IdleReason::ItemNotFlown { seq, code } => {
                write!(f, "mission item {seq} not flown: {}", result_name(*code))
            }
            IdleReason::ItemWithoutPoint { seq } => write!(f, "mission item {seq} has no point"),
        }
    }
}

/// Idle or streaming.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    Idle(IdleReason),
    Streaming,
}

impl Phase {
    /// The phase for a vehicle `armed`, with `goal` (or why there is none).
    pub fn of(armed: bool, goal: Result<Vec2, IdleReason>) -> Self {
        match (armed, goal) {
            (false, _) => Phase::Idle(IdleReason::Disarmed),
            (true, Err(why)) => Phase::Idle(why),
            (true, Ok(_)) => Phase::Streaming,
        }
    }

    /// The announcement of entering this phase (`goal` is the one streamed towards).
    pub fn announcement(&self, goal: Option<Vec2>) -> String {
        match (self, goal) {
            (Phase::Idle(why), _) => format!("guidance idle: {why}"),
            (Phase::Streaming, Some(g)) => {
                format!("guidance active: goal ({:.3}, {:.3})", g[0], g[1])
            }
            (Phase::Streaming, None) => unreachable!("streaming has a goal"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_announcements_are_the_ground_stations_texts() {
        let idle =
            |armed, goal: Result<Vec2, IdleReason>| Phase::of(armed, goal).announcement(goal.ok());
        assert_eq!(
            idle(false, Ok([0.5, 1.25])),
            "guidance idle: vehicle disarmed"
        );
        assert_eq!(
            idle(true, Err(IdleReason::NotGuided)),
            "guidance idle: vehicle not in GUIDED"
        );
        assert_eq!(
            idle(true, Err(IdleReason::NoGoal)),
            "guidance idle: no mission or goal"
        );
        assert_eq!(
            idle(
                true,
                Err(IdleReason::ItemNotFlown {
                    seq: 3,
                    code: MavMissionResult::MAV_MISSION_INVALID_PARAM5_X
                })
            ),
            "guidance idle: mission item 3 not flown: INVALID_PARAM5_X"
        );
        assert_eq!(
            idle(true, Ok([0.5, 1.25])),
            "guidance active: goal (0.500, 1.250)"
        );
        assert_eq!(
            Phase::Idle(IdleReason::WaitingForVehicle).announcement(None),
            "guidance idle: waiting for the vehicle"
        );
    }
}

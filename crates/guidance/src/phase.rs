//! What the guidance is doing: idle (and why), or streaming setpoints towards a goal.
//!
//! It streams while the vehicle is armed, in GUIDED, and a goal is active (a started mission,
//! or a DO_REPOSITION station); each change is announced in a STATUSTEXT ("guidance idle:
//! vehicle disarmed", "guidance active: goal (x, y)" with the goal in model units).

use std::fmt;

use flowguide_core::flow::Vec2;

/// Why the guidance is idle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IdleReason {
    /// Nothing heard from the vehicle yet.
    WaitingForVehicle,
    Disarmed,
    NotGuided,
    /// No started mission and no station to keep.
    NoGoal,
}

impl fmt::Display for IdleReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            IdleReason::WaitingForVehicle => "waiting for the vehicle",
            IdleReason::Disarmed => "vehicle disarmed",
            IdleReason::NotGuided => "vehicle not in GUIDED",
            IdleReason::NoGoal => "no mission or goal",
        })
    }
}

/// Idle or streaming.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Idle(IdleReason),
    Streaming,
}

impl Phase {
    /// The phase for a vehicle `armed`, `guided`, with `goal`.
    pub fn of(armed: bool, guided: bool, goal: Option<Vec2>) -> Self {
        match (armed, guided, goal) {
            (false, _, _) => Phase::Idle(IdleReason::Disarmed),
            (true, false, _) => Phase::Idle(IdleReason::NotGuided),
            (true, true, None) => Phase::Idle(IdleReason::NoGoal),
            (true, true, Some(_)) => Phase::Streaming,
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
        let idle = |armed, guided, goal| Phase::of(armed, guided, goal).announcement(goal);
        assert_eq!(idle(false, true, None), "guidance idle: vehicle disarmed");
        assert_eq!(
            idle(true, false, None),
            "guidance idle: vehicle not in GUIDED"
        );
        assert_eq!(idle(true, true, None), "guidance idle: no mission or goal");
        assert_eq!(
            idle(true, true, Some([0.5, 1.25])),
            "guidance active: goal (0.500, 1.250)"
        );
        assert_eq!(
            Phase::Idle(IdleReason::WaitingForVehicle).announcement(None),
            "guidance idle: waiting for the vehicle"
        );
    }
}

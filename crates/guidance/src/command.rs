//! The commands the guidance owns (COMMAND_LONG, or COMMAND_INT with lat/lon x 1e7):
//!
//! * `MAV_CMD_MISSION_START` (param1 = first item, default 0): starts the mission and ends any
//!   station-keeping; DENIED without a mission.
//! * `MAV_CMD_DO_REPOSITION` (lat/lon in param5/6, or x/y of COMMAND_INT): keeps station at the
//!   point at once and pauses the mission; DENIED outside the flow domain or off its water
//!   (land, a hole of the grid).
//!
//! Any other command addressed to component 191 is UNSUPPORTED; one broadcast to the system
//! (component 0) is the autopilot's to answer, so the guidance stays silent.

use flowguide_core::flow::{FlowField, Place, Vec2};
use flowguide_core::frames::ModelFrame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::{command_ack, statustext};

use crate::effect::{Effect, Push, StateChange};
use crate::ids::GUIDANCE_COMP;
use crate::mission::MissionState;

/// A command as either message carries it.
#[derive(Debug, Clone, Copy)]
pub struct Command {
    pub command: MavCmd,
    /// param1..param7 (param5/6 unused for COMMAND_INT, whose `z` is param7).
    pub params: [f32; 7],
    /// Latitude and longitude (degrees).
    pub latlon: (f64, f64),
    /// Addressed to component 191 (not broadcast).
    pub explicit: bool,
}

impl Command {
    pub fn from_long(c: &COMMAND_LONG_DATA) -> Self {
        Self {
            command: c.command,
            params: [
                c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
            ],
            latlon: (c.param5 as f64, c.param6 as f64),
            explicit: c.target_component == GUIDANCE_COMP,
        }
    }

    pub fn from_int(c: &COMMAND_INT_DATA) -> Self {
        Self {
            command: c.command,
            params: [c.param1, c.param2, c.param3, c.param4, 0.0, 0.0, c.z],
            latlon: (c.x as f64 * 1e-7, c.y as f64 * 1e-7),
            explicit: c.target_component == GUIDANCE_COMP,
        }
    }
}

/// Carries out `cmd` from `from` on the `mission` and the station to keep (`reposition`, in
/// the model frame; `frames` place it, and it must be on the `flow`'s water), and acknowledges
/// it.
pub fn on_command<F: FlowField>(
    from: (u8, u8),
    cmd: &Command,
    frames: &ModelFrame,
    flow: &F,
    mission: &mut MissionState,
    reposition: &mut Option<Vec2>,
    out: &mut Vec<Effect<F>>,
) {
    let result = match cmd.command {
        MavCmd::MAV_CMD_MISSION_START => {
            if mission.items().is_empty() {
                out.send(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "no mission to start",
                ));
                MavResult::MAV_RESULT_DENIED
            } else {
                let p = cmd.params[0];
                let first = if p.is_finite() && p >= 0.0 && (p as usize) < mission.items().len() {
                    p as usize
                } else {
                    0
                };
                mission.set_current(first);
                mission.active = true;
                *reposition = None;
                out.persist(StateChange::Mission(mission.saved()));
                out.send(statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!("mission started at item {first}"),
                ));
                out.send(mission.current_message());
                MavResult::MAV_RESULT_ACCEPTED
            }
        }
        MavCmd::MAV_CMD_DO_REPOSITION => {
            let (lat, lon) = cmd.latlon;
            let g = frames.global_to_model(lat, lon);
            if !(g[0].is_finite()
                && g[1].is_finite()
                && flow.domain().contains(g)
                && flow.place(g) == Place::Water)
            {
                out.send(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "reposition outside the flow domain",
                ));
                MavResult::MAV_RESULT_DENIED
            } else {
                *reposition = Some(g);
                if mission.active {
                    mission.active = false;
                    out.persist(StateChange::Mission(mission.saved()));
                }
                out.send(statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!("station-keeping at ({:.3}, {:.3})", g[0], g[1]),
                ));
                MavResult::MAV_RESULT_ACCEPTED
            }
        }
        _ if cmd.explicit => MavResult::MAV_RESULT_UNSUPPORTED,
        // Broadcast commands the guidance does not own are the autopilot's to answer.
        _ => return,
    };
    out.send(command_ack(from, cmd.command, result));
}

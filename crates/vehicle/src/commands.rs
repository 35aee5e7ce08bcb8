//! COMMAND_LONG and COMMAND_INT to the autopilot, answered as ArduPilot Rover answers them
//! (`GCS_Common.cpp`, `Rover/GCS_Mavlink.cpp`). Every command gets a COMMAND_ACK (the caller
//! sends it before whatever the command sends).
//!
//! | command | effect | result |
//! |---|---|---|
//! | DO_SET_MODE 176 | param1 must have CUSTOM_MODE_ENABLED; param2 the mode | ACCEPTED; DENIED without the flag or for a mode the vehicle lacks; FAILED if the mode refuses (AUTO without a mission) |
//! | COMPONENT_ARM_DISARM 400 | param1 1 arm, 0 disarm (param2 force codes accepted) | ACCEPTED; FAILED in RTL; DENIED for other param1 |
//! | MISSION_START 300 | AUTO | ACCEPTED / FAILED |
//! | NAV_RETURN_TO_LAUNCH 20 | RTL | ACCEPTED |
//! | DO_CHANGE_SPEED 178 | param2 m/s for the mode in force (cut to the thrust limit) | ACCEPTED; FAILED in MANUAL / HOLD or for param2 <= 0 |
//! | DO_REPOSITION 192 (COMMAND_INT) | a position target; switches to GUIDED if param2 has CHANGE_MODE (1); param1 > 0 sets the speed | ACCEPTED; DENIED outside a guided mode without the flag, for a bad or zero lat / lon or a frame that is not global; COMMAND_LONG: COMMAND_INT_ONLY |
//! | DO_SET_MISSION_CURRENT 224 | param1 the item (-1 keep) | ACCEPTED (+ MISSION_CURRENT to every link); DENIED for another negative; FAILED for no such item |
//! | DO_SET_HOME 179 | param1 1 (or lat = lon = 0): here; else param5 / param6 (x / y) | ACCEPTED (+ HOME_POSITION to every link) |
//! | SET_MESSAGE_INTERVAL 511 | param1 message id, param2 interval µs, on this link ([`crate::streams`]) | ACCEPTED; DENIED for a message not streamed |
//! | GET_MESSAGE_INTERVAL 510 | MESSAGE_INTERVAL (µs, -1 off) | ACCEPTED |
//! | REQUEST_MESSAGE 512 | param1 message id, sent once on this link (244: MESSAGE_INTERVAL of param2) | ACCEPTED; FAILED for an unknown id (PROTOCOL_VERSION 300 too) |
//! | REQUEST_AUTOPILOT_CAPABILITIES 520 | AUTOPILOT_VERSION (param1 must be 1) | ACCEPTED / FAILED |
//! | GET_HOME_POSITION 410 | HOME_POSITION and GPS_GLOBAL_ORIGIN | ACCEPTED |
//! | DO_SEND_BANNER 42428 | the banner as STATUSTEXT | ACCEPTED |
//! | anything else | nothing | UNSUPPORTED |

use flowguide_core::flow::FlowField;
use flowguide_core::frames::Ned;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::numbers;
use flowguide_mavlink::out::statustext;

use crate::modes::Mode;
use crate::outbox::Out;
use crate::state::VehicleState;
use crate::streams::LinkStreams;
use crate::telemetry::{self, Extras};

/// One command, from COMMAND_LONG or COMMAND_INT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub command: MavCmd,
    /// param1..7 (COMMAND_INT: param5 and param6 as the floats of x and y).
    pub p: [f32; 7],
    /// COMMAND_INT's frame and x, y; `None` for COMMAND_LONG.
    pub int: Option<(MavFrame, i32, i32)>,
}

impl Command {
    pub fn of_long(c: &COMMAND_LONG_DATA) -> Self {
        Self {
            command: c.command,
            p: [
                c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
            ],
            int: None,
        }
    }

    pub fn of_int(c: &COMMAND_INT_DATA) -> Self {
        Self {
            command: c.command,
            p: [
                c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
            ],
            int: Some((c.frame, c.x, c.y)),
        }
    }
}

/// Everything a command may touch.
pub struct Ctx<'a, F: FlowField + ?Sized> {
    /// The link the command came in on.
    pub link: usize,
    pub v: &'a mut VehicleState,
    pub streams: &'a mut [LinkStreams],
    pub flow: &'a F,
    pub extras: Extras,
}

/// A lat / lon (degrees x 1e7) that ArduPilot's `check_latlng` accepts.
pub(crate) fn valid_latlon(lat_e7: i32, lon_e7: i32) -> bool {
    numbers::valid_lat_e7(lat_e7) && numbers::valid_lon_e7(lon_e7)
}

/// Sets the mode, saying why on `out` if it refuses.
pub fn set_mode<F: FlowField + ?Sized>(
    ctx: &mut Ctx<F>,
    number: u32,
    out: &mut Vec<Out>,
) -> MavResult {
    let Some(mode) = Mode::from_number(number) else {
        let text = format!("unsupported mode {number}");
        out.push(Out::to(
            ctx.link,
            statustext(MavSeverity::MAV_SEVERITY_WARNING, &text),
        ));
        return MavResult::MAV_RESULT_DENIED;
    };
    match ctx.v.set_mode(mode) {
        Ok(()) => {
            out.push(Out::to(ctx.link, telemetry::heartbeat(ctx.v)));
            MavResult::MAV_RESULT_ACCEPTED
        }
        Err(why) => {
            out.push(Out::all(statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                &why,
            )));
            MavResult::MAV_RESULT_FAILED
        }
    }
}

/// Carries out `c`; returns the result for the COMMAND_ACK and what to send after it.
// GET_MESSAGE_INTERVAL, REQUEST_AUTOPILOT_CAPABILITIES and GET_HOME_POSITION are superseded by
// REQUEST_MESSAGE, but MAVSDK, DroneKit and MAVProxy send them.
#[allow(deprecated)]
pub fn handle<F: FlowField + ?Sized>(c: &Command, ctx: &mut Ctx<F>) -> (MavResult, Vec<Out>) {
    use MavCmd::*;
    use MavResult::*;
    let mut out = Vec::new();
    let link = ctx.link;
    let p = c.p;
    let r = match c.command {
        MAV_CMD_DO_SET_MODE => {
            let flags = if p[0].is_finite() { p[0] as u32 } else { 0 };
            if flags & MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as u32 == 0 {
                MAV_RESULT_DENIED
            } else {
                set_mode(ctx, p[1] as u32, &mut out)
            }
        }
        MAV_CMD_COMPONENT_ARM_DISARM => {
            if p[0] != 0.0 && p[0] != 1.0 {
                MAV_RESULT_DENIED
            } else {
                match ctx.v.set_armed(p[0] == 1.0) {
                    Ok(()) => {
                        out.push(Out::to(link, telemetry::heartbeat(ctx.v)));
                        MAV_RESULT_ACCEPTED
                    }
                    Err(why) => {
                        out.push(Out::all(statustext(
                            MavSeverity::MAV_SEVERITY_WARNING,
                            &why,
                        )));
                        MAV_RESULT_FAILED
                    }
                }
            }
        }
        MAV_CMD_MISSION_START => set_mode(ctx, Mode::Auto.number(), &mut out),
        MAV_CMD_NAV_RETURN_TO_LAUNCH => set_mode(ctx, Mode::Rtl.number(), &mut out),
        MAV_CMD_DO_CHANGE_SPEED => {
            if ctx.v.change_speed(p[1] as f64) {
                MAV_RESULT_ACCEPTED
            } else {
                MAV_RESULT_FAILED
            }
        }
        MAV_CMD_DO_REPOSITION => reposition(c, ctx, &mut out),
        MAV_CMD_DO_SET_MISSION_CURRENT => {
            let n = ctx.v.mission.items().len();
            if p[0] == -1.0 {
                MAV_RESULT_ACCEPTED
            } else if !(p[0].is_finite() && p[0] >= 0.0) {
                MAV_RESULT_DENIED
            } else if p[0] > i16::MAX as f32 || !ctx.v.auto.set_current(p[0] as u16, n) {
                MAV_RESULT_FAILED
            } else {
                let ids = telemetry::messages(42, ctx.v, ctx.flow, &ctx.extras);
                out.extend(ids.into_iter().map(Out::all));
                MAV_RESULT_ACCEPTED
            }
        }
        MAV_CMD_DO_SET_HOME => {
            let f = &ctx.v.boat.frames;
            let (lat, lon) = match c.int {
                Some((_, x, y)) => (x as f64 * 1e-7, y as f64 * 1e-7),
                None => (p[4] as f64, p[5] as f64),
            };
            if p[0] == 1.0 || (lat == 0.0 && lon == 0.0) {
                let here = ctx.v.boat.ned();
                ctx.v.set_home(here);
                MAV_RESULT_ACCEPTED
            } else if lat.abs() <= 90.0 && lon.abs() <= 180.0 {
                let home = f.global_to_ned(lat, lon);
                ctx.v.set_home(home);
                MAV_RESULT_ACCEPTED
            } else {
                MAV_RESULT_DENIED
            }
        }
        MAV_CMD_SET_MESSAGE_INTERVAL => {
            let tau = ctx.v.boat.tau_us;
            let ok = p[0].is_finite()
                && p[0] >= 0.0
                && ctx.streams[link].set_interval(p[0] as u32, p[1] as f64, tau);
            if ok {
                MAV_RESULT_ACCEPTED
            } else {
                MAV_RESULT_DENIED
            }
        }
        MAV_CMD_GET_MESSAGE_INTERVAL => {
            out.push(Out::to(link, message_interval(ctx, p[0])));
            MAV_RESULT_ACCEPTED
        }
        MAV_CMD_REQUEST_MESSAGE => {
            let id = if p[0].is_finite() && p[0] >= 0.0 {
                p[0] as u32
            } else {
                u32::MAX
            };
            if id == 244 {
                out.push(Out::to(link, message_interval(ctx, p[1])));
                MAV_RESULT_ACCEPTED
            } else if telemetry::knows(id) {
                let msgs = telemetry::messages(id, ctx.v, ctx.flow, &ctx.extras);
                out.extend(msgs.into_iter().map(|m| Out::to(link, m)));
                MAV_RESULT_ACCEPTED
            } else {
                MAV_RESULT_FAILED
            }
        }
        MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
            if p[0] == 1.0 {
                out.push(Out::to(link, telemetry::autopilot_version(ctx.extras.sys)));
                MAV_RESULT_ACCEPTED
            } else {
                MAV_RESULT_FAILED
            }
        }
        MAV_CMD_GET_HOME_POSITION => {
            for id in [242, 49] {
                let msgs = telemetry::messages(id, ctx.v, ctx.flow, &ctx.extras);
                out.extend(msgs.into_iter().map(|m| Out::to(link, m)));
            }
            MAV_RESULT_ACCEPTED
        }
        MAV_CMD_DO_SEND_BANNER => {
            for line in telemetry::banner() {
                out.push(Out::to(
                    link,
                    statustext(MavSeverity::MAV_SEVERITY_INFO, &line),
                ));
            }
            MAV_RESULT_ACCEPTED
        }
        _ => MAV_RESULT_UNSUPPORTED,
    };
    (r, out)
}

fn message_interval<F: FlowField + ?Sized>(ctx: &Ctx<F>, id: f32) -> MavMessage {
    let id = if id.is_finite() && id >= 0.0 && id <= u16::MAX as f32 {
        id as u32
    } else {
        u32::MAX
    };
    let interval_us = if !crate::streams::is_streamed(id) {
        0
    } else {
        ctx.streams[ctx.link]
            .interval_us(id)
            .map_or(-1, |iv| iv.min(i32::MAX as u64) as i32)
    };
    MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
        message_id: id.min(u16::MAX as u32) as u16,
        interval_us,
    })
}

fn reposition<F: FlowField + ?Sized>(
    c: &Command,
    ctx: &mut Ctx<F>,
    out: &mut Vec<Out>,
) -> MavResult {
    use MavResult::*;
    let Some((frame, x, y)) = c.int else {
        return MAV_RESULT_COMMAND_INT_ONLY;
    };
    let change_mode = c.p[1].is_finite()
        && (c.p[1] as u32)
            & MavDoRepositionFlags::MAV_DO_REPOSITION_FLAGS_CHANGE_MODE.bits() as u32
            != 0;
    if !ctx.v.in_guided_mode() && !change_mode {
        return MAV_RESULT_DENIED;
    }
    if !valid_latlon(x, y) || (x == 0 && y == 0) || !numbers::is_global(frame) {
        return MAV_RESULT_DENIED;
    }
    if !ctx.v.in_guided_mode() && set_mode(ctx, Mode::Guided.number(), out) != MAV_RESULT_ACCEPTED {
        return MAV_RESULT_FAILED;
    }
    if c.p[0] > 0.0 && !ctx.v.change_speed(c.p[0] as f64) {
        return MAV_RESULT_FAILED;
    }
    let dest: Ned = ctx
        .v
        .boat
        .frames
        .global_to_ned(x as f64 * 1e-7, y as f64 * 1e-7);
    if !ctx.v.set_target(dest) {
        return MAV_RESULT_FAILED;
    }
    out.push(Out::all(statustext(
        MavSeverity::MAV_SEVERITY_INFO,
        "Reposition: guided target set",
    )));
    MAV_RESULT_ACCEPTED
}

//! Frames for driving the guidance state machine without sockets; running the binary ([`cli`]).

#![allow(dead_code)]

pub mod cli;
pub mod kkt;

use flowguide_mavlink::codec::{decode, encode, DecodeStats, Frame};
use flowguide_mavlink::{MavMessage, MavlinkVersion};
use mavlink::MavHeader;

/// `msg` as a frame from (`sys`, `comp`).
pub fn frame(sys: u8, comp: u8, msg: MavMessage) -> Frame {
    let h = MavHeader {
        system_id: sys as u32,
        component_id: comp,
        sequence: 0,
    };
    let bytes = encode(MavlinkVersion::V2, h, &msg);
    decode(&bytes, &mut DecodeStats::default()).remove(0)
}

/// The vehicle's LOCAL_POSITION_NED at model point `p` (through `frames`), stamped
/// `time_boot_ms`.
pub fn position_report(
    frames: &flowguide_core::frames::ModelFrame,
    p: [f64; 2],
    time_boot_ms: u32,
) -> MavMessage {
    use flowguide_mavlink::dialect::*;
    let n = frames.model_to_ned(p);
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms,
        x: n.north as f32,
        y: n.east as f32,
        ..Default::default()
    })
}

/// A frame from the vehicle (1, 1).
pub fn from_vehicle(msg: MavMessage) -> Frame {
    frame(1, 1, msg)
}

/// The vehicle's HEARTBEAT: an armed ArduPilot boat in GUIDED (mode 15).
pub fn heartbeat_armed_guided() -> MavMessage {
    use flowguide_mavlink::dialect::*;
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 15,
        mavtype: MavType::MAV_TYPE_SURFACE_BOAT,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// PARAM_SET of `name` to `v` on the guidance (1, 191).
pub fn param_set(name: &str, v: f32) -> MavMessage {
    use flowguide_mavlink::dialect::*;
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: v,
        target_system: 1,
        target_component: 191,
        param_id: name.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

/// COMMAND_LONG MAV_CMD_MISSION_START to the guidance (component 191): start its own mission.
pub fn mission_start() -> MavMessage {
    use flowguide_mavlink::dialect::*;
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_MISSION_START,
        target_system: 1,
        target_component: 191,
        ..Default::default()
    })
}

/// From the ground station (255, 190).
pub fn from_gcs(msg: MavMessage) -> Frame {
    frame(255, 190, msg)
}

/// MISSION_COUNT of `n` items to the guidance.
pub fn mission_count(n: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(flowguide_mavlink::dialect::MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 191,
        ..Default::default()
    })
}

/// A NAV_LOITER_UNLIM item `seq` at local north `x`, east `y` (metres x 1e4) for the guidance.
pub fn loiter_item(seq: u16, x: i32, y: i32) -> MavMessage {
    use flowguide_mavlink::dialect::*;
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        seq,
        command: MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
        frame: MavFrame::MAV_FRAME_LOCAL_NED,
        x,
        y,
        target_system: 1,
        target_component: 191,
        ..Default::default()
    })
}

//! NaN in a mission item's parameters, as the MAVLink definitions allow it: per supported
//! command and parameter (1..4), an item with NaN there is accepted by the vehicle and by the
//! guidance exactly when the parameter's definition in `common.xml` gives NaN a meaning
//! (transcribed below), and refused with `INVALID_PARAMn` otherwise; an infinity never passes.
//! MAVSDK and QGroundControl send NaN yaws (param4) on waypoints and loiters.

use flowguide_core::flow::{DoubleGyre, FlowField};
use flowguide_core::frames::ModelFrame;
use flowguide_mavlink::dialect::{MavCmd, MavFrame, MavMissionResult, MISSION_ITEM_INT_DATA};
use flowguide_mission::{Geo, MissionItem};

/// Parameters 1..4 of each supported mission command as `common.xml` defines them.
const DEFINITIONS: &[(MavCmd, [&str; 4])] = &[
    (
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        [
            "Hold time. (ignored by fixed wing, time to stay at waypoint for rotary wing)",
            "Acceptance radius (if the sphere with this radius is hit, the waypoint counts as reached)",
            "0 to pass through the WP, if > 0 radius to pass by WP. Positive value for clockwise orbit, negative value for counter-clockwise orbit. Allows trajectory control.",
            "Desired yaw angle at waypoint (rotary wing). NaN to use the current system yaw heading mode (e.g. yaw towards next waypoint, yaw to home, etc.).",
        ],
    ),
    (
        MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
        [
            "Empty",
            "Empty",
            "Loiter radius around waypoint for forward-only moving vehicles (not multicopters). If positive loiter clockwise, else counter-clockwise",
            "Desired yaw angle. NaN to use the current system yaw heading mode (e.g. yaw towards next waypoint, yaw to home, etc.).",
        ],
    ),
    (
        MavCmd::MAV_CMD_NAV_LOITER_TIME,
        [
            "Loiter time (only starts once Lat, Lon and Alt is reached).",
            "Leave loiter circle only when track heading towards the next waypoint (MAV_BOOL_FALSE: Leave on time expiry). Values not equal to 0 or 1 are invalid.",
            "Loiter radius around waypoint for forward-only moving vehicles (not multicopters). If positive loiter clockwise, else counter-clockwise.",
            "Loiter circle exit location and/or path to next waypoint (\"xtrack\") for forward-only moving vehicles (not multicopters). 0 for the vehicle to converge towards the center xtrack when it leaves the loiter (the line between the centers of the current and next waypoint), 1 to converge to the direct line between the location that the vehicle exits the loiter radius and the next waypoint. NaN to use the current system default xtrack behaviour.",
        ],
    ),
    (
        MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
        ["Empty", "Empty", "Empty", "Empty"],
    ),
    (
        MavCmd::MAV_CMD_NAV_GUIDED_ENABLE,
        [
            "Guided mode on (MAV_BOOL_FALSE: Off). Values not equal to 0 or 1 are invalid.",
            "Empty",
            "Empty",
            "Empty",
        ],
    ),
    (
        MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        [
            "Speed type of value set in param2 (such as airspeed, ground speed, and so on)",
            "Speed (-1 indicates no change, -2 indicates return to default vehicle speed)",
            "Throttle (-1 indicates no change, -2 indicates return to default vehicle throttle value)",
            "reserved, default 0",
        ],
    ),
];

const INVALID: [MavMissionResult; 4] = [
    MavMissionResult::MAV_MISSION_INVALID_PARAM1,
    MavMissionResult::MAV_MISSION_INVALID_PARAM2,
    MavMissionResult::MAV_MISSION_INVALID_PARAM3,
    MavMissionResult::MAV_MISSION_INVALID_PARAM4,
];

/// A valid item of `command` (a point inside the flow domain; param1 1 where it switches on)
/// with `value` in parameter `index` (1..4).
#[allow(deprecated)] // MAV_FRAME_GLOBAL_INT, as ground stations send it.
fn item(command: MavCmd, index: usize, value: f32, f: &ModelFrame) -> MISSION_ITEM_INT_DATA {
    let (lat, lon) = f.model_to_global([1.0, 0.5]);
    let mut d = MISSION_ITEM_INT_DATA {
        command,
        frame: MavFrame::MAV_FRAME_GLOBAL_INT,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        autocontinue: 1,
        ..Default::default()
    };
    if command == MavCmd::MAV_CMD_NAV_GUIDED_ENABLE {
        d.param1 = 1.0;
    }
    match index {
        1 => d.param1 = value,
        2 => d.param2 = value,
        3 => d.param3 = value,
        _ => d.param4 = value,
    }
    d
}

#[test]
fn the_vehicle_takes_nan_exactly_where_the_definition_gives_it_a_meaning() {
    let f = ModelFrame::default();
    let geo = Geo {
        frames: &f,
        domain: DoubleGyre::default().domain(),
    };
    for (command, params) in DEFINITIONS {
        for (i, text) in params.iter().enumerate() {
            let index = i + 1;
            let got = MissionItem::from_int(&item(*command, index, f32::NAN, &f), &geo);
            if text.contains("NaN") {
                assert!(got.is_ok(), "{command:?} param{index} NaN: {got:?}");
            } else {
                assert_eq!(got.unwrap_err(), INVALID[i], "{command:?} param{index} NaN");
            }
            let inf = MissionItem::from_int(&item(*command, index, f32::INFINITY, &f), &geo);
            assert_eq!(inf.unwrap_err(), INVALID[i], "{command:?} param{index} inf");
        }
    }
}

#[test]
fn the_guidance_takes_nan_where_the_vehicle_does_for_the_commands_it_flies() {
    use flowguide_guidance::mission::check_item;
    use flowguide_mission::WireItem;
    let f = ModelFrame::default();
    let flow = DoubleGyre::default();
    let geo = Geo {
        frames: &f,
        domain: flow.domain(),
    };
    let flies = [
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
        MavCmd::MAV_CMD_NAV_LOITER_TIME,
    ];
    for (command, params) in DEFINITIONS.iter().filter(|(c, _)| flies.contains(c)) {
        for (i, text) in params.iter().enumerate() {
            let index = i + 1;
            let wire = WireItem::of_int(&item(*command, index, f32::NAN, &f));
            let got = check_item(wire, &geo, &flow);
            if text.contains("NaN") {
                assert!(got.is_ok(), "{command:?} param{index} NaN: {got:?}");
            } else {
                assert_eq!(got.unwrap_err(), INVALID[i], "{command:?} param{index} NaN");
            }
        }
    }
}

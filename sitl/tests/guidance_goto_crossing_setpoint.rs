//! A ground station's goto that reaches the autopilot while the guidance streams is flown, even
//! when one of the guidance's setpoints, already on its way, arrives right after it and replaces
//! the autopilot's position target (the latest target wins, as in ArduPilot): the autopilot
//! reports the new target to every link as it takes it, so the guidance hears of it before
//! that setpoint can hide it. The situation of a mission flown in AUTO, then GUIDED (the
//! guidance keeps station at the last item) and a goto: DO_REPOSITION (MAVProxy's `guided`,
//! MAVSDK), MISSION_ITEM_INT with current = 2 (older MAVProxy, QGC) and
//! SET_POSITION_TARGET_GLOBAL_INT with a position. Vehicle and guidance in one loop, no
//! sockets ([`common::duo`]).

mod common;

use common::duo::{still_at, Duo};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

/// The station the guidance keeps (the mission's only item) and the goto, model frame.
const STATION: [f64; 2] = [0.98, 0.5];
const GOTO: [f64; 2] = [0.9, 0.55];
/// The guidance's default acceptance radius (m), and what a 1e-7 degree point leaves.
const RADIUS_M: f64 = 5.0 + 0.05;
/// What a point's round trip through 1e-7 degrees leaves, model units (0.05 m).
const E7_TOL: f64 = 5e-4;

/// The guidance's setpoint on its way: a velocity (mask 0x0DC7), LOCAL_NED.
fn setpoint(time_boot_ms: u32) -> MavMessage {
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms,
        vx: 0.01,
        type_mask: PositionTargetTypemask::from_bits_truncate(0x0DC7),
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        ..Default::default()
    })
}

/// The goto in each form a ground station sends it, with its name.
fn gotos(d: &Duo) -> [(&'static str, MavMessage); 3] {
    let (lat, lon) = d.b.cfg.frames.model_to_global(GOTO);
    let (x, y) = ((lat * 1e7).round() as i32, (lon * 1e7).round() as i32);
    let frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
    [
        (
            "DO_REPOSITION",
            MavMessage::COMMAND_INT(COMMAND_INT_DATA {
                param1: -1.0,
                param2: 1.0, // MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, as MAVProxy sends it
                x,
                y,
                command: MavCmd::MAV_CMD_DO_REPOSITION,
                target_system: 1,
                target_component: 1,
                frame,
                ..Default::default()
            }),
        ),
        (
            "MISSION_ITEM_INT current = 2",
            MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                x,
                y,
                command: MavCmd::MAV_CMD_NAV_WAYPOINT,
                frame,
                current: 2,
                target_system: 1,
                target_component: 1,
                ..Default::default()
            }),
        ),
        (
            "SET_POSITION_TARGET_GLOBAL_INT",
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
                lat_int: x,
                lon_int: y,
                type_mask: PositionTargetTypemask::from_bits_truncate(0x0DF8),
                target_system: 1,
                target_component: 1,
                coordinate_frame: frame,
                ..Default::default()
            }),
        ),
    ]
}

/// Whether model point `g` is the goto, as far as 1e-7 degrees hold it.
fn at_goto(g: [f64; 2]) -> bool {
    (g[0] - GOTO[0]).hypot(g[1] - GOTO[1]) < E7_TOL
}

fn said(d: &Duo, text: &str) -> bool {
    d.guidance_texts.iter().any(|t| t == text)
}

/// A mission of one waypoint flown in AUTO, then GUIDED: the guidance streams, keeping station
/// at the waypoint.
fn streaming_at_the_station() -> Duo {
    let mut d = Duo::new(still_at([1.0, 0.5]));
    let items = vec![
        d.home_placeholder(),
        d.item(MavCmd::MAV_CMD_NAV_WAYPOINT, STATION, 0.0),
    ];
    assert_eq!(d.upload(&items), MavMissionResult::MAV_MISSION_ACCEPTED);
    d.arm();
    assert_eq!(d.mode(10), MavResult::MAV_RESULT_ACCEPTED);
    d.run_until(200.0, |d| {
        d.gcs_current()
            .is_some_and(|c| c.mission_state == MissionState::MISSION_STATE_COMPLETE)
    })
    .expect("AUTO completes the mission");
    assert_eq!(d.mode(15), MavResult::MAV_RESULT_ACCEPTED);
    let applied = d.b.ap.v.setpoints.applied;
    let station = format!(
        "guidance active: goal ({:.3}, {:.3})",
        STATION[0], STATION[1]
    );
    d.run_until(10.0, |d| {
        said(d, &station) && d.b.ap.v.setpoints.applied > applied
    })
    .expect("the guidance streams at the station");
    d
}

#[test]
fn a_goto_crossed_by_a_setpoint_on_its_way_is_flown() {
    let taken = format!(
        "guidance: goto, station-keeping at ({:.3}, {:.3})",
        GOTO[0], GOTO[1]
    );
    for i in 0..3 {
        let mut d = streaming_at_the_station();
        let (name, goto) = gotos(&d)[i].clone();
        let ms = (d.b.ap.tau_us() / 1000) as u32;
        let back = d.gcs_crossing(goto, Some(setpoint(ms)));
        let refused = back.iter().any(|m| match m {
            MavMessage::COMMAND_ACK(a) => a.result != MavResult::MAV_RESULT_ACCEPTED,
            MavMessage::MISSION_ACK(a) => a.mavtype != MavMissionResult::MAV_MISSION_ACCEPTED,
            _ => false,
        });
        assert!(!refused, "{name}: {back:?}");
        d.run_until(10.0, |d| said(d, &taken) && d.g.goal().is_ok_and(at_goto))
            .unwrap_or_else(|| panic!("{name}: the guidance never takes the goto"));
        d.run_until(600.0, |d| d.dist_m(GOTO) <= RADIUS_M)
            .unwrap_or_else(|| panic!("{name}: the goto is not flown, {} m off", d.dist_m(GOTO)));
    }
}

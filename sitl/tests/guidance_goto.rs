//! A ground station's goto goes to the autopilot (DO_REPOSITION as MAVSDK sends it, DroneKit's
//! `simple_goto` MISSION_ITEM with current = 2); the autopilot reports its target
//! (POSITION_TARGET_GLOBAL_INT) and the guidance makes it a flow-aware station-keeping goal:
//! it steers there with its own setpoints and keeps station. Leaving GUIDED ends it. Vehicle
//! and guidance in one loop, no sockets ([`common::duo`]).

#![allow(deprecated)] // MISSION_ITEM: what DroneKit sends

mod common;

use common::duo::Duo;
use flowguide_config::Config;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

/// The guidance's default acceptance radius (m).
const RADIUS_M: f64 = 5.0;

fn active_towards(d: &Duo, p: [f64; 2]) -> bool {
    let want = format!("guidance active: goal ({:.3}, {:.3})", p[0], p[1]);
    d.guidance_texts.iter().any(|t| t == &want)
}

fn gotos(d: &Duo) -> usize {
    d.guidance_texts
        .iter()
        .filter(|t| t.starts_with("guidance: goto, station-keeping"))
        .count()
}

fn goto_taken(d: &Duo, p: [f64; 2]) -> bool {
    let want = format!(
        "guidance: goto, station-keeping at ({:.3}, {:.3})",
        p[0], p[1]
    );
    d.guidance_texts.iter().any(|t| t == &want)
}

#[test]
fn gotos_reported_by_the_vehicle_become_the_guidances_goals() {
    // The default current (the double gyre), near the left gyre's centre, where the boat can
    // hold against it.
    let mut cfg = Config::default();
    cfg.scenario.start = [0.55, 0.5];
    let mut d = Duo::new(cfg);
    d.arm();
    assert_eq!(d.mode(15), MavResult::MAV_RESULT_ACCEPTED);
    d.run_until(2.0, |_| false);
    assert!(d.g.goal().is_err(), "no goal yet");
    // MAVSDK's goto_location: COMMAND_INT DO_REPOSITION, frame GLOBAL_INT, change-mode flag.
    let a = [0.5, 0.45];
    let (lat, lon) = d.b.cfg.frames.model_to_global(a);
    let back = d.gcs(MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        param1: f32::NAN,
        param2: 1.0,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        command: MavCmd::MAV_CMD_DO_REPOSITION,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_INT,
        ..Default::default()
    }));
    assert!(back.iter().any(|m| matches!(m, MavMessage::COMMAND_ACK(k)
        if k.result == MavResult::MAV_RESULT_ACCEPTED)));
    d.run_until(5.0, |d| goto_taken(d, a) && active_towards(d, a))
        .expect("the guidance takes the goto");
    d.run_until(600.0, |d| d.dist_m(a) <= RADIUS_M)
        .expect("it gets there");
    let applied = d.b.ap.v.setpoints.applied;
    assert!(applied > 0, "the guidance's setpoints steered");
    // It keeps station there, against the current.
    d.run_until(200.0, |_| false);
    assert!(d.dist_m(a) <= 2.0 * RADIUS_M, "{}", d.dist_m(a));

    // DroneKit's simple_goto: MISSION_ITEM, current = 2, frame GLOBAL_RELATIVE_ALT, degrees.
    let b = [0.55, 0.55];
    let (lat, lon) = d.b.cfg.frames.model_to_global(b);
    let back = d.gcs(MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
        x: lat as f32,
        y: lon as f32,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        current: 2,
        target_system: 1,
        target_component: 0,
        ..Default::default()
    }));
    assert!(back.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(k)
        if k.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)));
    // Its point in f32 degrees is off by up to a metre: any new goto announced is it.
    d.run_until(5.0, |d| gotos(d) == 2)
        .expect("the guidance takes the second goto");
    // An f32 holds these degrees to about a metre.
    d.run_until(600.0, |d| d.dist_m(b) <= RADIUS_M + 1.0)
        .expect("the second goto is flown");
    assert_eq!(gotos(&d), 2, "each goto taken once");

    // Out of GUIDED the goto is over.
    d.mode(4);
    d.run_until(5.0, |d| d.g.goal().is_err())
        .expect("idle in HOLD");
    d.mode(15);
    d.run_until(5.0, |_| false);
    assert!(d.g.goal().is_err(), "no goal left after HOLD");
}

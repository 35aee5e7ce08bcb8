//! The guidance asks for the telemetry it needs on its own link, so a ground station's rate
//! choices on its link never stop the thrust; and when its own link's position reports are
//! turned off (SR1_POSITION 0), it asks for them again and the mission still completes.
//! Vehicle and guidance in one loop, no sockets ([`common::duo`]).

mod common;

use common::duo::{still_at, Duo};
use flowguide_config::Config;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

/// The guidance's default acceptance radius (m), and what a 1e-7 degree point leaves.
const RADIUS_M: f64 = 5.0;
const E7_TOL_M: f64 = 0.05;

/// Boots at model (1.0, 0.5) in still water.
fn config() -> Config {
    still_at([1.0, 0.5])
}

fn fly_two_waypoints(d: &mut Duo) {
    let items = vec![
        d.home_placeholder(),
        d.item(MavCmd::MAV_CMD_NAV_WAYPOINT, [0.9, 0.5], 0.0),
        d.item(MavCmd::MAV_CMD_NAV_WAYPOINT, [0.9, 0.6], 0.0),
    ];
    assert_eq!(d.upload(&items), MavMissionResult::MAV_MISSION_ACCEPTED);
    d.arm();
    assert_eq!(d.mode(15), MavResult::MAV_RESULT_ACCEPTED);
}

fn positions(msgs: &[MavMessage]) -> usize {
    msgs.iter()
        .filter(|m| matches!(m, MavMessage::LOCAL_POSITION_NED(_)))
        .count()
}

#[test]
fn a_ground_station_turning_positions_off_on_its_link_does_not_stop_the_mission() {
    let mut d = Duo::new(config());
    d.run_until(3.0, |_| false);
    let r = d.command(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [32.0, -1.0, 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    let heard = d.gcs_heard.len();
    fly_two_waypoints(&mut d);
    d.run_until(800.0, |d| d.g.mirror().flying() == (2, true))
        .expect("the mission completes");
    assert!(d.dist_m([0.9, 0.6]) <= RADIUS_M + E7_TOL_M);
    assert_eq!(positions(&d.gcs_heard[heard..]), 0, "off on the GCS link");
    assert_eq!(d.b.ap.v.setpoints.timeouts, 0);
}

#[test]
fn positions_turned_off_on_the_companion_link_are_asked_for_again() {
    let mut d = Duo::new(config());
    d.run_until(3.0, |_| false);
    let asked = d.g.rates().requests;
    assert!(asked >= 4, "every wanted message asked for: {asked}");
    fly_two_waypoints(&mut d);
    d.run_until(50.0, |_| false);
    // A ground station sets the companion link's (SR1) position group to 0 Hz.
    let back = d.gcs(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 0.0,
        target_system: 1,
        target_component: 1,
        param_id: "SR1_POSITION".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    assert!(back
        .iter()
        .any(|m| matches!(m, MavMessage::PARAM_VALUE(p) if p.param_value == 0.0)));
    d.run_until(800.0, |d| d.g.mirror().flying() == (2, true))
        .expect("the mission completes");
    assert!(d.g.rates().requests > asked, "asked again");
    assert!(d.dist_m([0.9, 0.6]) <= RADIUS_M + E7_TOL_M);
}

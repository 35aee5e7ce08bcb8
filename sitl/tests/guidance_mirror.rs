//! The guidance mirrors the vehicle's mission: it downloads it from the autopilot (component 1)
//! when it starts and whenever the plan id changes, flies it with its MPC when the vehicle is in
//! GUIDED, and keeps the autopilot's current item in step, so the ground station sees the
//! progress in the autopilot's own MISSION_CURRENT. Vehicle and guidance in one loop, no
//! sockets ([`common::duo`]).

mod common;

use common::duo::{still_at, Duo};
use flowguide_config::Config;
use flowguide_mavlink::dialect::*;

/// The guidance's default acceptance radius (m), and what a 1e-7 degree point leaves.
const RADIUS_M: f64 = 5.0;
const E7_TOL_M: f64 = 0.05;

/// Boots at model (1.0, 0.5) in still water.
fn config() -> Config {
    still_at([1.0, 0.5])
}

fn two_waypoints(d: &Duo, a: [f64; 2], b: [f64; 2]) -> Vec<MISSION_ITEM_INT_DATA> {
    vec![
        d.home_placeholder(),
        d.item(MavCmd::MAV_CMD_NAV_WAYPOINT, a, 0.0),
        d.item(MavCmd::MAV_CMD_NAV_WAYPOINT, b, 0.0),
    ]
}

#[test]
fn guided_flies_the_vehicles_mission_and_the_ground_station_sees_the_progress() {
    let mut d = Duo::new(config());
    let items = two_waypoints(&d, [0.9, 0.5], [0.9, 0.6]);
    assert_eq!(d.upload(&items), MavMissionResult::MAV_MISSION_ACCEPTED);
    let id = d.b.ap.v.mission.plan_id();
    assert_ne!(id, 0);
    d.run_until(5.0, |d| d.g.mirror().plan_id() == Some(id))
        .expect("the guidance reads the new plan");
    assert_eq!(d.g.mirror().entries().len(), 2, "home is not an item");
    d.arm();
    assert_eq!(d.mode(15), MavResult::MAV_RESULT_ACCEPTED);
    // 10 m west, then 10 m north, at most 0.125 m/s.
    d.run_until(400.0, |d| d.gcs_current().is_some_and(|c| c.seq == 2))
        .expect("the ground station sees item 2 current");
    assert!(d.dist_m([0.9, 0.5]) < 2.0 * RADIUS_M);
    d.run_until(400.0, |d| d.g.mirror().flying() == (2, true))
        .expect("the guidance finishes the mission");
    assert!(d.dist_m([0.9, 0.6]) <= RADIUS_M + E7_TOL_M);
    assert!(d.g.stats().solves > 5, "{:?}", d.g.stats());
    assert!(d.b.ap.v.setpoints.applied > 0);
    assert!(d
        .guidance_texts
        .iter()
        .any(|t| t.contains("mission complete")));
    // After the last item it keeps station there.
    d.run_until(100.0, |_| false);
    assert!(d.dist_m([0.9, 0.6]) <= RADIUS_M + E7_TOL_M);
}

#[test]
fn a_new_plan_is_read_again_and_flown_from_the_vehicles_current_item() {
    let mut d = Duo::new(config());
    let first = two_waypoints(&d, [0.9, 0.5], [0.9, 0.6]);
    d.upload(&first);
    d.arm();
    d.mode(15);
    d.run_until(400.0, |d| d.g.mirror().flying().0 == 2)
        .expect("item 1 done");
    // A ground station uploads another plan mid-flight; out of AUTO the vehicle starts it over.
    let second = two_waypoints(&d, [1.0, 0.4], [1.1, 0.4]);
    assert_eq!(d.upload(&second), MavMissionResult::MAV_MISSION_ACCEPTED);
    let id = d.b.ap.v.mission.plan_id();
    d.run_until(5.0, |d| d.g.mirror().plan_id() == Some(id))
        .expect("the new plan is read");
    assert_eq!(d.g.mirror().flying(), (1, false));
    d.run_until(600.0, |d| d.g.mirror().flying() == (2, true))
        .expect("the new plan is flown");
    assert!(d.dist_m([1.1, 0.4]) <= RADIUS_M + E7_TOL_M);
    assert!(d.g.mirror().downloads >= 3, "at start, and once per plan");
}

#[test]
fn nav_guided_enable_in_auto_hands_the_steering_to_the_guidance_until_its_point() {
    let mut d = Duo::new(config());
    let items = vec![
        d.home_placeholder(),
        d.item(MavCmd::MAV_CMD_NAV_GUIDED_ENABLE, [0.9, 0.5], 1.0),
        d.item(MavCmd::MAV_CMD_NAV_WAYPOINT, [0.9, 0.6], 0.0),
    ];
    d.upload(&items);
    d.arm();
    assert_eq!(d.mode(10), MavResult::MAV_RESULT_ACCEPTED);
    d.run_until(600.0, |d| {
        d.gcs_current()
            .is_some_and(|c| c.mission_state == MissionState::MISSION_STATE_COMPLETE)
    })
    .expect("the mission completes in AUTO");
    // The hand-over leg was the guidance's: its setpoints were applied, its solves ran.
    assert!(d.b.ap.v.setpoints.applied > 0);
    assert!(d.g.stats().solves > 0);
    assert!(d
        .guidance_texts
        .iter()
        .any(|t| t.starts_with("guidance active")));
}

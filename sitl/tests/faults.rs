//! Missions flown through a faulty link between the vehicle and the guidance: 20% loss each
//! way with 200 ms (vehicle time) latency still reaches the goal and keeps station, scoring
//! like the offline loop from the same start; a silent window trips the vehicle's setpoint
//! timeout and the guidance's heartbeat-loss state, and both recover by themselves.

mod common;

use flowguide_sitl::mission_run::MissionSummary;
use flowguide_vehicle::faults::FaultSettings;

/// Allowed relative difference of j_total between the faulty mission and the offline loop.
const J_TOTAL_REL_TOL: f64 = 0.05;
/// How much farther from the goal than the offline loop the faulty mission may end (model
/// units; at station both orbit the goal at about 0.09).
const FINAL_ERROR_TOL: f64 = 0.05;
/// Distance from the goal at the end that counts as station regained after a silence (model
/// units: the settled orbit's radius is about 0.09).
const STATION_TOL: f64 = 0.2;

fn fly(duration: f64, faults: FaultSettings) -> MissionSummary {
    let (cfg, mission) = common::station_keep(100.0, duration);
    let dir = tempfile::tempdir().unwrap();
    common::fly(&cfg, &mission, faults, dir.path())
}

#[test]
fn a_lossy_late_link_still_reaches_the_goal_and_keeps_station() {
    let s = fly(
        30.0,
        FaultSettings {
            loss_in: 0.2,
            loss_out: 0.2,
            latency_s: 0.2,
            seed: 3,
            ..Default::default()
        },
    );
    let f = s.vehicle.faults;
    assert!(f.lost_in > 0 && f.lost_out > 0 && f.delayed > 0, "{f:?}");
    // The waypoint was reached: the vehicle's mission (home, the waypoint, the loiter: a total
    // of 2, which leaves home out as ArduPilot counts) moved on to its loiter item, as a ground station reads progress (the guidance's
    // MISSION_SET_CURRENT is re-sent until MISSION_CURRENT shows it, and MISSION_CURRENT
    // repeats; a single MISSION_ITEM_REACHED can be lost for good).
    let progress = s.mission_current.expect("MISSION_CURRENT heard");
    assert_eq!((progress.seq, progress.total), (2, 2), "{s:#?}");
    let reference = s.reference.as_ref().expect("one goal, so a reference");
    assert!(
        s.mission.summary.final_error < reference.final_error + FINAL_ERROR_TOL,
        "{s:#?}"
    );
    let ratio = s.j_total_ratio.expect("one goal, so a reference");
    assert!(
        (ratio - 1.0).abs() < J_TOTAL_REL_TOL,
        "ratio {ratio}: {s:#?}"
    );
}

#[test]
fn a_silent_link_trips_both_watchdogs_and_both_recover() {
    // 500 s of vehicle time (5 s of wall time at speedup 100) without a datagram either way.
    let s = fly(
        40.0,
        FaultSettings {
            silences: vec![(1200.0, 500.0)],
            ..Default::default()
        },
    );
    assert!(s.vehicle.faults.silenced_in > 0 && s.vehicle.faults.silenced_out > 0);
    assert!(s.vehicle.setpoint_timeouts >= 1, "{s:#?}");
    assert_eq!(s.guidance.link_losses, 1, "{s:#?}");
    let said = |what: &str| s.statustext.iter().any(|t| t.contains(what));
    assert!(said("setpoint timeout"), "{:?}", s.statustext);
    assert!(said("vehicle link restored"), "{:?}", s.statustext);
    // Guidance resumed: setpoints flowed again after the window and station is regained.
    assert!(s.mission.summary.final_error < STATION_TOL, "{s:#?}");
}

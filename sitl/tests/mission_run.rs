//! A mission flown over MAVLink scores like `flowguide simulate` from the same state: the
//! link (transport, re-sent setpoints, the latency between report and setpoint) does not
//! degrade the control.

mod common;

/// Allowed relative difference of j_total between the MAVLink mission and the offline loop.
const J_TOTAL_REL_TOL: f64 = 0.05;

#[test]
fn mavlink_mission_matches_the_offline_loop() {
    // A shorter, slower run than the README's (10 model units at speedup 40: 20 s of wall
    // time), leaving the host slack.
    let (cfg, mission) = common::station_keep(40.0, 10.0);
    let dir = tempfile::tempdir().unwrap();
    let s = common::fly(&cfg, &mission, Default::default(), dir.path());
    let reference = s.reference.clone().expect("one goal, so a reference");
    let ratio = s.mission.summary.j_total / reference.j_total;
    assert!(
        (ratio - 1.0).abs() < J_TOTAL_REL_TOL,
        "ratio {ratio}: {s:#?}"
    );
    assert_eq!(s.mission.summary.steps, 100);
    assert!(s.guidance.solves >= 100);
    for f in ["vehicle.tlog", "guidance.tlog", "track.png", "summary.json"] {
        assert!(dir.path().join(f).metadata().unwrap().len() > 0, "{f}");
    }
}

#[test]
fn a_signed_mission_flies_signed_end_to_end() {
    // The same short mission with [vehicle.signing]: the runner's ground station, the vehicle
    // and the guidance all sign on one key, nothing is refused, and the score is the same.
    let (mut cfg, mission) = common::station_keep(40.0, 10.0);
    let dir = tempfile::tempdir().unwrap();
    let key = dir.path().join("signing.key");
    std::fs::write(&key, format!("{}\n", "3c".repeat(32))).unwrap();
    cfg.vehicle.signing = Some(flowguide_vehicle::config::SigningSettings {
        key_file: Some(key.to_str().unwrap().into()),
        allow_setup: false,
    });
    let s = common::fly(&cfg, &mission, Default::default(), &dir.path().join("out"));
    let reference = s.reference.clone().expect("one goal, so a reference");
    let ratio = s.mission.summary.j_total / reference.j_total;
    assert!(
        (ratio - 1.0).abs() < J_TOTAL_REL_TOL,
        "ratio {ratio}: {s:#?}"
    );
    assert_eq!(s.guidance.unsigned_vehicle_refused, 0);
    let links = &s.vehicle.signing;
    assert_eq!(
        links.len(),
        2,
        "the runner's link and the companion: {links:?}"
    );
    for l in links {
        assert_eq!(l.refused(), 0, "{l:?}");
        assert!(l.signed_out > 0, "{l:?}");
    }
    let companion = links.last().unwrap();
    assert!(
        companion.accepted > 100,
        "the guidance's frames, signed: {companion:?}"
    );
}

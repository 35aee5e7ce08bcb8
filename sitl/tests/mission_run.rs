//! A mission flown over MAVLink scores like `flowguide simulate` from the same state: the
//! link (transport, re-sent setpoints, the latency between report and setpoint) does not
//! degrade the control.

use flowguide::config::Config;
use flowguide_sitl::mission_run::{run, MissionFile, RunnerOptions};

/// Allowed relative difference of j_total between the MAVLink mission and the offline loop.
const J_TOTAL_REL_TOL: f64 = 0.05;

#[test]
fn mavlink_mission_matches_the_offline_loop() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut cfg = Config::from_toml_str(
        &std::fs::read_to_string(root.join("config/sitl.toml")).unwrap(),
        "sitl.toml",
    )
    .unwrap();
    // A shorter, slower run than the README's (10 model units at speedup 40: 20 s of wall
    // time), leaving the host slack.
    cfg.vehicle.speedup = 40.0;
    cfg.validate().unwrap();
    let text = std::fs::read_to_string(root.join("config/missions/station-keep.toml")).unwrap();
    let mut mission = MissionFile::from_toml_str(&text).unwrap();
    mission.duration = 10.0;
    mission.validate(&cfg).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = RunnerOptions {
        gcs: vec![],
        out_dir: dir.path().to_path_buf(),
        progress: false,
        faults: Default::default(),
    };
    let rt = tokio::runtime::Runtime::new().unwrap();
    let s = rt.block_on(run(&cfg, &mission, &opts)).unwrap();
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

//! The README's mission flown with the fixes of a glider that surfaces
//! (`config/sitl-sparse-fixes.toml`: a fix every 80 s, ten MPC steps, with 1 m of noise per
//! axis): the guidance plans the steps between fixes from predictions and never stops the
//! thrust, the vehicle reaches the waypoint and keeps station there, at a cost near the
//! offline loop's from the same start with exact states.

mod common;

use flowguide_config::Config;
use flowguide_sitl::mission_run::MissionFile;

/// Model time flown (2400 s of vehicle time: the waypoint is reached after about 1000 s).
const DURATION: f64 = 30.0;
/// Distance from the goal at the end that counts as keeping station (model units): with exact
/// fixes the settled orbit's radius is about 0.04 to 0.09, with these fixes it measured 0.08.
const STATION_TOL: f64 = 0.15;
/// Largest j_total against the offline loop from the same start with exact states (measured
/// 1.20 on the README's 80 units).
const J_RATIO_MAX: f64 = 1.5;
/// Fixes the vehicle may send beyond or short of one per 80 s of the run (the run's span
/// includes its start and one step beyond its end).
const FIX_COUNT_SLACK: f64 = 6.0;

#[test]
fn sparse_noisy_fixes_still_reach_the_goal_and_keep_station() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let path = root.join("config/sitl-sparse-fixes.toml");
    let cfg = Config::from_toml_str(&std::fs::read_to_string(&path).unwrap(), "sparse").unwrap();
    cfg.validate().unwrap();
    let fix_s = cfg.vehicle.sensing.fix_interval_s;
    assert_eq!(fix_s, 80.0);
    assert!(cfg.guidance.predict_max_s > 2.0 * fix_s);
    let text = std::fs::read_to_string(root.join("config/missions/station-keep.toml")).unwrap();
    let mut mission = MissionFile::from_toml_str(&text).unwrap();
    mission.duration = DURATION;
    mission.validate(&cfg).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let s = common::fly(&cfg, &mission, Default::default(), dir.path());

    let expected_fixes = s.vehicle.tau_s / fix_s;
    assert!(
        (s.vehicle.fixes_sent as f64 - expected_fixes).abs() <= FIX_COUNT_SLACK,
        "{} fixes in {} s: {s:#?}",
        s.vehicle.fixes_sent,
        s.vehicle.tau_s
    );
    assert!(s.guidance.predicted_steps > 0, "{s:#?}");
    assert_eq!(s.guidance.report_stops, 0, "{s:#?}");
    // The waypoint was reached: the mission moved on to its loiter (total 2, home left out).
    let progress = s.mission_current.expect("MISSION_CURRENT heard");
    assert_eq!((progress.seq, progress.total), (2, 2), "{s:#?}");
    assert!(s.mission.summary.final_error < STATION_TOL, "{s:#?}");
    let ratio = s.j_total_ratio.expect("one goal, so a reference");
    assert!(ratio < J_RATIO_MAX, "ratio {ratio}: {s:#?}");
}

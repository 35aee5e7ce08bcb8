//! The closed loop in a gridded current: it stays off land near a coast, and a run that
//! would outlast the data stops with `data_ended`.

mod common;

use common::cli::{simulate_json, synthetic_gulf};
use flowguide_config::{Config, FlowSpec};
use flowguide_core::flow::{FlowField, Place};

/// Hourly frames of the synthetic ocean the runs plan in.
const FRAMES: usize = 30;

#[test]
fn a_run_along_a_coast_stays_in_the_water() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = synthetic_gulf(dir.path(), FRAMES);
    // From just off the synthetic north coast (near 90 W, 29.9 N) to a goal along it.
    let doc = simulate_json(
        &cfg,
        &["--start", "-10,57", "--goal", "-30,50", "--duration", "16"],
        &dir.path().join("r.json"),
    );
    let c = Config::from_toml_str(&std::fs::read_to_string(&cfg).unwrap(), "c").unwrap();
    let flow = c.load_flow().unwrap().flow;
    assert!(matches!(c.flow, FlowSpec::Gridded(_)));
    let traj = doc["trajectory"].as_array().unwrap();
    assert!(
        traj.len() >= 150,
        "{} steps; end {:?}",
        traj.len(),
        doc.get("end")
    );
    for r in traj {
        let p = [r["x"].as_f64().unwrap(), r["y"].as_f64().unwrap()];
        assert_eq!(flow.place(p), Place::Water, "at {p:?}");
    }
    assert!(doc.get("end").is_none(), "{:?}", doc.get("end"));
}

#[test]
fn a_run_past_the_data_stops_with_data_ended() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = synthetic_gulf(dir.path(), FRAMES);
    // 30 hourly frames from the file's start; the config starts 6 h in and plans 4 h ahead.
    let doc = simulate_json(&cfg, &["--duration", "40"], &dir.path().join("r.json"));
    let end = &doc["end"];
    assert_eq!(end["kind"], "data_ended", "{doc:?}");
    let t = end["t"].as_f64().unwrap();
    // The data's last frame is model time 29 - 6 = 23: the run stops at the first step whose
    // 4-unit horizon would pass it, 19.1.
    assert!((t - 19.1).abs() < 0.11, "stopped at {t}");
    let steps = doc["summary"]["steps"].as_u64().unwrap();
    assert_eq!(steps as usize, doc["trajectory"].as_array().unwrap().len());
}

//! A point on the edge of the data within rounding is inside: the double gyre exported on a
//! lat/lon grid over exactly [0, 2] x [0, 1] reads back with its far edges a rounding error
//! inside (1.99999999999995...), and the paper's own start [2, 1] on that edge is accepted;
//! a start a fraction of a grid step beyond it is still refused.

mod common;

use common::cli::{flowguide, ok, s};

/// The spacing of the export (model length).
const SPACING: f64 = 0.02;

/// `[frames]` of a regional run (10 km, 1 hour, the Gulf's centre): its lat/lon round trip
/// puts the grid's far edges a rounding error inside the exported [0, 2] x [0, 1].
const FRAMES: &str = "[frames]\norigin_lat = 24.5\norigin_lon = -89.0\nlen_scale_m = 10000.0\n";

#[test]
fn the_papers_start_on_the_grids_edge_is_inside() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("frames.toml");
    std::fs::write(&cfg, FRAMES).unwrap();
    let file = dir.path().join("h.nc");
    ok(&flowguide(&[
        "flow",
        "export",
        "--config",
        s(&cfg),
        "--latlon",
        "--spacing",
        &SPACING.to_string(),
        "--t-range",
        "0,6",
        "--t-step",
        "0.1",
        "--out",
        s(&file),
    ]));
    // The case itself: the file's domain ends a rounding error short of [2, 1].
    let info = flowguide(&["flow", "info", "--config", s(&cfg), "--flow", s(&file)]);
    ok(&info);
    let doc: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let x_max = doc["model"]["domain"]["x_max"].as_f64().unwrap();
    assert!(x_max < 2.0 && 2.0 - x_max < 1e-9 * SPACING, "x_max {x_max}");
    let out = dir.path().join("run.json");
    let run = |start: &str| {
        flowguide(&[
            "simulate",
            "--config",
            s(&cfg),
            "--flow",
            s(&file),
            "--start",
            start,
            "--duration",
            "0.5",
            "--out",
            s(&out),
        ])
    };
    ok(&run("2,1"));
    assert!(out.exists());
    // Half a grid step beyond the edge is outside.
    let beyond = format!("{},1", 2.0 + 0.5 * SPACING);
    let o = run(&beyond);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("scenario.start") && err.contains("outside"),
        "{err}"
    );
}

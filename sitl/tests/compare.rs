//! `flowguide-mission --compare` flies one mission in AUTO (the vehicle's own navigation) and
//! with the guidance, and reports both side by side: a table on stdout, compare.json,
//! compare.csv and compare.png. Both runs are real flights of the vehicle: the boat moved,
//! AUTO thrust at WP_SPEED, the guidance solved, and each item has a typed arrival.

use std::process::Command;

/// The boot point of config/sitl.toml (a stagnation point of the gyre: the boat waits there
/// unmoved until armed) and the README mission's point, 158 m west-south-west of it.
const BOOT: [f64; 2] = [2.0, 1.0];
const POINT: [f64; 2] = [0.5, 0.5];
/// Model time units flown by each run (400 s of vehicle time).
const DURATION: f64 = 5.0;
/// Relative tolerance of AUTO's energy against WP_SPEED^2 x its driving time (the f32 of the
/// ENERGY report, interpolation at the step's ends).
const ENERGY_REL_TOL: f64 = 1e-3;
/// Model lengths: the first step's position is the boot point.
const START_TOL: f64 = 0.01;
/// Model lengths each run moves at least: 400 s at 0.125 m/s through the water is 50 m, and
/// the current along the top of the domain runs west with it.
const MOVED_MIN: f64 = 0.1;
/// Metres: the radius of both items.
const RADIUS_M: f64 = 5.0;

/// The README mission, cut to 5 model time units.
const MISSION: &str = r#"
duration = 5.0
[[item]]
command = "waypoint"
model = [0.5, 0.5]
radius_m = 5.0
[[item]]
command = "loiter_unlim"
model = [0.5, 0.5]
"#;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flowguide-mission"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn compare_flies_auto_and_the_guidance_and_tabulates_both() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = tempfile::tempdir().unwrap();
    let mission = dir.path().join("m.toml");
    std::fs::write(&mission, MISSION).unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        mission.to_str().unwrap(),
        "--config",
        root.join("config/sitl.toml").to_str().unwrap(),
        "--speedup",
        "50",
        "--compare",
        "--no-progress",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );

    // The table: a header naming both pilots, then one row per metric, per item, and the goal.
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].contains("400 s of vehicle time"), "{stdout}");
    let head: Vec<&str> = lines[1].split_whitespace().collect();
    assert_eq!(head, ["auto", "guidance"], "{stdout}");
    let rows = [
        "energy",
        "j_state",
        "j_control",
        "j_total",
        "final error (model)",
        "1 waypoint (0.50, 0.50)",
        "2 loiter_unlim (0.50, 0.50)",
        "goal",
    ];
    assert_eq!(lines.len(), 2 + rows.len(), "{stdout}");
    for (line, name) in lines[2..].iter().zip(rows) {
        assert!(line.starts_with(name), "{line:?} is not the {name} row");
    }

    let c: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(c["duration"], DURATION);
    let runs = c["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0]["pilot"], "auto");
    assert_eq!(runs[1]["pilot"], "guidance");
    let len_scale_m = flowguide_config::load_config(Some(&root.join("config/sitl.toml")))
        .unwrap()
        .frames
        .len_scale_m;
    for r in runs {
        let pilot = &r["pilot"];
        let track = r["track"].as_array().unwrap();
        assert_eq!(track.len(), 50, "{pilot}: one state a step");
        let p = |v: &serde_json::Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
        let first = p(&track[0]);
        assert!(
            (first[0] - BOOT[0]).hypot(first[1] - BOOT[1]) < START_TOL,
            "{pilot}: starts at {first:?}"
        );
        let last = p(track.last().unwrap());
        let moved = (last[0] - first[0]).hypot(last[1] - first[1]);
        assert!(moved > MOVED_MIN, "{pilot}: moved {moved}");
        // Typed outcomes, as the track shows them: an arrival within the time limit, or the
        // closest approach (over every report, so no step's state came closer) outside the
        // radius.
        let nearest_m = len_scale_m
            * track
                .iter()
                .map(|x| (p(x)[0] - POINT[0]).hypot(p(x)[1] - POINT[1]))
                .fold(f64::INFINITY, f64::min);
        let arrivals = r["arrivals"].as_array().unwrap();
        assert_eq!(arrivals.len(), 2);
        for a in arrivals {
            match a["outcome"].as_str().unwrap() {
                "arrived" => {
                    // (Within the time limit by how arrivals are searched.)
                    let after = a["after_s"].as_f64().unwrap();
                    assert!(after > 0.0, "{pilot}: {a}");
                }
                "not_arrived" => {
                    let closest = a["closest_m"].as_f64().unwrap();
                    assert!(closest > RADIUS_M, "{pilot}: {a}");
                    assert!(nearest_m >= closest * (1.0 - 1e-9), "{pilot}: {a}");
                }
                other => panic!("{pilot}: outcome {other}"),
            }
        }
        assert_eq!(r["goal"], arrivals[1]);
        assert!(r["summary"]["energy"].as_f64().unwrap() > 0.0, "{pilot}");
    }
    // The goal row says what the JSON says.
    let goal_row = lines[9].strip_prefix("goal").unwrap();
    let said: Vec<&str> = runs
        .iter()
        .map(|r| match r["goal"]["outcome"].as_str().unwrap() {
            "arrived" => "arrived",
            _ => "not arrived",
        })
        .collect();
    let cells: Vec<String> = goal_row
        .split("  ")
        .map(str::trim)
        .filter(|c| !c.is_empty())
        .map(String::from)
        .collect();
    assert_eq!(cells, said, "{stdout}");
    // AUTO drives at WP_SPEED (the thrust limit, 0.1 model units) until it arrives (or the
    // time limit): energy >= 0.01 x that time (model units).
    let auto = &runs[0];
    let driving = match auto["arrivals"][0]["after_s"].as_f64() {
        Some(s) => s / 80.0,
        None => DURATION,
    };
    let e = auto["summary"]["energy"].as_f64().unwrap();
    assert!(
        e >= 0.01 * driving * (1.0 - ENERGY_REL_TOL),
        "AUTO energy {e}"
    );
    assert!(auto["guidance"].is_null(), "no guidance runs in AUTO");
    // Each of the 50 steps planned, or counted missed when the host was too slow for it.
    let g = &runs[1]["guidance"];
    let planned = g["solves"].as_u64().unwrap() + g["missed_deadlines"].as_u64().unwrap();
    assert!(planned >= 50, "{g}");

    // The CSV: a header and one row a run, as many fields each.
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let csv: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(csv.len(), 3);
    assert_eq!(csv[0][..3], ["pilot", "energy", "j_state"]);
    assert!(csv.iter().all(|r| r.len() == csv[0].len()));
    assert_eq!((csv[1][0], csv[2][0]), ("auto", "guidance"));
    for (row, r) in csv[1..].iter().zip(runs) {
        assert_eq!(row[6], r["goal"]["outcome"].as_str().unwrap());
    }
    let png = std::fs::read(out.join("compare.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    for f in [
        "auto/vehicle.tlog",
        "guidance/vehicle.tlog",
        "guidance/guidance.tlog",
    ] {
        assert!(out.join(f).metadata().unwrap().len() > 0, "{f}");
    }
}

#[test]
fn compare_refuses_a_bad_mission_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.toml");
    std::fs::write(&m, MISSION.replace("radius_m = 5.0", "radius_m = -1.0")).unwrap();
    let o = run(&[m.to_str().unwrap(), "--compare", "--no-progress"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("item[0].radius_m"), "{err}");
}

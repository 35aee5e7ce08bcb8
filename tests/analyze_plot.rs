//! `flowguide analyze` and `flowguide plot`: the numbers and figures from a run and a sweep,
//! and bad input refused with exit code 2 and the field named.

mod common;

use common::cli::{flowguide, ok, s};
use std::path::Path;

const PNG_MAGIC: &[u8] = b"\x89PNG\r\n\x1a\n";
const GIF_MAGIC: &[u8] = b"GIF89a";

/// A config for short runs (20 model time units).
fn short_config(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("short.toml");
    std::fs::write(&p, "[scenario]\nduration = 20.0\n").unwrap();
    p
}

#[test]
fn a_run_is_analysed_into_approach_orbit_histograms_and_lcs() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run.json");
    ok(&flowguide(&[
        "simulate",
        "--horizon",
        "4",
        "--r-over-q",
        "3",
        "--duration",
        "40",
        "--no-timing",
        "--out",
        s(&run),
    ]));
    let out = dir.path().join("a.json");
    ok(&flowguide(&[
        "analyze",
        s(&run),
        "--lcs",
        "--ftle-nx",
        "81",
        "--ftle-ny",
        "41",
        "--frame-step",
        "1",
        "--out",
        s(&out),
    ]));
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    // At T_H = 4, R/Q = 3 the seed's agent leaves the right gyre without an extra loop.
    assert_eq!(a["approach"]["class"], "direct", "{}", a["approach"]);
    assert!(a["orbit"]["mean_radius"].as_f64().unwrap() > 0.0);
    let h = &a["histograms"]["speed"]["vehicle"]["counts"];
    let n: u64 = h
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .sum();
    assert_eq!(n, 400);
    let lcs = &a["lcs"];
    assert_eq!(lcs["ftle_forward"].as_array().unwrap().len(), 400);
    let p = lcs["repelling_alignment"]["p_value"].as_f64().unwrap();
    assert!(p > 0.0 && p <= 1.0);
    assert_eq!(lcs["measure"], "stretch");
    // The settled half of the run against the ridges' intersections.
    let st = &a["station"];
    assert_eq!(st["steps"], 200);
    // The distance to the nearest intersection is null (not finite) exactly when no frame has one:
    // the seed's stretch measure at this grid may keep too few ridges to cross.
    let crossings = st["mean_intersections"].as_f64().unwrap();
    match st["median_distance"].as_f64() {
        Some(d) => assert!(crossings > 0.0 && d >= 0.0, "{st}"),
        None => assert_eq!(crossings, 0.0, "{st}"),
    }
    assert!(a.get("split").is_none());

    // Against the R/Q = 2 run, which loops around the right gyre: the two part.
    let other = dir.path().join("other.json");
    ok(&flowguide(&[
        "simulate",
        "--horizon",
        "4",
        "--r-over-q",
        "2",
        "--duration",
        "40",
        "--no-timing",
        "--out",
        s(&other),
    ]));
    ok(&flowguide(&[
        "analyze",
        s(&run),
        "--lcs",
        "--ftle-nx",
        "81",
        "--ftle-ny",
        "41",
        "--frame-step",
        "1",
        "--against",
        s(&other),
        "--out",
        s(&out),
    ]));
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let sp = &a["split"];
    assert!(sp["t_split"].as_f64().unwrap() > 0.0, "{sp}");
    for kind in ["repelling", "attracting"] {
        let f = sp[kind]["fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f), "{sp}");
    }
}

#[test]
fn a_sweep_is_analysed_and_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let sp = dir.path().join("s.toml");
    std::fs::write(
        &sp,
        "[[axis]]\nparam = \"mpc.horizon\"\nvalues = [1.0, 2.0]\n\
         [[axis]]\nparam = \"mpc.r_over_q\"\nlog10 = { start = -1.0, step = 0.5, count = 5 }\n\
         [[axis]]\nparam = \"scenario.duration\"\nvalues = [20.0]\n",
    )
    .unwrap();
    let rows = dir.path().join("rows.jsonl");
    ok(&flowguide(&[
        "sweep",
        s(&sp),
        "--out",
        s(&rows),
        "--no-timing",
    ]));
    let out = dir.path().join("study.json");
    ok(&flowguide(&["analyze", s(&rows), "--out", s(&out)]));
    let st: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(st["rows"], 10);
    assert_eq!(st["fronts"].as_array().unwrap().len(), 2);
    assert_eq!(st["horizons"].as_array().unwrap().len(), 2);
    let png = dir.path().join("pareto.png");
    ok(&flowguide(&["plot", "pareto", s(&rows), "--out", s(&png)]));
    assert!(std::fs::read(&png).unwrap().starts_with(PNG_MAGIC));
    let cfg = short_config(dir.path());
    let png = dir.path().join("rq.png");
    ok(&flowguide(&[
        "plot",
        "rq",
        "--config",
        s(&cfg),
        "--horizon",
        "2",
        "--r-over-q",
        "0.1,1",
        "--sweep",
        s(&rows),
        "--out",
        s(&png),
    ]));
    assert!(std::fs::read(&png).unwrap().starts_with(PNG_MAGIC));
}

#[test]
fn every_figure_draws_from_short_runs() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = short_config(dir.path());
    let ftle = ["--ftle-nx", "41", "--ftle-ny", "21", "--frame-step", "2"];
    let cases: Vec<(&str, Vec<&str>)> = vec![
        ("horizon", vec!["--horizons", "1,2"]),
        ("orbit", vec![]),
        ("frequency", vec!["--periods", "5,10"]),
        ("histograms", vec!["--r-over-q", "1,10"]),
        ("ridge", ftle.to_vec()),
        ("animation", [&ftle[..], &["--every", "50"]].concat()),
    ];
    for (fig, extra) in cases {
        let out = dir.path().join(format!("{fig}.img"));
        let mut args = vec!["plot", fig, "--config", s(&cfg), "--out", s(&out)];
        args.extend(extra);
        ok(&flowguide(&args));
        let bytes = std::fs::read(&out).unwrap();
        let magic = if fig == "animation" {
            GIF_MAGIC
        } else {
            PNG_MAGIC
        };
        assert!(bytes.starts_with(magic), "{fig}");
    }
}

#[test]
fn bad_input_names_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["plot", "rq", "--r-over-q", "-1"], "mpc.r_over_q"),
        (vec!["plot", "horizon", "--horizons", "0"], "mpc.horizon"),
        (vec!["plot", "frequency", "--periods", "0"], "--periods"),
        (vec!["plot", "pareto", "missing.jsonl"], "missing.jsonl"),
        (vec!["analyze", "missing.jsonl"], "missing.jsonl"),
        (vec!["analyze", "missing.json"], "missing.json"),
    ];
    for (mut args, want) in cases {
        args.extend(["--out", s(&out)]);
        let o = flowguide(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_ne!(o.status.code(), Some(0), "{args:?}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote output");
    }
    // A file that is not a run document.
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{\"params\": 3}").unwrap();
    let o = flowguide(&["analyze", s(&junk), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("params"));
}

//! `flowguide ftle-along`: FTLE sampled at every step of a simulated run; bad run files are
//! refused with exit code 2 and nothing written.

use std::process::Command;

fn flowguide(args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .args(args)
        .output()
        .expect("flowguide runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

#[test]
fn samples_every_step_of_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run.json");
    let out = dir.path().join("along.json");
    let (code, err) = flowguide(&[
        "simulate",
        "--duration",
        "2",
        "--no-timing",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, err) = flowguide(&[
        "ftle-along",
        run.to_str().unwrap(),
        "--duration",
        "3",
        "--nx",
        "41",
        "--ny",
        "21",
        "--frame-step",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let samples = doc["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 20);
    for s in samples {
        for k in ["ftle_forward", "ftle_backward"] {
            let v = s[k].as_f64().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{k} = {v}");
        }
    }
    assert_eq!(doc["params"]["frames"].as_u64(), Some(5)); // t = 0 .. 1.9 every 0.5
    assert!(doc["crossings"].is_array());
}

#[test]
fn bad_run_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("along.json");
    let bad = dir.path().join("bad.json");
    std::fs::write(
        &bad,
        "{\"params\": {\"flow\": {\"amplitude\": 0.1}}, \"trajectory\": [{\"t\": 0, \"x\": 1}]}",
    )
    .unwrap();
    let (code, err) = flowguide(&[
        "ftle-along",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("trajectory[0].y"), "{err}");
    std::fs::write(&bad, "not json").unwrap();
    let (code, _) = flowguide(&[
        "ftle-along",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(!out.exists());
}

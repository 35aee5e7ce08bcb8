//! Same input, bitwise same output: the JSON of two runs is byte-identical with timing off,
//! and everything but the solve times is identical with timing on.

use std::process::Command;

fn run(dir: &std::path::Path, name: &str, extra: &[&str]) -> Vec<u8> {
    let out = dir.join(name);
    let st = Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .args(["simulate", "--duration", "20", "--predictions", "--out"])
        .arg(&out)
        .args(extra)
        .status()
        .expect("flowguide runs");
    assert!(st.success());
    std::fs::read(out).unwrap()
}

fn strip_timing(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove("solve_ms");
            m.values_mut().for_each(strip_timing);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_timing),
        _ => {}
    }
}

#[test]
fn same_input_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let a = run(dir.path(), "a.json", &["--no-timing"]);
    let b = run(dir.path(), "b.json", &["--no-timing"]);
    assert_eq!(a, b);

    let mut c: serde_json::Value = serde_json::from_slice(&run(dir.path(), "c.json", &[])).unwrap();
    let mut d: serde_json::Value = serde_json::from_slice(&a).unwrap();
    strip_timing(&mut c);
    strip_timing(&mut d);
    assert_eq!(c, d, "timing must not change the trajectory");
}

//! `flowguide guide` refuses bad input with exit code 2 and a message naming it.

use std::process::Command;

fn guide(args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .arg("guide")
        .args(args)
        .output()
        .expect("flowguide runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn bad_link_config_and_state() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = guide(&["--vehicle", "serial:/dev/ttyUSB0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--vehicle"), "{err}");
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, "[frames]\nlen_scale_m = 0\n").unwrap();
    let (code, err) = guide(&["--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("frames.len_scale_m"), "{err}");
    let state = dir.path().join("state");
    std::fs::create_dir(&state).unwrap();
    std::fs::write(state.join("mission.json"), "not json").unwrap();
    let (code, err) = guide(&["--state-dir", state.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mission.json"), "{err}");
}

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

#[test]
fn bad_signing_keys_are_refused_without_showing_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("state");
    let state = state.to_str().unwrap();
    let cfg = dir.path().join("c.toml");
    let key = dir.path().join("k.key");
    let with_key = |path: &std::path::Path| {
        std::fs::write(
            &cfg,
            format!(
                "[guidance.signing]\nkey_file = {:?}\n",
                path.to_str().unwrap()
            ),
        )
        .unwrap();
    };
    // Missing file.
    with_key(&dir.path().join("absent.key"));
    let (code, err) = guide(&["--config", cfg.to_str().unwrap(), "--state-dir", state]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("guidance.signing.key_file"), "{err}");
    // Not 64 hex digits: refused, and the secret-looking text is not echoed.
    std::fs::write(&key, "sesame-opens-the-door-0123456789\n").unwrap();
    with_key(&key);
    let (code, err) = guide(&["--config", cfg.to_str().unwrap(), "--state-dir", state]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("guidance.signing.key_file") && err.contains("64 hexadecimal"),
        "{err}"
    );
    assert!(!err.contains("sesame"), "{err}");
    // Empty name.
    std::fs::write(&cfg, "[guidance.signing]\nkey_file = \"\"\n").unwrap();
    let (code, err) = guide(&["--config", cfg.to_str().unwrap(), "--state-dir", state]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("guidance.signing.key_file"), "{err}");
}

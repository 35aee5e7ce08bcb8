//! Bad input to the terminal cost-to-go ends with exit code 2 and a message naming the field
//! or the flag, and writes no run document.

mod common;

use common::cli::{flowguide, s};

fn refused(dir: &std::path::Path, config: &str, extra: &[&str]) -> String {
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, config).unwrap();
    let out = dir.join("out.json");
    let cache = dir.join("cache");
    let mut args = vec![
        "simulate",
        "--config",
        s(&cfg),
        "--duration",
        "1",
        "--terminal-cache",
        s(&cache),
        "--out",
        s(&out),
    ];
    args.extend_from_slice(extra);
    let o = flowguide(&args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!out.exists());
    err
}

#[test]
fn bad_terminal_settings_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let e = refused(d, "[mpc.terminal]\ncells = 2\n", &[]);
    assert!(e.contains("mpc.terminal.cells"), "{e}");
    let e = refused(d, "[mpc.terminal]\ncontrols = 8\n", &[]);
    assert!(e.contains("mpc.terminal.controls"), "{e}");
    let e = refused(d, "[mpc.terminal]\ntol = nan\n", &[]);
    assert!(e.contains("mpc.terminal.tol"), "{e}");
    let e = refused(d, "[mpc.terminal]\nkind = \"table\"\n", &[]);
    assert!(e.contains("kind"), "{e}");
    let e = refused(d, "[mpc.terminal]\ngrid = 3\n", &[]);
    assert!(e.contains("grid"), "{e}");
    let e = refused(d, "", &["--terminal", "values"]);
    assert!(e.contains("--terminal"), "{e}");
    // The double gyre's period 10 is not a whole number of steps of 0.3.
    let e = refused(d, "", &["--terminal", "value", "--dt", "0.3"]);
    assert!(e.contains("mpc.dt"), "{e}");
}

#[test]
fn the_mavlink_guidance_refuses_a_cost_to_go_it_cannot_build() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    let state = dir.path().join("state");
    // The double gyre's period 10 is not a whole number of steps of 0.3.
    std::fs::write(&cfg, "[mpc]\ndt = 0.3\n[mpc.terminal]\nkind = \"value\"\n").unwrap();
    let o = flowguide(&["guide", "--config", s(&cfg), "--state-dir", s(&state)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("mpc.dt"), "{err}");
    assert!(
        !state.exists(),
        "refused before it opened its state directory"
    );
}

//! Bad input to `flowguide simulate` ends with exit code 2, a message naming the field, and
//! no output file.

use std::process::Command;

fn simulate(args: &[&str], dir: &std::path::Path) -> (i32, String, bool) {
    let out = dir.join("run.json");
    let o = Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .arg("simulate")
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("flowguide runs");
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    (o.status.code().unwrap_or(-1), stderr, out.exists())
}

#[test]
fn bad_values_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--dt", "0"], "mpc.dt"),
        (&["--dt", "-0.1"], "mpc.dt"),
        (&["--horizon", "0.05"], "mpc.horizon"),
        (&["--umax", "0"], "mpc.umax"),
        (&["--r-over-q", "NaN"], "mpc.r_over_q"),
        (&["--omega", "nan"], "flow.omega"),
        (&["--start", "2.5,0.5"], "scenario.start"),
        (&["--goal", "0.5,-1"], "scenario.goal"),
        (&["--start", "1,2,3"], "--start"),
        (&["--thrust", "square"], "--thrust"),
        (&["--duration", "0"], "scenario.duration"),
    ];
    for (args, field) in cases {
        let (code, stderr, wrote) = simulate(args, dir.path());
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(
            stderr.contains(field),
            "{args:?}: message must name {field}: {stderr}"
        );
        assert!(!wrote, "{args:?} left an output file");
    }
}

#[test]
fn unknown_config_keys_and_bad_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[mpc]\nhorizon = 4.0\nhorizn = 3.0\n").unwrap();
    let (code, stderr, wrote) = simulate(&["--config", cfg.to_str().unwrap()], dir.path());
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("horizn"), "{stderr}");
    assert!(!wrote);

    std::fs::write(&cfg, "[mpc]\ndt = -1.0\n").unwrap();
    let (code, stderr, _) = simulate(&["--config", cfg.to_str().unwrap()], dir.path());
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("mpc.dt"), "{stderr}");

    let missing = dir.path().join("missing.toml");
    let (code, stderr, _) = simulate(&["--config", missing.to_str().unwrap()], dir.path());
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("missing.toml"), "{stderr}");
}

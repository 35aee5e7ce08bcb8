//! The binaries refuse bad input with exit code 2 and a message naming what is wrong.

use std::process::Command;

fn run(bin: &str, args: &[&str]) -> (i32, String) {
    let out = Command::new(bin).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn sitl_bad_flags_and_config() {
    let bin = env!("CARGO_BIN_EXE_flowguide-sitl");
    let (code, err) = run(bin, &["--gcs", "tcp:1.2.3.4:5"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--gcs"), "{err}");
    let (code, err) = run(bin, &["--speedup=-3"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("vehicle.speedup"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, "[vehicle]\nspeedup = 10\nsped = 3\n").unwrap();
    let (code, err) = run(bin, &["--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("sped"), "{err}");
    std::fs::write(&cfg, "[vehicle.sensing]\nnoise = 1\n").unwrap();
    let (code, err) = run(bin, &["--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("noise"), "{err}");
    // Fault flags.
    for (args, field) in [
        (&["--loss-in", "1.5"][..], "faults.loss_in"),
        (&["--latency-s=-1"][..], "faults.latency_s"),
        (&["--silence", "10,0"][..], "faults.silence[0].length"),
        (&["--silence", "10"][..], "START,LENGTH"),
        (&["--vehicles", "0"][..], "--vehicles"),
        (
            &["--sysid", "250", "--vehicles", "6"][..],
            "system ids must be 1-254",
        ),
        (&["--vehicles", "65535"][..], "system ids must be 1-254"),
        (&["--sysid", "0"][..], "--sysid"),
        // Sensing flags.
        (&["--fix-noise-m=-1"][..], "vehicle.sensing.noise_m"),
        (
            &["--fix-interval-s", "NaN"][..],
            "vehicle.sensing.fix_interval_s",
        ),
    ] {
        let (code, err) = run(bin, args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(field), "{args:?}: {err}");
    }
}

#[test]
fn mission_runner_bad_mission() {
    let bin = env!("CARGO_BIN_EXE_flowguide-mission");
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.toml");
    std::fs::write(
        &m,
        "duration = 5\n[[item]]\ncommand = \"waypoint\"\nmodel = [0.5, 1.5]\n",
    )
    .unwrap();
    let (code, err) = run(bin, &[m.to_str().unwrap(), "--no-progress"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("item[0].model"), "{err}");
    let (code, err) = run(
        bin,
        &[m.to_str().unwrap(), "--no-progress", "--fix-interval-s=-80"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("vehicle.sensing.fix_interval_s"), "{err}");
    let (code, err) = run(bin, &["/nonexistent/mission.toml"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("/nonexistent/mission.toml"), "{err}");
}

#[test]
fn a_bad_vehicle_key_file_is_named_never_shown() {
    let dir = tempfile::tempdir().unwrap();
    let key = dir.path().join("k.key");
    let cfg = dir.path().join("c.toml");
    let secret = "sesame-opens-the-door-0123456789";
    std::fs::write(&key, format!("{secret}\n")).unwrap();
    std::fs::write(
        &cfg,
        format!(
            "[vehicle.signing]\nkey_file = {:?}\n",
            key.to_str().unwrap()
        ),
    )
    .unwrap();
    let m = dir.path().join("m.toml");
    std::fs::write(
        &m,
        "duration = 1.0\n[[item]]\ncommand = \"loiter_unlim\"\nmodel = [0.5, 0.5]\n",
    )
    .unwrap();
    let c = cfg.to_str().unwrap();
    let mission_args = [m.to_str().unwrap(), "--config", c, "--no-progress"];
    for (bin, args) in [
        (env!("CARGO_BIN_EXE_flowguide-sitl"), &["--config", c][..]),
        (env!("CARGO_BIN_EXE_flowguide-mission"), &mission_args[..]),
    ] {
        let (code, err) = run(bin, args);
        assert_eq!(code, 2, "{bin}: {err}");
        assert!(err.contains("vehicle.signing.key_file"), "{bin}: {err}");
        assert!(
            !err.contains(secret),
            "{bin}: the key's text is never shown"
        );
    }
}

//! `[mpc.terminal] kind = "none"` (the default) leaves a run as it was: byte-identical run
//! documents with the setting absent, given in a config, or given as `--terminal none`, none
//! of which mentions it; and the value table changes the run when asked for.

mod common;

use common::cli::{flowguide, ok, s};

fn run(dir: &std::path::Path, name: &str, extra: &[&str]) -> Vec<u8> {
    let out = dir.join(name);
    let mut args = vec![
        "simulate",
        "--duration",
        "20",
        "--predictions",
        "--no-timing",
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", s(&out)]);
    ok(&flowguide(&args));
    std::fs::read(out).unwrap()
}

#[test]
fn kind_none_leaves_the_run_bitwise_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("none.toml");
    std::fs::write(&cfg, "[mpc.terminal]\nkind = \"none\"\n").unwrap();
    let absent = run(dir.path(), "a.json", &[]);
    let in_config = run(dir.path(), "b.json", &["--config", s(&cfg)]);
    let flag = run(dir.path(), "c.json", &["--terminal", "none"]);
    assert_eq!(absent, in_config);
    assert_eq!(absent, flag);
    assert!(!String::from_utf8_lossy(&absent).contains("\"terminal\":"));

    let cache = dir.path().join("cache");
    let value = run(
        dir.path(),
        "d.json",
        &["--terminal", "value", "--terminal-cache", s(&cache)],
    );
    assert_ne!(absent, value);
    assert!(String::from_utf8_lossy(&value).contains("\"terminal\":"));
}

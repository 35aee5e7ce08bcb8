//! `flowguide simulate --terminal value` caches its value table in a file keyed by everything
//! the table depends on: a second run reads it (and flies the same), a file of another key
//! under the run's name is rebuilt, never used, and so is a damaged one or one of the first
//! format.

mod common;

use std::path::Path;

use common::cli::{flowguide, ok, s};

/// A short run of the seed's case at T_H = 2 with the value table, on a coarse grid (fast).
fn run(dir: &Path, cache: &Path, name: &str, extra: &[&str]) -> Vec<u8> {
    let cfg = dir.join("coarse.toml");
    std::fs::write(&cfg, "[mpc.terminal]\ncells = 16\n").unwrap();
    let out = dir.join(name);
    let mut args = vec![
        "simulate",
        "--config",
        s(&cfg),
        "--horizon",
        "2",
        "--duration",
        "10",
        "--terminal",
        "value",
        "--terminal-cache",
        s(cache),
        "--no-timing",
        "--out",
        s(&out),
    ];
    args.extend_from_slice(extra);
    ok(&flowguide(&args));
    std::fs::read(out).unwrap()
}

/// The one table file in `cache`.
fn the_file(cache: &Path) -> std::path::PathBuf {
    let files: Vec<_> = std::fs::read_dir(cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "fgvt"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files[0].clone()
}

#[test]
fn a_cached_table_is_reused_and_one_of_another_key_is_rebuilt() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let first = run(dir.path(), &cache, "a.json", &[]);
    let file = the_file(&cache);
    let built = std::fs::read(&file).unwrap();

    // Read back: the same run, the file untouched.
    let again = run(dir.path(), &cache, "b.json", &[]);
    assert_eq!(first, again);
    assert_eq!(std::fs::read(&file).unwrap(), built);

    // A table of other weights, put under this run's name: rebuilt, not used.
    let other_cache = dir.path().join("other");
    run(dir.path(), &other_cache, "c.json", &["--r-over-q", "20"]);
    let other = std::fs::read(the_file(&other_cache)).unwrap();
    assert_ne!(other, built);
    std::fs::write(&file, &other).unwrap();
    let rebuilt = run(dir.path(), &cache, "d.json", &[]);
    assert_eq!(rebuilt, first);
    assert_eq!(std::fs::read(&file).unwrap(), built);

    // A damaged file (truncated): rebuilt.
    std::fs::write(&file, &built[..built.len() / 2]).unwrap();
    let repaired = run(dir.path(), &cache, "e.json", &[]);
    assert_eq!(repaired, first);
    assert_eq!(std::fs::read(&file).unwrap(), built);

    // A file of the first format (no energies, magic FGVT1): rebuilt.
    assert_eq!(&built[..6], b"FGVT2\n");
    let mut old = built.clone();
    old[..6].copy_from_slice(b"FGVT1\n");
    std::fs::write(&file, &old).unwrap();
    let renewed = run(dir.path(), &cache, "f.json", &[]);
    assert_eq!(renewed, first);
    assert_eq!(std::fs::read(&file).unwrap(), built);
}

//! `scripts/import-cycles` (run first by `scripts/test` over the workspace) fails on an import
//! circle: on a planted crate whose modules name each other it prints the circle and exits 1,
//! on the same crate without the circle it exits 0. Needs `python3`, as `scripts/test` does.

use std::path::Path;
use std::process::{Command, Output};

/// Writes the files of a crate `planted` under `root` (paths from the crate's directory).
fn plant(root: &Path, files: &[(&str, &str)]) {
    for (path, text) in files {
        let p = root.join("planted").join(path);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
}

fn run(root: &Path) -> Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/import-cycles");
    Command::new("python3")
        .arg(script)
        .arg(root)
        .output()
        .expect("python3 runs scripts/import-cycles")
}

const LIB: &str = "pub mod a;\npub mod b;\npub mod net;\n";
const NET: &str = "pub mod x;\npub mod y;\n";

#[test]
fn a_planted_circle_fails_the_check() {
    let dir = tempfile::tempdir().unwrap();
    plant(
        dir.path(),
        &[
            ("src/lib.rs", LIB),
            ("src/a.rs", "use crate::b::B;\npub struct A(pub B);\n"),
            ("src/b.rs", "pub struct B;\npub fn f(_: crate::a::A) {}\n"),
            ("src/net/mod.rs", NET),
            ("src/net/x.rs", "use super::y::Y;\npub struct X(pub Y);\n"),
            (
                "src/net/y.rs",
                "pub struct Y;\npub fn g(_: super::x::X) {}\n",
            ),
        ],
    );
    let out = run(dir.path());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("planted: a <-> b"), "{stdout}");
    assert!(stdout.contains("planted: net::x <-> net::y"), "{stdout}");
}

#[test]
fn the_same_crate_without_the_circle_passes() {
    let dir = tempfile::tempdir().unwrap();
    plant(
        dir.path(),
        &[
            ("src/lib.rs", LIB),
            ("src/a.rs", "use crate::b::B;\npub struct A(pub B);\n"),
            ("src/b.rs", "pub struct B;\n"),
            ("src/net/mod.rs", NET),
            ("src/net/x.rs", "use super::y::Y;\npub struct X(pub Y);\n"),
            ("src/net/y.rs", "pub struct Y;\n"),
        ],
    );
    let out = run(dir.path());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("no import circles"), "{stdout}");
}

//! Running the `flowguide` binary from the tests.

use std::path::Path;
use std::process::{Command, Output};

/// `flowguide ARGS...`, waited for.
pub fn flowguide(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .args(args)
        .output()
        .expect("flowguide runs")
}

/// Asserts that the command succeeded, showing its stderr if not.
pub fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A path as the `&str` an argument list wants.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

//! The workspace's `cargo metadata` and its resolved graph of normal dependencies, for the
//! tests that check what the crates depend on.

#![allow(dead_code)]

use std::collections::HashMap;
use std::process::Command;

/// `cargo metadata --format-version 1 --locked` (and `--offline`) of the workspace.
pub fn metadata(offline: bool) -> serde_json::Value {
    let mut args = vec!["metadata", "--format-version", "1", "--locked"];
    if offline {
        args.push("--offline");
    }
    let out = Command::new(env!("CARGO"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

/// The package name of every id, and the ids of each node's normal (non-dev, non-build)
/// dependencies.
pub fn normal_graph(
    meta: &serde_json::Value,
) -> (HashMap<String, String>, HashMap<String, Vec<String>>) {
    let names = meta["packages"]
        .as_array()
        .expect("cargo metadata lists packages")
        .iter()
        .map(|p| {
            (
                p["id"].as_str().unwrap().to_string(),
                p["name"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let deps = meta["resolve"]["nodes"]
        .as_array()
        .expect("cargo metadata resolves the graph")
        .iter()
        .map(|n| {
            let normal = n["deps"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| {
                    d["dep_kinds"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .any(|k| k["kind"].is_null())
                })
                .map(|d| d["pkg"].as_str().unwrap().to_string())
                .collect();
            (n["id"].as_str().unwrap().to_string(), normal)
        })
        .collect();
    (names, deps)
}

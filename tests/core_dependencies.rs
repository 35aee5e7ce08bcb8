//! The core crate stays small and pure: its dependency tree (normal dependencies, transitively,
//! as `cargo metadata` resolves them) holds none of the edge's crates, and its direct
//! dependencies are the allowed few.

use std::collections::{BTreeSet, HashMap};
use std::process::Command;

/// What `flowguide-core` may depend on directly.
const ALLOWED_DIRECT: &[&str] = &[
    "clarabel",
    "nalgebra",
    "rayon",
    "serde",
    "thiserror",
    "tracing",
];

/// Crates that belong to the edges and must not be anywhere in the core's tree. (serde_json
/// is in it, through clarabel; the core itself does not use it.)
const FORBIDDEN: &[&str] = &[
    "tokio",
    "mavlink",
    "plotters",
    "clap",
    "image",
    "netcdf-reader",
    "netcdf3",
    "hdf5-reader",
    "indicatif",
    "tracing-subscriber",
    "toml",
    "flowguide-mavlink",
    "flowguide-io",
    "flowguide-plot",
    "flowguide-guidance",
    "flowguide-vehicle",
    "flowguide-config",
];

fn metadata() -> serde_json::Value {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--locked"])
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

/// The package name of every id, and the normal (non-dev, non-build) dependencies of each node.
fn graph(meta: &serde_json::Value) -> (HashMap<String, String>, HashMap<String, Vec<String>>) {
    let names = meta["packages"]
        .as_array()
        .unwrap()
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
        .unwrap()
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

#[test]
fn the_core_depends_on_the_allowed_crates_only() {
    let meta = metadata();
    let (names, deps) = graph(&meta);
    let core = names
        .iter()
        .find(|(_, n)| n.as_str() == "flowguide-core")
        .map(|(id, _)| id.clone())
        .expect("flowguide-core is a workspace member");

    let direct: BTreeSet<&str> = deps[&core].iter().map(|id| names[id].as_str()).collect();
    let stray: Vec<&&str> = direct
        .iter()
        .filter(|n| !ALLOWED_DIRECT.contains(n))
        .collect();
    assert!(
        stray.is_empty(),
        "flowguide-core depends directly on {stray:?}; allowed: {ALLOWED_DIRECT:?}"
    );

    let mut seen = BTreeSet::new();
    let mut todo = vec![core.clone()];
    while let Some(id) = todo.pop() {
        if seen.insert(id.clone()) {
            todo.extend(deps[&id].iter().cloned());
        }
    }
    let tree: BTreeSet<&str> = seen.iter().map(|id| names[id].as_str()).collect();
    let bad: Vec<&&str> = FORBIDDEN.iter().filter(|f| tree.contains(**f)).collect();
    assert!(
        bad.is_empty(),
        "the core's dependency tree holds edge crates {bad:?}"
    );
    // The check sees the tree at all: the core's own allowed dependencies are in it.
    assert!(
        tree.contains("clarabel") && tree.contains("nalgebra"),
        "{tree:?}"
    );
}

//! The core crate stays small and pure: its dependency tree (normal dependencies, transitively,
//! as `cargo metadata` resolves them) holds none of the edge's crates, and its direct
//! dependencies are the allowed few.

use std::collections::BTreeSet;

#[path = "common/metadata.rs"]
mod metadata;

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

#[test]
fn the_core_depends_on_the_allowed_crates_only() {
    let meta = metadata::metadata(false);
    let (names, deps) = metadata::normal_graph(&meta);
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

//! Each crate of the workspace depends on what docs/architecture.md says it does, and on nothing
//! else: the table there is the allow-list. For every workspace crate, its direct normal
//! dependencies (not dev, not build; as `cargo metadata` resolves them) must be exactly the
//! workspace crates and the other crates its row lists. A dependency the row does not list fails
//! (a forbidden dependency: an edge crate in a pure layer, a layer importing upwards), and so
//! does a row listing one the crate does not have (the table went stale).

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// The document whose table is the allow-list.
const DOC: &str = "docs/architecture.md";

/// The header cells that open the allow-list table.
const HEADER: [&str; 5] = [
    "crate",
    "path",
    "what it holds",
    "workspace crates it uses",
    "other crates it uses",
];

/// Crate name -> the names of its direct dependencies.
type Deps = BTreeMap<String, BTreeSet<String>>;

fn metadata() -> serde_json::Value {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--locked", "--offline"])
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

/// Every workspace member's direct normal dependencies, by package name.
fn actual(meta: &serde_json::Value) -> Deps {
    let names: BTreeMap<&str, &str> = meta["packages"]
        .as_array()
        .expect("cargo metadata lists packages")
        .iter()
        .map(|p| (p["id"].as_str().unwrap(), p["name"].as_str().unwrap()))
        .collect();
    let members: BTreeSet<&str> = meta["workspace_members"]
        .as_array()
        .expect("cargo metadata lists the workspace members")
        .iter()
        .map(|m| m.as_str().unwrap())
        .collect();
    meta["resolve"]["nodes"]
        .as_array()
        .expect("cargo metadata resolves the graph")
        .iter()
        .filter(|n| members.contains(n["id"].as_str().unwrap()))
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
                .map(|d| names[d["pkg"].as_str().unwrap()].to_string())
                .collect();
            (names[n["id"].as_str().unwrap()].to_string(), normal)
        })
        .collect()
}

/// The names in backticks in one table cell (`—` or no backticks: none).
fn ticked(cell: &str) -> BTreeSet<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The allow-list table of `doc`: crate -> the workspace crates and the other crates its row
/// allows (one set). Panics naming the problem if the table is missing or a row is malformed.
fn allowed(doc: &str) -> Deps {
    let mut lines = doc.lines().map(str::trim);
    lines
        .by_ref()
        .find(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            cells == HEADER
        })
        .unwrap_or_else(|| panic!("{DOC} has no table headed {HEADER:?}"));
    let mut rows = Deps::new();
    for line in lines.skip(1).take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        assert_eq!(cells.len(), HEADER.len(), "malformed row in {DOC}: {line}");
        let name = ticked(cells[0]);
        assert_eq!(name.len(), 1, "row without one crate name in {DOC}: {line}");
        let name = name.into_iter().next().unwrap();
        let mut uses = ticked(cells[3]);
        uses.extend(ticked(cells[4]));
        assert!(
            rows.insert(name.clone(), uses).is_none(),
            "{name} has two rows in {DOC}"
        );
    }
    rows
}

/// What differs between the table and the crates, one message per difference (empty: they agree).
fn violations(allowed: &Deps, actual: &Deps) -> Vec<String> {
    let mut out = Vec::new();
    for (krate, deps) in actual {
        let Some(ok) = allowed.get(krate) else {
            out.push(format!("{krate} has no row in {DOC}"));
            continue;
        };
        for d in deps.difference(ok) {
            out.push(format!(
                "{krate} depends on {d}, which its row in {DOC} does not allow"
            ));
        }
        for d in ok.difference(deps) {
            out.push(format!(
                "{DOC} lists {d} for {krate}, which does not depend on it"
            ));
        }
    }
    for krate in allowed.keys().filter(|k| !actual.contains_key(*k)) {
        out.push(format!(
            "{DOC} has a row for {krate}, not a workspace crate"
        ));
    }
    out
}

#[test]
fn every_crate_depends_on_what_the_architecture_table_allows() {
    let doc_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(DOC);
    let doc = std::fs::read_to_string(&doc_path).expect("the architecture document reads");
    let allowed = allowed(&doc);
    let actual = actual(&metadata());
    // The check sees the workspace: its crates and their edge dependencies are there.
    assert!(actual.len() >= 10, "{actual:?}");
    assert!(actual["flowguide-mavlink"].contains("tokio"), "{actual:?}");
    assert!(actual["flowguide-plot"].contains("plotters"), "{actual:?}");
    let bad = violations(&allowed, &actual);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|n| n.to_string()).collect()
}

const PLANTED_DOC: &str = "\
# Architecture

| crate | path | what it holds | workspace crates it uses | other crates it uses |
|---|---|---|---|---|
| `flowguide-core` | `crates/core` | the pure core | — | `nalgebra`, `serde` |
| `flowguide-mission` | `crates/mission` | mission items | `flowguide-core` | `serde` |

Prose after the table, with `backticks`.
";

#[test]
fn the_table_is_read_as_written() {
    let rows = allowed(PLANTED_DOC);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows["flowguide-core"], set(&["nalgebra", "serde"]));
    assert_eq!(rows["flowguide-mission"], set(&["flowguide-core", "serde"]));
}

#[test]
fn a_forbidden_dependency_would_be_caught() {
    let rows = allowed(PLANTED_DOC);
    let mut actual = Deps::new();
    actual.insert("flowguide-core".into(), set(&["nalgebra", "serde"]));
    actual.insert(
        "flowguide-mission".into(),
        set(&["flowguide-core", "serde"]),
    );
    assert!(violations(&rows, &actual).is_empty());

    // tokio planted in the core, and the mission importing upwards.
    actual
        .get_mut("flowguide-core")
        .unwrap()
        .insert("tokio".into());
    actual
        .get_mut("flowguide-mission")
        .unwrap()
        .insert("flowguide-guidance".into());
    assert_eq!(
        violations(&rows, &actual),
        vec![
            format!("flowguide-core depends on tokio, which its row in {DOC} does not allow"),
            format!(
                "flowguide-mission depends on flowguide-guidance, which its row in {DOC} does not allow"
            ),
        ]
    );
}

#[test]
fn a_stale_or_missing_row_would_be_caught() {
    let rows = allowed(PLANTED_DOC);
    let mut actual = Deps::new();
    actual.insert("flowguide-core".into(), set(&["serde"]));
    actual.insert("flowguide-io".into(), set(&["flowguide-core"]));
    assert_eq!(
        violations(&rows, &actual),
        vec![
            format!("{DOC} lists nalgebra for flowguide-core, which does not depend on it"),
            format!("flowguide-io has no row in {DOC}"),
            format!("{DOC} has a row for flowguide-mission, not a workspace crate"),
        ]
    );
}

//! Each crate of the workspace depends on what docs/architecture.md says it does, and on nothing
//! else: the table there is the allow-list. For every workspace crate, its direct normal
//! dependencies (not dev, not build; as `cargo metadata` resolves them) must be exactly the
//! workspace crates and the other crates its row lists. A dependency the row does not list fails
//! (a forbidden dependency: an edge crate in a pure layer, a layer importing upwards), and so
//! does a row listing one the crate does not have (the table went stale).

use std::collections::{BTreeMap, BTreeSet};
#[path = "common/metadata.rs"]
mod metadata;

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

/// Every package's direct normal dependencies (not dev, not build), by package name.
fn graph(meta: &serde_json::Value) -> Deps {
    let (names, deps) = metadata::normal_graph(meta);
    let mut g = Deps::new();
    for (id, normal) in deps {
        // Two versions of one crate: one node by name, the union of their dependencies.
        g.entry(names[&id].clone())
            .or_default()
            .extend(normal.iter().map(|d| names[d].clone()));
    }
    g
}

/// Every workspace member's direct normal dependencies, by package name.
fn actual(meta: &serde_json::Value) -> Deps {
    let members: BTreeSet<String> = meta["workspace_members"]
        .as_array()
        .expect("cargo metadata lists the workspace members")
        .iter()
        .map(|id| {
            let p = meta["packages"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| &p["id"] == id)
                .expect("a workspace member is a package");
            p["name"].as_str().unwrap().to_string()
        })
        .collect();
    graph(meta)
        .into_iter()
        .filter(|(name, _)| members.contains(name))
        .collect()
}

/// Everything `root` compiles: its normal dependencies, transitively (`root` included).
fn tree(graph: &Deps, root: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![root.to_string()];
    while let Some(name) = todo.pop() {
        if let Some(deps) = graph.get(&name) {
            todo.extend(deps.iter().filter(|d| !seen.contains(*d)).cloned());
        }
        seen.insert(name);
    }
    seen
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

/// The floors of the document's diagram: crate -> floor. A line `floor N  a  b (gloss)  c`
/// puts a, b and c on floor N, and so do the indented lines after it; text in parentheses is
/// a gloss, not a crate.
fn floors(doc: &str) -> BTreeMap<String, u32> {
    let mut out = BTreeMap::new();
    let mut floor = None;
    for line in doc.lines() {
        let rest = if let Some(rest) = line.strip_prefix("floor ") {
            let (n, rest) = rest.split_once(' ').unwrap_or((rest, ""));
            floor = Some(n.parse::<u32>().expect("a floor's number"));
            rest
        } else if floor.is_some() && line.starts_with("  ") {
            line
        } else {
            floor = None;
            continue;
        };
        let mut depth = 0;
        let bare: String = rest
            .chars()
            .filter(|c| {
                match c {
                    '(' => depth += 1,
                    ')' => depth -= 1,
                    _ => return depth == 0,
                }
                false
            })
            .collect();
        for name in bare.split_whitespace() {
            assert!(
                out.insert(name.to_string(), floor.unwrap()).is_none(),
                "{name} is on two floors in {DOC}"
            );
        }
    }
    out
}

/// Dependencies between workspace crates that do not point down a floor, one message each.
fn upward(floors: &BTreeMap<String, u32>, actual: &Deps) -> Vec<String> {
    let mut out = Vec::new();
    for (krate, deps) in actual {
        let Some(&here) = floors.get(krate) else {
            out.push(format!("{krate} is on no floor of {DOC}"));
            continue;
        };
        for d in deps {
            if let Some(&there) = floors.get(d) {
                if there >= here {
                    out.push(format!(
                        "{krate} (floor {here}) depends on {d} (floor {there}): dependencies point down"
                    ));
                }
            }
        }
    }
    out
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
    let actual = actual(&metadata::metadata(true));
    // The check sees the workspace: its crates and their edge dependencies are there.
    assert!(actual.len() >= 10, "{actual:?}");
    assert!(actual["flowguide-mavlink"].contains("tokio"), "{actual:?}");
    assert!(actual["flowguide-plot"].contains("plotters"), "{actual:?}");
    let mut bad = violations(&allowed, &actual);
    bad.extend(upward(&floors(&doc), &actual));
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The crates that compose or hold settings, and what none of them may compile: the runtime,
/// MAVLink, and the layers that do I/O.
const NO_IO: &[&str] = &[
    "flowguide-config",
    "flowguide-guidance-settings",
    "flowguide-vehicle-settings",
];
const IO_CRATES: &[&str] = &[
    "tokio",
    "mavlink",
    "flowguide-mavlink",
    "flowguide-io",
    "flowguide-guidance",
    "flowguide-vehicle",
];

#[test]
fn the_config_and_the_settings_compile_no_runtime_and_no_mavlink() {
    let g = graph(&metadata::metadata(true));
    // The check sees the trees: the guidance's holds tokio and MAVLink.
    let guidance = tree(&g, "flowguide-guidance");
    assert!(
        guidance.contains("tokio") && guidance.contains("mavlink"),
        "{guidance:?}"
    );
    for krate in NO_IO {
        let t = tree(&g, krate);
        assert!(t.contains("flowguide-core"), "{krate}: {t:?}");
        let bad: Vec<&&str> = IO_CRATES.iter().filter(|c| t.contains(**c)).collect();
        assert!(bad.is_empty(), "{krate} compiles {bad:?}");
    }
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|n| n.to_string()).collect()
}

const PLANTED_DOC: &str = "\
# Architecture

```
floor 1  flowguide-mission (mission items)
         flowguide-io (files)
floor 0  flowguide-core (pure)
```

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
fn the_floors_are_read_as_drawn() {
    let f = floors(PLANTED_DOC);
    let expected: BTreeMap<String, u32> = [
        ("flowguide-mission", 1),
        ("flowguide-io", 1),
        ("flowguide-core", 0),
    ]
    .into_iter()
    .map(|(n, k)| (n.to_string(), k))
    .collect();
    assert_eq!(f, expected);
}

#[test]
fn a_dependency_pointing_up_or_sideways_would_be_caught() {
    let f = floors(PLANTED_DOC);
    let mut actual = Deps::new();
    actual.insert("flowguide-core".into(), set(&["serde"]));
    actual.insert("flowguide-mission".into(), set(&["flowguide-core"]));
    assert!(upward(&f, &actual).is_empty());
    // The core importing upwards, the mission sideways, and a crate the diagram lacks.
    actual.insert("flowguide-core".into(), set(&["flowguide-mission"]));
    actual.insert(
        "flowguide-mission".into(),
        set(&["flowguide-core", "flowguide-io"]),
    );
    actual.insert("flowguide-extra".into(), set(&["flowguide-core"]));
    assert_eq!(
        upward(&f, &actual),
        vec![
            "flowguide-core (floor 0) depends on flowguide-mission (floor 1): dependencies point down"
                .to_string(),
            format!("flowguide-extra is on no floor of {DOC}"),
            "flowguide-mission (floor 1) depends on flowguide-io (floor 1): dependencies point down"
                .to_string(),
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

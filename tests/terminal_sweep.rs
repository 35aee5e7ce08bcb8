//! A sweep whose base config asks for the terminal cost-to-go runs each point with the value
//! table of its weights: its rows' costs are those of `flowguide simulate` at the same point.

mod common;

use common::cli::{flowguide, ok, s, simulate_json};

#[test]
fn a_sweep_with_the_value_table_matches_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = d.join("base.toml");
    std::fs::write(
        &base,
        "[mpc]\nhorizon = 2.0\n[mpc.terminal]\nkind = \"value\"\ncells = 16\n[scenario]\nduration = 10.0\n",
    )
    .unwrap();
    let spec = d.join("sweep.toml");
    std::fs::write(
        &spec,
        "base = \"base.toml\"\n[[axis]]\nparam = \"mpc.r_over_q\"\nvalues = [2.0, 20.0]\n",
    )
    .unwrap();
    let cache = d.join("cache");
    let rows = d.join("rows.jsonl");
    ok(&flowguide(&[
        "sweep",
        s(&spec),
        "--no-timing",
        "--terminal-cache",
        s(&cache),
        "--out",
        s(&rows),
    ]));
    let rows: Vec<serde_json::Value> = std::fs::read_to_string(&rows)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    for (row, rq) in rows.iter().zip(["2", "20"]) {
        assert!(row["error"].is_null(), "{row}");
        let run = simulate_json(
            &base,
            &["--r-over-q", rq, "--terminal-cache", s(&cache)],
            &d.join(format!("run-{rq}.json")),
        );
        assert_eq!(
            row["summary"]["j_total"], run["summary"]["j_total"],
            "R/Q {rq}"
        );
    }
    // Two weights, two tables.
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 2);
}

//! `flowguide sweep`: an interrupted sweep resumes to the same rows as an uninterrupted one,
//! and shards merged equal one whole run, row for row (byte for byte with `--no-timing`).

mod common;

use common::cli::{flowguide, ok, s};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A sweep of `horizons x r_over_q` short runs (`duration` model time).
fn spec(dir: &Path, name: &str, horizons: &str, rq: &str, duration: f64) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!(
            "[[axis]]\nparam = \"mpc.horizon\"\nvalues = [{horizons}]\n\
             [[axis]]\nparam = \"mpc.r_over_q\"\nvalues = [{rq}]\n\
             [[axis]]\nparam = \"scenario.duration\"\nvalues = [{duration}]\n"
        ),
    )
    .unwrap();
    p
}

#[test]
fn two_shards_merged_equal_the_whole_sweep_row_for_row() {
    let dir = tempfile::tempdir().unwrap();
    let sp = spec(dir.path(), "s.toml", "1.0, 2.0, 3.0", "0.5, 5.0, 50.0", 5.0);
    let whole = dir.path().join("whole.jsonl");
    ok(&flowguide(&[
        "sweep",
        s(&sp),
        "--out",
        s(&whole),
        "--no-timing",
    ]));
    let mut shards = Vec::new();
    for i in 0..2 {
        let p = dir.path().join(format!("shard{i}.jsonl"));
        let shard = format!("{i}/2");
        ok(&flowguide(&[
            "sweep",
            s(&sp),
            "--out",
            s(&p),
            "--no-timing",
            "--shard",
            &shard,
        ]));
        shards.push(p);
    }
    let a = std::fs::read_to_string(&shards[0]).unwrap();
    let b = std::fs::read_to_string(&shards[1]).unwrap();
    assert_eq!((a.lines().count(), b.lines().count()), (5, 4));
    let merged = dir.path().join("merged.jsonl");
    ok(&flowguide(&[
        "sweep",
        "merge",
        s(&shards[1]),
        s(&shards[0]),
        "--out",
        s(&merged),
        "--spec",
        s(&sp),
    ]));
    let w = std::fs::read(&whole).unwrap();
    assert_eq!(std::fs::read(&merged).unwrap(), w);
    assert_eq!(String::from_utf8(w).unwrap().lines().count(), 9);
    // CSV: a header and one line per row.
    let csv = dir.path().join("merged.csv");
    ok(&flowguide(&["sweep", "merge", s(&whole), "--out", s(&csv)]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("index,params.mpc.horizon,"), "{header}");
    assert!(header.contains("summary.j_total") && header.contains("features.approach.class"));
    assert_eq!(text.lines().count(), 10);
}

#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_rows() {
    let dir = tempfile::tempdir().unwrap();
    let rq: Vec<String> = (0..20)
        .map(|k| format!("{}", 0.5 * (k + 1) as f64))
        .collect();
    let sp = spec(dir.path(), "s.toml", "1.0, 2.0, 3.0", &rq.join(", "), 30.0);
    let reference = dir.path().join("reference.jsonl");
    ok(&flowguide(&[
        "sweep",
        s(&sp),
        "--out",
        s(&reference),
        "--no-timing",
    ]));
    let total = std::fs::read_to_string(&reference).unwrap().lines().count();
    assert_eq!(total, 60);

    let out = dir.path().join("rows.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .args([
            "sweep",
            s(&sp),
            "--out",
            s(&out),
            "--no-timing",
            "--threads",
            "1",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let lines = std::fs::read_to_string(&out)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if lines >= 3 {
            break;
        }
        assert!(Instant::now() < deadline, "the sweep wrote no rows");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = std::fs::read_to_string(&out).unwrap();
    let done = partial.lines().filter(|l| l.ends_with('}')).count();
    assert!(
        done < total,
        "killed after it finished; make the sweep longer"
    );
    // A torn line, as a kill during a write could leave.
    std::fs::write(&out, format!("{partial}{{\"index\": 59, \"par")).unwrap();

    let o = flowguide(&["sweep", s(&sp), "--out", s(&out), "--no-timing"]);
    ok(&o);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        said.contains(&format!("{done} done, {} to run", total - done)),
        "{said}"
    );
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        std::fs::read_to_string(&reference).unwrap()
    );
    // A finished sweep run again runs nothing and changes nothing.
    let o = flowguide(&["sweep", s(&sp), "--out", s(&out), "--no-timing"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("60 done, 0 to run"));
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(&reference).unwrap()
    );
}

#[test]
fn bad_points_become_error_rows_and_a_foreign_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sp = dir.path().join("bad.toml");
    std::fs::write(
        &sp,
        "[[axis]]\nparam = \"mpc.dt\"\nvalues = [0.1, -1.0]\n\
         [[axis]]\nparam = \"scenario.duration\"\nvalues = [2.0]\n",
    )
    .unwrap();
    let out = dir.path().join("rows.jsonl");
    let o = flowguide(&["sweep", s(&sp), "--out", s(&out)]);
    ok(&o);
    let rows: Vec<serde_json::Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    assert!(rows[0]["summary"]["j_total"].is_number());
    assert!(
        rows[1]["error"].as_str().unwrap().contains("mpc.dt"),
        "{}",
        rows[1]
    );

    // The same --out with another sweep: refused, nothing changed.
    let other = spec(dir.path(), "other.toml", "1.0", "1.0", 2.0);
    let before = std::fs::read(&out).unwrap();
    let o = flowguide(&["sweep", s(&other), "--out", s(&out)]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a point of this sweep"));
    assert_eq!(std::fs::read(&out).unwrap(), before);

    // An unknown field and a bad shard name what is wrong.
    let bad = dir.path().join("unknown.toml");
    std::fs::write(&bad, "[[axis]]\nparam = \"mpc.horizn\"\nvalues = [1.0]\n").unwrap();
    let o = flowguide(&["sweep", s(&bad), "--out", s(&dir.path().join("x.jsonl"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("axis[0].param"));
    let o = flowguide(&["sweep", s(&sp), "--out", s(&out), "--shard", "3/2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("0 <= I < N"));
}

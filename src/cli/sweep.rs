//! `flowguide sweep SPEC.toml --out ROWS.jsonl`: run every point of a sweep in parallel, one
//! JSON line per run; and `flowguide sweep merge`: join shards.
//!
//! Streaming and resuming: each finished run is appended to `--out` as one line and flushed, so
//! an interrupted sweep loses only the runs in flight. Re-running the same command reads the
//! rows already there (a torn last line is cut off), checks they belong to this sweep (same
//! swept values at the same index), and runs only the missing points. When every point of the
//! shard is done the file is rewritten in index order, so a finished sweep's file depends only
//! on its inputs (with `--no-timing`, byte for byte).
//!
//! Sharding: `--shard I/N` (`0 <= I < N`) takes the points whose index is `I` mod `N`, so the
//! shards of a cluster array job share out every horizon evenly. `flowguide sweep merge A B ...
//! --out ALL.jsonl` (or `.csv`) joins them in index order; a point present twice is kept once
//! (the first file's), and with `--spec` the merge reports points that are missing.

use std::collections::BTreeMap;
use std::io::{BufRead, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use clap::{Args, Subcommand};
use rayon::prelude::*;

use super::output::write_atomic;
use super::CliError;
use flowguide_config::sweep::{Sweep, SweepSpec};
use flowguide_core::analysis::row::Row;
use flowguide_core::mpc::{Clock, NoClock};
use flowguide_io::clock::WallClock;

/// `flowguide sweep`.
#[derive(Debug, Clone, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepCmd {
    #[command(subcommand)]
    pub sub: Option<SweepSub>,
    #[command(flatten)]
    pub run: SweepArgs,
}

/// `flowguide sweep merge`.
#[derive(Debug, Clone, Subcommand)]
pub enum SweepSub {
    /// Join shard files into one, in index order (JSON lines, or CSV if --out ends in .csv).
    Merge(MergeArgs),
}

/// Arguments of a sweep run.
#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// The sweep file (TOML: `base`, `[[axis]]` tables); see docs/sweeps.md.
    #[arg(required = true)]
    pub spec: Option<PathBuf>,
    /// Rows (JSON lines), appended to and resumed from.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (0-based): the points with index = I mod N.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Report solve times as 0, so the rows depend only on the inputs.
    #[arg(long = "no-timing")]
    pub no_timing: bool,
    /// Where value tables are cached, for a sweep with `[mpc.terminal] kind = "value"`
    /// (default as `simulate --terminal-cache`).
    #[arg(long = "terminal-cache", value_name = "DIR")]
    pub terminal_cache: Option<PathBuf>,
}

/// Arguments of `flowguide sweep merge`.
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// Shard files (JSON lines).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The merged file: JSON lines, or CSV when it ends in `.csv`.
    #[arg(long)]
    pub out: PathBuf,
    /// The sweep file, to report missing points.
    #[arg(long)]
    pub spec: Option<PathBuf>,
}

/// `I/N` with `0 <= I < N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("expected I/N, got `{s}`"))?;
    let i: usize = i.trim().parse().map_err(|e| format!("`{i}`: {e}"))?;
    let n: usize = n.trim().parse().map_err(|e| format!("`{n}`: {e}"))?;
    if n == 0 || i >= n {
        return Err(format!("need 0 <= I < N, got {i}/{n}"));
    }
    Ok((i, n))
}

/// Reads a sweep file and its base config into a [`Sweep`].
pub fn load_sweep(path: &Path) -> Result<Sweep, CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Io {
        context: format!("cannot read sweep {}", path.display()),
        source,
    })?;
    let spec: SweepSpec = toml::from_str(&text)
        .map_err(|e| CliError::Input(format!("cannot parse sweep {}: {e}", path.display())))?;
    let base = match &spec.base {
        Some(b) => {
            let p = path.parent().unwrap_or(Path::new(".")).join(b);
            super::load_config(Some(&p))?
        }
        None => flowguide_config::Config::default(),
    };
    base.validate()?;
    Sweep::new(base, &spec).map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
}

/// The complete rows of a JSON-lines file and the byte length they span (a torn last line is
/// not counted). A missing file has none.
pub fn read_rows(path: &Path) -> Result<(Vec<Row>, u64), CliError> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0)),
        Err(source) => {
            return Err(CliError::Io {
                context: format!("cannot read {}", path.display()),
                source,
            })
        }
    };
    let mut reader = std::io::BufReader::new(file);
    let (mut rows, mut good, mut line_no) = (Vec::new(), 0u64, 0usize);
    let mut line = String::new();
    loop {
        line.clear();
        let n = reader.read_line(&mut line).map_err(|source| CliError::Io {
            context: format!("cannot read {}", path.display()),
            source,
        })?;
        if n == 0 {
            break;
        }
        line_no += 1;
        if !line.ends_with('\n') {
            tracing::warn!(path = %path.display(), line = line_no, "dropping a torn last line");
            break;
        }
        if line.trim().is_empty() {
            good += n as u64;
            continue;
        }
        let row: Row = serde_json::from_str(&line).map_err(|e| {
            CliError::Input(format!(
                "{}:{line_no}: not a sweep row: {e}",
                path.display()
            ))
        })?;
        rows.push(row);
        good += n as u64;
    }
    Ok((rows, good))
}

fn row_line(row: &Row) -> Result<Vec<u8>, CliError> {
    let mut v =
        serde_json::to_vec(row).map_err(|e| CliError::Other(format!("cannot encode row: {e}")))?;
    v.push(b'\n');
    Ok(v)
}

fn rows_bytes(rows: &[Row]) -> Result<Vec<u8>, CliError> {
    let mut out = Vec::new();
    for r in rows {
        out.extend(row_line(r)?);
    }
    Ok(out)
}

/// Runs `flowguide sweep SPEC --out ROWS`.
pub fn run(cmd: &SweepCmd) -> Result<(), CliError> {
    match &cmd.sub {
        Some(SweepSub::Merge(m)) => return merge(m),
        None => {}
    }
    let a = &cmd.run;
    let spec = a.spec.as_deref().expect("required by clap");
    let out = a.out.as_deref().expect("required by clap");
    let sweep = load_sweep(spec)?;
    let (shard, shards) = a.shard.unwrap_or((0, 1));
    let mine: Vec<usize> = (shard..sweep.len()).step_by(shards).collect();

    let (mut rows, good_len) = read_rows(out)?;
    for r in &rows {
        let want = (r.index < sweep.len()).then(|| sweep.point(r.index));
        let same = want.as_ref().is_some_and(|p| p.params() == r.params);
        if !same || r.index % shards != shard {
            return Err(CliError::Input(format!(
                "{} holds row {} which is not a point of this sweep{}; use another --out",
                out.display(),
                r.index,
                if shards > 1 { " shard" } else { "" }
            )));
        }
    }
    let done: std::collections::BTreeSet<usize> = rows.iter().map(|r| r.index).collect();
    let pending: Vec<usize> = mine.iter().copied().filter(|i| !done.contains(i)).collect();

    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(out)
        .map_err(|source| CliError::Io {
            context: format!("cannot open {}", out.display()),
            source,
        })?;
    // Cut a torn last line, then append.
    file.set_len(good_len)
        .and_then(|_| file.seek(std::io::SeekFrom::End(0)).map(|_| ()))
        .map_err(|source| CliError::Io {
            context: format!("cannot prepare {}", out.display()),
            source,
        })?;
    tracing::info!(
        points = sweep.len(),
        shard,
        shards,
        done = done.len(),
        pending = pending.len(),
        "sweep"
    );
    eprintln!(
        "{} points in the sweep, {} in this shard, {} done, {} to run",
        sweep.len(),
        mine.len(),
        done.len(),
        pending.len()
    );
    // The value tables of the pending points (`[mpc.terminal] kind = "value"`), one per key,
    // built or read from the cache before the runs start.
    let mut keys: Vec<flowguide_core::mpc::ValueKey> = Vec::new();
    for &i in &pending {
        if let Ok(Some(k)) = sweep.value_key(&sweep.point(i)) {
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
    }
    let cache = a
        .terminal_cache
        .clone()
        .unwrap_or_else(super::terminal::default_cache_dir);
    let tables = keys
        .into_iter()
        .map(|k| super::terminal::table_of_key(k, &cache, true))
        .collect::<Result<Vec<_>, _>>()?;
    let bar = indicatif::ProgressBar::new(pending.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs  {per_sec}  elapsed {elapsed}  eta {eta}",
        )
        .expect("static template"),
    );
    let writer = Mutex::new((file, None::<CliError>));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Other(format!("cannot start worker threads: {e}")))?;
    let wall = WallClock::new();
    let clock: &(dyn Clock + Sync) = if a.no_timing { &NoClock } else { &wall };
    let started = std::time::Instant::now();
    let new_rows: Vec<Row> = pool.install(|| {
        pending
            .par_iter()
            .map(|&i| {
                let row = sweep.run_point_with(&sweep.point(i), clock, &tables);
                let mut w = writer.lock().unwrap_or_else(|p| p.into_inner());
                if w.1.is_none() {
                    let res = row_line(&row).and_then(|line| {
                        w.0.write_all(&line)
                            .and_then(|_| w.0.flush())
                            .map_err(|source| CliError::Io {
                                context: format!("cannot append to {}", out.display()),
                                source,
                            })
                    });
                    if let Err(e) = res {
                        w.1 = Some(e);
                    }
                }
                drop(w);
                bar.inc(1);
                row
            })
            .collect()
    });
    bar.finish_and_clear();
    let (file, err) = writer.into_inner().unwrap_or_else(|p| p.into_inner());
    if let Some(e) = err {
        return Err(e);
    }
    file.sync_all().map_err(|source| CliError::Io {
        context: format!("cannot sync {}", out.display()),
        source,
    })?;
    drop(file);
    let errors = new_rows.iter().filter(|r| r.error.is_some()).count();
    rows.extend(new_rows);
    rows.sort_by_key(|r| r.index);
    write_atomic(out, &rows_bytes(&rows)?)?;
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{} runs in {:.1} s ({:.1} runs/s), {} failed; {} rows -> {}",
        pending.len(),
        secs,
        pending.len() as f64 / secs.max(1e-9),
        errors,
        rows.len(),
        out.display()
    );
    Ok(())
}

/// Runs `flowguide sweep merge`.
pub fn merge(a: &MergeArgs) -> Result<(), CliError> {
    let mut by_index: BTreeMap<usize, Row> = BTreeMap::new();
    let mut dup = 0usize;
    for p in &a.inputs {
        if !p.exists() {
            return Err(CliError::Input(format!(
                "no such shard file: {}",
                p.display()
            )));
        }
        let (rows, _) = read_rows(p)?;
        for r in rows {
            match by_index.entry(r.index) {
                std::collections::btree_map::Entry::Occupied(_) => dup += 1,
                std::collections::btree_map::Entry::Vacant(v) => {
                    v.insert(r);
                }
            }
        }
    }
    let rows: Vec<Row> = by_index.into_values().collect();
    if let Some(spec) = &a.spec {
        let sweep = load_sweep(spec)?;
        let missing = sweep.len() - rows.iter().filter(|r| r.index < sweep.len()).count();
        if missing > 0 {
            eprintln!("{missing} of {} points are missing", sweep.len());
        }
    }
    let bytes = if a.out.extension().is_some_and(|e| e == "csv") {
        rows_csv(&rows)
    } else {
        rows_bytes(&rows)?
    };
    write_atomic(&a.out, &bytes)?;
    println!(
        "{} rows ({} duplicates dropped) -> {}",
        rows.len(),
        dup,
        a.out.display()
    );
    Ok(())
}

/// Flattens `v` into `(dotted.name, value)` cells; arrays stay whole (as JSON text).
fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&name, x, out);
            }
        }
        serde_json::Value::Null => out.push((prefix.to_string(), String::new())),
        serde_json::Value::String(s) => out.push((prefix.to_string(), s.clone())),
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Rows as CSV: one column per flattened field (`index`, `params.*`, `summary.*`,
/// `features.*`, `error`, in first-seen order), empty where a row lacks it.
pub fn rows_csv(rows: &[Row]) -> Vec<u8> {
    let mut cols: Vec<String> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    let cells: Vec<BTreeMap<String, String>> = rows
        .iter()
        .map(|r| {
            let mut c = Vec::new();
            let v = serde_json::to_value(r).unwrap_or_default();
            // Keys in a fixed order (index, params, results, error), whatever the map type.
            for k in ["index", "params", "summary", "features", "error"] {
                if let Some(x) = v.get(k) {
                    flatten(k, x, &mut c);
                }
            }
            for (k, _) in &c {
                if seen.insert(k.clone()) {
                    cols.push(k.clone());
                }
            }
            c.into_iter().collect()
        })
        .collect();
    let mut s = cols
        .iter()
        .map(|c| csv_cell(c))
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    for c in &cells {
        let line: Vec<String> = cols
            .iter()
            .map(|k| csv_cell(c.get(k).map(String::as_str).unwrap_or("")))
            .collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_bad_ones_say_why() {
        assert_eq!(parse_shard("0/2"), Ok((0, 2)));
        assert!(parse_shard("2/2").unwrap_err().contains("0 <= I < N"));
        assert!(parse_shard("1").unwrap_err().contains("I/N"));
    }

    #[test]
    fn a_torn_last_line_is_not_read_and_not_counted() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.jsonl");
        let row = Row {
            index: 3,
            params: BTreeMap::new(),
            summary: None,
            features: None,
            error: Some("x".into()),
        };
        let line = row_line(&row).unwrap();
        let mut bytes = line.clone();
        bytes.extend_from_slice(b"{\"index\": 4, \"par");
        std::fs::write(&p, &bytes).unwrap();
        let (rows, good) = read_rows(&p).unwrap();
        assert_eq!(rows, vec![row]);
        assert_eq!(good, line.len() as u64);
    }

    #[test]
    fn csv_quotes_cells_that_need_it() {
        assert_eq!(csv_cell("a,b"), "\"a,b\"");
        assert_eq!(csv_cell("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_cell("1.5"), "1.5");
    }
}

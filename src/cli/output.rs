//! Output files: atomic writes, the run JSON document, the trajectory CSV.
//!
//! The JSON document (`flowguide simulate --out`):
//! `{"params": {...every resolved parameter...}, "summary": {...}, "trajectory": [{t, x, y,
//! ux, uy, vx, vy, iterations, solve_ms, status[, predicted, predicted_controls]}, ...]}`.
//! Numbers are model units; `solve_ms` milliseconds. `mpc.qp` (Clarabel's settings) is listed
//! only when it differs from the defaults; `status` is the step's
//! [`StepStatus`](flowguide_core::sim::StepStatus) by its serde name, in the CSV too.

use std::path::Path;

use serde::Serialize;

use super::CliError;
use flowguide_config::Config;
use flowguide_core::sim::{Run, RunEnd, StepRecord, Summary};

/// Writes `bytes` to `path` atomically ([`flowguide_io::fsio::write_atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    flowguide_io::fsio::write_atomic(path, bytes).map_err(|source| CliError::Io {
        context: format!("cannot write {}", path.display()),
        source,
    })
}

/// The resolved parameters as written into the run document.
#[derive(Serialize)]
struct Params<'a> {
    #[serde(flatten)]
    config: &'a Config,
    /// `R = (R/Q) Q`.
    r: f64,
    /// MPC intervals `N`.
    intervals: usize,
    /// Closed-loop steps `M`.
    steps: usize,
}

#[derive(Serialize)]
struct Document<'a> {
    params: Params<'a>,
    summary: &'a Summary,
    /// Why the run stopped, unless it ran all its steps.
    #[serde(skip_serializing_if = "RunEnd::is_completed")]
    end: &'a RunEnd,
    trajectory: &'a [StepRecord],
}

/// The run document as pretty JSON.
pub fn run_json(cfg: &Config, run: &Run) -> Result<Vec<u8>, CliError> {
    let doc = Document {
        params: Params {
            config: cfg,
            r: cfg.mpc.r(),
            intervals: cfg.mpc.intervals(),
            steps: run.summary.steps,
        },
        summary: &run.summary,
        end: &run.end,
        trajectory: &run.records,
    };
    let mut out = serde_json::to_vec_pretty(&doc)
        .map_err(|e| CliError::Other(format!("cannot encode JSON: {e}")))?;
    out.push(b'\n');
    Ok(out)
}

/// The trajectory as CSV: `t,x,y,ux,uy,vx,vy,iterations,solve_ms,status`.
pub fn trajectory_csv(records: &[StepRecord]) -> Vec<u8> {
    let mut s = String::from("t,x,y,ux,uy,vx,vy,iterations,solve_ms,status\n");
    for r in records {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            r.t, r.x, r.y, r.ux, r.uy, r.vx, r.vy, r.iterations, r.solve_ms, r.status
        ));
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_whole_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn atomic_write_into_a_missing_directory_fails_cleanly() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing").join("a.json");
        assert!(write_atomic(&p, b"x").is_err());
        assert!(!p.exists());
    }
}

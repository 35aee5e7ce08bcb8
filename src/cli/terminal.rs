//! The MPC's terminal cost-to-go at the edge: the value table for a run's flow and weights,
//! read from the cache directory when a file of the same key is there, else built (with a
//! progress bar) and written there.
//!
//! A cached file is used only if the key in its header equals the run's key (the flow, `dt`,
//! `Q`, `R`, the thrust limit, the model's substeps, the goal and `[mpc.terminal]`'s grid);
//! a file of another key under the same name, or a damaged one, is rebuilt and overwritten.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use flowguide_config::Config;
use flowguide_core::flow::Flow;
use flowguide_core::mpc::terminal::TerminalError;
use flowguide_core::mpc::{TerminalKind, ValueKey, ValueTable};
use flowguide_io::value_table::{load_or_build, Origin, ValueFileError};

use super::CliError;

/// The cache directory when none is given: `$XDG_CACHE_HOME/flowguide/terminal`, else
/// `$HOME/.cache/flowguide/terminal`, else `.flowguide-cache/terminal`.
pub fn default_cache_dir() -> PathBuf {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME")
                .filter(|v| !v.is_empty())
                .map(|h| PathBuf::from(h).join(".cache"))
        });
    match base {
        Some(b) => b.join("flowguide").join("terminal"),
        None => PathBuf::from(".flowguide-cache").join("terminal"),
    }
}

impl From<TerminalError> for CliError {
    fn from(e: TerminalError) -> Self {
        match e {
            TerminalError::NonFinite | TerminalError::Malformed(_) => {
                CliError::Other(e.to_string())
            }
            _ => CliError::Input(e.to_string()),
        }
    }
}

impl From<ValueFileError> for CliError {
    fn from(e: ValueFileError) -> Self {
        match e {
            ValueFileError::Build(e) => e.into(),
            e => CliError::Other(e.to_string()),
        }
    }
}

/// The table the validated `cfg` needs in `flow` (`None` for `kind = "none"`): from
/// `cache_dir` if a file of its key is there, else built and cached. `show_progress`: a bar
/// while it builds.
pub fn table_for(
    cfg: &Config,
    flow: &Flow,
    cache_dir: &Path,
    show_progress: bool,
) -> Result<Option<Arc<ValueTable>>, CliError> {
    if cfg.mpc.terminal.kind == TerminalKind::None {
        return Ok(None);
    }
    let key = ValueKey::new(flow, &cfg.mpc, cfg.scenario.goal);
    table_of_key(key, cache_dir, show_progress).map(Some)
}

/// The table of `key`: from `cache_dir` if a file of that key is there, else built (a bar
/// while it builds if `show_progress`) and cached.
pub fn table_of_key(
    key: ValueKey,
    cache_dir: &Path,
    show_progress: bool,
) -> Result<Arc<ValueTable>, CliError> {
    let started = Instant::now();
    let bar = if show_progress {
        indicatif::ProgressBar::new(0)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "value table {bar:40} {pos}/{len} phase sweeps  eta {eta}",
        )
        .expect("static template"),
    );
    let mut progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let (table, origin) = load_or_build(key, cache_dir, &mut progress)?;
    bar.finish_and_clear();
    if origin == Origin::Built {
        tracing::info!(
            seconds = started.elapsed().as_secs_f64(),
            "value table ready"
        );
    }
    Ok(Arc::new(table))
}

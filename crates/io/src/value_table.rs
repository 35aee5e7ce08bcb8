//! Value-table files: the MPC's terminal cost-to-go ([`flowguide_core::mpc::terminal`]) cached
//! on disk, keyed by everything it depends on.
//!
//! # Format
//!
//! ```text
//! "FGVT2\n"                      magic, 6 bytes
//! L                              u64 little-endian: the header's length in bytes
//! header                         L bytes of JSON: {"key": ValueKey, "grid": ValueGrid,
//!                                "periods": .., "change": .., "rho": .., "energy_rate": ..}
//! values                         grid.len() f64 little-endian (phase, y row, x fastest)
//! energies                       grid.len() f64 little-endian, the policy's energy, as values
//! ```
//!
//! A file is used only when its header's key equals the wanted key (compared as parsed
//! values, not by hash): [`read`] returns `Ok(None)` for a file of another key, which the
//! caller rebuilds. A file of the first format (`FGVT1`, without the energies) is malformed:
//! rebuilt. The file name ([`file_name`]) carries a 64-bit FNV-1a hash of the key's
//! JSON, so different keys live side by side.

use std::path::{Path, PathBuf};

use flowguide_core::mpc::terminal::{TerminalError, ValueGrid, ValueStats};
use flowguide_core::mpc::{ValueKey, ValueTable};
use serde::{Deserialize, Serialize};

/// The file's first bytes.
pub const MAGIC: &[u8; 6] = b"FGVT2\n";

/// Why a value-table file cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ValueFileError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}: {source}")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The bytes are not a value table (truncated, another format, damaged).
    #[error("{path} is not a value table: {reason}")]
    Malformed { path: String, reason: String },
    /// No file of the key, and the table cannot be built.
    #[error(transparent)]
    Build(#[from] TerminalError),
}

/// Where [`load_or_build`]'s table came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// A file of the key in the cache directory.
    Cache,
    /// Built now (and written to the cache directory).
    Built,
}

/// The table of `key`: from `dir` if a file of that key is there, else built
/// (`progress(done, total)` as [`flowguide_core::mpc::terminal::build`]'s) and written there.
/// A damaged file is rebuilt and overwritten (logged).
pub fn load_or_build(
    key: ValueKey,
    dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(ValueTable, Origin), ValueFileError> {
    let path = cache_path(dir, &key);
    match read(&path, &key) {
        Ok(Some(t)) => {
            tracing::info!(file = %path.display(), "value table from the cache");
            return Ok((t, Origin::Cache));
        }
        Ok(None) => {}
        Err(ValueFileError::Malformed { path, reason }) => {
            tracing::warn!(%path, %reason, "damaged value table, rebuilding");
        }
        Err(e) => return Err(e),
    }
    let tol = key.grid.tol;
    let table = flowguide_core::mpc::terminal::build(key, progress)?;
    let s = table.stats();
    tracing::info!(
        periods = s.periods,
        change = s.change,
        rho = s.rho,
        energy_rate = s.energy_rate,
        file = %path.display(),
        "value table built"
    );
    if s.change > tol {
        tracing::warn!(
            change = s.change,
            tol,
            "the value iteration stopped at mpc.terminal.max_periods before converging"
        );
    }
    write(&path, &table)?;
    Ok((table, Origin::Built))
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    key: ValueKey,
    grid: ValueGrid,
    periods: usize,
    change: f64,
    rho: f64,
    energy_rate: f64,
}

/// The file's bytes.
pub fn encode(table: &ValueTable) -> Vec<u8> {
    let s = table.stats();
    let header = serde_json::to_vec(&Header {
        key: table.key().clone(),
        grid: *table.grid(),
        periods: s.periods,
        change: if s.change.is_finite() {
            s.change
        } else {
            f64::MAX
        },
        rho: s.rho,
        energy_rate: s.energy_rate,
    })
    .expect("a value table's header serialises");
    let mut out = Vec::with_capacity(14 + header.len() + 16 * table.values().len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(header.len() as u64).to_le_bytes());
    out.extend_from_slice(&header);
    for v in table.values().iter().chain(table.energies()) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// The table in `bytes` if it was built for `want`; `Ok(None)` if it was built for another key.
pub fn decode(
    bytes: &[u8],
    want: &ValueKey,
    path: &str,
) -> Result<Option<ValueTable>, ValueFileError> {
    let bad = |reason: String| ValueFileError::Malformed {
        path: path.to_string(),
        reason,
    };
    if bytes.len() < 14 || &bytes[..6] != MAGIC {
        return Err(bad("no FGVT2 header".into()));
    }
    let len = u64::from_le_bytes(bytes[6..14].try_into().expect("8 bytes")) as usize;
    let body = bytes
        .get(14..14usize.saturating_add(len))
        .ok_or_else(|| bad("truncated header".into()))?;
    let header: Header = serde_json::from_slice(body).map_err(|e| bad(format!("header: {e}")))?;
    if header.key != *want {
        return Ok(None);
    }
    let data = &bytes[14 + len..];
    let n = header.grid.len();
    if data.len() != 16 * n {
        return Err(bad(format!(
            "{} bytes of values and energies for a grid of {n}",
            data.len(),
        )));
    }
    let mut numbers = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")));
    let values = numbers.by_ref().take(n).collect();
    let energy = numbers.collect();
    let stats = ValueStats {
        periods: header.periods,
        change: header.change,
        rho: header.rho,
        energy_rate: header.energy_rate,
    };
    ValueTable::from_parts(header.key, header.grid, values, energy, stats)
        .map(Some)
        .map_err(|e: TerminalError| bad(e.to_string()))
}

/// The file name of `key`'s table in a cache directory: `value-<fnv1a64 of the key JSON>.fgvt`.
pub fn file_name(key: &ValueKey) -> String {
    let json = serde_json::to_vec(key).expect("a value key serialises");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in json {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("value-{h:016x}.fgvt")
}

/// The path of `key`'s table in `dir`.
pub fn cache_path(dir: &Path, key: &ValueKey) -> PathBuf {
    dir.join(file_name(key))
}

/// Reads `path`'s table if the file exists and was built for `want` (`Ok(None)`: no file, or
/// one of another key).
pub fn read(path: &Path, want: &ValueKey) -> Result<Option<ValueTable>, ValueFileError> {
    let p = path.display().to_string();
    match std::fs::read(path) {
        Ok(bytes) => decode(&bytes, want, &p),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(ValueFileError::Read { path: p, source }),
    }
}

/// Writes `table` to `path` atomically (the directory is created if missing).
pub fn write(path: &Path, table: &ValueTable) -> Result<(), ValueFileError> {
    let err = |source| ValueFileError::Write {
        path: path.display().to_string(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    crate::fsio::write_atomic(path, &encode(table)).map_err(err)
}

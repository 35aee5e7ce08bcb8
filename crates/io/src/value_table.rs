//! Value-table files: the MPC's terminal cost-to-go ([`flowguide_core::mpc::terminal`]) cached
//! on disk, keyed by everything it depends on.
//!
//! # Format
//!
//! ```text
//! "FGVT1\n"                      magic, 6 bytes
//! L                              u64 little-endian: the header's length in bytes
//! header                         L bytes of JSON: {"key": ValueKey, "grid": ValueGrid,
//!                                "periods": .., "change": .., "rho": ..}
//! values                         grid.len() f64 little-endian (phase, y row, x fastest)
//! ```
//!
//! A file is used only when its header's key equals the wanted key (compared as parsed
//! values, not by hash): [`read`] returns `Ok(None)` for a file of another key, which the
//! caller rebuilds. The file name ([`file_name`]) carries a 64-bit FNV-1a hash of the key's
//! JSON, so different keys live side by side.

use std::path::{Path, PathBuf};

use flowguide_core::mpc::terminal::{TerminalError, ValueGrid, ValueStats};
use flowguide_core::mpc::{ValueKey, ValueTable};
use serde::{Deserialize, Serialize};

/// The file's first bytes.
pub const MAGIC: &[u8; 6] = b"FGVT1\n";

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
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    key: ValueKey,
    grid: ValueGrid,
    periods: usize,
    change: f64,
    rho: f64,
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
    })
    .expect("a value table's header serialises");
    let mut out = Vec::with_capacity(14 + header.len() + 8 * table.values().len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(header.len() as u64).to_le_bytes());
    out.extend_from_slice(&header);
    for v in table.values() {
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
        return Err(bad("no FGVT1 header".into()));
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
    if data.len() != 8 * header.grid.len() {
        return Err(bad(format!(
            "{} bytes of values for a grid of {}",
            data.len(),
            header.grid.len()
        )));
    }
    let values = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    let stats = ValueStats {
        periods: header.periods,
        change: header.change,
        rho: header.rho,
    };
    ValueTable::from_parts(header.key, header.grid, values, stats)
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

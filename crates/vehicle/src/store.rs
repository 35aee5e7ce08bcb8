//! The vehicle's mission on disk, as an autopilot keeps its mission in storage across a
//! restart: `mission.json` in its state directory, the items' wire fields (home excluded),
//! written atomically (temporary file, fsync, rename) whenever the stored plan changes. On
//! boot the items are checked again against the frames and flow domain in force; a file that
//! does not parse, or an item that no longer passes, is an error naming the file, not a silent
//! reset. No file: no mission. Parameters are not persisted (they come from the config).

use std::path::{Path, PathBuf};

use flowguide_mission::server::result_name;
use flowguide_mission::{Geo, MissionItem, WireItem};
use serde::{Deserialize, Serialize};

/// The file's name in the state directory.
pub const MISSION_FILE: &str = "mission.json";

/// Why the stored mission could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a vehicle mission file: {reason}")]
    Parse { path: PathBuf, reason: String },
    #[error("{path}: item {seq} is refused now ({code})")]
    Item {
        path: PathBuf,
        seq: usize,
        code: String,
    },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    /// Items 1..=n (home, item 0, is not stored).
    items: Vec<WireItem>,
}

/// The mission file of one vehicle.
#[derive(Debug, Clone)]
pub struct MissionStore {
    path: PathBuf,
}

impl MissionStore {
    /// The store in `dir` (created at the first save).
    pub fn open(dir: &Path) -> Self {
        Self {
            path: dir.join(MISSION_FILE),
        }
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The stored items, checked against `geo`; none if there is no file.
    pub fn load(&self, geo: &Geo) -> Result<Vec<MissionItem>, StoreError> {
        let text = match std::fs::read_to_string(&self.path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(source) => {
                return Err(StoreError::Io {
                    path: self.path.clone(),
                    source,
                })
            }
        };
        let file: File = serde_json::from_str(&text).map_err(|e| StoreError::Parse {
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        file.items
            .into_iter()
            .enumerate()
            .map(|(i, w)| {
                MissionItem::from_wire(w, geo).map_err(|code| StoreError::Item {
                    path: self.path.clone(),
                    seq: i + 1,
                    code: result_name(code),
                })
            })
            .collect()
    }

    /// Replaces the stored items.
    pub fn save(&self, items: &[WireItem]) -> Result<(), StoreError> {
        let io = |source| StoreError::Io {
            path: self.path.clone(),
            source,
        };
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let json = serde_json::to_vec_pretty(&File {
            items: items.to_vec(),
        })
        .expect("wire items serialize");
        flowguide_io::fsio::write_atomic(&self.path, &json).map_err(io)
    }
}

//! The guidance's persistent state: parameters, mission and signing timestamps, one JSON file
//! each in a state directory, written atomically ([`flowguide_io::fsio::write_atomic`]) on
//! every change ([`Store::persist`], performed by the runner), so a restarted guidance comes
//! back with both ([`Store::restore`]) and a crash never leaves half a file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use flowguide_core::flow::FlowField;
use flowguide_mavlink::params::index_of;
use flowguide_mavlink::signing::{SavedState, SigningState};

use crate::config::GuidanceConfig as Config;
use crate::effect::StateChange;
use crate::guidance::Guidance;
use crate::params::{self, NAMES};
use crate::saved::SavedMission;

/// Why the state could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("cannot use state directory {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("state file {path} is damaged: {message}")]
    Damaged { path: String, message: String },
}

/// The state directory.
#[derive(Debug, Clone)]
pub struct Store {
    dir: PathBuf,
}

const PARAMS_FILE: &str = "params.json";
const MISSION_FILE: &str = "mission.json";
const SIGNING_FILE: &str = "signing.json";

impl Store {
    /// Opens (creating) `dir`.
    pub fn open(dir: &Path) -> Result<Self, StoreError> {
        std::fs::create_dir_all(dir).map_err(|source| StoreError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        Ok(Self {
            dir: dir.to_path_buf(),
        })
    }

    fn read(&self, name: &str) -> Result<Option<String>, StoreError> {
        let p = self.dir.join(name);
        match std::fs::read_to_string(&p) {
            Ok(s) => Ok(Some(s)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(StoreError::Io {
                path: p.display().to_string(),
                source,
            }),
        }
    }

    fn write(&self, name: &str, text: &str) -> Result<(), StoreError> {
        let p = self.dir.join(name);
        flowguide_io::fsio::write_atomic(&p, text.as_bytes()).map_err(|source| StoreError::Io {
            path: p.display().to_string(),
            source,
        })
    }

    fn damaged(&self, name: &str, message: impl ToString) -> StoreError {
        StoreError::Damaged {
            path: self.dir.join(name).display().to_string(),
            message: message.to_string(),
        }
    }

    /// The directory of the value tables' files ([`crate::tables`]): `terminal/` in the state
    /// directory.
    pub fn value_tables_dir(&self) -> PathBuf {
        self.dir.join("terminal")
    }

    /// A guidance for `cfg` carrying on with the state persisted here: the parameters applied
    /// over `cfg`, and the mission (its items checked again: one refused now is an error
    /// naming the file).
    pub fn restore<F: FlowField + Clone>(
        &self,
        flow: F,
        cfg: &Config,
    ) -> Result<Guidance<F>, StoreError> {
        let cfg = self.load_params(cfg)?;
        let saved = self.load_mission()?;
        Guidance::new(flow, &cfg)
            .with_mission(saved)
            .map_err(|e| self.damaged(MISSION_FILE, e))
    }

    /// Persists `change`.
    pub fn persist(&self, change: &StateChange) -> Result<(), StoreError> {
        match change {
            StateChange::Mission(m) => self.save_mission(m),
            StateChange::Params(cfg) => self.save_params(cfg),
        }
    }

    /// `cfg` with the persisted writable parameters applied (each one validated).
    pub fn load_params(&self, cfg: &Config) -> Result<Config, StoreError> {
        let Some(text) = self.read(PARAMS_FILE)? else {
            return Ok(cfg.clone());
        };
        let saved: BTreeMap<String, f64> =
            serde_json::from_str(&text).map_err(|e| self.damaged(PARAMS_FILE, e))?;
        let mut c = cfg.clone();
        for (name, v) in saved {
            let i = index_of(&params::Table(&mut c), &name)
                .ok_or_else(|| self.damaged(PARAMS_FILE, format!("unknown parameter {name}")))?;
            if params::read_only(i) {
                continue;
            }
            c = params::set(&c, i, v).map_err(|e| self.damaged(PARAMS_FILE, e))?;
        }
        Ok(c)
    }

    /// Persists the writable parameters of `cfg`.
    pub fn save_params(&self, cfg: &Config) -> Result<(), StoreError> {
        let map: BTreeMap<&str, f64> = NAMES
            .iter()
            .enumerate()
            .filter(|&(i, _)| !params::read_only(i))
            .map(|(i, &name)| (name, params::get(cfg, i)))
            .collect();
        let text = serde_json::to_string_pretty(&map).expect("a map of numbers serializes");
        self.write(PARAMS_FILE, &text)
    }

    /// The persisted mission (empty if none).
    pub fn load_mission(&self) -> Result<SavedMission, StoreError> {
        match self.read(MISSION_FILE)? {
            None => Ok(SavedMission::default()),
            Some(t) => serde_json::from_str(&t).map_err(|e| self.damaged(MISSION_FILE, e)),
        }
    }

    /// Persists `m`.
    pub fn save_mission(&self, m: &SavedMission) -> Result<(), StoreError> {
        let text = serde_json::to_string_pretty(m).expect("a mission serializes");
        self.write(MISSION_FILE, &text)
    }

    /// The persisted signing state (empty if none).
    pub fn load_signing(&self) -> Result<SigningState, StoreError> {
        let Some(text) = self.read(SIGNING_FILE)? else {
            return Ok(SigningState::default());
        };
        let saved: SavedState =
            serde_json::from_str(&text).map_err(|e| self.damaged(SIGNING_FILE, e))?;
        Ok(saved.into())
    }

    /// Persists the signing state.
    pub fn save_signing(&self, st: &SigningState) -> Result<(), StoreError> {
        let text = serde_json::to_string(&SavedState::from(st)).expect("numbers serialize");
        self.write(SIGNING_FILE, &text)
    }
}

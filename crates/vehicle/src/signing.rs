//! MAVLink 2 signing on every link of the vehicle, as ArduPilot does it (`GCS_Signing.cpp`):
//! one key for the vehicle, set from `[vehicle.signing] key_file` or over a link by
//! SETUP_SIGNING, and kept with its timestamp in the state directory.
//!
//! Without a key nothing is checked and nothing is signed (as ArduPilot ships). With a key:
//!
//! * every frame received on any link meets [`VehicleSigning::admit`] before routing or
//!   handling: accepted if signed with the key and newer than its stream's last frame, per
//!   stream `(system, component, link_id)`, a new stream at most a minute behind the local
//!   timestamp ([`flowguide_mavlink::signing`]); refused (counted per link, never routed,
//!   never logged, never handled) if unsigned, wrongly signed or replayed. Unsigned frames of
//!   [`UNSIGNED_ALLOWED`] go through: RADIO_STATUS, as ArduPilot (a radio modem does not sign
//!   what it injects); nothing that changes state is among them.
//! * every frame the vehicle sends is signed with link id = the link's number (ArduPilot signs
//!   with its channel number); forwarded frames go on unchanged.
//!
//! SETUP_SIGNING (256) is obeyed only with `allow_setup`, and only when it got through
//! admission: over a link that does not sign yet (no key), or signed with the current key.
//! Its `secret_key` becomes the key (all zeros: signing off), the local timestamp moves up to
//! `initial_timestamp` (never back) and the streams start afresh. The key and the timestamps
//! are written to the state directory at once ([`SigningStore`]); a stored key overrides
//! `key_file` at the next boot, as ArduPilot's stored key does.
//!
//! Timestamps: 10 us units since 2015-01-01 UTC, from the wall clock (the caller's `now`).

use std::path::{Path, PathBuf};

use flowguide_mavlink::codec::{Auth, RawFrame};
use flowguide_mavlink::dialect::{RADIO_STATUS_DATA, SETUP_SIGNING_DATA};
use flowguide_mavlink::signing::{sign, Key, SavedState, SigningState, Verdict};
use mavlink::MessageData;

/// Unsigned messages a signing vehicle still takes: RADIO_STATUS (ArduPilot's one exception).
pub const UNSIGNED_ALLOWED: &[u32] = &[RADIO_STATUS_DATA::ID];

/// The key file in the state directory (64 hexadecimal digits, as `key_file`; mode 0600).
pub const KEY_FILE: &str = "signing.key";
/// The signing timestamps in the state directory.
pub const STATE_FILE: &str = "signing.json";

/// What signing saw on one link.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct LinkSigningReport {
    /// The link's endpoint.
    pub link: String,
    /// Frames sent signed.
    pub signed_out: u64,
    /// Frames received with a good signature.
    pub accepted: u64,
    /// Unsigned frames refused.
    pub unsigned_refused: u64,
    /// Unsigned frames taken anyway ([`UNSIGNED_ALLOWED`]).
    pub unsigned_allowed: u64,
    /// Frames refused for a wrong signature (another key, or altered).
    pub bad_signature: u64,
    /// Frames refused as replays (or a new stream more than a minute old).
    pub replayed: u64,
    /// SETUP_SIGNING obeyed.
    pub setup_accepted: u64,
    /// SETUP_SIGNING refused (`allow_setup` off).
    pub setup_refused: u64,
}

impl LinkSigningReport {
    /// Every frame refused on this link.
    pub fn refused(&self) -> u64 {
        self.unsigned_refused + self.bad_signature + self.replayed + self.setup_refused
    }
}

/// Why the stored signing state could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum SigningStoreError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {reason}")]
    Damaged { path: PathBuf, reason: String },
}

/// The key and timestamps of one vehicle in its state directory.
#[derive(Debug, Clone)]
pub struct SigningStore {
    dir: PathBuf,
}

impl SigningStore {
    pub fn open(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
        }
    }

    fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SigningStoreError + '_ {
        move |source| SigningStoreError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    fn read(path: &Path) -> Result<Option<String>, SigningStoreError> {
        match std::fs::read_to_string(path) {
            Ok(t) => Ok(Some(t)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(Self::io(path)(e)),
        }
    }

    /// The stored key, if SETUP_SIGNING ever set one (`Some(None)`: set to off).
    pub fn load_key(&self) -> Result<Option<Option<Key>>, SigningStoreError> {
        let path = self.dir.join(KEY_FILE);
        let Some(text) = Self::read(&path)? else {
            return Ok(None);
        };
        let key = Key::from_hex(&text).ok_or_else(|| SigningStoreError::Damaged {
            path: path.clone(),
            reason: "must hold 64 hexadecimal digits".into(),
        })?;
        Ok(Some((!key.is_zero()).then_some(key)))
    }

    /// The stored timestamps (empty if none).
    pub fn load_state(&self) -> Result<SigningState, SigningStoreError> {
        let path = self.dir.join(STATE_FILE);
        let Some(text) = Self::read(&path)? else {
            return Ok(SigningState::default());
        };
        let saved: SavedState =
            serde_json::from_str(&text).map_err(|e| SigningStoreError::Damaged {
                path: path.clone(),
                reason: e.to_string(),
            })?;
        Ok(saved.into())
    }

    /// Stores the key (`None`: off, written as zeros), readable by the owner only.
    pub fn save_key(&self, key: Option<&Key>) -> Result<(), SigningStoreError> {
        let path = self.dir.join(KEY_FILE);
        std::fs::create_dir_all(&self.dir).map_err(Self::io(&self.dir))?;
        let hex = key.map_or_else(|| "0".repeat(64), Key::to_hex);
        flowguide_io::fsio::write_atomic(&path, format!("{hex}\n").as_bytes())
            .map_err(Self::io(&path))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600))
                .map_err(Self::io(&path))?;
        }
        Ok(())
    }

    pub fn save_state(&self, st: &SigningState) -> Result<(), SigningStoreError> {
        let path = self.dir.join(STATE_FILE);
        std::fs::create_dir_all(&self.dir).map_err(Self::io(&self.dir))?;
        let text = serde_json::to_string(&SavedState::from(st)).expect("numbers serialize");
        flowguide_io::fsio::write_atomic(&path, text.as_bytes()).map_err(Self::io(&path))
    }
}

/// What the vehicle is told at start.
#[derive(Debug, Clone, Default)]
pub struct SigningOptions {
    /// The key of `[vehicle.signing] key_file` (a key stored by SETUP_SIGNING overrides it).
    pub key: Option<Key>,
    /// `[vehicle.signing] allow_setup`.
    pub allow_setup: bool,
}

/// What became of a SETUP_SIGNING.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setup {
    /// The new key is in force (`on`: false if it turned signing off).
    Accepted { on: bool },
    /// `allow_setup` is off.
    Refused,
}

/// The vehicle's signing: key, timestamps, and what each link saw.
#[derive(Debug)]
pub struct VehicleSigning {
    key: Option<Key>,
    allow_setup: bool,
    state: SigningState,
    saved: SigningState,
    store: Option<SigningStore>,
    /// Per link, in link order.
    pub reports: Vec<LinkSigningReport>,
}

impl VehicleSigning {
    /// The signing of a vehicle with `links` (their endpoints), its store (if it has a state
    /// directory) and `now` (signing timestamp).
    pub fn new(
        options: &SigningOptions,
        store: Option<SigningStore>,
        links: Vec<String>,
        now: u64,
    ) -> Result<Self, SigningStoreError> {
        let (stored_key, state) = match &store {
            Some(s) => (s.load_key()?, s.load_state()?),
            None => (None, SigningState::default()),
        };
        let key = match stored_key {
            Some(k) => k,
            None => options.key.clone().filter(|k| !k.is_zero()),
        };
        let mut state = state;
        state.advance(now);
        Ok(Self {
            key,
            allow_setup: options.allow_setup,
            saved: state.clone(),
            state,
            store,
            reports: links
                .into_iter()
                .map(|link| LinkSigningReport {
                    link,
                    ..Default::default()
                })
                .collect(),
        })
    }

    /// Whether a key is in force.
    pub fn on(&self) -> bool {
        self.key.is_some()
    }

    /// Checks a frame received on `link` at `now`, marks it, and says whether it may go on.
    pub fn admit(&mut self, link: usize, f: &mut RawFrame, now: u64) -> bool {
        let Some(key) = &self.key else {
            return true;
        };
        self.state.advance(now);
        let rep = &mut self.reports[link];
        match self.state.check(&f.raw, f.sys(), f.comp(), key) {
            Verdict::Accepted => {
                rep.accepted += 1;
                f.auth = Auth::Signed;
                true
            }
            Verdict::Unsigned if UNSIGNED_ALLOWED.contains(&f.msgid) => {
                rep.unsigned_allowed += 1;
                f.auth = Auth::Unsigned;
                true
            }
            Verdict::Unsigned => {
                rep.unsigned_refused += 1;
                false
            }
            Verdict::BadSignature => {
                rep.bad_signature += 1;
                false
            }
            Verdict::Replayed => {
                rep.replayed += 1;
                false
            }
        }
    }

    /// Signs a frame to be sent on `link` at `now` (nothing without a key).
    pub fn sign(&mut self, link: usize, bytes: &mut Vec<u8>, now: u64) {
        let Some(key) = &self.key else { return };
        let ts = self.state.next_outgoing(now);
        if sign(bytes, key, link as u8, ts) {
            self.reports[link].signed_out += 1;
        }
    }

    /// A SETUP_SIGNING that got through [`Self::admit`] on `link`.
    pub fn setup(&mut self, link: usize, s: &SETUP_SIGNING_DATA) -> Setup {
        if !self.allow_setup {
            self.reports[link].setup_refused += 1;
            return Setup::Refused;
        }
        self.reports[link].setup_accepted += 1;
        let key = Key::new(s.secret_key);
        self.key = (!key.is_zero()).then_some(key);
        self.state.streams.clear();
        self.state.advance(s.initial_timestamp);
        if let Some(store) = &self.store {
            if let Err(e) = store.save_key(self.key.as_ref()) {
                tracing::error!(error = %e, "cannot store the signing key");
            }
        }
        self.save();
        Setup::Accepted {
            on: self.key.is_some(),
        }
    }

    /// Writes the timestamps to the store if they changed since the last save.
    pub fn save(&mut self) {
        if self.state == self.saved {
            return;
        }
        if let Some(store) = &self.store {
            if let Err(e) = store.save_state(&self.state) {
                tracing::warn!(error = %e, "signing state not saved");
            }
        }
        self.saved = self.state.clone();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowguide_mavlink::codec::{decode_raw, encode, DecodeStats};
    use flowguide_mavlink::dialect::{MavMessage, HEARTBEAT_DATA};
    use mavlink::{MavHeader, MavlinkVersion};

    fn raw(msg: &MavMessage, key: Option<(&Key, u64)>) -> RawFrame {
        let h = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        };
        let mut b = encode(MavlinkVersion::V2, h, msg);
        if let Some((k, ts)) = key {
            assert!(sign(&mut b, k, 3, ts));
        }
        decode_raw(&b, &mut DecodeStats::default()).remove(0)
    }

    const NOW: u64 = 400_000_000_000;

    #[test]
    fn with_a_key_only_signed_fresh_frames_and_radio_status_get_through() {
        let key = Key::new([5; 32]);
        let opts = SigningOptions {
            key: Some(key.clone()),
            allow_setup: false,
        };
        let mut s = VehicleSigning::new(&opts, None, vec!["a".into()], NOW).unwrap();
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let radio = MavMessage::RADIO_STATUS(Default::default());
        assert!(!s.admit(0, &mut raw(&hb, None), NOW));
        assert!(s.admit(0, &mut raw(&radio, None), NOW));
        assert!(!s.admit(0, &mut raw(&hb, Some((&Key::new([6; 32]), NOW))), NOW));
        let mut good = raw(&hb, Some((&key, NOW + 1)));
        assert!(s.admit(0, &mut good, NOW));
        assert_eq!(good.auth, Auth::Signed);
        assert!(
            !s.admit(0, &mut good, NOW),
            "the same frame again is a replay"
        );
        let r = &s.reports[0];
        assert_eq!(
            (
                r.accepted,
                r.unsigned_refused,
                r.unsigned_allowed,
                r.bad_signature,
                r.replayed
            ),
            (1, 1, 1, 1, 1)
        );
        assert_eq!(r.refused(), 3);
    }

    #[test]
    fn setup_signing_is_obeyed_only_when_allowed_and_persists() {
        let dir = tempfile::tempdir().unwrap();
        let store = SigningStore::open(dir.path());
        let setup = SETUP_SIGNING_DATA {
            secret_key: [9; 32],
            initial_timestamp: NOW + 500,
            ..Default::default()
        };
        let mut off = VehicleSigning::new(
            &SigningOptions::default(),
            Some(store.clone()),
            vec!["a".into()],
            NOW,
        )
        .unwrap();
        assert_eq!(off.setup(0, &setup), Setup::Refused);
        assert!(!off.on());
        let allow = SigningOptions {
            key: None,
            allow_setup: true,
        };
        let mut s =
            VehicleSigning::new(&allow, Some(store.clone()), vec!["a".into()], NOW).unwrap();
        assert_eq!(s.setup(0, &setup), Setup::Accepted { on: true });
        // A restart comes back with the key and a timestamp no earlier than the one set.
        let back = VehicleSigning::new(&allow, Some(store.clone()), vec!["a".into()], 0).unwrap();
        assert_eq!(back.key, Some(Key::new([9; 32])));
        assert!(back.state.timestamp >= NOW + 500);
        // All zeros turns signing off, and that persists too (over a key_file's key).
        let mut s = back;
        let zero = SETUP_SIGNING_DATA {
            secret_key: [0; 32],
            ..setup
        };
        assert_eq!(s.setup(0, &zero), Setup::Accepted { on: false });
        let with_file = SigningOptions {
            key: Some(Key::new([1; 32])),
            allow_setup: true,
        };
        let back = VehicleSigning::new(&with_file, Some(store), vec!["a".into()], NOW).unwrap();
        assert!(!back.on());
    }
}

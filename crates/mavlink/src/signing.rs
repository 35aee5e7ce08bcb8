//! MAVLink 2 message signing: the signature of a frame, a link's signing state, and the
//! acceptance rules for received signed frames (mavlink.io, "Message Signing").
//!
//! A signed frame sets incompatibility flag 0x01 (covered by the CRC) and carries 13 more
//! bytes after the CRC: `link_id` (1), `timestamp` (6, little-endian, units of 10 us since
//! 2015-01-01 00:00 UTC) and `signature` (6) = the first 48 bits of
//! `SHA-256(key || frame from the start byte through the timestamp)`.
//!
//! A received frame is accepted when its signature matches the shared key and its timestamp
//! is newer than the last accepted one of its stream `(system, component, link_id)`; a stream
//! never seen before must not be more than one minute behind the local timestamp. The local
//! timestamp never goes back: it is the largest of the clock, the last one sent plus one and
//! every accepted one. [`SigningState`] is plain data so the edge can persist it; with it
//! persisted, a frame captured before a restart is still refused after it.
//!
//! Nothing here reads a clock or a file except [`Key::load`]; the key is never printed
//! (`Debug` shows `Key(..)`).

use std::collections::BTreeMap;
use std::path::Path;

use sha2::{Digest, Sha256};

use crate::codec::{IFLAG_SIGNED, SIGNATURE_LEN, STX_V2, V2_HEADER};

/// The signing epoch, 2015-01-01 00:00:00 UTC, in Unix seconds.
pub const EPOCH_UNIX_S: u64 = 1_420_070_400;
/// How far (in 10 us units) a new stream may be behind the local timestamp: one minute.
pub const NEW_STREAM_WINDOW: u64 = 6_000_000;
/// Streams remembered; beyond this the one heard from least recently is forgotten (so a
/// flood of forged stream ids cannot grow the table without bound).
pub const MAX_STREAMS: usize = 256;
const TIMESTAMP_MAX: u64 = (1 << 48) - 1;

/// A 32-byte shared secret.
#[derive(Clone, PartialEq, Eq)]
pub struct Key([u8; 32]);

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Key(..)")
    }
}

/// Why a key could not be read; never holds the key's text.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    #[error("cannot read the key file {path}: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("the key file {path} must hold 64 hexadecimal digits (32 bytes), and nothing else")]
    Format { path: String },
}

impl Key {
    pub fn new(bytes: [u8; 32]) -> Self {
        Key(bytes)
    }

    /// A key from 64 hexadecimal digits (surrounding whitespace allowed).
    pub fn from_hex(text: &str) -> Option<Self> {
        let t = text.trim();
        if t.len() != 64 || !t.is_ascii() {
            return None;
        }
        let mut k = [0u8; 32];
        for (i, b) in k.iter_mut().enumerate() {
            *b = u8::from_str_radix(&t[2 * i..2 * i + 2], 16).ok()?;
        }
        Some(Key(k))
    }

    /// The key's bytes (to hand to a peer in SETUP_SIGNING).
    pub fn bytes(&self) -> [u8; 32] {
        self.0
    }

    /// The all-zero key, which SETUP_SIGNING uses to turn signing off.
    pub fn is_zero(&self) -> bool {
        self.0 == [0u8; 32]
    }

    /// The key as 64 lower-case hexadecimal digits (the key file's format).
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Reads a key file of 64 hexadecimal digits.
    pub fn load(path: &Path) -> Result<Self, KeyError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| KeyError::Read {
            path: p.clone(),
            source,
        })?;
        Key::from_hex(&text).ok_or(KeyError::Format { path: p })
    }
}

/// The 48-bit signature of `signed_part` (a frame from its start byte through the timestamp).
fn signature(key: &Key, signed_part: &[u8]) -> [u8; 6] {
    let mut h = Sha256::new();
    h.update(key.0);
    h.update(signed_part);
    let d = h.finalize();
    let mut s = [0u8; 6];
    s.copy_from_slice(&d[..6]);
    s
}

/// Signs an unsigned MAVLink 2 frame in place: sets the signed flag, recomputes the CRC
/// (which covers the flag) and appends link id, timestamp and signature. Returns false, and
/// leaves the bytes alone, for anything else (a MAVLink 1 frame, a signed or short one).
pub fn sign(frame: &mut Vec<u8>, key: &Key, link_id: u8, timestamp: u64) -> bool {
    if frame.len() < V2_HEADER + 2 || frame[0] != STX_V2 || frame[2] & IFLAG_SIGNED != 0 {
        return false;
    }
    let plen = frame[1] as usize;
    if frame.len() != V2_HEADER + plen + 2 {
        return false;
    }
    let msgid = frame[7] as u32 | (frame[8] as u32) << 8 | (frame[9] as u32) << 16;
    let Some(extra) = crate::catalog::entry(msgid).map(|e| e.crc_extra) else {
        return false;
    };
    frame[2] |= IFLAG_SIGNED;
    let crc = mavlink::calculate_crc(&frame[1..V2_HEADER + plen], extra);
    frame[V2_HEADER + plen..].copy_from_slice(&crc.to_le_bytes());
    frame.push(link_id);
    frame.extend_from_slice(&(timestamp.min(TIMESTAMP_MAX)).to_le_bytes()[..6]);
    let s = signature(key, frame);
    frame.extend_from_slice(&s);
    true
}

/// The signature block of a frame: `(link_id, timestamp, signature)`, if it is signed.
pub fn signature_block(frame: &[u8]) -> Option<(u8, u64, [u8; 6])> {
    if frame.len() < V2_HEADER + 2 + SIGNATURE_LEN || frame[0] != STX_V2 {
        return None;
    }
    if frame[2] & IFLAG_SIGNED == 0 {
        return None;
    }
    let b = &frame[frame.len() - SIGNATURE_LEN..];
    let mut ts = [0u8; 8];
    ts[..6].copy_from_slice(&b[1..7]);
    let mut s = [0u8; 6];
    s.copy_from_slice(&b[7..]);
    Some((b[0], u64::from_le_bytes(ts), s))
}

/// How a received frame fared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Signed with the key and newer than its stream's last frame.
    Accepted,
    /// Not signed (MAVLink 1, or MAVLink 2 without the flag).
    Unsigned,
    /// Signed, but not with this key (or altered).
    BadSignature,
    /// Correctly signed but not newer than its stream's last accepted frame (a replay), or a
    /// new stream more than a minute behind the local timestamp.
    Replayed,
}

/// A link's signing state: the local timestamp and the last timestamp of each stream.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SigningState {
    /// The newest timestamp sent or accepted (10 us since 2015).
    pub timestamp: u64,
    /// `(system, component, link_id)` -> last accepted timestamp.
    pub streams: BTreeMap<(u8, u8, u8), u64>,
}

impl SigningState {
    /// Moves the local timestamp up to `now` (never back).
    pub fn advance(&mut self, now: u64) {
        self.timestamp = self.timestamp.max(now);
    }

    /// The timestamp for the next outgoing frame: later than every one before.
    pub fn next_outgoing(&mut self, now: u64) -> u64 {
        self.timestamp = (self.timestamp + 1).max(now);
        self.timestamp
    }

    /// Checks a received frame from `(sys, comp)` and, if accepted, records its timestamp.
    pub fn check(&mut self, frame: &[u8], sys: u8, comp: u8, key: &Key) -> Verdict {
        let Some((link, ts, sig)) = signature_block(frame) else {
            return Verdict::Unsigned;
        };
        let signed_part = &frame[..frame.len() - 6];
        if signature(key, signed_part) != sig {
            return Verdict::BadSignature;
        }
        let stream = (sys, comp, link);
        match self.streams.get(&stream) {
            Some(&last) if ts <= last => return Verdict::Replayed,
            None if ts + NEW_STREAM_WINDOW < self.timestamp => return Verdict::Replayed,
            _ => {}
        }
        if !self.streams.contains_key(&stream) && self.streams.len() >= MAX_STREAMS {
            // Forget the stream with the oldest last timestamp.
            if let Some(oldest) = self
                .streams
                .iter()
                .min_by_key(|(_, t)| **t)
                .map(|(k, _)| *k)
            {
                self.streams.remove(&oldest);
            }
        }
        self.streams.insert(stream, ts);
        self.advance(ts);
        Verdict::Accepted
    }
}

/// [`SigningState`] as its state file holds it: `streams` as `[system, component, link_id,
/// timestamp]` rows (JSON has no tuple keys).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedState {
    pub timestamp: u64,
    pub streams: Vec<(u8, u8, u8, u64)>,
}

impl From<&SigningState> for SavedState {
    fn from(st: &SigningState) -> Self {
        Self {
            timestamp: st.timestamp,
            streams: st
                .streams
                .iter()
                .map(|(&(s, c, l), &t)| (s, c, l, t))
                .collect(),
        }
    }
}

impl From<SavedState> for SigningState {
    fn from(saved: SavedState) -> Self {
        Self {
            timestamp: saved.timestamp,
            streams: saved
                .streams
                .into_iter()
                .map(|(s, c, l, t)| ((s, c, l), t))
                .collect(),
        }
    }
}

/// A signing timestamp from Unix microseconds (0 before the epoch).
pub fn timestamp_from_unix_us(us: u64) -> u64 {
    us.saturating_sub(EPOCH_UNIX_S * 1_000_000) / 10
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode, DecodeStats};
    use crate::dialect::{MavMessage, PARAM_REQUEST_LIST_DATA};
    use mavlink::{MavHeader, MavlinkVersion};

    fn key(b: u8) -> Key {
        Key::new([b; 32])
    }

    fn frame(seq: u8) -> Vec<u8> {
        let h = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: seq,
        };
        let m = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 191,
        });
        encode(MavlinkVersion::V2, h, &m)
    }

    #[test]
    fn a_signed_frame_still_decodes_and_verifies() {
        let mut f = frame(3);
        assert!(sign(&mut f, &key(7), 2, 1234));
        let mut st = DecodeStats::default();
        let d = decode(&f, &mut st);
        assert_eq!(d.len(), 1, "the CRC covers the signed flag");
        let (link, ts, _) = signature_block(&f).unwrap();
        assert_eq!((link, ts), (2, 1234));
        let mut s = SigningState::default();
        assert_eq!(s.check(&f, 255, 190, &key(7)), Verdict::Accepted);
        assert_eq!(s.timestamp, 1234);
        // Signing twice is refused.
        let before = f.clone();
        assert!(!sign(&mut f, &key(7), 2, 1235));
        assert_eq!(f, before);
    }

    #[test]
    fn wrong_keys_altered_frames_and_replays_are_refused() {
        let mut s = SigningState::default();
        let mut f = frame(1);
        sign(&mut f, &key(7), 0, 5_000_000_000);
        assert_eq!(s.check(&f, 255, 190, &key(8)), Verdict::BadSignature);
        let mut altered = f.clone();
        altered[10] ^= 1;
        assert_eq!(s.check(&altered, 255, 190, &key(7)), Verdict::BadSignature);
        assert_eq!(s.check(&f, 255, 190, &key(7)), Verdict::Accepted);
        assert_eq!(
            s.check(&f, 255, 190, &key(7)),
            Verdict::Replayed,
            "same timestamp again"
        );
        assert_eq!(s.check(&frame(2), 255, 190, &key(7)), Verdict::Unsigned);
        // A new stream a minute and more behind the local timestamp.
        let mut old = frame(3);
        sign(&mut old, &key(7), 9, 5_000_000_000 - NEW_STREAM_WINDOW - 1);
        assert_eq!(s.check(&old, 255, 190, &key(7)), Verdict::Replayed);
        let mut recent = frame(4);
        sign(
            &mut recent,
            &key(7),
            9,
            5_000_000_000 - NEW_STREAM_WINDOW + 1,
        );
        assert_eq!(s.check(&recent, 255, 190, &key(7)), Verdict::Accepted);
    }

    #[test]
    fn outgoing_timestamps_never_go_back() {
        let mut s = SigningState::default();
        assert_eq!(s.next_outgoing(100), 100);
        assert_eq!(s.next_outgoing(100), 101);
        assert_eq!(s.next_outgoing(50), 102, "a clock stepped back");
        s.advance(10);
        assert_eq!(s.timestamp, 102);
    }

    #[test]
    fn the_stream_table_is_bounded() {
        let mut s = SigningState::default();
        for k in 0..(MAX_STREAMS as u64 + 40) {
            let mut f = frame(0);
            sign(&mut f, &key(1), (k % 251) as u8, 1_000 + k);
            s.check(&f, (k / 251) as u8, 1, &key(1));
        }
        assert_eq!(s.streams.len(), MAX_STREAMS);
    }

    #[test]
    fn keys_parse_from_hex_only_and_never_print() {
        let hex = "00112233445566778899aabbccddeeff00112233445566778899AABBCCDDEEFF\n";
        let k = Key::from_hex(hex).unwrap();
        assert_eq!(k.0[1], 0x11);
        assert_eq!(format!("{k:?}"), "Key(..)");
        assert!(Key::from_hex(&hex[..62]).is_none());
        assert!(Key::from_hex(&hex.replace('0', "g")).is_none());
        assert!(Key::from_hex("é".repeat(32).as_str()).is_none());
        assert_eq!(Key::from_hex(&k.to_hex()), Some(k));
        assert!(Key::new([0; 32]).is_zero());
    }

    #[test]
    fn the_state_file_form_round_trips() {
        let mut s = SigningState::default();
        let mut f = frame(0);
        sign(&mut f, &key(1), 4, 77);
        s.check(&f, 255, 190, &key(1));
        let text = serde_json::to_string(&SavedState::from(&s)).unwrap();
        let back: SavedState = serde_json::from_str(&text).unwrap();
        assert_eq!(SigningState::from(back), s);
    }

    #[test]
    fn timestamps_count_from_2015_in_10_us() {
        assert_eq!(timestamp_from_unix_us(EPOCH_UNIX_S * 1_000_000 + 25), 2);
        assert_eq!(timestamp_from_unix_us(5), 0);
    }
}

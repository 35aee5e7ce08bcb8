//! MAVLink frames from datagram bytes, and back, in two layers.
//!
//! **Raw frames** ([`decode_raw`]). A datagram may hold several frames. Each is recognised by
//! its start byte (0xFE MAVLink 1, 0xFD MAVLink 2) and its length, and checked against its CRC
//! with the message's CRC_EXTRA ([`crate::catalog`]). A frame whose message id the dialect does
//! not define cannot have its CRC checked (CRC_EXTRA is unknown): it is still yielded, so a
//! router forwards it as a broadcast as mavlink-router does, and counted `unknown`. Bytes that
//! do not form a frame (noise, a truncated frame, a bad CRC) are skipped and counted as
//! corrupt. A raw frame carries its header, message id and bytes; its target comes from the
//! catalog's offsets ([`RawFrame::target`]), so routing never decodes a payload.
//!
//! **Messages** ([`parse`], [`decode`]). Decoding a raw frame into the dialect's
//! [`MavMessage`] is a second step that may fail for a reason of meaning: an enum field holding
//! a value the dialect does not list (a newer MAV_CMD, a new enum entry), or an unknown id.
//! Such frames are counted `undecodable` (or `unknown`), apart from corrupt ones. MAVLink 2
//! payloads cut short of their trailing zero bytes decode zero-extended.
//!
//! Decoding never fails as a whole and never panics. A signed MAVLink 2 frame (incompatibility
//! flag 0x01) keeps its 13-byte signature in `raw`; whether it is accepted is the link's
//! business ([`crate::signing`]).

use mavlink::{MavHeader, MavlinkVersion, Message};

use crate::catalog;
use crate::dialect::MavMessage;
use crate::route::Target;

/// MAVLink 1 start byte.
pub const STX_V1: u8 = 0xFE;
/// MAVLink 2 start byte.
pub const STX_V2: u8 = 0xFD;
/// MAVLink 1 header bytes (start byte to message id).
pub const V1_HEADER: usize = 6;
/// MAVLink 2 header bytes (start byte to message id).
pub const V2_HEADER: usize = 10;
/// Bytes of a MAVLink 2 signature block after the CRC.
pub const SIGNATURE_LEN: usize = 13;
/// Incompatibility flag of a signed MAVLink 2 frame.
pub const IFLAG_SIGNED: u8 = 0x01;

/// Whether a frame's signature was checked by its link, and how it fared (frames with a bad
/// signature or a replayed timestamp are dropped by the link and never get this far).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Auth {
    /// The link does not sign.
    #[default]
    Unchecked,
    /// Signed with the link's key, and fresh.
    Signed,
    /// Not signed, on a link that signs.
    Unsigned,
}

/// One frame as it came in: header, message id and bytes, checked but not decoded.
#[derive(Debug, Clone)]
pub struct RawFrame {
    pub version: MavlinkVersion,
    pub header: MavHeader,
    pub msgid: u32,
    /// The whole frame (forwarded unchanged by routers).
    pub raw: Vec<u8>,
    /// Set by the receiving link ([`Auth::Unchecked`] from [`decode_raw`]).
    pub auth: Auth,
}

impl RawFrame {
    /// Sender system id (MAVLink system ids are one byte on the wire).
    pub fn sys(&self) -> u8 {
        self.header.system_id as u8
    }
    /// Sender component id.
    pub fn comp(&self) -> u8 {
        self.header.component_id
    }

    /// The payload as sent (a MAVLink 2 payload may be cut short of its trailing zeros).
    pub fn payload(&self) -> &[u8] {
        let hlen = match self.version {
            MavlinkVersion::V1 => V1_HEADER,
            MavlinkVersion::V2 => V2_HEADER,
        };
        &self.raw[hlen..hlen + self.raw[1] as usize]
    }

    /// The payload byte at `offset`, zero past the end (MAVLink 2 zero-extension).
    pub fn byte(&self, offset: usize) -> u8 {
        self.payload().get(offset).copied().unwrap_or(0)
    }

    /// Where the frame is addressed, from its target fields; a broadcast if it has none or
    /// its message id is unknown.
    pub fn target(&self) -> Target {
        let Some(e) = catalog::entry(self.msgid) else {
            return Target::BROADCAST;
        };
        Target {
            system: e.target_system.map_or(0, |o| self.byte(o)),
            component: e.target_component.map_or(0, |o| self.byte(o)),
        }
    }
}

/// One decoded frame and the bytes it came in.
#[derive(Debug, Clone)]
pub struct Frame {
    pub version: MavlinkVersion,
    pub header: MavHeader,
    pub msg: MavMessage,
    pub raw: Vec<u8>,
    /// Set by the receiving link ([`Auth::Unchecked`] from [`decode`]).
    pub auth: Auth,
}

impl Frame {
    /// Sender system id (MAVLink system ids are one byte on the wire).
    pub fn sys(&self) -> u8 {
        self.header.system_id as u8
    }
    /// Sender component id.
    pub fn comp(&self) -> u8 {
        self.header.component_id
    }
}

/// What decoding saw and skipped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecodeStats {
    /// Frames framed and checked (raw frames, including `unknown` ones).
    pub frames: u64,
    /// Runs of bytes that did not start a frame.
    pub noise: u64,
    /// Frames cut short by the end of the datagram.
    pub truncated: u64,
    /// Frames whose CRC did not match.
    pub bad_crc: u64,
    /// Frames with a message id the dialect does not define (CRC unchecked; not decoded).
    pub unknown: u64,
    /// Frames of a known message whose payload did not decode (e.g. an enum value the dialect
    /// does not list): a reason of meaning, not of corruption.
    pub undecodable: u64,
}

impl DecodeStats {
    /// Corrupt bytes and frames dropped: noise, truncated frames, bad CRCs.
    pub fn corrupt(&self) -> u64 {
        self.noise + self.truncated + self.bad_crc
    }
}

/// Total length of the frame starting at `buf[0]`, if its header is complete.
pub fn frame_len(buf: &[u8]) -> Option<usize> {
    match *buf.first()? {
        STX_V1 => Some(V1_HEADER + *buf.get(1)? as usize + 2),
        STX_V2 => {
            let plen = *buf.get(1)? as usize;
            let signed = *buf.get(2)? & IFLAG_SIGNED != 0;
            Some(V2_HEADER + plen + 2 + if signed { SIGNATURE_LEN } else { 0 })
        }
        _ => None,
    }
}

/// Every frame in `buf`, checked but not decoded, counting what is skipped.
pub fn decode_raw(buf: &[u8], stats: &mut DecodeStats) -> Vec<RawFrame> {
    let mut out = Vec::new();
    let mut i = 0;
    let mut in_noise = false;
    while i < buf.len() {
        let b = buf[i];
        if b != STX_V1 && b != STX_V2 {
            if !in_noise {
                stats.noise += 1;
                in_noise = true;
            }
            i += 1;
            continue;
        }
        in_noise = false;
        let Some(len) = frame_len(&buf[i..]) else {
            stats.truncated += 1;
            break;
        };
        if i + len > buf.len() {
            stats.truncated += 1;
            break;
        }
        match check(&buf[i..i + len]) {
            Some(f) => {
                stats.frames += 1;
                if catalog::entry(f.msgid).is_none() {
                    stats.unknown += 1;
                }
                out.push(f);
                i += len;
            }
            None => {
                // Resynchronise on the next start byte.
                stats.bad_crc += 1;
                i += 1;
            }
        }
    }
    out
}

/// The frame `f` (exactly one frame's bytes), if its CRC holds or cannot be checked.
fn check(f: &[u8]) -> Option<RawFrame> {
    let (version, hlen, seq, sys, comp, msgid) = if f[0] == STX_V1 {
        (MavlinkVersion::V1, V1_HEADER, f[2], f[3], f[4], f[5] as u32)
    } else {
        let id = f[7] as u32 | (f[8] as u32) << 8 | (f[9] as u32) << 16;
        (MavlinkVersion::V2, V2_HEADER, f[4], f[5], f[6], id)
    };
    let plen = f[1] as usize;
    if let Some(e) = catalog::entry(msgid) {
        let crc = mavlink::calculate_crc(&f[1..hlen + plen], e.crc_extra);
        if crc != u16::from_le_bytes([f[hlen + plen], f[hlen + plen + 1]]) {
            return None;
        }
    }
    Some(RawFrame {
        version,
        header: MavHeader {
            system_id: sys as u32,
            component_id: comp,
            sequence: seq,
        },
        msgid,
        raw: f.to_vec(),
        auth: Auth::Unchecked,
    })
}

/// Decodes a raw frame into the dialect's message; on failure (counted `undecodable`, or
/// already counted `unknown`) the raw frame comes back, for an answer built from its bytes.
pub fn parse(f: RawFrame, stats: &mut DecodeStats) -> Result<Frame, RawFrame> {
    if catalog::entry(f.msgid).is_none() {
        return Err(f);
    }
    match MavMessage::parse(f.version, f.msgid, f.payload()) {
        Ok(msg) => Ok(Frame {
            version: f.version,
            header: f.header,
            msg,
            raw: f.raw,
            auth: f.auth,
        }),
        Err(_) => {
            stats.undecodable += 1;
            Err(f)
        }
    }
}

/// Decodes every frame in `buf` that the dialect can decode, counting what is skipped.
pub fn decode(buf: &[u8], stats: &mut DecodeStats) -> Vec<Frame> {
    decode_raw(buf, stats)
        .into_iter()
        .filter_map(|f| parse(f, stats).ok())
        .collect()
}

/// A message as an id and payload bytes, for what the dialect's types cannot hold (e.g. a
/// COMMAND_ACK of a command id outside its enum).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawMessage {
    pub msgid: u32,
    /// The whole MAVLink 2 payload (trailing zeros are cut when it is framed).
    pub payload: Vec<u8>,
}

/// Frames a raw message as MAVLink 2 with its CRC_EXTRA (the id must be in the dialect).
pub fn encode_raw(header: MavHeader, m: &RawMessage) -> Vec<u8> {
    let extra = catalog::entry(m.msgid).map_or(0, |e| e.crc_extra);
    let mut plen = m.payload.len().min(catalog::MAX_PAYLOAD);
    while plen > 1 && m.payload[plen - 1] == 0 {
        plen -= 1;
    }
    let mut v = Vec::with_capacity(V2_HEADER + plen + 2);
    v.extend([STX_V2, plen as u8, 0, 0, header.sequence]);
    v.extend([header.system_id as u8, header.component_id]);
    v.extend(&m.msgid.to_le_bytes()[..3]);
    v.extend(&m.payload[..plen]);
    let crc = mavlink::calculate_crc(&v[1..], extra);
    v.extend(crc.to_le_bytes());
    v
}

/// Encodes `msg` as one frame.
pub fn encode(version: MavlinkVersion, header: MavHeader, msg: &MavMessage) -> Vec<u8> {
    let mut v = Vec::with_capacity(64);
    // Writing into a Vec cannot fail.
    mavlink::write_versioned_msg(&mut v, version, header, msg).expect("write to a Vec");
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::{MavAutopilot, MavModeFlag, MavState, MavType, HEARTBEAT_DATA};

    fn heartbeat() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 15,
            mavtype: MavType::MAV_TYPE_SURFACE_BOAT,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        })
    }

    fn hdr(seq: u8) -> MavHeader {
        MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: seq,
        }
    }

    #[test]
    fn both_versions_round_trip_several_per_datagram() {
        let mut buf = encode(MavlinkVersion::V2, hdr(7), &heartbeat());
        buf.extend(encode(MavlinkVersion::V1, hdr(8), &heartbeat()));
        let mut st = DecodeStats::default();
        let frames = decode(&buf, &mut st);
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[0].version, MavlinkVersion::V2);
        assert_eq!(frames[1].version, MavlinkVersion::V1);
        assert_eq!(frames[1].header.sequence, 8);
        assert_eq!(frames[0].raw.len() + frames[1].raw.len(), buf.len());
        assert!(matches!(frames[0].msg, MavMessage::HEARTBEAT(ref h) if h.custom_mode == 15));
        assert_eq!(st.corrupt(), 0);
    }

    #[test]
    fn damage_is_counted_not_fatal() {
        let good = encode(MavlinkVersion::V2, hdr(1), &heartbeat());
        let mut st = DecodeStats::default();
        // Truncated.
        assert!(decode(&good[..good.len() - 3], &mut st).is_empty());
        assert_eq!(st.truncated, 1);
        // Bad CRC, then a good frame: the good one still decodes.
        let mut bad = good.clone();
        bad[12] ^= 0xFF;
        bad.extend(&good);
        let f = decode(&bad, &mut st);
        assert_eq!(f.len(), 1);
        assert_eq!(st.bad_crc, 1);
        // Noise around a frame.
        let mut st = DecodeStats::default();
        let mut noisy = vec![1, 2, 3];
        noisy.extend(&good);
        noisy.extend([9, 9]);
        assert_eq!(decode(&noisy, &mut st).len(), 1);
        assert_eq!(st.noise, 2);
        // Every prefix and every single-byte corruption of a frame: no panic.
        for n in 0..good.len() {
            decode(&good[..n], &mut st);
            let mut g = good.clone();
            g[n] = g[n].wrapping_add(1);
            decode(&g, &mut st);
        }
    }

    /// A deterministic byte stream (splitmix64).
    struct Bytes(u64);
    impl Bytes {
        fn next(&mut self) -> u8 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            (z ^ (z >> 31)) as u8
        }
    }

    /// A message of `id` with as many payload bytes random as still decode: each byte of the
    /// default payload in turn takes a random value, kept if the payload still decodes (so
    /// enum fields keep valid values and every other field gets a random one).
    fn random_message(id: u32, rng: &mut Bytes) -> MavMessage {
        let mut p = [0u8; catalog::MAX_PAYLOAD];
        MavMessage::default_message_from_id(id)
            .unwrap()
            .ser(MavlinkVersion::V2, &mut p);
        for i in 0..p.len() {
            let old = p[i];
            p[i] = rng.next();
            if MavMessage::parse(MavlinkVersion::V2, id, &p).is_err() {
                p[i] = old;
            }
        }
        MavMessage::parse(MavlinkVersion::V2, id, &p).unwrap()
    }

    #[test]
    fn raw_targets_agree_with_the_decoded_ones_for_every_message() {
        let mut rng = Bytes(14);
        let mut targeted = 0;
        for id in catalog::ids() {
            for _ in 0..4 {
                let msg = random_message(id, &mut rng);
                let v1 = (id < 256).then_some(MavlinkVersion::V1);
                for version in [MavlinkVersion::V2].into_iter().chain(v1) {
                    let bytes = encode(version, hdr(0), &msg);
                    let mut st = DecodeStats::default();
                    let raw = decode_raw(&bytes, &mut st);
                    assert_eq!(raw.len(), 1, "{}", msg.message_name());
                    let t = raw[0].target();
                    // What the receiver decodes (MAVLink 1 carries no extension fields).
                    let got = parse(raw[0].clone(), &mut st).unwrap().msg;
                    let want = (
                        got.target_system_id().unwrap_or(0),
                        got.target_component_id().unwrap_or(0),
                    );
                    assert_eq!(
                        (t.system, t.component),
                        want,
                        "{} {version:?}",
                        msg.message_name()
                    );
                }
            }
            targeted += usize::from(catalog::entry(id).unwrap().target_system.is_some());
        }
        assert!(targeted > 60, "{targeted} messages with a target");
    }

    #[test]
    fn unknown_ids_pass_as_raw_broadcasts_and_bad_enums_as_undecodable() {
        // A message id no dialect defines: framed, not CRC-checked, not decoded.
        let unknown = RawMessage {
            msgid: 0xABCDE,
            payload: vec![1, 2, 3],
        };
        let bytes = encode_raw(hdr(3), &unknown);
        let mut st = DecodeStats::default();
        let raw = decode_raw(&bytes, &mut st);
        assert_eq!((raw.len(), st.unknown, st.corrupt()), (1, 1, 0));
        assert_eq!(raw[0].target(), Target::BROADCAST);
        assert_eq!(raw[0].raw, bytes);
        assert!(parse(raw[0].clone(), &mut st).is_err());
        assert_eq!(st.undecodable, 0, "unknown, not undecodable");
        // BATTERY_STATUS with battery_function 250, outside MavBatteryFunction.
        let id = 147;
        let mut p = [0u8; catalog::MAX_PAYLOAD];
        MavMessage::default_message_from_id(id)
            .unwrap()
            .ser(MavlinkVersion::V2, &mut p);
        p[33] = 250; // battery_function: after 4+4+2+20+2 bytes of wider fields, and id
        let m = RawMessage {
            msgid: id,
            payload: p[..36].to_vec(),
        };
        let bytes = encode_raw(hdr(4), &m);
        let mut st = DecodeStats::default();
        let raw = decode_raw(&bytes, &mut st);
        assert_eq!((raw.len(), st.unknown, st.corrupt()), (1, 0, 0));
        let back = parse(raw[0].clone(), &mut st).unwrap_err();
        assert_eq!((st.undecodable, back.raw), (1, bytes));
    }

    #[test]
    fn a_raw_message_frames_as_the_dialect_does() {
        let msg = heartbeat();
        let mut p = [0u8; catalog::MAX_PAYLOAD];
        let n = msg.ser(MavlinkVersion::V2, &mut p);
        let raw = RawMessage {
            msgid: 0,
            payload: p[..n].to_vec(),
        };
        assert_eq!(
            encode_raw(hdr(9), &raw),
            encode(MavlinkVersion::V2, hdr(9), &msg)
        );
    }
}

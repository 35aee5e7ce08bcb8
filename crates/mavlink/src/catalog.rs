//! The dialect's message catalog: for every message id the dialect defines, its CRC_EXTRA and
//! where its target fields sit in the payload.
//!
//! Routing reads a frame's target from these offsets ([`crate::codec::RawFrame::target`]), so
//! it needs no decoding and does not care whether the rest of the payload means anything to
//! this dialect. MAVLink 2 cuts trailing zero bytes off a payload; a field past the end reads
//! as zero, as the protocol says.
//!
//! The catalog is derived once, at first use, from the dialect's own generated code (so it
//! cannot drift from it): for each id, the dialect's default message is serialized twice with
//! its target field set to 0x00 and to 0xFF, and the one byte that differs is the field's
//! offset. Target fields are the ones the dialect reports through `target_system_id` /
//! `target_component_id`. Ids are looked for up to [`MAX_ID`]; a test checks that the dialect
//! has none above it.

use std::collections::HashMap;
use std::sync::OnceLock;

use mavlink::{MavlinkVersion, Message};

use crate::dialect::MavMessage;

/// The largest message id looked for (the dialects' ids are all below 2^16).
pub const MAX_ID: u32 = 0xFFFF;

/// The largest MAVLink payload (bytes).
pub const MAX_PAYLOAD: usize = 255;

/// What routing needs to know of one message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    /// The CRC_EXTRA byte of the message's definition.
    pub crc_extra: u8,
    /// Offset of `target_system` in the payload, if the message has one.
    pub target_system: Option<usize>,
    /// Offset of `target_component` in the payload, if the message has one.
    pub target_component: Option<usize>,
}

/// The catalog entry of `msgid`, if the dialect defines it.
pub fn entry(msgid: u32) -> Option<&'static Entry> {
    static CATALOG: OnceLock<HashMap<u32, Entry>> = OnceLock::new();
    CATALOG
        .get_or_init(|| (0..=MAX_ID).filter_map(probe).collect())
        .get(&msgid)
}

/// Every message id in the catalog, ascending.
pub fn ids() -> Vec<u32> {
    let mut v: Vec<u32> = (0..=MAX_ID).filter(|&id| entry(id).is_some()).collect();
    v.sort_unstable();
    v
}

fn probe(msgid: u32) -> Option<(u32, Entry)> {
    let msg = MavMessage::default_message_from_id(msgid)?;
    let e = Entry {
        crc_extra: MavMessage::extra_crc(msgid),
        target_system: offset_of(&msg, |m| m.target_system_id_mut()),
        target_component: offset_of(&msg, |m| m.target_component_id_mut()),
    };
    Some((msgid, e))
}

/// The payload offset of the one-byte field `field` selects in `msg`, if `msg` has it.
fn offset_of(msg: &MavMessage, field: fn(&mut MavMessage) -> Option<&mut u8>) -> Option<usize> {
    let payload = |v: u8| {
        let mut m = msg.clone();
        *field(&mut m)? = v;
        let mut buf = [0u8; MAX_PAYLOAD];
        m.ser(MavlinkVersion::V2, &mut buf);
        Some(buf)
    };
    let (a, b) = (payload(0x00)?, payload(0xFF)?);
    let mut diff = (0..MAX_PAYLOAD).filter(|&i| a[i] != b[i]);
    let at = diff.next()?;
    debug_assert!(diff.next().is_none(), "a target field is one byte");
    Some(at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_catalog_holds_the_dialect_and_its_target_offsets() {
        let ids = ids();
        assert!(ids.len() > 250, "{} messages", ids.len());
        // Offsets of the wire layout (fields sorted by size, extensions last), by hand.
        let command_long = entry(76).unwrap();
        assert_eq!(
            (command_long.target_system, command_long.target_component),
            (Some(30), Some(31))
        );
        let command_ack = entry(77).unwrap();
        assert_eq!(
            (command_ack.target_system, command_ack.target_component),
            (Some(8), Some(9)),
            "extension fields"
        );
        let set_mode = entry(11).unwrap();
        assert_eq!(
            (set_mode.target_system, set_mode.target_component),
            (Some(4), None)
        );
        assert_eq!(entry(0).unwrap().target_system, None);
        assert_eq!(entry(0).unwrap().crc_extra, 50);
        assert!(entry(42428).is_none(), "a command id, not a message");
    }

    #[test]
    fn no_message_id_lies_above_the_scanned_range() {
        let above =
            (MAX_ID + 1..1 << 24).find(|&id| MavMessage::default_message_from_id(id).is_some());
        assert_eq!(above, None);
    }
}

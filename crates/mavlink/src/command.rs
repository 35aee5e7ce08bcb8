//! Commands read from a raw frame, and COMMAND_ACKs built from bytes, for commands the
//! dialect's types cannot hold: a command id outside its MAV_CMD enum (a newer command, a
//! user command, another dialect's), or a COMMAND_INT whose frame field is outside MAV_FRAME.
//! Every such command addressed to a node still gets an answer: COMMAND_ACK UNSUPPORTED.
//!
//! Wire layout (fields sorted by size, extensions last): COMMAND_LONG (76) and COMMAND_INT
//! (75) both carry `command` (u16) at payload offset 28, after seven 4-byte fields; COMMAND_ACK
//! (77) carries `command` (u16) at 0, `result` (u8) at 2, then the extensions `progress` (u8)
//! at 3, `result_param2` (i32) at 4, `target_system` at 8, `target_component` at 9.

use crate::codec::{RawFrame, RawMessage};
use crate::dialect::MavResult;
use crate::route::Target;

/// COMMAND_INT's message id.
pub const COMMAND_INT: u32 = 75;
/// COMMAND_LONG's message id.
pub const COMMAND_LONG: u32 = 76;
/// COMMAND_ACK's message id.
pub const COMMAND_ACK: u32 = 77;
/// Offset of `command` in COMMAND_LONG and COMMAND_INT payloads.
const COMMAND_OFFSET: usize = 28;
/// Length of a COMMAND_ACK payload with its extensions.
const ACK_LEN: usize = 10;

/// A COMMAND_LONG or COMMAND_INT read from its bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawCommand {
    /// The MAV_CMD id, whether or not the dialect lists it.
    pub command: u16,
    /// Where it is addressed.
    pub target: Target,
    /// Its sender (system, component).
    pub from: (u8, u8),
}

/// The command `f` carries, if it is a COMMAND_LONG or COMMAND_INT.
pub fn read(f: &RawFrame) -> Option<RawCommand> {
    if f.msgid != COMMAND_LONG && f.msgid != COMMAND_INT {
        return None;
    }
    Some(RawCommand {
        command: u16::from_le_bytes([f.byte(COMMAND_OFFSET), f.byte(COMMAND_OFFSET + 1)]),
        target: f.target(),
        from: (f.sys(), f.comp()),
    })
}

/// A COMMAND_ACK of `command` (any id) with `result`, to `to` = (system, component).
pub fn ack(to: (u8, u8), command: u16, result: MavResult) -> RawMessage {
    let mut payload = vec![0u8; ACK_LEN];
    payload[..2].copy_from_slice(&command.to_le_bytes());
    payload[2] = result as u8;
    payload[8] = to.0;
    payload[9] = to.1;
    RawMessage {
        msgid: COMMAND_ACK,
        payload,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode_raw, encode, encode_raw, DecodeStats};
    use crate::dialect::{MavCmd, MavMessage, COMMAND_INT_DATA, COMMAND_LONG_DATA};
    use crate::out::command_ack;
    use mavlink::{MavHeader, MavlinkVersion};

    fn hdr() -> MavHeader {
        MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 5,
        }
    }

    fn raw(msg: &MavMessage) -> RawFrame {
        let b = encode(MavlinkVersion::V2, hdr(), msg);
        decode_raw(&b, &mut DecodeStats::default()).remove(0)
    }

    #[test]
    fn commands_read_from_bytes_match_the_decoded_ones() {
        let cmd = MavCmd::MAV_CMD_REQUEST_MESSAGE;
        let long = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: cmd,
            target_system: 1,
            target_component: 191,
            param1: 3.0,
            ..Default::default()
        });
        let int = MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            command: cmd,
            target_system: 1,
            target_component: 0,
            x: -7,
            ..Default::default()
        });
        let want = |c| RawCommand {
            command: cmd as u16,
            target: Target {
                system: 1,
                component: c,
            },
            from: (255, 190),
        };
        assert_eq!(read(&raw(&long)), Some(want(191)));
        assert_eq!(read(&raw(&int)), Some(want(0)));
        assert_eq!(
            read(&raw(&command_ack(
                (1, 1),
                cmd,
                MavResult::MAV_RESULT_ACCEPTED
            ))),
            None
        );
    }

    #[test]
    fn a_raw_ack_is_the_dialects_ack_byte_for_byte() {
        for cmd in [MavCmd::MAV_CMD_DO_SET_MODE, MavCmd::MAV_CMD_REQUEST_MESSAGE] {
            for result in [
                MavResult::MAV_RESULT_UNSUPPORTED,
                MavResult::MAV_RESULT_ACCEPTED,
            ] {
                let typed = command_ack((255, 190), cmd, result);
                assert_eq!(
                    encode_raw(hdr(), &ack((255, 190), cmd as u16, result)),
                    encode(MavlinkVersion::V2, hdr(), &typed)
                );
            }
        }
        // An id outside the enum: the bytes carry it all the same.
        let b = encode_raw(
            hdr(),
            &ack((255, 190), 12345, MavResult::MAV_RESULT_UNSUPPORTED),
        );
        let f = decode_raw(&b, &mut DecodeStats::default()).remove(0);
        assert_eq!(u16::from_le_bytes([f.byte(0), f.byte(1)]), 12345);
        assert_eq!(
            f.target(),
            Target {
                system: 255,
                component: 190
            }
        );
    }
}

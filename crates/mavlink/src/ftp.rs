//! MAVLink FTP (FILE_TRANSFER_PROTOCOL, id 110), refused: every request gets a NAK at once, so
//! a client that tries FTP first (MAVProxy's parameter fetch, Mission Planner) falls back to
//! the ordinary protocol without waiting out its timeouts.
//!
//! Payload (little-endian): `seq u16, session u8, opcode u8, size u8, req_opcode u8,
//! burst_complete u8, padding u8, offset u32`, then `data` from byte 12. A NAK is opcode 129
//! with `req_opcode` the request's opcode, `seq` the request's + 1, the same session, size 1
//! and `data[0]` the error: 10 FileNotFound for opening or listing, 1 Fail for anything else.

use crate::dialect::{MavMessage, FILE_TRANSFER_PROTOCOL_DATA};

/// Opcode of a NAK.
pub const OP_NAK: u8 = 129;
/// Opcode of an ACK (a reply, never a request).
pub const OP_ACK: u8 = 128;
/// Error: generic failure.
pub const ERR_FAIL: u8 = 1;
/// Error: no such file or directory.
pub const ERR_FILE_NOT_FOUND: u8 = 10;

/// Opcodes that name a file or directory: ListDirectory 3, OpenFileRO 4, CreateFile 6,
/// RemoveFile 8, CreateDirectory 9, RemoveDirectory 10, OpenFileWO 11, CalcFileCRC32 14.
const PATH_OPCODES: [u8; 8] = [3, 4, 6, 8, 9, 10, 11, 14];

/// The NAK answering `req` from `to` = (system, component); `None` if `req` is itself a reply.
pub fn nak(req: &FILE_TRANSFER_PROTOCOL_DATA, to: (u8, u8)) -> Option<MavMessage> {
    let p = &req.payload;
    let opcode = p[3];
    if opcode == OP_ACK || opcode == OP_NAK {
        return None;
    }
    let seq = u16::from_le_bytes([p[0], p[1]]).wrapping_add(1);
    let mut payload = [0u8; 251];
    payload[..2].copy_from_slice(&seq.to_le_bytes());
    payload[2] = p[2];
    payload[3] = OP_NAK;
    payload[4] = 1;
    payload[5] = opcode;
    payload[12] = if PATH_OPCODES.contains(&opcode) {
        ERR_FILE_NOT_FOUND
    } else {
        ERR_FAIL
    };
    Some(MavMessage::FILE_TRANSFER_PROTOCOL(
        FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: to.0,
            target_component: to.1,
            payload,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_is_not_found_and_replies_are_not_answered() {
        let mut payload = [0u8; 251];
        payload[..2].copy_from_slice(&41u16.to_le_bytes());
        payload[2] = 3; // session
        payload[3] = 4; // OpenFileRO
        let req = FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload,
        };
        let Some(MavMessage::FILE_TRANSFER_PROTOCOL(n)) = nak(&req, (255, 230)) else {
            panic!("no NAK");
        };
        assert_eq!((n.target_system, n.target_component), (255, 230));
        assert_eq!(u16::from_le_bytes([n.payload[0], n.payload[1]]), 42);
        assert_eq!(&n.payload[2..6], &[3, OP_NAK, 1, 4]);
        assert_eq!(n.payload[12], ERR_FILE_NOT_FOUND);
        payload[3] = 1; // TerminateSession
        let req = FILE_TRANSFER_PROTOCOL_DATA { payload, ..req };
        let Some(MavMessage::FILE_TRANSFER_PROTOCOL(n)) = nak(&req, (255, 230)) else {
            panic!("no NAK");
        };
        assert_eq!(n.payload[12], ERR_FAIL);
        payload[3] = OP_NAK;
        assert!(nak(&FILE_TRANSFER_PROTOCOL_DATA { payload, ..req }, (1, 1)).is_none());
    }
}

//! MAVLink FTP (FILE_TRANSFER_PROTOCOL) answered by a node that holds no files, so a ground
//! station that tries FTP first (MAVProxy fetches parameters as `@PARAM/param.pck`) hears at
//! once that there is nothing there and falls back to PARAM_REQUEST_LIST, instead of waiting
//! for its request to time out.
//!
//! The FTP header inside FILE_TRANSFER_PROTOCOL's 251-byte payload (little-endian): `seq` u16,
//! `session` u8, `opcode` u8, `size` u8, `req_opcode` u8, `burst_complete` u8, padding u8,
//! `offset` u32, then `size` data bytes. A reply carries `seq + 1`, the request's session, and
//! opcode ACK (128) or NAK (129) with the request's opcode in `req_opcode`; a NAK's one data
//! byte is the error. Answers: TerminateSession and ResetSessions ACK; opening, listing or
//! checksumming a file NAK FileNotFound; anything else NAK UnknownCommand.

use crate::dialect::{MavMessage, FILE_TRANSFER_PROTOCOL_DATA};

const OP_TERMINATE_SESSION: u8 = 1;
const OP_RESET_SESSIONS: u8 = 2;
const OP_LIST_DIRECTORY: u8 = 3;
const OP_OPEN_FILE_RO: u8 = 4;
const OP_CALC_FILE_CRC32: u8 = 14;
const OP_LIST_DIRECTORY_WITH_TIME: u8 = 16;
const OP_ACK: u8 = 128;
const OP_NAK: u8 = 129;
const ERR_UNKNOWN_COMMAND: u8 = 7;
const ERR_FILE_NOT_FOUND: u8 = 10;
/// Offset of the data bytes after the FTP header.
const DATA: usize = 12;

/// The reply to FTP request `req` from `to` = (system, component).
pub fn reply_without_files(to: (u8, u8), req: &FILE_TRANSFER_PROTOCOL_DATA) -> MavMessage {
    let r = &req.payload;
    let seq = u16::from_le_bytes([r[0], r[1]]).wrapping_add(1);
    let opcode = r[3];
    let mut p = [0u8; 251];
    p[..2].copy_from_slice(&seq.to_le_bytes());
    p[2] = r[2];
    p[5] = opcode;
    let error = match opcode {
        OP_TERMINATE_SESSION | OP_RESET_SESSIONS => None,
        OP_LIST_DIRECTORY | OP_OPEN_FILE_RO | OP_CALC_FILE_CRC32 | OP_LIST_DIRECTORY_WITH_TIME => {
            Some(ERR_FILE_NOT_FOUND)
        }
        _ => Some(ERR_UNKNOWN_COMMAND),
    };
    match error {
        None => p[3] = OP_ACK,
        Some(e) => {
            p[3] = OP_NAK;
            p[4] = 1;
            p[DATA] = e;
        }
    }
    MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: to.0,
        target_component: to.1,
        payload: p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(seq: u16, session: u8, opcode: u8) -> FILE_TRANSFER_PROTOCOL_DATA {
        let mut payload = [0u8; 251];
        payload[..2].copy_from_slice(&seq.to_le_bytes());
        payload[2] = session;
        payload[3] = opcode;
        FILE_TRANSFER_PROTOCOL_DATA {
            target_system: 1,
            target_component: 1,
            payload,
            ..Default::default()
        }
    }

    fn reply(opcode: u8) -> FILE_TRANSFER_PROTOCOL_DATA {
        match reply_without_files((255, 190), &request(0xFFFF, 9, opcode)) {
            MavMessage::FILE_TRANSFER_PROTOCOL(d) => d,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn opening_a_file_is_refused_as_not_found_and_sessions_end_cleanly() {
        let open = reply(OP_OPEN_FILE_RO);
        assert_eq!((open.target_system, open.target_component), (255, 190));
        let p = open.payload;
        assert_eq!(u16::from_le_bytes([p[0], p[1]]), 0, "seq + 1, wrapped");
        assert_eq!(
            (p[2], p[3], p[4], p[5], p[DATA]),
            (9, OP_NAK, 1, OP_OPEN_FILE_RO, 10)
        );
        let end = reply(OP_TERMINATE_SESSION).payload;
        assert_eq!((end[3], end[4], end[5]), (OP_ACK, 0, OP_TERMINATE_SESSION));
        let write = reply(7).payload;
        assert_eq!((write[3], write[DATA]), (OP_NAK, ERR_UNKNOWN_COMMAND));
    }
}

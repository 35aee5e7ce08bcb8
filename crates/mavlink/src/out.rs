//! A sender identity: system id, component id and a running sequence number.

use crate::dialect::{MavMessage, MavSeverity, STATUSTEXT_DATA};
use mavlink::{MavHeader, MavlinkVersion};

use crate::codec::{encode, encode_raw, RawMessage};

/// Encodes outgoing messages as MAVLink 2 frames from one (system, component).
#[derive(Debug, Clone)]
pub struct Identity {
    pub system: u8,
    pub component: u8,
    seq: u8,
}

impl Identity {
    pub fn new(system: u8, component: u8) -> Self {
        Self {
            system,
            component,
            seq: 0,
        }
    }

    /// The next frame's bytes.
    pub fn frame(&mut self, msg: &MavMessage) -> Vec<u8> {
        encode(MavlinkVersion::V2, self.next_header(), msg)
    }

    /// The next frame's bytes, of a message built from bytes.
    pub fn frame_raw(&mut self, msg: &RawMessage) -> Vec<u8> {
        encode_raw(self.next_header(), msg)
    }

    fn next_header(&mut self) -> MavHeader {
        let h = MavHeader {
            system_id: self.system as u32,
            component_id: self.component,
            sequence: self.seq,
        };
        self.seq = self.seq.wrapping_add(1);
        h
    }
}

/// A STATUSTEXT (text cut to the 50 bytes the message holds).
pub fn statustext(severity: MavSeverity, text: &str) -> MavMessage {
    let mut end = text.len().min(50);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity,
        text: text[..end].into(),
        id: 0,
        chunk_seq: 0,
    })
}

/// A COMMAND_ACK of `command` to `to` = (system, component).
pub fn command_ack(
    to: (u8, u8),
    command: crate::dialect::MavCmd,
    result: crate::dialect::MavResult,
) -> MavMessage {
    MavMessage::COMMAND_ACK(crate::dialect::COMMAND_ACK_DATA {
        command,
        result,
        progress: 0,
        result_param2: 0,
        target_system: to.0,
        target_component: to.1,
    })
}

/// A COMMAND_LONG of `command` with params 1..7 `p` to `to` = (system, component).
pub fn command_long(to: (u8, u8), command: crate::dialect::MavCmd, p: [f32; 7]) -> MavMessage {
    MavMessage::COMMAND_LONG(crate::dialect::COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system: to.0,
        target_component: to.1,
        confirmation: 0,
    })
}

/// A MISSION_ACK (mission_type 0, the mission) to `to` = (system, component).
pub fn mission_ack(to: (u8, u8), result: crate::dialect::MavMissionResult) -> MavMessage {
    MavMessage::MISSION_ACK(crate::dialect::MISSION_ACK_DATA {
        target_system: to.0,
        target_component: to.1,
        mavtype: result,
        mission_type: crate::dialect::MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    })
}

/// A NAMED_VALUE_FLOAT.
pub fn named_value(time_boot_ms: u32, name: &str, value: f64) -> MavMessage {
    MavMessage::NAMED_VALUE_FLOAT(crate::dialect::NAMED_VALUE_FLOAT_DATA {
        time_boot_ms,
        value: value as f32,
        name: name.into(),
    })
}

/// The text of a fixed-size MAVLink char array, up to its first NUL.
pub fn text_of(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

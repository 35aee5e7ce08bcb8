//! Frames for driving the guidance state machine without sockets.

#![allow(dead_code)]

use flowguide::link::codec::{decode, encode, DecodeStats, Frame};
use flowguide::link::{MavMessage, MavlinkVersion};
use mavlink::MavHeader;

/// `msg` as a frame from (`sys`, `comp`).
pub fn frame(sys: u8, comp: u8, msg: MavMessage) -> Frame {
    let h = MavHeader {
        system_id: sys as u32,
        component_id: comp,
        sequence: 0,
    };
    let bytes = encode(MavlinkVersion::V2, h, &msg);
    decode(&bytes, &mut DecodeStats::default()).remove(0)
}

/// From the ground station (255, 190).
pub fn from_gcs(msg: MavMessage) -> Frame {
    frame(255, 190, msg)
}

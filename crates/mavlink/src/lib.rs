//! # flowguide-mavlink
//!
//! flowguide's MAVLink edge, in layers: the dialect's types, the frame codec (bytes <-> frames),
//! signing, then links (UDP) and what rides on them (routing, telemetry logs). Everything that
//! touches the MAVLink wire format lives here; the numerical core never imports it.
//!
//! | module | what it does |
//! |---|---|
//! | [`dialect`] | the MAVLink dialect every crate speaks (one re-export, so it is chosen once) |
//! | [`numbers`] | dialect enum values from their wire numbers (commands, frames) |
//! | [`codec`] | datagram bytes <-> frames (MAVLink 1 and 2, CRC-checked; malformed frames counted) |
//! | [`signing`] | MAVLink 2 signatures, the replay rules and a link's signing state |
//! | [`ftp`] | the refusal of MAVLink FTP (a NAK for every request, so clients fall back at once) |
//! | [`out`] | a sender identity (system, component, sequence) and builders of common replies |
//! | [`setpoint`] | the type masks of velocity setpoints |
//! | [`route`] | the MAVLink routing table (which link each system/component was seen on) |
//! | [`tlog`] | pymavlink telemetry logs: 8-byte big-endian microsecond timestamp, then the frame |
//! | [`udp`] | `udpin:` / `udpout:` endpoints and the UDP link that speaks them |

pub mod codec;
pub mod ftp;
pub mod numbers;
pub mod out;
pub mod route;
pub mod setpoint;
pub mod signing;
pub mod tlog;
pub mod udp;

/// The MAVLink dialect flowguide speaks: ArduPilot's (`ardupilotmega`, which includes
/// `common`), so EKF_STATUS_REPORT, AUTOPILOT_VERSION_REQUEST and DO_SEND_BANNER decode.
pub mod dialect {
    pub use mavlink::dialects::ardupilotmega::*;
}

pub use dialect::MavMessage;
pub use mavlink::MavlinkVersion;

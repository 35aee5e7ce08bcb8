//! # flowguide-mavlink
//!
//! flowguide's MAVLink edge, in layers: the dialect's types, the frame codec (bytes <-> frames),
//! signing, then links (UDP) and what rides on them (routing, telemetry logs). Everything that
//! touches the MAVLink wire format lives here; the numerical core never imports it.
//!
//! | module | what it does |
//! |---|---|
//! | [`dialect`] | the MAVLink dialect every crate speaks (one re-export, so it is chosen once) |
//! | [`catalog`] | each message id's CRC_EXTRA and target field offsets, derived from the dialect |
//! | [`codec`] | datagram bytes <-> raw frames (MAVLink 1 and 2, CRC-checked; corrupt frames counted) <-> messages (undecodable ones counted apart) |
//! | [`command`] | COMMAND_LONG / COMMAND_INT read from bytes, COMMAND_ACK built from bytes (any command id) |
//! | [`numbers`] | dialect enum values from their wire numbers (commands, frames) |
//! | [`signing`] | MAVLink 2 signatures, the replay rules and a link's signing state |
//! | [`ftp`] | the refusal of MAVLink FTP (a NAK for every request, so clients fall back to the parameter protocol at once) |
//! | [`out`] | a sender identity (system, component, sequence) and builders of common replies |
//! | [`params`] | the parameter protocol (list, read, set -> PARAM_VALUE) over a component's table |
//! | [`setpoint`] | the type masks of velocity setpoints |
//! | [`route`] | frame targets and the routing table (which link each system/component was seen on) |
//! | [`tlog`] | pymavlink telemetry logs: 8-byte big-endian microsecond timestamp, then the frame |
//! | [`udp`] | `udpin:` / `udpout:` endpoints and the UDP link that speaks them |

pub mod catalog;
pub mod codec;
pub mod command;
pub mod ftp;
pub mod numbers;
pub mod out;
pub mod params;
pub mod route;
pub mod setpoint;
pub mod signing;
pub mod tlog;
pub mod udp;

/// The MAVLink dialect flowguide speaks: ArduPilot's `ardupilotmega`, a superset of `common`
/// (its generated types include every common message and enum entry).
pub mod dialect {
    pub use mavlink::dialects::ardupilotmega::*;
}

pub use dialect::MavMessage;
pub use mavlink::MavlinkVersion;

//! The MAVLink edge: endpoints, frame codec, UDP links, routing, telemetry logs.
//!
//! Everything that touches sockets or the MAVLink wire format lives here (and in [`crate::node`]
//! and the `flowguide-sitl` crate); the numerical core never imports it.
//!
//! | module | what it does |
//! |---|---|
//! | [`codec`] | datagram bytes <-> frames (MAVLink 1 and 2, CRC-checked; malformed frames counted) |
//! | [`udp`] | `udpin:` / `udpout:` endpoints and the UDP link that speaks them |
//! | [`route`] | the MAVLink routing table (which link each system/component was seen on) |
//! | [`tlog`] | pymavlink telemetry logs: 8-byte big-endian microsecond timestamp, then the frame |
//! | [`out`] | a sender identity (system, component, sequence) that encodes outgoing messages |
//! | [`signing`] | MAVLink 2 signatures, the replay rules and a link's signing state |

pub mod codec;
pub mod out;
pub mod route;
pub mod signing;
pub mod tlog;
pub mod udp;

pub use mavlink::dialects::common::MavMessage;
pub use mavlink::MavlinkVersion;

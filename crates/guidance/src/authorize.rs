//! Who may do what to the guidance: default deny.
//!
//! Every received frame meets [`authorize`] once, before any handler sees it; only what it
//! lets through is handled. The lists are explicit:
//!
//! | list | messages | obeyed from |
//! |---|---|---|
//! | [`VEHICLE_REPORTS`] | HEARTBEAT, LOCAL_POSITION_NED | the vehicle served, (sys, 1) |
//! | [`READS`] | PARAM_REQUEST_LIST, PARAM_REQUEST_READ, MISSION_REQUEST_LIST, MISSION_REQUEST_INT, MISSION_REQUEST, MISSION_ACK (a download's last word) | anyone: they change nothing |
//! | [`WRITES`] | PARAM_SET, MISSION_COUNT, MISSION_ITEM_INT, MISSION_CLEAR_ALL, MISSION_SET_CURRENT, COMMAND_LONG, COMMAND_INT | a ground station in `guidance.trusted_gcs`, and signed when the link signs |
//!
//! On a link that signs, an unsigned write is refused ([`Refusal::Unsigned`]); a write from a
//! sender outside `guidance.trusted_gcs` is refused ([`Refusal::Untrusted`]). A message addressed to
//! component 191 that is in no list is refused as a write is, and from a sender who may
//! write because nobody listed it ([`Refusal::Unlisted`]): a handler added for a new message
//! does nothing until the message is listed. Refusals are counted and answered with the
//! protocol's refusal where it has one.
//!
//! Ignored (not refused, not counted): a message addressed to another system or component;
//! a parameter or mission message to component 0 (the autopilot answers it); one broadcast
//! to the system that is in no list (another component's business, e.g.
//! SET_MODE for the autopilot); an untargeted report other than the vehicle's own (a ground
//! station's HEARTBEAT, the vehicle's other telemetry).

use flowguide_mavlink::codec::{Auth, Frame};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::route::is_for;
use mavlink::{Message, MessageData};

use crate::ids::{GUIDANCE_COMP, VEHICLE_COMP};

/// The vehicle's reports the guidance follows, from the vehicle it serves only.
pub const VEHICLE_REPORTS: &[u32] = &[HEARTBEAT_DATA::ID, LOCAL_POSITION_NED_DATA::ID];

/// Requests anyone may make: they change nothing.
#[allow(deprecated)] // MISSION_REQUEST: still sent by older ground stations.
pub const READS: &[u32] = &[
    PARAM_REQUEST_LIST_DATA::ID,
    PARAM_REQUEST_READ_DATA::ID,
    MISSION_REQUEST_LIST_DATA::ID,
    MISSION_REQUEST_INT_DATA::ID,
    MISSION_REQUEST_DATA::ID,
    MISSION_ACK_DATA::ID,
];

/// Messages that change the guidance's state: obeyed from a trusted (and, when the link signs,
/// signed) sender only.
#[allow(deprecated)] // MISSION_SET_CURRENT: still sent by older ground stations.
pub const WRITES: &[u32] = &[
    PARAM_SET_DATA::ID,
    MISSION_COUNT_DATA::ID,
    MISSION_ITEM_INT_DATA::ID,
    MISSION_CLEAR_ALL_DATA::ID,
    MISSION_SET_CURRENT_DATA::ID,
    COMMAND_LONG_DATA::ID,
    COMMAND_INT_DATA::ID,
];

/// Who the guidance is, and whom it obeys.
#[derive(Debug, Clone, Copy)]
pub struct Policy<'a> {
    /// The vehicle's system id (also this component's).
    pub sys: u8,
    /// `guidance.trusted_gcs`.
    pub trusted_gcs: &'a [u8],
    /// The link signs: writes must be signed.
    pub signing: bool,
}

/// What to do with a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Hand it to its handler.
    Obey,
    /// Not for the guidance: nothing happens.
    Ignore,
    /// Refused: counted, and answered where the protocol has a refusal.
    Refuse(Refusal),
}

/// Why a frame was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// A write (or an unlisted message) not signed, on a link that signs (whoever sent it).
    Unsigned,
    /// A write (or an unlisted message), signed if the link signs, from a sender outside
    /// `guidance.trusted_gcs`.
    Untrusted,
    /// In no list, from a sender who may write.
    Unlisted,
}

/// The one check: what the guidance does with `f` under `policy`.
pub fn authorize(f: &Frame, policy: &Policy) -> Verdict {
    let msg = &f.msg;
    let id = msg.message_id();
    if VEHICLE_REPORTS.contains(&id) {
        return if (f.sys(), f.comp()) == (policy.sys, VEHICLE_COMP) {
            Verdict::Obey
        } else {
            Verdict::Ignore
        };
    }
    if msg.target_system_id().is_none() || !is_for(msg, policy.sys, GUIDANCE_COMP) {
        return Verdict::Ignore;
    }
    let command = id == COMMAND_LONG_DATA::ID || id == COMMAND_INT_DATA::ID;
    if !command && msg.target_component_id() == Some(0) {
        // Parameters and missions to every component are the autopilot's: DroneKit sends all
        // of them so and takes any component's PARAM_VALUE, MISSION_COUNT or MISSION_ACK for
        // the vehicle's (a second count broke its uploads and downloads).
        return Verdict::Ignore;
    }
    if READS.contains(&id) {
        return Verdict::Obey;
    }
    let listed = WRITES.contains(&id);
    if !listed && msg.target_component_id() != Some(GUIDANCE_COMP) {
        return Verdict::Ignore;
    }
    if policy.signing && f.auth != Auth::Signed {
        Verdict::Refuse(Refusal::Unsigned)
    } else if !policy.trusted_gcs.contains(&f.sys()) {
        Verdict::Refuse(Refusal::Untrusted)
    } else if !listed {
        Verdict::Refuse(Refusal::Unlisted)
    } else {
        Verdict::Obey
    }
}

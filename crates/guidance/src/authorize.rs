//! Who may do what to the guidance: default deny.
//!
//! Every received frame meets [`authorize`] once, before any handler sees it; only what it
//! lets through is handled. The lists are explicit:
//!
//! | list | messages | obeyed from |
//! |---|---|---|
//! | [`VEHICLE_REPORTS`] | HEARTBEAT, LOCAL_POSITION_NED, MISSION_CURRENT, POSITION_TARGET_GLOBAL_INT, SYSTEM_TIME | the vehicle served, (sys, 1); with signing, signed (unless `guidance.signing.accept_unsigned_vehicle`) |
//! | [`VEHICLE_REPLIES`] | MISSION_COUNT, MISSION_ITEM_INT, MISSION_ACK (the mirror's download), COMMAND_ACK (rate requests), SET_POSITION_TARGET_GLOBAL_INT (NAV_GUIDED_ENABLE's point), addressed to (sys, 191) | the vehicle served, (sys, 1); with signing, signed (unless `guidance.signing.accept_unsigned_vehicle`) |
//! | [`READS`] | PARAM_REQUEST_LIST, PARAM_REQUEST_READ, MISSION_REQUEST_LIST, MISSION_REQUEST_INT, MISSION_REQUEST, MISSION_ACK (a download's last word) | anyone: they change nothing |
//! | [`WRITES`] | PARAM_SET, MISSION_COUNT, MISSION_ITEM_INT, MISSION_CLEAR_ALL, MISSION_SET_CURRENT, COMMAND_LONG, COMMAND_INT | without signing, a ground station in `guidance.trusted_gcs`; with signing, any signed sender |
//!
//! Who may write: a system id proves nothing (anyone can claim 255), so without signing the
//! list only keeps out honest strangers; by default it holds the ground stations people use
//! (255: QGroundControl, MAVProxy, Mission Planner, DroneKit; 245: MAVSDK), a narrower one is
//! opt-in. With signing the key decides: on a link that signs, an unsigned write is refused
//! ([`Refusal::Unsigned`]) and a signed one obeyed from any system id; without signing, a write
//! from a sender outside `guidance.trusted_gcs` is refused ([`Refusal::Untrusted`]). Parameter
//! requests count only when addressed to component 191: one broadcast to component 0 is the
//! autopilot's (DroneKit restarts its parameter download when a second component answers with
//! another `param_count`), so the guidance ignores it. A message addressed to
//! component 191 that is in no list is refused as a write is, and from a sender who may
//! write because nobody listed it ([`Refusal::Unlisted`]): a handler added for a new message
//! does nothing until the message is listed. Refusals are counted and answered with the
//! protocol's refusal where it has one.
//!
//! The vehicle's reports and replies: with signing, the vehicle signs too (the bundled vehicle
//! with `[vehicle.signing]`, ArduPilot with its key set), so an unsigned one is a forgery as
//! (sys, 1) and refused ([`Refusal::UnsignedVehicle`], counted, never answered); an autopilot
//! that cannot sign is followed unsigned only with `guidance.signing.accept_unsigned_vehicle`.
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
pub const VEHICLE_REPORTS: &[u32] = &[
    HEARTBEAT_DATA::ID,
    LOCAL_POSITION_NED_DATA::ID,
    MISSION_CURRENT_DATA::ID,
    POSITION_TARGET_GLOBAL_INT_DATA::ID,
    SYSTEM_TIME_DATA::ID,
];

/// The vehicle's replies to the guidance's own requests (and its hand-over point), from the
/// vehicle it serves, addressed to this component.
pub const VEHICLE_REPLIES: &[u32] = &[
    MISSION_COUNT_DATA::ID,
    MISSION_ITEM_INT_DATA::ID,
    MISSION_ACK_DATA::ID,
    COMMAND_ACK_DATA::ID,
    SET_POSITION_TARGET_GLOBAL_INT_DATA::ID,
];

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
    /// With signing, the vehicle's reports and replies are followed unsigned too (an
    /// autopilot that cannot sign).
    pub unsigned_vehicle: bool,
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
    /// A write (or an unlisted message), on a link that does not sign, from a sender outside
    /// `guidance.trusted_gcs`.
    Untrusted,
    /// In no list, from a sender who may write.
    Unlisted,
    /// A report or reply as the vehicle, unsigned, on a link that signs.
    UnsignedVehicle,
}

/// The one check: what the guidance does with `f` under `policy`.
pub fn authorize(f: &Frame, policy: &Policy) -> Verdict {
    let msg = &f.msg;
    let id = msg.message_id();
    let from_vehicle = (f.sys(), f.comp()) == (policy.sys, VEHICLE_COMP);
    let vehicle_unsigned = policy.signing && !policy.unsigned_vehicle && f.auth != Auth::Signed;
    if VEHICLE_REPORTS.contains(&id) {
        return if from_vehicle && vehicle_unsigned {
            Verdict::Refuse(Refusal::UnsignedVehicle)
        } else if from_vehicle {
            Verdict::Obey
        } else {
            Verdict::Ignore
        };
    }
    if msg.target_system_id().is_none() || !is_for(msg, policy.sys, GUIDANCE_COMP) {
        return Verdict::Ignore;
    }
    if VEHICLE_REPLIES.contains(&id) && from_vehicle {
        return if msg.target_component_id() != Some(GUIDANCE_COMP) {
            Verdict::Ignore
        } else if vehicle_unsigned {
            Verdict::Refuse(Refusal::UnsignedVehicle)
        } else {
            Verdict::Obey
        };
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
    } else if !policy.signing && !policy.trusted_gcs.contains(&f.sys()) {
        Verdict::Refuse(Refusal::Untrusted)
    } else if !listed {
        Verdict::Refuse(Refusal::Unlisted)
    } else {
        Verdict::Obey
    }
}

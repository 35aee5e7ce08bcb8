//! The mission protocol (mission_type 0; other types are answered MAV_MISSION_UNSUPPORTED,
//! and an empty count for downloads).
//!
//! * Upload: MISSION_COUNT -> MISSION_REQUEST_INT 0 -> MISSION_ITEM_INT 0 -> ... -> MISSION_ACK
//!   ACCEPTED. A request unanswered for [`MISSION_RESEND_S`] (wall) is sent again; after
//!   [`MISSION_RETRIES`] resends the upload is cancelled (MAV_MISSION_OPERATION_CANCELLED). An
//!   item is checked as it arrives ([`MissionItem::from_wire`], and on the current's water: land is
//!   MAV_MISSION_INVALID_PARAM5_X); a bad one ends the upload
//!   with its MISSION_ACK result. A count of 0 clears the mission. The last item sent again
//!   after the final ACK (the ACK was lost) is ACKed again.
//! * Download: MISSION_REQUEST_LIST -> MISSION_COUNT, MISSION_REQUEST_INT (or MISSION_REQUEST)
//!   -> MISSION_ITEM_INT; a sequence out of range gets MAV_MISSION_INVALID_SEQUENCE.
//! * MISSION_CLEAR_ALL clears it, MISSION_SET_CURRENT moves the current item (answered with
//!   MISSION_CURRENT either way).
//!
//! Every change to the mission is persisted ([`StateChange::Mission`]).

use flowguide_core::flow::{FlowField, Place};
use flowguide_core::frames::ModelFrame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::{mission_ack, statustext};

use crate::effect::{Effect, Push, StateChange};
use crate::mission::{MissionItem, MissionState};

/// Seconds (wall) before an unanswered MISSION_REQUEST_INT is sent again.
pub const MISSION_RESEND_S: f64 = 1.0;
/// Resends before an upload is given up.
pub const MISSION_RETRIES: u32 = 5;

/// An upload in progress.
struct Transfer {
    from: (u8, u8),
    count: u16,
    items: Vec<MissionItem>,
    sent_at: f64,
    retries: u32,
}

/// The upload in progress, if any.
#[derive(Default)]
pub struct Upload {
    transfer: Option<Transfer>,
}

/// What an uploaded item is checked against.
pub struct ItemCheck<'a, F> {
    pub frames: &'a ModelFrame,
    /// The current: an item's target must be in its domain and on water.
    pub flow: &'a F,
    /// Acceptance radius of an item that gives none (m).
    pub default_radius_m: f64,
}

impl Upload {
    /// A mission-protocol message from `from` at wall time `now` (any other is ignored).
    // MISSION_REQUEST and MISSION_SET_CURRENT are deprecated but still sent by older GCSs.
    #[allow(deprecated)]
    pub fn on_message<F: FlowField>(
        &mut self,
        from: (u8, u8),
        msg: &MavMessage,
        now: f64,
        check: &ItemCheck<F>,
        mission: &mut MissionState,
        out: &mut Vec<Effect<F>>,
    ) {
        match msg {
            MavMessage::MISSION_COUNT(c) => self.on_count(from, c, now, mission, out),
            MavMessage::MISSION_ITEM_INT(it) => self.on_item(from, it, now, check, mission, out),
            MavMessage::MISSION_REQUEST_LIST(r) => {
                let count = if r.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
                    mission.items.len() as u16
                } else {
                    0
                };
                out.send(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                    count,
                    target_system: from.0,
                    target_component: from.1,
                    mission_type: r.mission_type,
                    opaque_id: 0,
                }));
            }
            MavMessage::MISSION_REQUEST_INT(r) => out.send(item(from, r.seq, mission)),
            MavMessage::MISSION_REQUEST(r) => out.send(item(from, r.seq, mission)),
            MavMessage::MISSION_CLEAR_ALL(c) => {
                if c.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
                    out.send(mission_ack(from, MavMissionResult::MAV_MISSION_UNSUPPORTED));
                    return;
                }
                *mission = MissionState::default();
                out.persist(StateChange::Mission(mission.clone()));
                out.send(mission_ack(from, MavMissionResult::MAV_MISSION_ACCEPTED));
                out.send(statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    "mission cleared",
                ));
            }
            MavMessage::MISSION_SET_CURRENT(s) => {
                if (s.seq as usize) < mission.items.len() {
                    mission.set_current(s.seq as usize);
                    out.persist(StateChange::Mission(mission.clone()));
                }
                out.send(mission.current_message());
            }
            _ => {}
        }
    }

    fn on_count<F>(
        &mut self,
        from: (u8, u8),
        c: &MISSION_COUNT_DATA,
        now: f64,
        mission: &mut MissionState,
        out: &mut Vec<Effect<F>>,
    ) {
        if c.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            out.send(mission_ack(from, MavMissionResult::MAV_MISSION_UNSUPPORTED));
            return;
        }
        if c.count == 0 {
            *mission = MissionState::default();
            out.persist(StateChange::Mission(mission.clone()));
            out.send(mission_ack(from, MavMissionResult::MAV_MISSION_ACCEPTED));
            return;
        }
        self.transfer = Some(Transfer {
            from,
            count: c.count,
            items: Vec::with_capacity(c.count as usize),
            sent_at: now,
            retries: 0,
        });
        out.send(request_item(from, 0));
    }

    fn on_item<F: FlowField>(
        &mut self,
        from: (u8, u8),
        it: &MISSION_ITEM_INT_DATA,
        now: f64,
        check: &ItemCheck<F>,
        mission: &mut MissionState,
        out: &mut Vec<Effect<F>>,
    ) {
        let Some(up) = self.transfer.as_mut().filter(|u| u.from == from) else {
            // The uploader missed our final ACK and sent the last item again: ACK again.
            if !mission.items.is_empty() && it.seq as usize + 1 == mission.items.len() {
                out.send(mission_ack(from, MavMissionResult::MAV_MISSION_ACCEPTED));
            }
            return;
        };
        if it.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            self.transfer = None;
            out.send(mission_ack(from, MavMissionResult::MAV_MISSION_UNSUPPORTED));
            return;
        }
        let want = up.items.len() as u16;
        if it.seq != want {
            if it.seq > want {
                out.send(request_item(from, want));
            }
            return;
        }
        let domain = check.flow.domain();
        let item = MissionItem::from_wire(it, check.frames, &domain, check.default_radius_m)
            .and_then(|item| {
                // Inside the domain but on land (or in a hole of the grid): x (latitude) refused.
                match check.flow.place(item.target) {
                    Place::Water => Ok(item),
                    _ => Err(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X),
                }
            });
        match item {
            Err(result) => {
                self.transfer = None;
                tracing::warn!(seq = it.seq, ?result, "mission item refused");
                out.send(mission_ack(from, result));
                out.send(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("mission item {} refused: {result:?}", it.seq),
                ));
            }
            Ok(item) => {
                up.items.push(item);
                up.sent_at = now;
                up.retries = 0;
                if up.items.len() < up.count as usize {
                    out.send(request_item(from, up.items.len() as u16));
                    return;
                }
                let up = self.transfer.take().expect("upload in progress");
                let n = up.items.len();
                *mission = MissionState {
                    items: up.items,
                    ..Default::default()
                };
                out.persist(StateChange::Mission(mission.clone()));
                out.send(mission_ack(from, MavMissionResult::MAV_MISSION_ACCEPTED));
                out.send(statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!("mission of {n} items received"),
                ));
                out.send(mission.current_message());
            }
        }
    }

    /// The resend timer at wall time `now`: a request sent again, or the upload cancelled.
    pub fn on_timer(&mut self, now: f64) -> Vec<MavMessage> {
        let Some(up) = &mut self.transfer else {
            return Vec::new();
        };
        if now - up.sent_at < MISSION_RESEND_S {
            return Vec::new();
        }
        if up.retries >= MISSION_RETRIES {
            let from = up.from;
            self.transfer = None;
            return vec![
                mission_ack(from, MavMissionResult::MAV_MISSION_OPERATION_CANCELLED),
                statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "mission upload timed out",
                ),
            ];
        }
        up.retries += 1;
        up.sent_at = now;
        vec![request_item(up.from, up.items.len() as u16)]
    }
}

/// Item `seq` for a download to `to`, or MAV_MISSION_INVALID_SEQUENCE.
fn item(to: (u8, u8), seq: u16, mission: &MissionState) -> MavMessage {
    match mission.items.get(seq as usize) {
        Some(item) => {
            let cur = mission.current == seq as usize;
            MavMessage::MISSION_ITEM_INT(item.to_wire(seq, cur, to))
        }
        None => mission_ack(to, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE),
    }
}

fn request_item(to: (u8, u8), seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: to.0,
        target_component: to.1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

//! Who a received frame is for, and which job handles it.
//!
//! [`Guidance::on_frame`] asks [`authorize`] once. A frame it ignores does nothing; a refused
//! one is counted (`untrusted_refused`, `unsigned_refused`, `unlisted_refused`,
//! `unsigned_vehicle_refused`) and answered with the protocol's refusal where there is one (an
//! unsigned report or reply as the vehicle is never answered):
//!
//! | refused | answer |
//! |---|---|
//! | PARAM_SET | PARAM_VALUE with the unchanged value (none for an unknown name) |
//! | MISSION_COUNT, MISSION_ITEM_INT, MISSION_CLEAR_ALL, and unlisted MISSION_ITEM, MISSION_WRITE_PARTIAL_LIST, MISSION_REQUEST_PARTIAL_LIST | MISSION_ACK MAV_MISSION_DENIED (MAV_MISSION_UNSUPPORTED if the sender may write) |
//! | MISSION_SET_CURRENT | MISSION_CURRENT as it stands |
//! | COMMAND_LONG / COMMAND_INT to component 191 | COMMAND_ACK DENIED (none when broadcast: the autopilot answers) |
//! | PARAM_EXT_SET | PARAM_EXT_ACK PARAM_ACK_FAILED |
//!
//! An obeyed frame goes to its job: the vehicle's HEARTBEAT to [`crate::health`], its
//! position to the supervision ([`crate::guidance`]), its other reports and its replies to
//! [`crate::reports`], parameter messages to [`crate::params`], mission messages to
//! [`crate::mission`], commands to [`crate::command`].

use flowguide_core::flow::FlowField;
use flowguide_mavlink::codec::Frame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::{command_ack, mission_ack};
use flowguide_mavlink::params as protocol;
use flowguide_mission::Geo;
use mavlink::Message;

use crate::authorize::{authorize, Policy, Refusal, Verdict};
use crate::command::{self, Command};
use crate::effect::{Effect, Push};
use crate::guidance::Guidance;
use crate::ids::{GUIDANCE_COMP, VEHICLE_COMP};
use crate::params;

impl<F: FlowField + Clone> Guidance<F> {
    /// Handles one received frame at wall time `now`: its effects, in order. A solve among
    /// them is to be run (on any thread) and its result handed to [`Guidance::on_solved`];
    /// until then the current setpoint keeps being re-sent on every position report.
    pub fn on_frame(&mut self, f: &Frame, now: f64) -> Vec<Effect<F>> {
        let mut out = Vec::new();
        let policy = Policy {
            sys: self.sys,
            trusted_gcs: &self.cfg.guidance.trusted_gcs,
            signing: self.cfg.guidance.signing.is_some(),
            unsigned_vehicle: self
                .cfg
                .guidance
                .signing
                .as_ref()
                .is_some_and(|s| s.accept_unsigned_vehicle),
        };
        match authorize(f, &policy) {
            Verdict::Ignore => {}
            Verdict::Refuse(why) => self.refuse(f, why, &mut out),
            Verdict::Obey => self.obey(f, now, &mut out),
        }
        out
    }

    // MISSION_REQUEST and MISSION_SET_CURRENT are deprecated but still sent by older GCSs.
    #[allow(deprecated)]
    fn obey(&mut self, f: &Frame, now: f64, out: &mut Vec<Effect<F>>) {
        let from = (f.sys(), f.comp());
        let from_vehicle = from == (self.sys, VEHICLE_COMP);
        match &f.msg {
            MavMessage::HEARTBEAT(h) => self.on_heartbeat(h, now, out),
            MavMessage::LOCAL_POSITION_NED(p) => self.on_position(p, now, out),
            msg if from_vehicle => self.on_vehicle_report(msg, now, out),
            msg @ (MavMessage::PARAM_REQUEST_LIST(_)
            | MavMessage::PARAM_REQUEST_READ(_)
            | MavMessage::PARAM_SET(_)) => {
                let changed = params::on_message(&mut self.cfg, msg, out);
                if changed {
                    self.schedule.config_changed();
                    self.correction.configure(&self.cfg.mpc.correction);
                }
            }
            msg @ (MavMessage::MISSION_COUNT(_)
            | MavMessage::MISSION_ITEM_INT(_)
            | MavMessage::MISSION_REQUEST_LIST(_)
            | MavMessage::MISSION_REQUEST_INT(_)
            | MavMessage::MISSION_REQUEST(_)
            | MavMessage::MISSION_CLEAR_ALL(_)
            | MavMessage::MISSION_SET_CURRENT(_)) => {
                let geo = Geo {
                    frames: &self.cfg.frames,
                    domain: self.flow.domain(),
                };
                self.mission
                    .on_message(from, msg, now, &geo, &self.flow, out);
            }
            MavMessage::COMMAND_LONG(c) => self.on_command(from, &Command::from_long(c), out),
            MavMessage::COMMAND_INT(c) => self.on_command(from, &Command::from_int(c), out),
            // MISSION_ACK ends a download: nothing to do.
            _ => {}
        }
    }

    fn on_command(&mut self, from: (u8, u8), cmd: &Command, out: &mut Vec<Effect<F>>) {
        let station = self.reposition;
        command::on_command(
            from,
            cmd,
            &self.cfg.frames,
            &self.flow,
            &mut self.mission,
            &mut self.reposition,
            out,
        );
        if self.reposition != station {
            // A station of its own supersedes a goto.
            self.targets.goto = None;
        }
    }

    fn refuse(&mut self, f: &Frame, why: Refusal, out: &mut Vec<Effect<F>>) {
        let (sys, comp) = (f.sys(), f.comp());
        let msg = f.msg.message_name();
        match why {
            Refusal::Unsigned => {
                self.stats.unsigned_refused += 1;
                tracing::warn!(sys, comp, msg, "unsigned write refused");
            }
            Refusal::Untrusted => {
                self.stats.untrusted_refused += 1;
                tracing::warn!(sys, comp, msg, "write from an untrusted system refused");
            }
            Refusal::Unlisted => {
                self.stats.unlisted_refused += 1;
                tracing::warn!(sys, comp, msg, "message the guidance does not take refused");
            }
            Refusal::UnsignedVehicle => {
                // A forgery as the vehicle: counted, never answered.
                self.stats.unsigned_vehicle_refused += 1;
                tracing::debug!(sys, comp, msg, "unsigned vehicle report refused");
                return;
            }
        }
        if let Some(m) = self.refusal(f, why) {
            out.send(m);
        }
    }

    /// The protocol's answer to a refused `f`, where it has one.
    #[allow(deprecated)]
    fn refusal(&mut self, f: &Frame, why: Refusal) -> Option<MavMessage> {
        let from = (f.sys(), f.comp());
        match &f.msg {
            // The parameter protocol answers a refused write with the unchanged value.
            MavMessage::PARAM_SET(s) => protocol::unchanged(&params::Table(&mut self.cfg), s),
            MavMessage::MISSION_COUNT(_)
            | MavMessage::MISSION_ITEM_INT(_)
            | MavMessage::MISSION_CLEAR_ALL(_)
            | MavMessage::MISSION_ITEM(_)
            | MavMessage::MISSION_WRITE_PARTIAL_LIST(_)
            | MavMessage::MISSION_REQUEST_PARTIAL_LIST(_) => Some(mission_ack(
                from,
                match why {
                    Refusal::Unlisted => MavMissionResult::MAV_MISSION_UNSUPPORTED,
                    Refusal::Unsigned | Refusal::Untrusted | Refusal::UnsignedVehicle => {
                        MavMissionResult::MAV_MISSION_DENIED
                    }
                },
            )),
            MavMessage::MISSION_SET_CURRENT(_) => Some(self.mission.current_message()),
            MavMessage::COMMAND_LONG(c) if c.target_component == GUIDANCE_COMP => {
                Some(command_ack(from, c.command, MavResult::MAV_RESULT_DENIED))
            }
            MavMessage::COMMAND_INT(c) if c.target_component == GUIDANCE_COMP => {
                Some(command_ack(from, c.command, MavResult::MAV_RESULT_DENIED))
            }
            MavMessage::PARAM_EXT_SET(s) => Some(MavMessage::PARAM_EXT_ACK(PARAM_EXT_ACK_DATA {
                param_id: s.param_id,
                param_value: "".into(),
                param_type: s.param_type,
                param_result: ParamAck::PARAM_ACK_FAILED,
            })),
            // Broadcast commands: not ours to refuse aloud.
            _ => None,
        }
    }
}

//! The vehicle's reports and replies besides its position, and what each one moves: the
//! heartbeat (armed, mode, link loss: [`crate::health`]; the first one starts the mission
//! download and the rate requests), MISSION_CURRENT and the mission protocol's replies to the
//! guidance's download ([`crate::mirror`]), POSITION_TARGET_GLOBAL_INT and the hand-over's
//! SET_POSITION_TARGET_GLOBAL_INT ([`crate::targets`]), COMMAND_ACK of the rate requests
//! ([`crate::rates`]), SYSTEM_TIME ([`crate::boot`]).
//!
//! A reboot (the boot instant moved, or the clock went back) or a link that comes back after a
//! loss re-synchronises: every vehicle-time mark is dropped (step schedule, setpoint, loiter
//! arrival, warm start, position targets), the telemetry is asked for again and the mission
//! read again.

use flowguide_core::flow::{FlowField, Place, Vec2};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::statustext;
use flowguide_mission::Geo;

use crate::boot::Boot;
use crate::effect::{Effect, Push};
use crate::guidance::Guidance;
use crate::ids::{GUIDANCE_COMP, MODE_GUIDED};
use crate::targets::Targets;

impl<F: FlowField + Clone> Guidance<F> {
    /// The vehicle's HEARTBEAT at wall time `now`.
    pub(crate) fn on_heartbeat(&mut self, h: &HEARTBEAT_DATA, now: f64, out: &mut Vec<Effect<F>>) {
        let first = !self.health.heard();
        let mut msgs = Vec::new();
        if let Some(restored) = self.health.on_heartbeat(h, now) {
            msgs.push(restored);
            // It may have rebooted meanwhile, however far its clock has run since.
            self.resync(now, out);
        } else if first {
            self.mirror.refresh(now, &mut msgs);
        }
        if h.custom_mode != MODE_GUIDED {
            self.targets.clear_goto();
        }
        self.rates.on_heartbeat(now, &mut msgs);
        msgs.into_iter().for_each(|m| out.send(m));
    }

    /// Any other report or reply from the vehicle (see the module doc).
    pub(crate) fn on_vehicle_report(
        &mut self,
        msg: &MavMessage,
        now: f64,
        out: &mut Vec<Effect<F>>,
    ) {
        let (sys, frames, flow) = (self.sys, &self.cfg.frames, &self.flow);
        let to_me = |ts: u8, tc: u8| ts == sys && tc == GUIDANCE_COMP;
        let domain = flow.domain();
        let geo = Geo { frames, domain };
        let water = |p: Vec2| flow.place(p) == Place::Water;
        let usable = |p: Vec2| {
            if !(p[0].is_finite() && p[1].is_finite() && domain.contains(p)) {
                Err("outside the flow domain")
            } else if flow.place(p) != Place::Water {
                Err("on land")
            } else {
                Ok(())
            }
        };
        let mut msgs = Vec::new();
        match msg {
            MavMessage::MISSION_COUNT(c) if to_me(c.target_system, c.target_component) => {
                self.mirror.on_count(c, now, &mut msgs)
            }
            MavMessage::MISSION_ITEM_INT(i) if to_me(i.target_system, i.target_component) => {
                self.mirror.on_item(i, now, &geo, &water, &mut msgs)
            }
            MavMessage::MISSION_ACK(a) if to_me(a.target_system, a.target_component) => {
                self.mirror.on_ack(a, now, &mut msgs)
            }
            MavMessage::MISSION_CURRENT(c) => self.mirror.on_current(c, now, &mut msgs),
            MavMessage::POSITION_TARGET_GLOBAL_INT(t) if self.health.guided() => {
                self.targets.on_reported(t, frames, &usable, &mut msgs);
                if self.targets.goto.is_some() {
                    self.reposition = None;
                }
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t)
                if to_me(t.target_system, t.target_component) =>
            {
                if let Some(seq) = self.mirror.vehicle_seq() {
                    self.targets.on_handover(t, seq, frames, &usable);
                }
            }
            MavMessage::COMMAND_ACK(a) if to_me(a.target_system, a.target_component) => {
                self.rates.on_ack(a, now, &mut msgs)
            }
            MavMessage::SYSTEM_TIME(t) => {
                let rebooted = self.boot.on_system_time(t);
                if rebooted {
                    self.stats.clock_resets += 1;
                    tracing::warn!("vehicle boot time moved: rebooted");
                    msgs.push(statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "vehicle boot time moved (reboot): re-synchronised",
                    ));
                    self.resync(now, out);
                }
            }
            _ => {}
        }
        msgs.into_iter().for_each(|m| out.send(m));
    }

    /// Drops every vehicle-time mark, asks for the telemetry again and reads the mission again.
    pub(crate) fn resync(&mut self, now: f64, out: &mut Vec<Effect<F>>) {
        // One reboot is one: its other sign, heard next, starts the new boot's marks.
        self.health.forget_clock();
        self.boot = Boot::default();
        self.schedule.reset();
        self.correction.forget();
        self.pace.forget();
        self.last_current_report_s = f64::NEG_INFINITY;
        self.mission.arrived_at = None;
        self.targets = Targets::default();
        self.rates.reset();
        let mut msgs = Vec::new();
        self.mirror.resync(now, &mut msgs);
        msgs.into_iter().for_each(|m| out.send(m));
    }
}

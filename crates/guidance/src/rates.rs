//! The telemetry the guidance needs, asked for on its own link.
//!
//! An autopilot keeps its stream rates per link (ArduPilot's SRn_ parameters; a
//! SET_MESSAGE_INTERVAL applies to the link it came in on), so what a ground station turns down
//! on its link never reaches the companion's, and the guidance asks for what it needs itself:
//!
//! | message | rate | why | group if SET_MESSAGE_INTERVAL is refused |
//! |---|---|---|---|
//! | LOCAL_POSITION_NED (32) | `guidance.report_rate_hz` (5 Hz) | the state the MPC plans from; each report re-sends the setpoint | POSITION (6) |
//! | POSITION_TARGET_GLOBAL_INT (87) | the same | a ground station's goto (see [`crate::targets`]) | EXTENDED_STATUS (2) |
//! | MISSION_CURRENT (42) | 1 Hz | the current item, the plan id (see [`crate::mirror`]) | EXTENDED_STATUS (2) |
//! | SYSTEM_TIME (2) | 1 Hz | the vehicle's boot time (reboots, see [`crate::boot`]) | EXTRA3 (12) |
//!
//! Each is asked with COMMAND_LONG MAV_CMD_SET_MESSAGE_INTERVAL (param1 the id, param2 the
//! interval in µs) to the autopilot, one at a time (a COMMAND_ACK does not say which message it
//! answers), sent again every [`RESEND_S`] (wall) until a COMMAND_ACK comes; a refusal (DENIED,
//! UNSUPPORTED, FAILED) falls back to REQUEST_DATA_STREAM for the message's group at that rate.
//! All are asked when the vehicle is first heard and again after a reboot or a link loss (rates
//! reset at boot). The position reports are watched: a gap of more than [`SLOW_FACTOR`]
//! intervals between two reports, or [`SILENT_BEATS`] vehicle heartbeats (one a second of
//! vehicle time) without one, means someone turned them down on this link (a ground station
//! setting SRn_POSITION, say): they are asked for again.

// REQUEST_DATA_STREAM is deprecated in MAVLink, but ArduPilot honours it and MAVProxy and
// DroneKit send it.
#![allow(deprecated)]

use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::command_long;

use crate::ids::VEHICLE_COMP;

/// Seconds (wall) before an unanswered request is sent again.
pub const RESEND_S: f64 = 1.0;
/// A gap between position reports of more than this many intervals: asked for again.
pub const SLOW_FACTOR: f64 = 2.5;
/// Vehicle heartbeats without a position report before it is asked for again.
pub const SILENT_BEATS: u32 = 3;

/// One message the guidance wants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Want {
    pub id: u32,
    pub hz: f64,
    /// The MAV_DATA_STREAM group that carries it on ArduPilot.
    pub stream: MavDataStream,
}

/// The messages wanted, the position reports at `report_hz` first.
pub fn wants(report_hz: f64) -> Vec<Want> {
    vec![
        Want {
            id: 32,
            hz: report_hz,
            stream: MavDataStream::MAV_DATA_STREAM_POSITION,
        },
        Want {
            id: 87,
            hz: report_hz,
            stream: MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS,
        },
        Want {
            id: 42,
            hz: 1.0,
            stream: MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS,
        },
        Want {
            id: 2,
            hz: 1.0,
            stream: MavDataStream::MAV_DATA_STREAM_EXTRA3,
        },
    ]
}

/// What has been asked for and answered.
#[derive(Debug, Clone)]
pub struct Rates {
    sys: u8,
    wants: Vec<Want>,
    done: Vec<bool>,
    /// The request under way: which want, sent when (wall).
    inflight: Option<(usize, f64)>,
    /// The vehicle has been heard.
    heard: bool,
    last_report_s: Option<f64>,
    beats_since_report: u32,
    /// Requests sent (each resend counts).
    pub requests: u64,
}

impl Rates {
    /// For vehicle `sys`, position reports at `report_hz`.
    pub fn new(sys: u8, report_hz: f64) -> Self {
        let wants = wants(report_hz);
        Self {
            sys,
            done: vec![false; wants.len()],
            wants,
            inflight: None,
            heard: false,
            last_report_s: None,
            beats_since_report: 0,
            requests: 0,
        }
    }

    /// Asks for everything again (after a reboot or a link loss).
    pub fn reset(&mut self) {
        self.done.iter_mut().for_each(|d| *d = false);
        self.inflight = None;
        self.last_report_s = None;
        self.beats_since_report = 0;
    }

    fn request(&mut self, i: usize, now: f64, out: &mut Vec<MavMessage>) {
        let w = self.wants[i];
        self.inflight = Some((i, now));
        self.requests += 1;
        let interval_us = (1e6 / w.hz).round() as f32;
        out.push(command_long(
            (self.sys, VEHICLE_COMP),
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [w.id as f32, interval_us, 0.0, 0.0, 0.0, 0.0, 0.0],
        ));
    }

    /// Sends what is due (call a few times a second with the wall time).
    pub fn on_timer(&mut self, now: f64, out: &mut Vec<MavMessage>) {
        if !self.heard {
            return;
        }
        match self.inflight {
            Some((i, sent)) if now - sent >= RESEND_S => self.request(i, now, out),
            Some(_) => {}
            None => {
                if let Some(i) = self.done.iter().position(|d| !d) {
                    self.request(i, now, out);
                }
            }
        }
    }

    /// The vehicle's HEARTBEAT.
    pub fn on_heartbeat(&mut self, now: f64, out: &mut Vec<MavMessage>) {
        let first = !self.heard;
        self.heard = true;
        if first {
            self.on_timer(now, out);
            return;
        }
        self.beats_since_report += 1;
        if self.beats_since_report >= SILENT_BEATS {
            self.beats_since_report = 0;
            self.done[0] = false;
        }
    }

    /// A position report stamped `tau_s` (vehicle time).
    pub fn on_report(&mut self, tau_s: f64) {
        let interval = 1.0 / self.wants[0].hz;
        if self
            .last_report_s
            .is_some_and(|t| tau_s - t > SLOW_FACTOR * interval)
        {
            tracing::info!(
                gap_s = tau_s - self.last_report_s.unwrap_or(tau_s),
                "position reports slowed: asked again"
            );
            self.done[0] = false;
        }
        self.last_report_s = Some(tau_s);
        self.beats_since_report = 0;
    }

    /// COMMAND_ACK from the vehicle to this guidance.
    pub fn on_ack(&mut self, a: &COMMAND_ACK_DATA, now: f64, out: &mut Vec<MavMessage>) {
        if a.command != MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL {
            return;
        }
        let Some((i, _)) = self.inflight.take() else {
            return;
        };
        self.done[i] = true;
        if a.result != MavResult::MAV_RESULT_ACCEPTED {
            let w = self.wants[i];
            out.push(MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
                req_message_rate: w.hz.ceil() as u16,
                target_system: self.sys,
                target_component: VEHICLE_COMP,
                req_stream_id: w.stream,
                start_stop: 1,
            }));
        }
        self.on_timer(now, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ack(result: MavResult) -> COMMAND_ACK_DATA {
        COMMAND_ACK_DATA {
            command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            result,
            ..Default::default()
        }
    }

    fn asked(out: &[MavMessage]) -> Vec<(u32, f32)> {
        out.iter()
            .filter_map(|m| match m {
                MavMessage::COMMAND_LONG(c) => Some((c.param1 as u32, c.param2)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn one_at_a_time_until_answered_then_again_when_reports_slow() {
        let mut r = Rates::new(1, 5.0);
        let mut out = Vec::new();
        r.on_timer(0.0, &mut out);
        assert!(out.is_empty(), "nothing before the vehicle is heard");
        r.on_heartbeat(0.0, &mut out);
        assert_eq!(asked(&out), vec![(32, 200_000.0)]);
        out.clear();
        r.on_timer(0.5, &mut out);
        assert!(out.is_empty());
        r.on_timer(1.0, &mut out);
        assert_eq!(asked(&out), vec![(32, 200_000.0)], "resent after a second");
        out.clear();
        r.on_ack(&ack(MavResult::MAV_RESULT_ACCEPTED), 1.1, &mut out);
        assert_eq!(asked(&out), vec![(87, 200_000.0)]);
        out.clear();
        r.on_ack(&ack(MavResult::MAV_RESULT_DENIED), 1.2, &mut out);
        assert!(matches!(
            out[0],
            MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
                req_stream_id: MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS,
                req_message_rate: 5,
                ..
            })
        ));
        assert_eq!(asked(&out), vec![(42, 1_000_000.0)]);
        out.clear();
        r.on_ack(&ack(MavResult::MAV_RESULT_ACCEPTED), 1.3, &mut out);
        r.on_ack(&ack(MavResult::MAV_RESULT_ACCEPTED), 1.4, &mut out);
        out.clear();
        r.on_timer(10.0, &mut out);
        assert!(out.is_empty(), "all answered");
        // Reports every 0.2 s are fine; a 1 s gap is not.
        r.on_report(100.0);
        r.on_report(100.2);
        r.on_timer(11.0, &mut out);
        assert!(out.is_empty());
        r.on_report(101.2);
        r.on_timer(12.0, &mut out);
        assert_eq!(asked(&out), vec![(32, 200_000.0)]);
        r.on_ack(&ack(MavResult::MAV_RESULT_ACCEPTED), 12.1, &mut out);
        out.clear();
        // No report for three heartbeats: asked again.
        for _ in 0..3 {
            r.on_heartbeat(13.0, &mut out);
        }
        r.on_timer(13.0, &mut out);
        assert_eq!(asked(&out), vec![(32, 200_000.0)]);
    }
}

//! The vehicle as heard: its heartbeat (armed, mode; the link lost after [`VEHICLE_LOST_S`]
//! of wall time without one, restored by the next) and its clock (a position report more than
//! [`CLOCK_BACK_S`] of vehicle time older than the last means it rebooted).

use flowguide_mavlink::dialect::{MavMessage, MavModeFlag, MavSeverity, HEARTBEAT_DATA};
use flowguide_mavlink::out::statustext;

use crate::ids::MODE_GUIDED;
use crate::stats::GuidanceStats;

/// A position report this much (vehicle s) older than the last one means the vehicle's clock
/// went back: it rebooted (or a new vehicle took its place).
pub const CLOCK_BACK_S: f64 = 1.0;
/// Seconds (wall) without a vehicle HEARTBEAT before the guidance declares the link lost
/// (as a GCS failsafe would; the vehicle sends one a second of vehicle time).
pub const VEHICLE_LOST_S: f64 = 3.0;

/// What the guidance last heard from the vehicle.
#[derive(Debug, Default)]
pub struct Health {
    /// Wall time of the last HEARTBEAT.
    last_heartbeat: Option<f64>,
    /// The link counts as lost.
    lost: bool,
    /// Latest vehicle time heard (s).
    tau_s: f64,
    armed: bool,
    mode: Option<u32>,
}

/// The vehicle's clock went back from `from_s` to `to_s` (vehicle s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockWentBack {
    pub from_s: f64,
    pub to_s: f64,
}

impl ClockWentBack {
    /// The STATUSTEXT saying so.
    pub fn message(&self) -> MavMessage {
        statustext(
            MavSeverity::MAV_SEVERITY_WARNING,
            &format!(
                // What matters first: STATUSTEXT holds 50 bytes and the rest is cut.
                "re-synchronised: vehicle clock went back {:.1} -> {:.1} s",
                self.from_s, self.to_s
            ),
        )
    }
}

impl Health {
    /// A vehicle HEARTBEAT at wall time `now`: the STATUSTEXT if it ends a loss.
    pub fn on_heartbeat(&mut self, h: &HEARTBEAT_DATA, now: f64) -> Option<MavMessage> {
        let restored = self.lost.then(|| {
            self.lost = false;
            let gap = now - self.last_heartbeat.unwrap_or(now);
            tracing::info!(gap_s = gap, "vehicle link restored");
            statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("vehicle link restored after {gap:.1} s"),
            )
        });
        self.last_heartbeat = Some(now);
        self.armed = h
            .base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
        self.mode = Some(h.custom_mode);
        restored
    }

    /// The heartbeat watch at wall time `now`: the STATUSTEXT if the link is now lost.
    pub fn on_timer(&mut self, now: f64, stats: &mut GuidanceStats) -> Option<MavMessage> {
        let t = self.last_heartbeat?;
        if self.lost || now - t <= VEHICLE_LOST_S {
            return None;
        }
        self.lost = true;
        stats.link_losses += 1;
        tracing::warn!(silent_s = now - t, "vehicle heartbeat lost");
        // Likely lost too, but sent: a GCS on another path may hear it.
        Some(statustext(
            MavSeverity::MAV_SEVERITY_WARNING,
            "vehicle heartbeat lost: guidance waits",
        ))
    }

    /// A position report at vehicle time `tau` (s): whether the clock went back.
    pub fn on_report(&mut self, tau: f64, stats: &mut GuidanceStats) -> Option<ClockWentBack> {
        let back = (tau + CLOCK_BACK_S < self.tau_s).then(|| {
            stats.clock_resets += 1;
            tracing::warn!(from = self.tau_s, to = tau, "vehicle clock went back");
            ClockWentBack {
                from_s: self.tau_s,
                to_s: tau,
            }
        });
        self.tau_s = tau;
        back
    }

    /// Forgets the vehicle's clock (after a reboot, by whatever sign): the next report starts
    /// it again, and is not taken for another reboot.
    pub fn forget_clock(&mut self) {
        self.tau_s = 0.0;
    }

    /// Latest vehicle time heard (s).
    pub fn tau_s(&self) -> f64 {
        self.tau_s
    }

    /// Armed, as of the last heartbeat.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Whether the link counts as lost (no heartbeat for [`VEHICLE_LOST_S`]).
    pub fn lost(&self) -> bool {
        self.lost
    }

    /// Whether a heartbeat has been heard.
    pub fn heard(&self) -> bool {
        self.last_heartbeat.is_some()
    }

    /// The mode (Rover number), as of the last heartbeat.
    pub fn mode(&self) -> Option<u32> {
        self.mode
    }

    /// In GUIDED, as of the last heartbeat.
    pub fn guided(&self) -> bool {
        self.mode == Some(MODE_GUIDED)
    }
}

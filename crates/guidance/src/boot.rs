//! Which boot of the vehicle the guidance is hearing.
//!
//! A reboot makes every vehicle-time mark the guidance holds (its step schedule, setpoint,
//! loiter arrival, the current item and the stream rates it asked for) belong to a life that is
//! over. Three signs, any one enough:
//!
//! * **The boot instant moved**: SYSTEM_TIME carries the vehicle's Unix time and its
//!   `time_boot_ms`; their difference is the Unix time of its boot. It moving by more than
//!   [`BOOT_MOVED_US`] is a new boot, however far the new boot's clock has run (the case a
//!   clock going back cannot see: heard only after the new clock passed the old one). Each
//!   SYSTEM_TIME updates the instant, so slow drift between the two clocks is followed. A
//!   `time_unix_usec` of 0 (an autopilot without a time source) says nothing.
//! * **The clock went back**: a position report more than `CLOCK_BACK_S` older than the last.
//! * **The link was lost** (no HEARTBEAT for `VEHICLE_LOST_S` of wall time): whatever happened
//!   meanwhile, the guidance re-synchronises when the link comes back.

use flowguide_mavlink::dialect::SYSTEM_TIME_DATA;

/// A boot instant moved by more than this (µs) is a new boot.
pub const BOOT_MOVED_US: u64 = 100_000;

/// The boot instant last heard.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Boot {
    boot_unix_us: Option<u64>,
}

impl Boot {
    /// SYSTEM_TIME from the vehicle: true if it comes from a new boot.
    pub fn on_system_time(&mut self, s: &SYSTEM_TIME_DATA) -> bool {
        if s.time_unix_usec == 0 {
            return false;
        }
        let boot = s
            .time_unix_usec
            .saturating_sub(s.time_boot_ms as u64 * 1000);
        let moved = self
            .boot_unix_us
            .is_some_and(|b| b.abs_diff(boot) > BOOT_MOVED_US);
        self.boot_unix_us = Some(boot);
        moved
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn st(unix_us: u64, boot_ms: u32) -> SYSTEM_TIME_DATA {
        SYSTEM_TIME_DATA {
            time_unix_usec: unix_us,
            time_boot_ms: boot_ms,
        }
    }

    #[test]
    fn a_new_boot_instant_is_a_reboot_drift_and_no_clock_are_not() {
        let mut b = Boot::default();
        let t0 = 1_700_000_000_000_000;
        assert!(!b.on_system_time(&st(t0 + 5_000_000, 5_000)));
        // A millisecond of drift a sample is followed.
        assert!(!b.on_system_time(&st(t0 + 6_001_000, 6_000)));
        assert!(!b.on_system_time(&st(t0 + 7_002_000, 7_000)));
        // Booted again 30 s later; heard when its clock is past the old one.
        assert!(b.on_system_time(&st(t0 + 30_000_000 + 9_000_000, 9_000)));
        assert!(!b.on_system_time(&st(t0 + 30_000_000 + 10_000_000, 10_000)));
        assert!(!b.on_system_time(&st(0, 11_000)));
    }
}

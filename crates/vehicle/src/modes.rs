//! The vehicle's modes: ArduPilot Rover's numbers (HEARTBEAT.custom_mode), names (as pymavlink,
//! MAVProxy and DroneKit print them) and HEARTBEAT base_mode flags.
//!
//! | mode | number | what the boat does |
//! |---|---|---|
//! | MANUAL | 0 | no thrust (no pilot): it drifts |
//! | HOLD | 4 | no thrust: it drifts |
//! | LOITER | 5 | keeps station where it entered the mode |
//! | AUTO | 10 | flies the stored mission itself ([`crate::nav`]), ignoring the current |
//! | RTL | 11 | goes home, then keeps station there |
//! | GUIDED | 15 | follows velocity setpoints or drives to position targets |
//!
//! base_mode = CUSTOM_MODE_ENABLED, + MANUAL_INPUT_ENABLED in MANUAL, + GUIDED_ENABLED in the
//! autopilot modes (LOITER, AUTO, RTL, GUIDED), + SAFETY_ARMED when armed (so HOLD disarmed is
//! 1, AUTO armed 137, MANUAL disarmed 65, as ArduPilot).

use flowguide_mavlink::dialect::MavModeFlag;

/// A mode the vehicle has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Manual,
    Hold,
    Loiter,
    Auto,
    Rtl,
    Guided,
}

impl Mode {
    /// Every mode.
    pub const ALL: [Mode; 6] = [
        Mode::Manual,
        Mode::Hold,
        Mode::Loiter,
        Mode::Auto,
        Mode::Rtl,
        Mode::Guided,
    ];

    /// ArduPilot Rover's number.
    pub fn number(self) -> u32 {
        match self {
            Mode::Manual => 0,
            Mode::Hold => 4,
            Mode::Loiter => 5,
            Mode::Auto => 10,
            Mode::Rtl => 11,
            Mode::Guided => 15,
        }
    }

    /// The mode numbered `n`, if the vehicle has it.
    pub fn from_number(n: u32) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.number() == n)
    }

    /// The name, as pymavlink prints it.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Manual => "MANUAL",
            Mode::Hold => "HOLD",
            Mode::Loiter => "LOITER",
            Mode::Auto => "AUTO",
            Mode::Rtl => "RTL",
            Mode::Guided => "GUIDED",
        }
    }

    /// Whether the autopilot steers in this mode.
    pub fn is_autopilot(self) -> bool {
        matches!(self, Mode::Loiter | Mode::Auto | Mode::Rtl | Mode::Guided)
    }

    /// HEARTBEAT base_mode in this mode.
    pub fn base_mode(self, armed: bool) -> MavModeFlag {
        let mut b = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if self == Mode::Manual {
            b |= MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
        }
        if self.is_autopilot() {
            b |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
        }
        if armed {
            b |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_base_modes_are_ardupilots() {
        for m in Mode::ALL {
            assert_eq!(Mode::from_number(m.number()), Some(m));
        }
        assert_eq!(Mode::from_number(7), None);
        assert_eq!(Mode::Hold.base_mode(false).bits(), 1);
        assert_eq!(Mode::Auto.base_mode(true).bits(), 137);
        assert_eq!(Mode::Manual.base_mode(false).bits(), 65);
        assert_eq!(Mode::Guided.base_mode(true).bits(), 137);
    }
}

//! Velocity setpoints (SET_POSITION_TARGET_LOCAL_NED): which `type_mask` bits say "velocity
//! only", and whether a position target gives a position. Bit set = field ignored (MAVLink POSITION_TARGET_TYPEMASK): bits 0-2 position, 3-5
//! velocity, 6-8 acceleration, 9 force, 10 yaw, 11 yaw rate.

/// Position (0x007) and acceleration (0x1C0) ignored: the bits a velocity-only setpoint sets.
pub const IGNORE_POSITION_AND_ACCELERATION: u16 = 0x01C7;
/// The velocity bits, clear in a velocity setpoint.
pub const VELOCITY_BITS: u16 = 0x0038;
/// The position bits (x, y, z): all clear when a target gives a position.
pub const POSITION_BITS: u16 = 0x0007;
/// What the guidance sends: velocity only, yaw and yaw rate ignored too.
pub const VELOCITY_ONLY: u16 = IGNORE_POSITION_AND_ACCELERATION | 0x0C00;

/// Whether `mask` commands a velocity and nothing else that the vehicle would have to follow.
pub fn is_velocity_only(mask: u16) -> bool {
    mask & IGNORE_POSITION_AND_ACCELERATION == IGNORE_POSITION_AND_ACCELERATION
        && mask & VELOCITY_BITS == 0
}

/// Whether a position target with `mask` gives a position (none of its position bits set).
pub fn gives_position(mask: u16) -> bool {
    mask & POSITION_BITS == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks() {
        assert_eq!(VELOCITY_ONLY, 0x0DC7);
        assert!(is_velocity_only(VELOCITY_ONLY));
        assert!(is_velocity_only(IGNORE_POSITION_AND_ACCELERATION));
        assert!(!is_velocity_only(0x0DC7 & !0x0001)); // a position bit cleared
        assert!(!is_velocity_only(0x0DC7 | 0x0008)); // a velocity bit set
    }
}

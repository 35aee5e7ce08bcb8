//! Dialect enum values from their wire numbers: a stored or received number back to the
//! dialect's enum, `None` if the dialect does not know it.

use num_traits::FromPrimitive;

use crate::dialect::{MavCmd, MavFrame};

/// The command numbered `n` (MAV_CMD).
pub fn command(n: u16) -> Option<MavCmd> {
    MavCmd::from_u16(n)
}

/// The frame numbered `n` (MAV_FRAME).
pub fn frame(n: u8) -> Option<MavFrame> {
    MavFrame::from_u8(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_unknowns() {
        assert_eq!(command(16), Some(MavCmd::MAV_CMD_NAV_WAYPOINT));
        assert_eq!(
            command(MavCmd::MAV_CMD_DO_CHANGE_SPEED as u16),
            Some(MavCmd::MAV_CMD_DO_CHANGE_SPEED)
        );
        assert_eq!(command(1), None);
        assert_eq!(frame(1), Some(MavFrame::MAV_FRAME_LOCAL_NED));
        assert_eq!(frame(200), None);
    }
}

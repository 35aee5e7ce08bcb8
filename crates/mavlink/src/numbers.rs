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

/// Whether `frame` gives x / y as latitude / longitude (degrees x 1e7 in the *_INT messages).
// The *_INT frame names are deprecated synonyms that GCSs still send.
#[allow(deprecated)]
pub fn is_global(frame: MavFrame) -> bool {
    matches!(
        frame,
        MavFrame::MAV_FRAME_GLOBAL
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_INT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    )
}

/// A latitude / longitude (degrees x 1e7) that ArduPilot's `check_latlng` accepts.
pub fn valid_lat_e7(lat_e7: i32) -> bool {
    lat_e7.unsigned_abs() <= 900_000_000
}

/// See [`valid_lat_e7`].
pub fn valid_lon_e7(lon_e7: i32) -> bool {
    lon_e7.unsigned_abs() <= 1_800_000_000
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

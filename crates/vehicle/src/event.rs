//! What happens while the vehicle flies, for the autopilot to tell every link about.

use flowguide_core::frames::Ned;
use flowguide_mavlink::dialect::MavSeverity;

/// Something every ground station (and the companion) should hear of.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// MISSION_ITEM_REACHED of this item (0 for a GUIDED target or home in RTL).
    Reached(u16),
    /// The current mission item or the mission's state changed (MISSION_CURRENT).
    Current,
    /// A STATUSTEXT.
    Text(MavSeverity, String),
    /// A velocity setpoint went unrenewed past GUID_TIMEOUT and the thrust stopped.
    SetpointTimeout,
    /// Home moved (HOME_POSITION and GPS_GLOBAL_ORIGIN to every link).
    Home,
    /// A new position target in a guided mode, this point (LOCAL_NED m): its
    /// POSITION_TARGET_GLOBAL_INT to every link at once, so that a companion streaming
    /// setpoints hears of it even when its next setpoint replaces it before the report is due.
    Target(Ned),
}

impl Event {
    pub fn info(text: impl Into<String>) -> Self {
        Event::Text(MavSeverity::MAV_SEVERITY_INFO, text.into())
    }

    pub fn warning(text: impl Into<String>) -> Self {
        Event::Text(MavSeverity::MAV_SEVERITY_WARNING, text.into())
    }
}

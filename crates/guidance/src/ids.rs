//! Who is who on the guidance's link: the vehicle it serves, this component, and the vehicle
//! mode it steers in.

/// The vehicle this guidance serves unless told otherwise ([`crate::Guidance::for_vehicle`]).
pub const VEHICLE_SYS: u8 = 1;
/// The vehicle's autopilot component.
pub const VEHICLE_COMP: u8 = 1;
/// This guidance's component id (MAV_COMP_ID_ONBOARD_COMPUTER).
pub const GUIDANCE_COMP: u8 = 191;
/// ArduPilot Rover's GUIDED mode number.
pub const MODE_GUIDED: u32 = 15;
/// ArduPilot Rover's AUTO mode number.
pub const MODE_AUTO: u32 = 10;

//! The vehicle's settings (`[vehicle]`), and everything it runs on ([`VehicleConfig`]: its
//! settings, the model frame, the thrust limit, where it boots). They are defined in
//! `flowguide-vehicle-settings`, which has no I/O, so that the config file's crate composes
//! them without compiling the vehicle; this module re-exports them.

pub use flowguide_vehicle_settings::{
    MissionDone, SigningSettings, VehicleConfig, VehicleSettings,
};

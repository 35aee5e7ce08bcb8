//! # flowguide-guidance
//!
//! The guidance process (`flowguide guide`): the companion computer that runs the MPC against
//! a vehicle over MAVLink.
//!
//! | module | what it does |
//! |---|---|
//! | [`config`] | its settings (`[guidance]`, signing) and what it runs on (MPC, frames) |
//! | [`guidance`] | the state machine: frames in, messages out, the MPC in between (no I/O) |
//! | [`mirror`] | the vehicle's mission, downloaded from the autopilot and flown in GUIDED |
//! | [`targets`] | goals from the vehicle's position targets: a ground station's goto, NAV_GUIDED_ENABLE's point |
//! | [`rates`] | the telemetry rates it asks for on its own link |
//! | [`boot`] | which boot of the vehicle it hears (reboots) |
//! | [`mission`] | its own mission (component 191): items, their frames and their execution |
//! | [`params`] | the parameter table over the MPC settings and the frames |
//! | [`store`] | parameters and mission persisted in a state directory |
//! | [`run`] | the async loop over one UDP link to the vehicle |

pub mod boot;
pub mod config;
pub mod guidance;
pub mod mirror;
pub mod mission;
pub mod params;
pub mod rates;
pub mod run;
pub mod store;
pub mod targets;

pub use config::{GuidanceConfig, GuidanceSettings, SigningSettings};
pub use guidance::{Guidance, GuidanceStats};
pub use run::{run, NodeError, RunReport, Signing, SigningReport};

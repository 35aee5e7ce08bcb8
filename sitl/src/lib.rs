//! # flowguide-sitl
//!
//! The bundled software-in-the-loop vehicle for flowguide, and a one-command mission runner.
//!
//! | module | what it does |
//! |---|---|
//! | [`vehicle`] | physics (flow + commanded velocity, RK4, fixed step), modes, arming, setpoints (pure) |
//! | [`node`] | the vehicle's MAVLink side: links, routing, commands, telemetry, vehicle clock |
//! | [`faults`] | loss, latency, jitter and silent windows injected on the companion link (pure) |
//! | [`args`] | what the binaries parse alike (config with speedup, GCS links) |
//! | [`mission_run`] | vehicle + guidance + a ground-station role in one process: a whole mission |
//!
//! The vehicle identifies like an ArduPilot Rover boat (system 1, component 1) so pymavlink,
//! MAVProxy and QGroundControl name its modes: MANUAL 0, HOLD 4, GUIDED 15.

pub mod args;
pub mod faults;
pub mod mission_run;
pub mod node;
pub mod vehicle;

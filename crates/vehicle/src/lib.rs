//! # flowguide-vehicle
//!
//! The simulated vehicle of flowguide's SITL: an ArduPilot-Rover-like surface boat that drifts
//! in the current plus its thrust, and speaks MAVLink as ArduPilot Rover does: it keeps the
//! mission, flies it in AUTO by itself, drives to GUIDED targets or follows a companion's
//! setpoints, and streams telemetry per link.
//!
//! | module | what it does |
//! |---|---|
//! | [`config`] | its settings (`[vehicle]`) and what it runs on (frames, thrust limit, start), from `flowguide-vehicle-settings` |
//! | [`physics`] | the boat: flow + thrust by the core's RK4 at a fixed step (pure) |
//! | [`modes`] | Rover's modes: numbers, names, HEARTBEAT flags |
//! | [`nav`] | the autopilot's own navigation: straight to a point, arrival, station-keeping (NED, pure) |
//! | [`guided`] | GUIDED's targets: velocity setpoints with their timeout, position targets |
//! | [`auto`] | AUTO: the stored mission flown item by item |
//! | [`params`] | the vehicle's parameters (WP_SPEED, WP_RADIUS, SRn_, ...) |
//! | [`streams`] | per-link telemetry rates (SRn_ groups, SET_MESSAGE_INTERVAL) |
//! | [`event`] | what happens in flight that every link hears of |
//! | [`state`] | the vehicle without its MAVLink: mode, arming, mission, targets; one physics step |
//! | [`sensing`] | the position fixes the reports carry: noise, and gaps between fixes (pure) |
//! | [`telemetry`] | what each message holds |
//! | [`commands`] | COMMAND_LONG / COMMAND_INT |
//! | [`outbox`] | where outgoing messages go (a link, several, all) |
//! | [`autopilot`] | the MAVLink side, sans-I/O: frames and time in, messages per link out |
//! | [`store`] | the mission persisted in the state directory |
//! | [`signing`] | MAVLink 2 signing on every link: the key, SETUP_SIGNING, refusals per link |
//! | [`runner`] | sockets, routing, the clock, faults, the tlog around the autopilot |
//! | [`faults`] | loss, latency, jitter and silent windows injected on the companion link (pure) |
//!
//! The vehicle identifies like an ArduPilot Rover boat (system 1, component 1) so pymavlink,
//! MAVProxy, DroneKit, MAVSDK and QGroundControl name its modes: MANUAL 0, HOLD 4, LOITER 5,
//! AUTO 10, RTL 11, GUIDED 15.

pub mod auto;
pub mod autopilot;
pub mod commands;
pub mod config;
pub mod event;
pub mod faults;
pub mod guided;
pub mod modes;
pub mod nav;
pub mod outbox;
pub mod params;
pub mod physics;
pub mod runner;
pub mod sensing;
pub mod signing;
pub mod state;
pub mod store;
pub mod streams;
pub mod telemetry;

pub use config::{VehicleConfig, VehicleSettings};
pub use runner::{run, Links, RunOptions, VehicleReport};

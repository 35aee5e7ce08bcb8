//! # flowguide-guidance
//!
//! The guidance process (`flowguide guide`): the companion computer that runs the MPC against
//! a vehicle over MAVLink. The state machine ([`Guidance`]) does no I/O: each handler returns
//! its [`Effect`]s (messages to send, state to persist, solves to run), and a runner performs
//! them ([`run()`] over UDP, [`Inline`] on the caller's thread).
//!
//! | module | what it does |
//! |---|---|
//! | [`config`] | its settings (`[guidance]`, signing) and what it runs on (MPC, frames), from `flowguide-guidance-settings` |
//! | [`ids`] | the vehicle's and this component's MAVLink ids, the GUIDED mode number |
//! | [`guidance`] | the state machine's state, and the supervision on each position report |
//! | [`dispatch`] | who a received frame is for, and which job handles it ([`Guidance::on_frame`]) |
//! | [`authorize`] | who may do what: the allow-lists of reads and writes, default deny |
//! | [`reports`] | the vehicle's other reports and replies: to the mirror, the targets, the rates, the boot watch |
//! | [`mirror`] | the vehicle's mission, downloaded from the autopilot and flown in GUIDED |
//! | [`targets`] | goals from the vehicle's position targets: a ground station's goto, NAV_GUIDED_ENABLE's point |
//! | [`rates`] | the telemetry rates it asks for on its own link |
//! | [`boot`] | which boot of the vehicle it hears (reboots by the boot instant) |
//! | [`params`] | the parameter table over the MPC settings, the frames and the guidance's settings |
//! | [`command`] | the commands it owns: MISSION_START, DO_REPOSITION |
//! | [`mission`] | its own mission (component 191): `flowguide-mission`'s items and protocol server, the commands it flies, their progress, set current |
//! | [`schedule`] | the MPC step schedule: due steps, deadlines, solve jobs, the setpoint |
//! | [`correct`] | the on-line correction of the forecast from each position report |
//! | [`tables`] | the terminal cost-to-go's value tables, one per goal, asked of the runner |
//! | [`pace`] | its own schedule when position reports come slowly: the vehicle's clock between reports, predicted states |
//! | [`health`] | the vehicle as heard: heartbeat loss, armed / mode, reboots (clock going back) |
//! | [`phase`] | idle (and why) or streaming |
//! | [`stats`] | the counters a run reports |
//! | [`effect`] | what the machine asks of its runner |
//! | [`saved`] | its own mission as persisted: the items' wire fields and the progress |
//! | [`store`] | parameters, mission and signing state persisted in a state directory |
//! | [`run`](mod@run) | the async runner over one UDP link to the vehicle |
//! | [`inline`] | the synchronous runner (tests, simple loops) |

pub mod authorize;
pub mod boot;
pub mod command;
pub mod config;
pub mod correct;
pub mod dispatch;
pub mod effect;
pub mod guidance;
pub mod health;
pub mod ids;
pub mod inline;
pub mod mirror;
pub mod mission;
pub mod pace;
pub mod params;
pub mod phase;
pub mod rates;
pub mod reports;
pub mod run;
pub mod saved;
pub mod schedule;
pub mod stats;
pub mod store;
pub mod tables;
pub mod targets;

pub use config::{GuidanceConfig, GuidanceSettings, SigningSettings};
pub use effect::{Effect, StateChange};
pub use guidance::Guidance;
pub use inline::Inline;
pub use run::{run, NodeError, RunReport, Signing, SigningReport};
pub use stats::GuidanceStats;

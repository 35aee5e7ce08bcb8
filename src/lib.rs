//! # flowguide
//!
//! Energy-optimal guidance of a weak vehicle (thrust below the current's speed) through a
//! strong, unsteady current by nonlinear model predictive control, after Krishna, Song &
//! Brunton, "Finite-Horizon, Energy-Optimal Trajectories in Unsteady Flows".
//!
//! ## Map of the crate
//!
//! The numerical core is synchronous and pure: it takes time and state explicitly, reads no
//! clock, does no I/O.
//!
//! | module | what it does |
//! |---|---|
//! | [`flow`] | current models: `FlowField` (velocity, Jacobian, Hessian), `DoubleGyre` |
//! | [`dynamics`] | RK4 discrete dynamics `x+ = Phi(x, u, t)` and its exact derivatives |
//! | [`mpc`] | the MPC problem, SQP / RTI on Clarabel, the receding-horizon controller |
//! | [`sim`] | the offline closed loop and its metrics |
//! | [`sweep`] | parameter sweeps: axes over a base config, one closed-loop run and one row per point |
//! | [`analysis`] | the seed's studies: Pareto fronts, bifurcations, orbits and spectra, LCS alignment, histograms |
//! | [`ftle`] | flow maps of drifter grids and finite-time Lyapunov exponent fields |
//! | [`compose`] | FTLE time series by composition of short flow maps |
//! | [`ridges`] | FTLE ridges (repelling / attracting LCS) as polylines |
//! | [`along`] | FTLE sampled along a trajectory, and its ridge crossings |
//! | [`config`] | the TOML configuration, validated, with the paper's defaults |
//! | [`frames`] | the one conversion between the model frame and LOCAL_NED / lat-lon / vehicle time |
//!
//! The edges (files, clocks, terminals, sockets):
//!
//! | module | what it does |
//! |---|---|
//! | [`cli`] | `flowguide simulate / sweep / analyze / plot / ftle / ftle-along / guide`: flags, JSON / CSV / `.npy`, PNG / GIF figures |
//! | [`link`] | MAVLink: frame codec, `udpin:` / `udpout:` links, routing, `.tlog` |
//! | [`node`] | the guidance (companion computer, component 191): MPC, missions, parameters over MAVLink |
//! | [`fsio`], [`wallclock`] | atomic file writes; the process clock |
//!
//! The bundled SITL vehicle and the one-command mission runner are the `flowguide-sitl` crate
//! (`sitl/`), which depends on this one.
//!
//! ## One MPC step
//!
//! ```
//! use flowguide::config::Config;
//! use flowguide::mpc::{Controller, NoClock, PlanStatus};
//!
//! let cfg = Config::default(); // the seed paper's case
//! let mut ctl = Controller::new(&cfg.mpc, cfg.scenario.goal);
//! let plan = ctl.plan(&cfg.flow, [1.2, 0.6], 0.0, &NoClock);
//! assert_eq!(plan.status, PlanStatus::Converged);
//! let u = plan.first_control(); // apply for one dt, then plan again
//! assert!(u[0].abs() <= cfg.mpc.umax && u[1].abs() <= cfg.mpc.umax);
//! ```
//!
//! ## Frames
//!
//! Model frame: `x` = east, `y` = north, dimensionless model lengths and times; the double
//! gyre's domain is `[0, 2] x [0, 1]`. The MAVLink edge (LOCAL_NED, metres, seconds) converts in
//! one place; see `docs/frames.md`.

// Index loops over small fixed-size matrices read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod along;
pub mod analysis;
pub mod cli;
pub mod compose;
pub mod config;
pub mod dynamics;
pub mod flow;
pub mod frames;
pub mod fsio;
pub mod ftle;
pub mod link;
pub mod mpc;
pub mod node;
pub mod ridges;
pub mod sim;
pub mod sweep;
pub mod wallclock;

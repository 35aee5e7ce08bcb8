//! # flowguide-core
//!
//! The numerical core of flowguide: energy-optimal guidance of a weak vehicle (thrust below
//! the current's speed) through a strong, unsteady current by nonlinear model predictive
//! control, after Krishna, Song & Brunton, "Finite-Horizon, Energy-Optimal Trajectories in
//! Unsteady Flows".
//!
//! Synchronous and pure: it takes time and state explicitly, reads no clock, opens no file and
//! no socket. Its dependencies are nalgebra, clarabel, serde, rayon, thiserror and tracing
//! (`tests/core_dependencies.rs` in the workspace checks it).
//!
//! ## Map of the crate
//!
//! | module | what it does |
//! |---|---|
//! | [`validate`] | `InvalidField` and the range checks every layer's settings use (a leaf) |
//! | [`flow`] | current models behind one seam: `FlowField` (velocity, Jacobian, Hessian), `Flow` (the kinds), `DoubleGyre` |
//! | [`integrate`] | the one RK4 integrator (values, jets, drifter batches) |
//! | [`catmull_rom`] | the Catmull-Rom cubic weights the gridded current and the composed flow maps interpolate with |
//! | [`dynamics`] | the discrete vehicle dynamics `x+ = Phi(x, u, t)` and its exact derivatives |
//! | [`mpc`] | the MPC problem, SQP / RTI with an active-set Riccati QP path and Clarabel, the receding-horizon controller, the terminal cost-to-go (a value function of a periodic flow) |
//! | [`metrics`] | the one metrics function of a trajectory (state error, energy, costs) |
//! | [`optimum`] | the whole-mission optimum: the open-loop optimal control of a whole scenario, from several starts |
//! | [`sim`] | the offline closed loop and the scenario it runs, with the truth apart from the forecast |
//! | [`estimate`] | the on-line correction of the forecast from the vehicle's own fixes: bias, Kalman filter, phase fit, error field, and the guard that chooses |
//! | [`lcs`] | FTLE fields, their composed time series, ridges, FTLE along a trajectory |
//! | [`analysis`] | the seed's studies: Pareto fronts, bifurcations, orbits and spectra, LCS alignment, histograms, sweep rows |
//! | [`frames`] | the one conversion between the model frame and LOCAL_NED / lat-lon / vehicle time |
//! | [`random`] | the seeded generator behind every random choice |
//! | [`sensing`] | position fixes with noise and at intervals, as a vehicle gets them |
//! | [`tagged`] | tables tagged by a `kind` with a default (the flow kinds) |
//!
//! ## One MPC step
//!
//! ```
//! use flowguide_core::flow::Flow;
//! use flowguide_core::mpc::{Controller, MpcSettings, NoClock, PlanStatus};
//!
//! let flow = Flow::default(); // the seed paper's double gyre
//! let mpc = MpcSettings::default(); // T_H = 4, dt = 0.1, R/Q = 2, |u_i| <= 0.1
//! let mut ctl = Controller::new(&mpc, [0.5, 0.5]);
//! let plan = ctl.plan(&flow, [1.2, 0.6], 0.0, &NoClock);
//! assert_eq!(plan.status, PlanStatus::Converged);
//! let u = plan.first_control(); // apply for one dt, then plan again
//! assert!(u[0].abs() <= mpc.umax && u[1].abs() <= mpc.umax);
//! ```
//!
//! ## Frames
//!
//! Model frame: `x` = east, `y` = north, dimensionless model lengths and times; the double
//! gyre's domain is `[0, 2] x [0, 1]`. The MAVLink edge (LOCAL_NED, metres, seconds) converts
//! through [`frames`] only; see `docs/frames.md`.

// Index loops over small fixed-size matrices read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod catmull_rom;
pub mod dynamics;
pub mod estimate;
pub mod flow;
pub mod frames;
pub mod integrate;
pub mod lcs;
pub mod metrics;
pub mod mpc;
pub mod optimum;
pub mod random;
pub mod sensing;
pub mod sim;
pub mod tagged;
pub mod validate;

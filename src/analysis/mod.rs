//! Analysis of closed-loop runs and sweeps: the seed paper's studies as pure functions.
//!
//! Everything here takes finished data (step records, sweep rows, crossing times) and returns
//! numbers; nothing reads files or clocks. Units are model units throughout (lengths in domain
//! units, times in model time, energy `|u|^2` per unit time, frequencies in cycles per model
//! time unit). Frame: model `x` = east, `y` = north.
//!
//! | module | what it answers |
//! |---|---|
//! | [`pareto`] | the non-dominated set of (state error, energy) and its break point (knee) |
//! | [`bifurcation`] | jumps of `j_total` along a parameter, with the trajectory classes either side |
//! | [`trajectory`] | how a run reaches the goal: turns around the right gyre, time to reach |
//! | [`orbit`] | the settled orbit around the goal: period, radius, locking, energy spectrum |
//! | [`lcs`] | energy spikes against repelling-ridge crossings, with a shifted-time baseline |
//! | [`histogram`] | distributions of thrust against flow (magnitude, heading, components) |
//! | [`study`] | a sweep's rows as fronts, bifurcations along R/Q and T_H, horizon scores |

pub mod bifurcation;
pub mod histogram;
pub mod lcs;
pub mod orbit;
pub mod pareto;
pub mod study;
pub mod trajectory;

use serde::{Deserialize, Serialize};

use crate::sim::StepRecord;

/// Per-run features written into every sweep row: enough to classify and compare runs
/// without keeping their trajectories.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFeatures {
    pub approach: trajectory::Approach,
    pub orbit: orbit::Orbit,
}

/// The features of one run towards `goal` in a gyre of angular frequency `omega`.
pub fn features(records: &[StepRecord], goal: [f64; 2], omega: f64) -> RunFeatures {
    RunFeatures {
        approach: trajectory::approach(records, goal, &trajectory::ApproachSettings::default()),
        orbit: orbit::orbit(records, goal, omega, &orbit::OrbitSettings::default()),
    }
}

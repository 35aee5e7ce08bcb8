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
//! | [`station`] | the settled orbit against the points where repelling and attracting ridges cross |
//! | [`split`] | two diverging runs: the ridges that lie between them after they part |
//! | [`histogram`] | distributions of thrust against flow (magnitude, heading, components) |
//! | [`row`] | one sweep row: swept values, summary and features, or the point's error |
//! | [`study`] | a sweep's rows as fronts, bifurcations along R/Q and T_H, horizon scores |

pub mod bifurcation;
pub mod histogram;
pub mod lcs;
pub mod orbit;
pub mod pareto;
pub mod row;
pub mod split;
pub mod station;
pub mod study;
pub mod trajectory;

use serde::{Deserialize, Serialize};

use crate::flow::FlowField;
use crate::sim::StepRecord;

/// The median of `v` (NaN if empty).
pub(crate) fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        crate::sim::Spread::of(v).median
    }
}

/// Per-run features written into every sweep row: enough to classify and compare runs
/// without keeping their trajectories.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFeatures {
    pub approach: trajectory::Approach,
    pub orbit: orbit::Orbit,
    pub thrust: histogram::ThrustUse,
}

/// The features of one run towards `goal` in `flow` (its forcing frequency and eddy centre,
/// where it has them) with thrust bound `umax`.
pub fn features<F: FlowField + ?Sized>(
    records: &[StepRecord],
    goal: [f64; 2],
    flow: &F,
    umax: f64,
) -> RunFeatures {
    let approach = trajectory::ApproachSettings {
        centre: flow.eddy_centre(),
        ..Default::default()
    };
    RunFeatures {
        approach: trajectory::approach(records, goal, &approach),
        orbit: orbit::orbit(
            records,
            goal,
            flow.forcing_omega(),
            &orbit::OrbitSettings::default(),
        ),
        thrust: histogram::thrust_use(records, umax),
    }
}

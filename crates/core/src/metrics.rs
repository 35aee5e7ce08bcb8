//! The metrics of a trajectory: the one place a run's costs are summed.
//!
//! Over the `M` steps of a trajectory (model units; `x_m` is the state where the thrust `u_m`
//! is applied, `g_m` the goal in force then, `e_m` the thrust's energy over the step, which is
//! `dt |u_m|^2` for a thrust held over the step):
//!
//! ```text
//! state_error = dt sum_m |x_m - g_m|^2      energy = sum_m e_m
//! j_state = Q state_error   j_control = R energy   j_total = j_state + j_control
//! final_error = |x_M - g_M|
//! ```
//!
//! Beside them, [`Metrics::authors`]: the same sums over magnitudes, as the seed's code
//! accumulates them (`double_sweep.py`, `mpc_bundle_rq.py`: `|x - g|` and `|u|` per step;
//! `read_d_sweep.py` and `read_slide_rq.py`, Fig. 2's cost panel, plot them times `dt`),
//! although the seed paper's captions say squared:
//!
//! ```text
//! state_error = dt sum_m |x_m - g_m|        energy = dt sum_m |u_m|
//! j_state = Q state_error   j_control = R energy   j_total = j_state + j_control
//! ```
//!
//! `dt`, `Q` and `R = (R/Q) Q` are the MPC's ([`MpcSettings`]). The sums run in step order, so
//! the same samples give bitwise the same metrics. `flowguide simulate` (and so every sweep
//! point) and the SITL mission's score (whose `e_m` comes from the vehicle's own energy
//! integral) use it.

use serde::{Deserialize, Serialize};

use crate::flow::Vec2;
use crate::mpc::MpcSettings;

/// One step of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The state `x_m` where the step's thrust is applied.
    pub x: Vec2,
    /// The goal `g_m` in force.
    pub goal: Vec2,
    /// The thrust `u_m` commanded for the step.
    pub u: Vec2,
    /// The thrust's energy `e_m` over the step.
    pub energy: f64,
}

impl Sample {
    /// A step with the thrust `u` held over its `dt`: `e_m = dt |u|^2`.
    pub fn held(x: Vec2, goal: Vec2, u: Vec2, dt: f64) -> Self {
        Self {
            x,
            goal,
            u,
            energy: dt * (u[0] * u[0] + u[1] * u[1]),
        }
    }
}

/// The metrics of a trajectory (see the module's equations).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    pub j_total: f64,
    pub j_state: f64,
    pub j_control: f64,
    pub state_error: f64,
    pub energy: f64,
    /// `|x_M - g_M|`.
    pub final_error: f64,
    /// The sums over magnitudes of the seed's code (see the module's equations).
    pub authors: Magnitudes,
}

/// A trajectory's sums of `|x - g|` and `|u|` times `dt`, and their weighted costs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Magnitudes {
    pub j_total: f64,
    pub j_state: f64,
    pub j_control: f64,
    pub state_error: f64,
    pub energy: f64,
}

/// The metrics of the steps `samples` ending at `final_state` with the goal `final_goal` in
/// force, with the MPC's step and weights `s`.
pub fn metrics(
    samples: &[Sample],
    final_state: Vec2,
    final_goal: Vec2,
    s: &MpcSettings,
) -> Metrics {
    let (mut state_error, mut energy) = (0.0, 0.0);
    let (mut distance, mut thrust) = (0.0, 0.0);
    for m in samples {
        state_error += s.dt * ((m.x[0] - m.goal[0]).powi(2) + (m.x[1] - m.goal[1]).powi(2));
        energy += m.energy;
        distance += s.dt * (m.x[0] - m.goal[0]).hypot(m.x[1] - m.goal[1]);
        thrust += s.dt * m.u[0].hypot(m.u[1]);
    }
    let j_state = s.q * state_error;
    let j_control = s.r() * energy;
    let (a_state, a_control) = (s.q * distance, s.r() * thrust);
    Metrics {
        j_total: j_state + j_control,
        j_state,
        j_control,
        state_error,
        energy,
        final_error: (final_state[0] - final_goal[0]).hypot(final_state[1] - final_goal[1]),
        authors: Magnitudes {
            j_total: a_state + a_control,
            j_state: a_state,
            j_control: a_control,
            state_error: distance,
            energy: thrust,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps of 0.5, Q = 2, R = 10: dyadic, so the sums by hand are exact.
    fn settings() -> MpcSettings {
        MpcSettings {
            dt: 0.5,
            q: 2.0,
            r_over_q: 5.0,
            ..MpcSettings::default()
        }
    }

    /// Metrics of a two-step trajectory worked out by hand (dyadic numbers: exact sums).
    #[test]
    fn two_steps_by_hand() {
        let s = settings();
        let g = [1.0, 0.0];
        let samples = [
            // |x - g|^2 = 4, e = 0.5 (0.0625 + 0.25) = 0.15625
            Sample::held([-1.0, 0.0], g, [0.25, 0.5], s.dt),
            // |x - g|^2 = 1, the energy as measured
            Sample {
                x: [1.0, 1.0],
                goal: g,
                u: [0.0, 0.0],
                energy: 0.25,
            },
        ];
        let m = metrics(&samples, [4.0, 4.0], g, &s);
        assert_eq!(m.state_error, 2.5);
        assert_eq!(m.energy, 0.40625);
        assert_eq!(m.j_state, 5.0);
        assert_eq!(m.j_control, 4.0625);
        assert_eq!(m.j_total, 9.0625);
        assert_eq!(m.final_error, 5.0);
    }

    /// The seed's code's sums over magnitudes, on 3-4-5 triangles (exact).
    #[test]
    fn magnitude_sums_by_hand() {
        let s = settings();
        let g = [1.0, 0.0];
        let samples = [
            // |x - g| = 5, |u| = 1.25
            Sample::held([4.0, 4.0], g, [0.75, 1.0], s.dt),
            // at the goal, no thrust
            Sample::held(g, g, [0.0, 0.0], s.dt),
        ];
        let a = metrics(&samples, g, g, &s).authors;
        assert_eq!(a.state_error, 2.5);
        assert_eq!(a.energy, 0.625);
        assert_eq!(a.j_state, 5.0);
        assert_eq!(a.j_control, 6.25);
        assert_eq!(a.j_total, 11.25);
    }
}

//! How a run reaches its goal: the time it first comes within `reach_radius` of the goal, and
//! the turns it takes around an eddy's centre `c` before that (the flow's
//! [`crate::flow::FlowField::eddy_centre`]: the double gyre's right gyre, `c = (1.5, 0.5)`).
//!
//! Turns are the winding angle `sum d(theta)` of `x - c` over the segments with both ends in
//! the right half (`x > 1`) and before the reach time, divided by `2 pi`, absolute. A run from
//! the seed's start `(2, 1)` that leaves the right gyre along its rim winds about a quarter
//! turn; each extra revolution adds one. `extra_loops = floor(turns + 1/4)` and the class is
//! `direct` (0) or `loops-K`. A run that never reaches the goal (a wide orbit, say) is counted
//! over its whole length and has no reach time. In a flow with no eddy centre the winding is
//! not counted and the class is `unclassified`.

use serde::{Deserialize, Serialize};

use crate::sim::StepRecord;

/// Where the right gyre turns and what counts as reaching the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachSettings {
    /// Centre the winding is counted around (model units), if the flow has one. Default
    /// `(1.5, 0.5)`, the double gyre's right gyre.
    pub centre: Option<[f64; 2]>,
    /// Only segments with `x >` this count (model units). Default 1 (the separatrix at rest).
    pub x_min: f64,
    /// Distance to the goal that counts as reached (model units). Default 0.1.
    pub reach_radius: f64,
}

impl Default for ApproachSettings {
    fn default() -> Self {
        Self {
            centre: Some([1.5, 0.5]),
            x_min: 1.0,
            reach_radius: 0.1,
        }
    }
}

/// The approach of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Approach {
    /// First time within `reach_radius` of the goal.
    pub reach_time: Option<f64>,
    /// Turns around the right gyre's centre before the reach time.
    pub right_gyre_turns: f64,
    /// `floor(turns + 1/4)`.
    pub extra_loops: u32,
    /// `direct` or `loops-K`.
    pub class: String,
}

/// The approach of `records` towards `goal`.
pub fn approach(records: &[StepRecord], goal: [f64; 2], s: &ApproachSettings) -> Approach {
    let reach = records
        .iter()
        .position(|r| (r.x - goal[0]).hypot(r.y - goal[1]) < s.reach_radius);
    let end = reach.unwrap_or(records.len());
    let Some(centre) = s.centre else {
        return Approach {
            reach_time: reach.map(|m| records[m].t),
            right_gyre_turns: 0.0,
            extra_loops: 0,
            class: "unclassified".to_string(),
        };
    };
    let mut winding = 0.0;
    for w in records[..end].windows(2) {
        if w[0].x <= s.x_min || w[1].x <= s.x_min {
            continue;
        }
        let a0 = (w[0].y - centre[1]).atan2(w[0].x - centre[0]);
        let a1 = (w[1].y - centre[1]).atan2(w[1].x - centre[0]);
        let mut d = a1 - a0;
        if d > std::f64::consts::PI {
            d -= 2.0 * std::f64::consts::PI;
        } else if d < -std::f64::consts::PI {
            d += 2.0 * std::f64::consts::PI;
        }
        winding += d;
    }
    let turns = winding.abs() / (2.0 * std::f64::consts::PI);
    let extra_loops = (turns + 0.25).floor() as u32;
    let class = match extra_loops {
        0 => "direct".to_string(),
        k => format!("loops-{k}"),
    };
    Approach {
        reach_time: reach.map(|m| records[m].t),
        right_gyre_turns: turns,
        extra_loops,
        class,
    }
}

/// A record at `(t, x, y)` with the given thrust and flow (synthetic data for the analysis
/// tests).
#[cfg(test)]
pub(crate) fn record(t: f64, p: [f64; 2], u: [f64; 2], v: [f64; 2]) -> StepRecord {
    StepRecord::new(t, p, u, v, crate::sim::StepStatus::Converged)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Discretisation of the 400-segment circle and the ends of the path.
    const TURNS_TOL: f64 = 0.01;

    /// Anticlockwise (the right gyre's sense) on a circle of radius 0.4 around the centre from
    /// `a0` through `turns` turns, then west along y = 0.9 to x = 0.5, then south to the goal.
    fn path(a0: f64, turns: f64) -> Vec<StepRecord> {
        let mut pts = Vec::new();
        let n = 400;
        for k in 0..=n {
            let a = a0 + 2.0 * PI * turns * k as f64 / n as f64;
            pts.push([1.5 + 0.4 * a.cos(), 0.5 + 0.4 * a.sin()]);
        }
        let [x, y] = *pts.last().unwrap();
        for k in 1..=50 {
            let f = k as f64 / 50.0;
            pts.push([x + f * (0.5 - x), y]);
        }
        for k in 1..=20 {
            pts.push([0.5, y + k as f64 / 20.0 * (0.5 - y)]);
        }
        pts.iter()
            .enumerate()
            .map(|(m, &p)| record(m as f64 * 0.1, p, [0.0; 2], [0.0; 2]))
            .collect()
    }

    #[test]
    fn a_quarter_turn_is_direct_and_an_extra_revolution_is_a_loop() {
        let s = ApproachSettings::default();
        // 45 -> 90 degrees on the circle, then west along y = 0.9 to x = 1, which winds on from
        // 90 degrees to atan2(0.4, -0.5), about 0.14 turns.
        let west = (0.4f64.atan2(-0.5) - PI / 2.0) / (2.0 * PI);
        let direct = approach(&path(PI / 4.0, 0.125), [0.5, 0.5], &s);
        assert_eq!(direct.class, "direct", "{direct:?}");
        assert!(
            (direct.right_gyre_turns - (0.125 + west)).abs() < TURNS_TOL,
            "{direct:?} {west}"
        );
        let looped = approach(&path(PI / 4.0, 1.125), [0.5, 0.5], &s);
        assert_eq!(looped.class, "loops-1", "{looped:?}");
        assert!(
            (looped.right_gyre_turns - (1.125 + west)).abs() < TURNS_TOL,
            "{looped:?}"
        );
    }

    #[test]
    fn a_run_that_never_comes_near_the_goal_is_counted_whole() {
        let a = approach(
            &path(0.0, 3.0)[..401],
            [0.5, 0.5],
            &ApproachSettings::default(),
        );
        assert_eq!(a.class, "loops-3");
        assert_eq!(a.reach_time, None);
        assert_eq!(a.extra_loops, 3);
        assert!((a.right_gyre_turns - 3.0).abs() < 1e-9);
    }
}

//! Where the settled agent sits relative to the flow's structures: the distance from each
//! settled step to the nearest point where a repelling and an attracting FTLE ridge cross (the
//! seed's Fig. 2 inset: "the sensor moves ... right on top of this intersection point for most
//! of the time when R/Q = 2").
//!
//! Over the steps `m` with `t_m >= window_start` (the settled orbit), with `I(t)` the
//! intersections of the repelling ridges (forward series) and the attracting ridges (backward
//! series) of the frame nearest `t`:
//!
//! ```text
//! d_m = min over p in I(t_m) of |x_m - p|          (model lengths; infinite if I is empty)
//! ```
//!
//! reported as the median of `d_m` and the fraction of steps with `d_m <= radius`. Two
//! references: the goal held still (`|g - p|` for the same frames), and a baseline that pairs
//! the positions with the intersections of other times: the settled positions shifted by one
//! common offset, circularly over the window, for `shuffles` offsets from a fixed-seed
//! generator (the orbit keeps its shape and loses its timing). The p-value is
//! `(1 + #{shifted median <= observed median}) / (1 + shuffles)`.

use serde::{Deserialize, Serialize};

use super::median;
use crate::lcs::along::FieldSeries;
use crate::lcs::ridges::intersections;
use crate::random::SplitMix64;

/// Thresholds of the station statistic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationSettings {
    /// Distance that counts as on top of an intersection (model lengths). Default 0.05.
    pub radius: f64,
    /// Shifted baselines. Default 1000.
    pub shuffles: usize,
    /// Seed of the shift generator. Default 1.
    pub seed: u64,
}

impl Default for StationSettings {
    fn default() -> Self {
        Self {
            radius: 0.05,
            shuffles: 1000,
            seed: 1,
        }
    }
}

/// The settled orbit against the ridges' intersections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Station {
    pub window_start: f64,
    pub steps: usize,
    /// Mean number of intersections per frame used.
    pub mean_intersections: f64,
    /// Median over the settled steps of the distance to the nearest intersection.
    pub median_distance: f64,
    /// Fraction of settled steps within `radius` of an intersection.
    pub within_fraction: f64,
    /// The same for a point held at the goal.
    pub goal_median_distance: f64,
    pub goal_within_fraction: f64,
    /// Mean over the shifted baselines of their median distance.
    pub baseline_median_distance: f64,
    pub p_value: f64,
}

fn nearest(p: [f64; 2], points: &[[f64; 2]]) -> f64 {
    points
        .iter()
        .map(|q| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(f64::INFINITY, f64::min)
}

/// The station statistic of the trajectory `(t, x, y)` from `window_start` on, towards `goal`,
/// against the ridges of the forward (`repelling`) and backward (`attracting`) series.
pub fn station(
    traj: &[(f64, f64, f64)],
    window_start: f64,
    goal: [f64; 2],
    repelling: &FieldSeries,
    attracting: &FieldSeries,
    s: &StationSettings,
) -> Station {
    let settled: Vec<(f64, [f64; 2])> = traj
        .iter()
        .filter(|p| p.0 >= window_start)
        .map(|&(t, x, y)| (t, [x, y]))
        .collect();
    let n = settled.len();
    // Intersections of each step's frame, computed once per frame.
    let mut by_frame: Vec<Option<Vec<[f64; 2]>>> = vec![None; repelling.fields.len()];
    let frame: Vec<usize> = settled.iter().map(|&(t, _)| repelling.nearest(t)).collect();
    for &k in &frame {
        if by_frame[k].is_none() {
            let kb = attracting.nearest(repelling.t0 + k as f64 * repelling.dt);
            by_frame[k] = Some(intersections(&repelling.ridges[k], &attracting.ridges[kb]));
        }
    }
    let at = |m: usize| by_frame[frame[m]].as_deref().unwrap_or(&[]);
    let within = |d: &[f64]| d.iter().filter(|&&v| v <= s.radius).count() as f64 / n.max(1) as f64;
    let d: Vec<f64> = (0..n).map(|m| nearest(settled[m].1, at(m))).collect();
    let dg: Vec<f64> = (0..n).map(|m| nearest(goal, at(m))).collect();
    let observed = median(&d);
    let mut rng = SplitMix64(s.seed);
    let (mut sum, mut at_most) = (0.0, 0usize);
    for _ in 0..s.shuffles {
        let off = (rng.next_f64() * n as f64) as usize % n.max(1);
        let shifted: Vec<f64> = (0..n)
            .map(|m| nearest(settled[(m + off) % n].1, at(m)))
            .collect();
        let b = median(&shifted);
        sum += b;
        if b <= observed {
            at_most += 1;
        }
    }
    let used: Vec<usize> = by_frame.iter().flatten().map(Vec::len).collect();
    Station {
        window_start,
        steps: n,
        mean_intersections: used.iter().sum::<usize>() as f64 / used.len().max(1) as f64,
        median_distance: observed,
        within_fraction: within(&d),
        goal_median_distance: median(&dg),
        goal_within_fraction: within(&dg),
        baseline_median_distance: if s.shuffles > 0 {
            sum / s.shuffles as f64
        } else {
            f64::NAN
        },
        p_value: (1 + at_most) as f64 / (1 + s.shuffles) as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{DoubleGyre, FlowField};
    use crate::lcs::ftle::{FtleField, Grid};
    use crate::lcs::ridges::Ridge;

    fn line(from: [f64; 2], to: [f64; 2]) -> Ridge {
        let points: Vec<[f64; 2]> = (0..21)
            .map(|k| {
                let w = k as f64 / 20.0;
                [
                    from[0] + w * (to[0] - from[0]),
                    from[1] + w * (to[1] - from[1]),
                ]
            })
            .collect();
        Ridge {
            sigma: vec![1.0; points.len()],
            points,
        }
    }

    /// A series with a frame every 0.1 whose frame `k` has one ridge through `centre(0.1 k)`
    /// along `dir`.
    fn series(centre: impl Fn(f64) -> [f64; 2], dir: [f64; 2], frames: usize) -> FieldSeries {
        let grid = Grid::over(DoubleGyre::default().domain(), 3, 3);
        let field = FtleField {
            grid,
            duration: 1.0,
            sigma: vec![0.0; 9],
            xi: vec![[1.0, 0.0]; 9],
        };
        FieldSeries {
            t0: 0.0,
            dt: 0.1,
            fields: vec![field; frames],
            ridges: (0..frames)
                .map(|k| {
                    let c = centre(0.1 * k as f64);
                    vec![line(
                        [c[0] - 0.3 * dir[0], c[1] - 0.3 * dir[1]],
                        [c[0] + 0.3 * dir[0], c[1] + 0.3 * dir[1]],
                    )]
                })
                .collect(),
        }
    }

    #[test]
    fn an_agent_riding_the_moving_intersection_beats_its_shifted_copies() {
        // The intersection circles the goal (0.5, 0.5) with radius 0.2, period 10; the agent
        // rides it. Only shifts by whole periods (3 of the 201 offsets) put it back on top.
        let c = |t: f64| {
            let a = 2.0 * std::f64::consts::PI * t / 10.0;
            [0.5 + 0.2 * a.cos(), 0.5 + 0.2 * a.sin()]
        };
        let frames = 401;
        let rep = series(c, [1.0, 0.0], frames);
        let att = series(c, [0.0, 1.0], frames);
        let traj: Vec<(f64, f64, f64)> = (0..=400)
            .map(|m| {
                let t = 0.1 * m as f64;
                let p = c(t);
                (t, p[0], p[1])
            })
            .collect();
        let st = station(
            &traj,
            20.0,
            [0.5, 0.5],
            &rep,
            &att,
            &StationSettings::default(),
        );
        assert_eq!(st.steps, 201);
        assert!(st.median_distance < 1e-9, "{st:?}");
        assert_eq!(st.within_fraction, 1.0);
        // The goal is 0.2 from the intersection at every frame.
        assert!((st.goal_median_distance - 0.2).abs() < 1e-9, "{st:?}");
        assert_eq!(st.goal_within_fraction, 0.0);
        assert!(st.baseline_median_distance > 0.1, "{st:?}");
        assert!(st.p_value < 0.05, "{st:?}");
        assert!((st.mean_intersections - 1.0).abs() < 1e-12);
    }
}

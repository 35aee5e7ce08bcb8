//! What splits two runs that diverge (a bifurcation): the seed says the diverging agent "ends
//! up on the wrong side of the blue LCS", i.e. a repelling ridge lies between the two.
//!
//! Two runs `a`, `b` on the same time grid. The split time `t_s` is the first step at which
//! `|x_a - x_b| >= split_distance`. Over the steps of `[t_s, t_s + follow]` the segment from
//! `x_a` to `x_b` is tested against the ridges of the frame nearest each step: the fraction of
//! those steps at which it crosses a repelling (forward-series) ridge, and an attracting
//! (backward-series) one. The chance level is the same fraction with the segments tested
//! against the ridges of every frame of the series, averaged: how often a ridge lies between
//! those two points at any time of the flow, not just when the runs part.

use serde::{Deserialize, Serialize};

use crate::lcs::along::FieldSeries;
use crate::lcs::ridges::segment_crosses;

/// Thresholds of the split test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitSettings {
    /// Separation that starts the split (model lengths). Default 0.05.
    pub split_distance: f64,
    /// Time after the split over which the ridges between the two are counted. Default 2.
    pub follow: f64,
}

impl Default for SplitSettings {
    fn default() -> Self {
        Self {
            split_distance: 0.05,
            follow: 2.0,
        }
    }
}

/// How often a ridge of one kind lies between the two runs after the split.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Between {
    /// Fraction of the followed steps at which the segment between them crosses a ridge.
    pub fraction: f64,
    /// The same against every frame's ridges (chance level).
    pub chance: f64,
}

/// The split of two runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Split {
    /// First time the runs are `split_distance` apart (`None`: they never are).
    pub t_split: Option<f64>,
    /// Positions of the two runs at the split.
    pub a: Option<[f64; 2]>,
    pub b: Option<[f64; 2]>,
    /// Separation at the end of the followed interval.
    pub separation_after: f64,
    pub repelling: Between,
    pub attracting: Between,
}

/// How often the segments `(p, q)` cross the ridges of `series`' frame `k`, and of any frame.
fn between(segments: &[([f64; 2], [f64; 2], usize)], series: &FieldSeries) -> Between {
    let crosses = |p, q, k: usize| segment_crosses(p, q, &series.ridges[k]);
    let n = segments.len().max(1) as f64;
    let frames = series.ridges.len();
    let fraction = segments
        .iter()
        .filter(|(p, q, k)| crosses(*p, *q, *k))
        .count() as f64
        / n;
    let hits: usize = segments
        .iter()
        .map(|&(p, q, _)| (0..frames).filter(|&k| crosses(p, q, k)).count())
        .sum();
    Between {
        fraction,
        chance: hits as f64 / (n * frames.max(1) as f64),
    }
}

/// The split of the trajectories `a` and `b` (`(t, x, y)` on the same steps) against the
/// ridges of the forward (`repelling`) and backward (`attracting`) series.
pub fn split(
    a: &[(f64, f64, f64)],
    b: &[(f64, f64, f64)],
    repelling: &FieldSeries,
    attracting: &FieldSeries,
    s: &SplitSettings,
) -> Split {
    let n = a.len().min(b.len());
    let sep = |m: usize| (a[m].1 - b[m].1).hypot(a[m].2 - b[m].2);
    let none = Between {
        fraction: 0.0,
        chance: 0.0,
    };
    let Some(m0) = (0..n).find(|&m| sep(m) >= s.split_distance) else {
        return Split {
            t_split: None,
            a: None,
            b: None,
            separation_after: if n > 0 { sep(n - 1) } else { 0.0 },
            repelling: none,
            attracting: none,
        };
    };
    let t_s = a[m0].0;
    let steps: Vec<usize> = (m0..n).take_while(|&m| a[m].0 <= t_s + s.follow).collect();
    let test = |series: &FieldSeries| {
        let segments: Vec<([f64; 2], [f64; 2], usize)> = steps
            .iter()
            .map(|&m| ([a[m].1, a[m].2], [b[m].1, b[m].2], series.nearest(a[m].0)))
            .collect();
        between(&segments, series)
    };
    let last = *steps.last().expect("the split step is followed");
    Split {
        t_split: Some(t_s),
        a: Some([a[m0].1, a[m0].2]),
        b: Some([b[m0].1, b[m0].2]),
        separation_after: sep(last),
        repelling: test(repelling),
        attracting: test(attracting),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{DoubleGyre, FlowField};
    use crate::lcs::ftle::{FtleField, Grid};
    use crate::lcs::ridges::Ridge;

    /// One frame a ridge list, a frame every 10 time units.
    fn series(frames: Vec<Vec<Ridge>>) -> FieldSeries {
        let grid = Grid::over(DoubleGyre::default().domain(), 3, 3);
        let field = FtleField {
            grid,
            duration: 1.0,
            sigma: vec![0.0; 9],
            xi: vec![[1.0, 0.0]; 9],
        };
        FieldSeries {
            t0: 0.0,
            dt: 10.0,
            fields: vec![field; frames.len()],
            ridges: frames,
        }
    }

    fn vertical(x: f64) -> Ridge {
        let points: Vec<[f64; 2]> = (0..=50).map(|k| [x, 0.02 * k as f64]).collect();
        Ridge {
            sigma: vec![1.0; points.len()],
            points,
        }
    }

    #[test]
    fn two_runs_parting_across_a_ridge_are_split_by_it() {
        // Both start at (1, 0.5); a drifts left, b right, across the ridge x = 1.01 at t ~ 0.3.
        let a: Vec<(f64, f64, f64)> = (0..100)
            .map(|m| (0.1 * m as f64, 1.0 - 0.01 * m as f64, 0.5))
            .collect();
        let b: Vec<(f64, f64, f64)> = (0..100)
            .map(|m| (0.1 * m as f64, 1.0 + 0.01 * m as f64, 0.5))
            .collect();
        // The ridge is there in the first frame (t < 5) only; later frames have it far left.
        let rep = series(vec![
            vec![vertical(1.01)],
            vec![vertical(0.2)],
            vec![vertical(0.2)],
            vec![vertical(0.2)],
        ]);
        let att = series(vec![vec![]; 4]);
        let s = split(&a, &b, &rep, &att, &SplitSettings::default());
        // Separation 0.02 m reaches 0.05 at m = 3 (t = 0.3).
        assert!((s.t_split.unwrap() - 0.3).abs() < 1e-12, "{s:?}");
        assert_eq!(s.repelling.fraction, 1.0);
        assert_eq!(s.repelling.chance, 0.25);
        assert_eq!(s.attracting.fraction, 0.0);
        // Runs that never part have no split.
        let none = split(&a, &a, &rep, &att, &SplitSettings::default());
        assert_eq!(none.t_split, None);
    }
}

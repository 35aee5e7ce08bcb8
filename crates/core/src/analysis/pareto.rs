//! Pareto fronts of energy against state error, and their break point.
//!
//! A point `(state_error, energy)` (both to be small) is on the front when no other point is
//! at least as good in both and better in one. The front is returned in order of increasing
//! state error (so decreasing energy).
//!
//! The break point is the knee of the front: with both coordinates scaled to `[0, 1]` over the
//! front (energy on a log10 axis, as our squared sums span decades, or linear, as the seed's
//! Fig. 7 draws its sums of magnitudes), the point farthest below the chord from the front's
//! first to its last point. Past it, state error grows fast for little energy saved. Its
//! depth, the scaled distance `1 - x - y` below the chord (0 for a straight front, towards 1
//! for a sharp corner), says how evident it is.
//!
//! Nearness to a front: a point `p` is `delta` from the front `F` when
//! `delta = max over f in F of min(p.state_error / f.state_error, p.energy / f.energy) - 1`,
//! the factor by which some front point beats it in both coordinates at once (0 on the front;
//! the multiplicative epsilon indicator).

use serde::{Deserialize, Serialize};

/// A candidate point with the index of the run it came from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub state_error: f64,
    pub energy: f64,
    /// The caller's index (e.g. the sweep row).
    pub id: usize,
}

/// The non-dominated points, by increasing state error. Non-finite points are skipped; of
/// equal points the first is kept.
pub fn front(points: &[Point]) -> Vec<Point> {
    let mut p: Vec<Point> = points
        .iter()
        .copied()
        .filter(|q| q.state_error.is_finite() && q.energy.is_finite())
        .collect();
    p.sort_by(|a, b| {
        a.state_error
            .total_cmp(&b.state_error)
            .then(a.energy.total_cmp(&b.energy))
            .then(a.id.cmp(&b.id))
    });
    let mut out: Vec<Point> = Vec::new();
    for q in p {
        if out.last().is_none_or(|last| q.energy < last.energy) {
            out.push(q);
        }
    }
    out
}

/// Axes a knee is found on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KneeAxes {
    /// Energy on a log10 axis.
    LogEnergy,
    /// Both axes linear.
    Linear,
}

/// Index into `front` of its break point and its depth (see the module header); `None` below
/// 3 points or for a front with no point below its chord.
pub fn knee(front: &[Point], axes: KneeAxes) -> Option<(usize, f64)> {
    if front.len() < 3 {
        return None;
    }
    let floor = 1e-300;
    let ly: Vec<f64> = front
        .iter()
        .map(|p| match axes {
            KneeAxes::LogEnergy => p.energy.max(floor).log10(),
            KneeAxes::Linear => p.energy,
        })
        .collect();
    let (x0, x1) = (front[0].state_error, front[front.len() - 1].state_error);
    let (y0, y1) = (ly[0], ly[ly.len() - 1]);
    let (sx, sy) = ((x1 - x0).abs().max(floor), (y1 - y0).abs().max(floor));
    // Scaled: x from 0 to 1 (error grows), y from 1 to 0 (energy falls); the chord is
    // x + y = 1 and a knee lies below it.
    (1..front.len() - 1)
        .map(|i| {
            let x = (front[i].state_error - x0) / sx;
            let y = (ly[i] - y1) / sy;
            (i, 1.0 - x - y)
        })
        .filter(|&(_, d)| d > 1e-9)
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// How far `p` is from `front` (see the module header): 0 on it, `0.05` when a front point
/// is 5% better in both coordinates.
pub fn distance_to_front(p: &Point, front: &[Point]) -> f64 {
    front
        .iter()
        .map(|f| (p.state_error / f.state_error).min(p.energy / f.energy))
        .fold(f64::NEG_INFINITY, f64::max)
        - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(state_error: f64, energy: f64, id: usize) -> Point {
        Point {
            state_error,
            energy,
            id,
        }
    }

    #[test]
    fn dominated_points_are_dropped_and_the_front_is_ordered() {
        let pts = [
            pt(1.0, 10.0, 0),
            pt(2.0, 5.0, 1),
            pt(2.5, 6.0, 2), // dominated by 1
            pt(3.0, 1.0, 3),
            pt(1.0, 12.0, 4), // dominated by 0
            pt(f64::NAN, 0.0, 5),
            pt(4.0, 1.0, 6), // ties 3 in energy, worse error
        ];
        let f = front(&pts);
        let ids: Vec<usize> = f.iter().map(|p| p.id).collect();
        assert_eq!(ids, vec![0, 1, 3]);
    }

    #[test]
    fn the_knee_of_a_hand_made_l_shaped_front() {
        // Energy falls by decades for little error until id 3, then error grows for little
        // energy saved.
        let pts = [
            pt(1.0, 1000.0, 0),
            pt(1.1, 100.0, 1),
            pt(1.2, 10.0, 2),
            pt(1.3, 1.0, 3),
            pt(3.0, 0.8, 4),
            pt(6.0, 0.6, 5),
            pt(10.0, 0.5, 6),
        ];
        let f = front(&pts);
        assert_eq!(f.len(), 7);
        let (k, depth) = knee(&f, KneeAxes::LogEnergy).unwrap();
        assert_eq!(f[k].id, 3);
        // Scaled over the front (error 1..10, log energy 3..log10 0.5): x = 0.3 / 9,
        // y = (0 - log10 0.5) / (3 - log10 0.5).
        let l = 0.5f64.log10();
        assert!(
            (depth - (1.0 - 0.3 / 9.0 - (-l) / (3.0 - l))).abs() < 1e-12,
            "{depth}"
        );
        // A straight line (in the scaled axes) has no knee.
        let line: Vec<Point> = (0..5)
            .map(|k| pt(k as f64, 10f64.powi(4 - k), k as usize))
            .collect();
        assert_eq!(knee(&front(&line), KneeAxes::LogEnergy), None);
        // On linear axes the last decades of energy hardly show: the corner moves to id 2
        // (x = 0.2 / 9, y = 9.5 / 999.5) ahead of id 3 (x = 0.3 / 9, y = 0.5 / 999.5).
        let lin: Vec<Point> = (0..5)
            .map(|k| pt(k as f64, 4.0 - k as f64, k as usize))
            .collect();
        assert_eq!(knee(&front(&lin), KneeAxes::Linear), None);
        assert_eq!(f[knee(&f, KneeAxes::Linear).unwrap().0].id, 2);
    }

    #[test]
    fn distance_to_a_front_is_the_factor_it_is_beaten_by_in_both() {
        let f = front(&[pt(1.0, 4.0, 0), pt(2.0, 2.0, 1), pt(4.0, 1.0, 2)]);
        assert_eq!(distance_to_front(&f[1], &f), 0.0);
        // (2.2, 2.1) is beaten by (2, 2) by 5% in energy and 10% in error: 5%.
        assert!((distance_to_front(&pt(2.2, 2.1, 3), &f) - 0.05).abs() < 1e-12);
        // (3, 3): (2, 2) beats it by 50% in both.
        assert!((distance_to_front(&pt(3.0, 3.0, 4), &f) - 0.5).abs() < 1e-12);
    }
}

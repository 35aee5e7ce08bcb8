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
//!
//! Whether a set of runs traces a front at all, and whether its knee is sharper than chance
//! ([`against_shuffles`]): every finite point set has a non-empty front, and a knee whenever a
//! front point lies below the chord, so their existence cannot fail as a test. The null model
//! keeps both coordinates' values and pairs them at random (a permutation of the energies
//! against the state errors: no trade-off between them); the statistics are the fraction of
//! points on the front and the knee's depth (0 without a knee), and each one-sided
//! permutation p-value is `(1 + #{null >= observed}) / (1 + draws)`.

use serde::{Deserialize, Serialize};

use crate::random::SplitMix64;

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

/// A statistic against its null distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NullTest {
    pub observed: f64,
    /// The mean over the null draws.
    pub null_mean: f64,
    /// The null draws' 95th percentile (nearest rank).
    pub null_p95: f64,
    /// One-sided permutation p-value of a statistic this large.
    pub p: f64,
}

impl NullTest {
    fn of(observed: f64, mut null: Vec<f64>) -> Self {
        let n = null.len();
        let above = null.iter().filter(|&&v| v >= observed).count();
        null.sort_by(f64::total_cmp);
        let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n.max(1));
        Self {
            observed,
            null_mean: null.iter().sum::<f64>() / n.max(1) as f64,
            null_p95: null.get(rank - 1).copied().unwrap_or(f64::NAN),
            p: (1 + above) as f64 / (1 + n) as f64,
        }
    }
}

/// A point set's front and knee against random pairings of its coordinates (see the module
/// header).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrontNull {
    pub draws: usize,
    /// The fraction of the finite points on the front.
    pub front_fraction: NullTest,
    /// The front's knee depth on `axes` (0 without a knee).
    pub knee_depth: NullTest,
}

/// [`FrontNull`] of `points` over `draws` random pairings from `seed` (`None` below 3 finite
/// points).
pub fn against_shuffles(
    points: &[Point],
    axes: KneeAxes,
    draws: usize,
    seed: u64,
) -> Option<FrontNull> {
    let finite: Vec<Point> = points
        .iter()
        .copied()
        .filter(|q| q.state_error.is_finite() && q.energy.is_finite())
        .collect();
    let n = finite.len();
    if n < 3 || draws == 0 {
        return None;
    }
    let stats = |pts: &[Point]| {
        let f = front(pts);
        let depth = knee(&f, axes).map_or(0.0, |(_, d)| d);
        (f.len() as f64 / n as f64, depth)
    };
    let (frac, depth) = stats(&finite);
    let mut rng = SplitMix64(seed);
    let mut energies: Vec<f64> = finite.iter().map(|q| q.energy).collect();
    let mut shuffled = finite.clone();
    let (mut fracs, mut depths) = (Vec::with_capacity(draws), Vec::with_capacity(draws));
    for _ in 0..draws {
        // Fisher-Yates.
        for i in (1..n).rev() {
            let j = (rng.next_u64() % (i as u64 + 1)) as usize;
            energies.swap(i, j);
        }
        for (q, e) in shuffled.iter_mut().zip(&energies) {
            q.energy = *e;
        }
        let (f, d) = stats(&shuffled);
        fracs.push(f);
        depths.push(d);
    }
    Some(FrontNull {
        draws,
        front_fraction: NullTest::of(frac, fracs),
        knee_depth: NullTest::of(depth, depths),
    })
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

    /// Points on a trade-off curve are all on the front, far beyond random pairings of the
    /// same coordinates; points with no trade-off (error and energy rising together) are not.
    #[test]
    fn a_trade_off_beats_its_shuffles_and_no_trade_off_does_not() {
        const DRAWS: usize = 999;
        let curve: Vec<Point> = (0..40)
            .map(|i| {
                let x = 1.0 + i as f64;
                pt(x, 1.0 / x, i)
            })
            .collect();
        let t = against_shuffles(&curve, KneeAxes::Linear, DRAWS, 1).expect("test");
        assert_eq!(t.front_fraction.observed, 1.0);
        assert!(t.front_fraction.null_mean < 0.3, "{t:?}");
        assert_eq!(t.front_fraction.p, 1.0 / (DRAWS + 1) as f64);
        let rising: Vec<Point> = (0..40)
            .map(|i| pt(1.0 + i as f64, 1.0 + i as f64, i))
            .collect();
        let t = against_shuffles(&rising, KneeAxes::Linear, DRAWS, 1).expect("test");
        assert_eq!(t.front_fraction.observed, 1.0 / 40.0);
        assert!(t.front_fraction.p > 0.5, "{t:?}");
        assert_eq!(t.knee_depth.observed, 0.0);
        assert_eq!(t.knee_depth.p, 1.0);
    }

    /// The same seed gives the same null; too few points give none.
    #[test]
    fn shuffles_are_seeded() {
        let pts: Vec<Point> = (0..12)
            .map(|i| pt((i * 7 % 12) as f64 + 1.0, (i * 5 % 12) as f64 + 1.0, i))
            .collect();
        let a = against_shuffles(&pts, KneeAxes::LogEnergy, 200, 9);
        assert_eq!(a, against_shuffles(&pts, KneeAxes::LogEnergy, 200, 9));
        assert!(against_shuffles(&pts[..2], KneeAxes::LogEnergy, 200, 9).is_none());
    }
}

//! Distributions of the thrust against the flow along a run (the seed's Fig. 8 and its
//! appendix): `|u|` against `|v|`, the heading of `dx/dt = v + u` against the flow's heading,
//! and `u_x`, `u_y` against `v_x`, `v_y`.
//!
//! Each pair shares its bin edges so the two histograms can be overlaid. Headings are
//! `atan2(north, east)` in degrees in `(-180, 180]`. Counts are step counts (each step lasts
//! `dt`).
//!
//! [`thrust_use`] condenses the seed's reading of these histograms into numbers: the fraction
//! of steps with a thrust component at its bound ("rarely uses the maximum control velocity"),
//! and the angle between the thrust `u` and the flow `v`,
//! `acos(u . v / (|u| |v|))` in degrees (0: with the flow, 90: across it, 180: against it),
//! over the steps with thrust (`|u| > THRUST_FLOOR umax`) and flow. For the figure's own
//! reading, by `|u|`: the fractions of steps with `|u| >= 0.99 umax` (at the bound of one
//! axis or beyond) and `|u| >= 0.99 sqrt(2) umax` (the box's corner: both at their bounds);
//! and, for the marginal heading histograms the seed overlays, their total-variation
//! distance `TV = (1/2) sum_b |p_b - q_b|` over [`HEADING_BINS`] bins of the full circle
//! (0: the vehicle moves in the flow's directions, as often; 1: never), and the same with
//! both headings folded as `arctan(ydot / xdot)` folds them, into `(-90, 90]` (the seed's
//! `mpc_hist_lzy.py`, which loses the quadrant).

use serde::{Deserialize, Serialize};

use crate::sim::StepRecord;

/// A histogram on `edges` (`bins + 1` increasing values).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    pub edges: Vec<f64>,
    pub counts: Vec<u64>,
}

impl Histogram {
    /// Counts of `values` in `bins` equal bins over `[lo, hi]` (values outside go to the end
    /// bins; non-finite values are dropped).
    pub fn of(values: impl IntoIterator<Item = f64>, lo: f64, hi: f64, bins: usize) -> Self {
        let bins = bins.max(1);
        let w = (hi - lo) / bins as f64;
        let mut counts = vec![0u64; bins];
        for v in values.into_iter().filter(|v| v.is_finite()) {
            let k = ((v - lo) / w).floor();
            let k = if k < 0.0 {
                0
            } else {
                (k as usize).min(bins - 1)
            };
            counts[k] += 1;
        }
        Self {
            edges: (0..=bins).map(|k| lo + k as f64 * w).collect(),
            counts,
        }
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }
}

/// Two histograms on the same edges: the vehicle's quantity and the flow's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    pub vehicle: Histogram,
    pub flow: Histogram,
}

/// The four pairs of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histograms {
    /// `|u|` against `|v|`.
    pub speed: Pair,
    /// Heading of `dx/dt` against the heading of `v` (degrees).
    pub heading: Pair,
    /// `u_x` against `v_x`.
    pub east: Pair,
    /// `u_y` against `v_y`.
    pub north: Pair,
    pub thrust: ThrustUse,
}

/// Thrust below this fraction of the bound counts as none (its direction is noise).
pub const THRUST_FLOOR: f64 = 1e-3;

/// How a run uses its thrust.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThrustUse {
    /// Fraction of steps with a thrust component at its bound (within 1%): bang-bang use.
    pub saturated_fraction: f64,
    /// Fraction of steps with thrust (`|u| > THRUST_FLOOR umax`) and flow.
    pub thrusting_fraction: f64,
    /// Mean angle between `u` and `v` over those steps (degrees).
    pub mean_angle_to_flow: f64,
    /// Fractions of those steps with the angle in `[0, 60)`, `[60, 120]` and `(120, 180]`.
    pub along_fraction: f64,
    pub across_fraction: f64,
    pub against_fraction: f64,
    /// Fraction of steps with `|u| >= 0.99 umax`.
    #[serde(default)]
    pub magnitude_at_bound_fraction: f64,
    /// Fraction of steps with `|u| >= 0.99 sqrt(2) umax` (both components at their bounds).
    #[serde(default)]
    pub corner_fraction: f64,
    /// Total-variation distance of the headings of `dx/dt` and of `v` (full circle).
    #[serde(default)]
    pub heading_distance: f64,
    /// The same with both headings folded into `(-90, 90]` as `arctan(ydot / xdot)` does.
    #[serde(default)]
    pub heading_distance_folded: f64,
}

/// Bins of the full circle in [`ThrustUse::heading_distance`] (10 degrees each).
pub const HEADING_BINS: usize = 36;

/// `atan2(y, x)` in degrees, or NaN for a zero vector.
fn heading(x: f64, y: f64) -> f64 {
    if x == 0.0 && y == 0.0 {
        f64::NAN
    } else {
        y.atan2(x).to_degrees()
    }
}

/// A heading folded into `(-90, 90]`, as `arctan(y / x)` gives it.
fn folded(a: f64) -> f64 {
    if a > 90.0 {
        a - 180.0
    } else if a <= -90.0 {
        a + 180.0
    } else {
        a
    }
}

/// Total-variation distance of the histograms of `a` and `b` on `bins` bins of `[lo, hi]`.
fn tv_distance(a: &[f64], b: &[f64], lo: f64, hi: f64, bins: usize) -> f64 {
    let (ha, hb) = (
        Histogram::of(a.iter().copied(), lo, hi, bins),
        Histogram::of(b.iter().copied(), lo, hi, bins),
    );
    let (na, nb) = (ha.total().max(1) as f64, hb.total().max(1) as f64);
    0.5 * ha
        .counts
        .iter()
        .zip(&hb.counts)
        .map(|(&x, &y)| (x as f64 / na - y as f64 / nb).abs())
        .sum::<f64>()
}

/// The thrust use of `records` for thrust bound `umax`.
pub fn thrust_use(records: &[StepRecord], umax: f64) -> ThrustUse {
    let n = records.len().max(1) as f64;
    let saturated = records
        .iter()
        .filter(|r| r.ux.abs().max(r.uy.abs()) >= 0.99 * umax)
        .count();
    let angles: Vec<f64> = records
        .iter()
        .filter(|r| r.ux.hypot(r.uy) > THRUST_FLOOR * umax && r.vx.hypot(r.vy) > 0.0)
        .map(|r| {
            let c = (r.ux * r.vx + r.uy * r.vy) / (r.ux.hypot(r.uy) * r.vx.hypot(r.vy));
            c.clamp(-1.0, 1.0).acos().to_degrees()
        })
        .collect();
    let k = angles.len().max(1) as f64;
    let frac = |f: &dyn Fn(f64) -> bool| angles.iter().filter(|&&a| f(a)).count() as f64 / k;
    let at = |level: f64| records.iter().filter(|r| r.ux.hypot(r.uy) >= level).count() as f64 / n;
    let moving: Vec<f64> = records
        .iter()
        .map(|r| heading(r.vx + r.ux, r.vy + r.uy))
        .collect();
    let flowing: Vec<f64> = records.iter().map(|r| heading(r.vx, r.vy)).collect();
    let fold = |v: &[f64]| v.iter().map(|&a| folded(a)).collect::<Vec<f64>>();
    ThrustUse {
        magnitude_at_bound_fraction: at(0.99 * umax),
        corner_fraction: at(0.99 * std::f64::consts::SQRT_2 * umax),
        heading_distance: tv_distance(&moving, &flowing, -180.0, 180.0, HEADING_BINS),
        heading_distance_folded: tv_distance(
            &fold(&moving),
            &fold(&flowing),
            -90.0,
            90.0,
            HEADING_BINS / 2,
        ),
        saturated_fraction: saturated as f64 / n,
        thrusting_fraction: angles.len() as f64 / n,
        mean_angle_to_flow: if angles.is_empty() {
            f64::NAN
        } else {
            angles.iter().sum::<f64>() / k
        },
        along_fraction: frac(&|a| a < 60.0),
        across_fraction: frac(&|a| (60.0..=120.0).contains(&a)),
        against_fraction: frac(&|a| a > 120.0),
    }
}

/// The histograms of `records` with `bins` bins, for thrust bound `umax`.
pub fn histograms(records: &[StepRecord], bins: usize, umax: f64) -> Histograms {
    let vmax = records
        .iter()
        .map(|r| r.vx.hypot(r.vy).max(r.ux.hypot(r.uy)))
        .fold(0.0f64, f64::max)
        .max(1e-12);
    let cmax = records
        .iter()
        .map(|r| r.vx.abs().max(r.vy.abs()).max(r.ux.abs()).max(r.uy.abs()))
        .fold(0.0f64, f64::max)
        .max(1e-12);
    let pair = |f: &dyn Fn(&StepRecord) -> f64, g: &dyn Fn(&StepRecord) -> f64, lo, hi| Pair {
        vehicle: Histogram::of(records.iter().map(f), lo, hi, bins),
        flow: Histogram::of(records.iter().map(g), lo, hi, bins),
    };
    let heading = |n: f64, e: f64| n.atan2(e).to_degrees();
    Histograms {
        speed: pair(&|r| r.ux.hypot(r.uy), &|r| r.vx.hypot(r.vy), 0.0, vmax),
        heading: pair(
            &|r| heading(r.vy + r.uy, r.vx + r.ux),
            &|r| heading(r.vy, r.vx),
            -180.0,
            180.0,
        ),
        east: pair(&|r| r.ux, &|r| r.vx, -cmax, cmax),
        north: pair(&|r| r.uy, &|r| r.vy, -cmax, cmax),
        thrust: thrust_use(records, umax),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::trajectory::record;

    #[test]
    fn counts_land_in_their_bins_and_ends_catch_the_rest() {
        let h = Histogram::of(
            [0.05, 0.15, 0.15, 0.95, 1.0, 7.0, -3.0, f64::NAN],
            0.0,
            1.0,
            10,
        );
        assert_eq!(h.edges.len(), 11);
        assert_eq!(h.counts[0], 2); // 0.05 and -3
        assert_eq!(h.counts[1], 2);
        assert_eq!(h.counts[9], 3); // 0.95, 1.0, 7.0
        assert_eq!(h.total(), 7);
    }

    #[test]
    fn a_vehicle_holding_station_against_the_flow_points_opposite_and_has_zero_heading_spread() {
        // Flow east at 0.1, thrust west at 0.1 (saturated): dx/dt = 0 -> heading atan2(0, 0) = 0.
        let recs: Vec<StepRecord> = (0..50)
            .map(|m| record(m as f64 * 0.1, [0.5, 0.5], [-0.1, 0.0], [0.1, 0.0]))
            .collect();
        let h = histograms(&recs, 20, 0.1);
        assert_eq!(h.thrust.saturated_fraction, 1.0);
        // Thrust straight against the flow.
        assert_eq!(h.thrust.against_fraction, 1.0);
        assert!((h.thrust.mean_angle_to_flow - 180.0).abs() < 1e-9);
        // u_x all in the first bin, v_x all in the last.
        assert_eq!(h.east.vehicle.counts[0], 50);
        assert_eq!(h.east.flow.counts[19], 50);
        // Flow heading 0 degrees: the bin holding 0 in (-180, 180) with 20 bins is bin 10.
        assert_eq!(h.heading.flow.counts[10], 50);
        assert_eq!(h.speed.vehicle.counts, h.speed.flow.counts);
    }

    /// Consecutive runs of `n` steps (0.1 apart, at (0.5, 0.5)) with thrust `u` in flow `v`.
    fn runs(parts: &[(usize, [f64; 2], [f64; 2])]) -> Vec<StepRecord> {
        parts
            .iter()
            .flat_map(|&(n, u, v)| std::iter::repeat_n((u, v), n))
            .enumerate()
            .map(|(m, (u, v))| record(m as f64 * 0.1, [0.5, 0.5], u, v))
            .collect()
    }

    #[test]
    fn thrust_across_the_flow_and_idle_steps_are_told_apart() {
        // 30 steps thrusting north across an eastward flow, 10 with it, 10 idle.
        let recs = runs(&[
            (30, [0.0, 0.05], [0.2, 0.0]),
            (10, [0.1, 0.0], [0.2, 0.0]),
            (10, [0.0, 0.0], [0.2, 0.0]),
        ]);
        let u = thrust_use(&recs, 0.1);
        assert_eq!(u.thrusting_fraction, 0.8);
        assert_eq!(u.across_fraction, 0.75);
        assert_eq!(u.along_fraction, 0.25);
        assert_eq!(u.against_fraction, 0.0);
        assert!((u.mean_angle_to_flow - 67.5).abs() < 1e-9, "{u:?}");
        assert_eq!(u.saturated_fraction, 0.2);
    }

    /// `|u|` at the bound and at the box's corner; the heading distance by hand: 30 steps
    /// moving at atan2(0.05, 0.2) = 14 degrees in a flow heading 0, 20 moving with it.
    #[test]
    fn magnitudes_at_the_bound_and_heading_distances_by_hand() {
        let recs = runs(&[
            (30, [0.0, 0.05], [0.2, 0.0]),
            (10, [0.1, 0.0], [0.2, 0.0]),
            (10, [0.1, -0.1], [0.3, 0.0]),
        ]);
        let u = thrust_use(&recs, 0.1);
        assert_eq!(u.magnitude_at_bound_fraction, 0.4);
        assert_eq!(u.corner_fraction, 0.2);
        // Moving: 30 at 14 deg (bin 19), 10 at 0 (bin 18), 10 at atan2(-0.1, 0.4) = -14 deg
        // (bin 16); the flow: all 50 at 0 (bin 18). TV = (0.6 + 0.8 + 0.2) / 2.
        assert!((u.heading_distance - 0.8).abs() < 1e-12, "{u:?}");
        assert!((u.heading_distance_folded - 0.8).abs() < 1e-12, "{u:?}");
    }

    /// Moving east in a westward flow: the full circle tells them apart, the folded headings
    /// of `arctan(ydot / xdot)` do not.
    #[test]
    fn folding_loses_the_quadrant() {
        let recs: Vec<StepRecord> = (0..20)
            .map(|m| record(m as f64 * 0.1, [0.5, 0.5], [0.3, 0.0], [-0.2, 0.0]))
            .collect();
        let u = thrust_use(&recs, 0.1);
        assert_eq!(u.heading_distance, 1.0);
        assert_eq!(u.heading_distance_folded, 0.0);
    }
}

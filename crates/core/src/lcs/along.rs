//! FTLE along a trajectory: sampled values and ridge crossings.
//!
//! A [`FieldSeries`] holds FTLE fields of one direction on one grid at start times
//! `t_k = t0 + k dt`. A trajectory point `(x, y, t)` is sampled bilinearly in space and
//! linearly in time (clamped to the series' span). A ridge crossing is a trajectory segment
//! `(p_m, p_{m+1})` that intersects a ridge polyline of the frame nearest `t_m`; it is
//! reported at the intersection, with the ridge's kind and the sigma there.

use serde::{Deserialize, Serialize};

use crate::flow::FlowField;
use crate::lcs::ftle::{ftle, FtleField, Grid, Measure};
use crate::lcs::ridges::{extract, segment_intersection, Ridge, RidgeSettings};

/// FTLE fields of one direction at evenly spaced start times, with their ridges.
pub struct FieldSeries {
    /// Start time of the first field.
    pub t0: f64,
    /// Time between fields (> 0).
    pub dt: f64,
    pub fields: Vec<FtleField>,
    /// Ridges of each field (same order); may be empty lists.
    pub ridges: Vec<Vec<Ridge>>,
}

/// FTLE fields of `flow` over `duration` (signed: > 0 forward, < 0 backward) at start times
/// `t0 + k frame_step`, `k = 0..frames`, in `measure`, with their ridges; `progress()` after
/// each field.
#[allow(clippy::too_many_arguments)]
pub fn series<F: FlowField + Sync + ?Sized>(
    flow: &F,
    grid: &Grid,
    t0: f64,
    frame_step: f64,
    frames: usize,
    duration: f64,
    step: f64,
    measure: Measure,
    ridge_settings: &RidgeSettings,
    progress: &mut dyn FnMut(),
) -> FieldSeries {
    let mut fields = Vec::with_capacity(frames);
    let mut ridges = Vec::with_capacity(frames);
    for k in 0..frames {
        let f = ftle(flow, grid, t0 + k as f64 * frame_step, duration, step).in_measure(measure);
        ridges.push(extract(&f, ridge_settings));
        fields.push(f);
        progress();
    }
    FieldSeries {
        t0,
        dt: frame_step,
        fields,
        ridges,
    }
}

/// Bilinear interpolation of a field at `(x, y)`, clamped to its grid.
pub fn sample_field(f: &FtleField, x: f64, y: f64) -> f64 {
    let g = &f.grid;
    let fx = ((x - g.x_min) / g.dx()).clamp(0.0, (g.nx - 1) as f64);
    let fy = ((y - g.y_min) / g.dy()).clamp(0.0, (g.ny - 1) as f64);
    let (i, j) = (
        (fx.floor() as usize).min(g.nx - 2),
        (fy.floor() as usize).min(g.ny - 2),
    );
    let (a, b) = (fx - i as f64, fy - j as f64);
    let s = |ii: usize, jj: usize| f.sigma[jj * g.nx + ii];
    (1.0 - b) * ((1.0 - a) * s(i, j) + a * s(i + 1, j))
        + b * ((1.0 - a) * s(i, j + 1) + a * s(i + 1, j + 1))
}

impl FieldSeries {
    /// The series' value at `(x, y, t)`.
    pub fn sample(&self, x: f64, y: f64, t: f64) -> f64 {
        let n = self.fields.len();
        let u = ((t - self.t0) / self.dt).clamp(0.0, (n - 1) as f64);
        let k = (u.floor() as usize).min(n.saturating_sub(2));
        if n == 1 {
            return sample_field(&self.fields[0], x, y);
        }
        let w = u - k as f64;
        (1.0 - w) * sample_field(&self.fields[k], x, y)
            + w * sample_field(&self.fields[k + 1], x, y)
    }

    /// Index of the field nearest `t`.
    pub fn nearest(&self, t: f64) -> usize {
        let u = ((t - self.t0) / self.dt).round();
        (u.max(0.0) as usize).min(self.fields.len() - 1)
    }
}

/// A trajectory crossing a ridge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// Time of the crossing (interpolated along the segment).
    pub t: f64,
    pub x: f64,
    pub y: f64,
    /// `repelling` (forward-time ridge) or `attracting` (backward-time ridge).
    pub kind: String,
    /// Sigma of the ridge at the crossing.
    pub sigma: f64,
}

/// The crossings of the trajectory `(t, x, y)` with the ridges of `series` (of `kind`).
pub fn crossings(traj: &[(f64, f64, f64)], series: &FieldSeries, kind: &str) -> Vec<Crossing> {
    let mut out = Vec::new();
    for w in traj.windows(2) {
        let (t0, x0, y0) = w[0];
        let (t1, x1, y1) = w[1];
        let k = series.nearest(t0);
        for ridge in &series.ridges[k] {
            for (seg, sig) in ridge.points.windows(2).zip(ridge.sigma.windows(2)) {
                if let Some((s, r)) = segment_intersection([x0, y0], [x1, y1], seg[0], seg[1]) {
                    out.push(Crossing {
                        t: t0 + s * (t1 - t0),
                        x: x0 + s * (x1 - x0),
                        y: y0 + s * (y1 - y0),
                        kind: kind.to_string(),
                        sigma: sig[0] + r * (sig[1] - sig[0]),
                    });
                }
            }
        }
    }
    out.sort_by(|a, b| a.t.total_cmp(&b.t));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::DoubleGyre;

    /// sigma = exp(-(x - 1)^2 / 0.01): one ridge along x = 1.
    fn ridge_field() -> FtleField {
        let grid = Grid::over(DoubleGyre::default().domain(), 81, 41);
        let mut sigma = Vec::new();
        for _row in 0..grid.ny {
            for i in 0..grid.nx {
                sigma.push((-(grid.x(i) - 1.0).powi(2) / 0.01).exp());
            }
        }
        FtleField {
            grid,
            duration: 1.0,
            xi: vec![[1.0, 0.0]; sigma.len()],
            sigma,
        }
    }

    #[test]
    fn sampling_reproduces_node_values_and_interpolates_in_time() {
        let f = ridge_field();
        let mut g = f.clone();
        g.sigma.iter_mut().for_each(|v| *v += 1.0);
        let series = FieldSeries {
            t0: 2.0,
            dt: 0.5,
            fields: vec![f.clone(), g],
            ridges: vec![vec![], vec![]],
        };
        let (x, y) = (f.grid.x(40), f.grid.y(20));
        assert_eq!(series.sample(x, y, 2.0), f.sigma[20 * 81 + 40]);
        assert!((series.sample(x, y, 2.25) - (f.sigma[20 * 81 + 40] + 0.5)).abs() < 1e-12);
        assert!((series.sample(x, y, 9.0) - (f.sigma[20 * 81 + 40] + 1.0)).abs() < 1e-12);
    }

    #[test]
    fn a_straight_trajectory_crosses_the_known_ridge_once() {
        let f = ridge_field();
        let ridges = vec![extract(&f, &RidgeSettings::default())];
        let series = FieldSeries {
            t0: 0.0,
            dt: 1.0,
            fields: vec![f],
            ridges,
        };
        // From x = 0.5 to x = 1.5 at y = 0.5 over t in [0, 10].
        let traj: Vec<(f64, f64, f64)> = (0..=100)
            .map(|m| (0.1 * m as f64, 0.5 + 0.01 * m as f64, 0.5))
            .collect();
        let c = crossings(&traj, &series, "repelling");
        assert_eq!(c.len(), 1, "{c:?}");
        assert!(
            (c[0].x - 1.0).abs() < 2e-3 && (c[0].t - 5.0).abs() < 0.2,
            "{:?}",
            c[0]
        );
        assert!(c[0].sigma > 0.99);
    }
}

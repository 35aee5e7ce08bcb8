//! Finite-time Lyapunov exponents of a flow on a grid of drifters.
//!
//! Drifters start on the nodes `x_i = x_min + i (x_max - x_min) / (nx - 1)`, `y_j` likewise
//! (row-major storage, index `j * nx + i`: row `j` is `y_j`), at model time `t0`, and are
//! advected over `T` (`T < 0`: backward) by fixed-step classical RK4 with step `h`
//! (`n = ceil(|T| / h)` steps of `T / n`). Then, as in the seed paper:
//!
//! ```text
//! DPhi  by central differences over the drifter grid (one-sided on the border)
//! C     = DPhi' DPhi                         (right Cauchy-Green tensor)
//! sigma = ln(sqrt(lambda_max(C))) / |T|      (closed-form 2x2 eigenvalues)
//! ```
//!
//! and the dominant eigenvector `xi_max` of `C` (needed for ridges). Forward FTLE (`T > 0`)
//! marks repelling structures, backward (`T < 0`) attracting ones. Units: model units; sigma in
//! 1 / model time.
//!
//! The seed's code (`ftle_calc.py`) plots another measure of the same tensor,
//! [`Measure::Stretch`]: `lambda_max(C) / |T|`, min-max normalised to `[0, 1]` over each field
//! (dimensionless). It is a monotone function of sigma, so its ridge lines are sigma's; a
//! threshold at a fraction of its maximum keeps only the strongest of them.
//!
//! Speed: drifters are advected in rows (rayon, one task per block of rows). The double gyre
//! overrides [`FlowField::advect`] with a kernel that evaluates the time terms once per stage
//! for a whole row and uses a branch-free polynomial `sin(pi z)` / `cos(pi z)`, so the inner
//! loop vectorizes (AVX2 + FMA chosen at run time where the CPU has them).

use rayon::prelude::*;

use crate::flow::{Domain, FlowField};
use crate::validate::{check_min, invalid, InvalidField};

/// A regular grid of drifters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Grid {
    pub x_min: f64,
    pub x_max: f64,
    pub nx: usize,
    pub y_min: f64,
    pub y_max: f64,
    pub ny: usize,
}

impl Grid {
    /// The whole domain with `nx x ny` nodes.
    pub fn over(d: Domain, nx: usize, ny: usize) -> Self {
        Self {
            x_min: d.x_min,
            x_max: d.x_max,
            nx,
            y_min: d.y_min,
            y_max: d.y_max,
            ny,
        }
    }
    /// Node spacing in x.
    pub fn dx(&self) -> f64 {
        (self.x_max - self.x_min) / (self.nx - 1) as f64
    }
    /// Node spacing in y.
    pub fn dy(&self) -> f64 {
        (self.y_max - self.y_min) / (self.ny - 1) as f64
    }
    /// `x_i`.
    pub fn x(&self, i: usize) -> f64 {
        self.x_min + i as f64 * self.dx()
    }
    /// `y_j`.
    pub fn y(&self, j: usize) -> f64 {
        self.y_min + j as f64 * self.dy()
    }
    /// Checks the grid: at least 3 nodes per axis, finite, ordered, inside `domain`.
    pub fn validate(&self, domain: &Domain) -> Result<(), InvalidField> {
        if self.nx < 3 {
            return Err(invalid("ftle.nx", format!("must be >= 3, got {}", self.nx)));
        }
        if self.ny < 3 {
            return Err(invalid("ftle.ny", format!("must be >= 3, got {}", self.ny)));
        }
        if self.nx.saturating_mul(self.ny) > 50_000_000 {
            return Err(invalid("ftle.nx", "nx * ny must be <= 5e7"));
        }
        for (name, v) in [
            ("ftle.x_min", self.x_min),
            ("ftle.x_max", self.x_max),
            ("ftle.y_min", self.y_min),
            ("ftle.y_max", self.y_max),
        ] {
            check_min(name, v, f64::NEG_INFINITY, false)?;
        }
        if self.x_max <= self.x_min || self.y_max <= self.y_min {
            return Err(invalid(
                "ftle.x_max",
                "the grid must have x_max > x_min and y_max > y_min",
            ));
        }
        let inside =
            domain.contains([self.x_min, self.y_min]) && domain.contains([self.x_max, self.y_max]);
        if !inside {
            return Err(invalid(
                "ftle.grid",
                format!(
                    "[{}, {}] x [{}, {}] is outside the flow domain [{}, {}] x [{}, {}]",
                    self.x_min,
                    self.x_max,
                    self.y_min,
                    self.y_max,
                    domain.x_min,
                    domain.x_max,
                    domain.y_min,
                    domain.y_max
                ),
            ));
        }
        Ok(())
    }
}

/// Integration step `h` of the flow maps (model time). Default 0.1: on the double gyre at
/// T = 15 it changes sigma by at most 3e-4 on the sharpest ridges and 2.4e-6 elsewhere against
/// h = 0.0125 (201 x 101 grid; `docs/ftle.md`).
pub const DEFAULT_STEP: f64 = 0.1;

/// Final drifter positions on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowMap {
    pub grid: Grid,
    /// `x` of each drifter after the advection, row-major.
    pub x: Vec<f64>,
    /// `y` likewise.
    pub y: Vec<f64>,
}

/// Advects the grid's drifters through `flow` from `t0` over `duration` with RK4 steps of at
/// most `step`.
pub fn flow_map<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    t0: f64,
    duration: f64,
    step: f64,
) -> FlowMap {
    let n = grid.nx * grid.ny;
    let mut xs = vec![0.0; n];
    let mut ys = vec![0.0; n];
    if flow.data_span().is_some() {
        // A flow from data advances all drifters together, one pass through its frames
        // (it parallelizes within the pass).
        for (k, (x, y)) in xs.iter_mut().zip(ys.iter_mut()).enumerate() {
            (*x, *y) = (grid.x(k % grid.nx), grid.y(k / grid.nx));
        }
        flow.advect(&mut xs, &mut ys, t0, duration, step);
        return FlowMap {
            grid: *grid,
            x: xs,
            y: ys,
        };
    }
    // Blocks of rows: enough tasks to balance two to a few dozen cores, long enough rows for
    // the vector kernel.
    let rows_per_task = (grid.ny / 64).max(1);
    xs.par_chunks_mut(grid.nx * rows_per_task)
        .zip(ys.par_chunks_mut(grid.nx * rows_per_task))
        .enumerate()
        .for_each(|(b, (bx, by))| {
            for (r, (rx, ry)) in bx
                .chunks_mut(grid.nx)
                .zip(by.chunks_mut(grid.nx))
                .enumerate()
            {
                let y = grid.y(b * rows_per_task + r);
                for (i, (px, py)) in rx.iter_mut().zip(ry.iter_mut()).enumerate() {
                    *px = grid.x(i);
                    *py = y;
                }
                flow.advect(rx, ry, t0, duration, step);
            }
        });
    FlowMap {
        grid: *grid,
        x: xs,
        y: ys,
    }
}

/// An FTLE field and the dominant Cauchy-Green eigenvectors.
#[derive(Debug, Clone, PartialEq)]
pub struct FtleField {
    pub grid: Grid,
    /// Integration time `T` (negative: backward).
    pub duration: f64,
    /// `sigma`, row-major (1 / model time).
    pub sigma: Vec<f64>,
    /// Unit dominant eigenvector of `C` at each node.
    pub xi: Vec<[f64; 2]>,
}

impl FtleField {
    /// The largest finite value.
    pub fn max(&self) -> f64 {
        self.sigma
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// What a field's nodes hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Measure {
    /// `sigma = ln(sqrt(lambda_max)) / |T|`, the seed paper's equation (1 / model time).
    Exponent,
    /// `lambda_max / |T|` min-max normalised over the field, the seed's code (`ftle_calc.py`).
    Stretch,
}

impl std::str::FromStr for Measure {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::validate::variant_from_str(s)
    }
}

impl FtleField {
    /// The field in `measure` (from sigma, which it holds): [`Measure::Stretch`] maps each
    /// node to `exp(2 |T| sigma) / |T|` and then `(v - min) / (max - min)` over the finite
    /// nodes (all 0 on a constant field). Eigenvectors are kept.
    pub fn in_measure(self, measure: Measure) -> FtleField {
        match measure {
            Measure::Exponent => self,
            Measure::Stretch => {
                let t = self.duration.abs();
                let lam: Vec<f64> = self.sigma.iter().map(|s| (2.0 * t * s).exp() / t).collect();
                let finite = lam.iter().copied().filter(|v| v.is_finite());
                let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
                let span = hi - lo;
                let sigma = lam
                    .iter()
                    .map(|v| if span > 0.0 { (v - lo) / span } else { 0.0 })
                    .collect();
                FtleField { sigma, ..self }
            }
        }
    }
}

/// Central difference of `f` along one axis at index `k` of `n` (one-sided at the ends).
#[inline]
fn diff(f: impl Fn(usize) -> f64, k: usize, n: usize, h: f64) -> f64 {
    if k == 0 {
        (f(1) - f(0)) / h
    } else if k == n - 1 {
        (f(n - 1) - f(n - 2)) / h
    } else {
        (f(k + 1) - f(k - 1)) / (2.0 * h)
    }
}

/// The largest eigenvalue of a symmetric 2x2 `[[a, b], [b, d]]` and its unit eigenvector.
#[inline]
pub fn dominant_eigen(a: f64, b: f64, d: f64) -> (f64, [f64; 2]) {
    let half_tr = 0.5 * (a + d);
    let disc = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let lam = half_tr + disc;
    // (b, lam - a) and (lam - d, b) both solve the eigen-equation; take the longer.
    let v1 = [b, lam - a];
    let v2 = [lam - d, b];
    // Plain square roots, not `hypot`: C's entries are far from overflow, and `hypot` was a
    // tenth of an FTLE field's cost.
    let (n1, n2) = (
        (v1[0] * v1[0] + v1[1] * v1[1]).sqrt(),
        (v2[0] * v2[0] + v2[1] * v2[1]).sqrt(),
    );
    let v = if n1 >= n2 { v1 } else { v2 };
    let nv = n1.max(n2);
    if nv > 0.0 {
        (lam, [v[0] / nv, v[1] / nv])
    } else {
        (lam, [1.0, 0.0])
    }
}

/// `sigma` and the dominant eigenvector of `C = F' F` for a flow-map gradient `F`
/// (`f[i][j] = d Phi_i / d x_j`), `inv_t = 1 / |T|`.
#[inline]
fn from_gradient(f: [[f64; 2]; 2], inv_t: f64) -> (f64, [f64; 2]) {
    let c11 = f[0][0] * f[0][0] + f[1][0] * f[1][0];
    let c12 = f[0][0] * f[0][1] + f[1][0] * f[1][1];
    let c22 = f[0][1] * f[0][1] + f[1][1] * f[1][1];
    let (lam, v) = dominant_eigen(c11, c12, c22);
    (0.5 * lam.ln() * inv_t, v)
}

/// An FTLE field from per-row flow-map gradients: `row(j, out)` fills `out[i]` with the
/// gradient at node `(i, j)`; rows run in parallel.
fn field_from_gradients(
    grid: &Grid,
    duration: f64,
    row: impl Fn(usize, &mut [[[f64; 2]; 2]]) + Sync,
) -> FtleField {
    let nx = grid.nx;
    let inv_t = 1.0 / duration.abs();
    let mut sigma = vec![0.0; nx * grid.ny];
    let mut xi = vec![[0.0; 2]; nx * grid.ny];
    sigma
        .par_chunks_mut(nx)
        .zip(xi.par_chunks_mut(nx))
        .enumerate()
        .for_each(|(j, (srow, xrow))| {
            let mut grads = vec![[[0.0; 2]; 2]; nx];
            row(j, &mut grads);
            for (i, f) in grads.iter().enumerate() {
                (srow[i], xrow[i]) = from_gradient(*f, inv_t);
            }
        });
    FtleField {
        grid: *grid,
        duration,
        sigma,
        xi,
    }
}

/// FTLE with the flow-map gradient from an auxiliary stencil: four extra drifters at
/// `(x +- delta, y)` and `(x, y +- delta)` around each node (pulled inside the flow's domain
/// at the walls), so the gradient no longer depends on the grid spacing. Costs four times the
/// drifters; for coarse grids.
pub fn ftle_aux<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    t0: f64,
    duration: f64,
    step: f64,
    delta: f64,
) -> FtleField {
    let d = flow.domain();
    let nx = grid.nx;
    field_from_gradients(grid, duration, |j, grads| {
        let y = grid.y(j);
        let (yd, yu) = ((y - delta).max(d.y_min), (y + delta).min(d.y_max));
        // Per node: left, right, down, up.
        let mut xs = Vec::with_capacity(4 * nx);
        let mut ys = Vec::with_capacity(4 * nx);
        let mut spans = Vec::with_capacity(nx);
        for i in 0..nx {
            let x = grid.x(i);
            let (xl, xr) = ((x - delta).max(d.x_min), (x + delta).min(d.x_max));
            xs.extend([xl, xr, x, x]);
            ys.extend([y, y, yd, yu]);
            spans.push((xr - xl, yu - yd));
        }
        flow.advect(&mut xs, &mut ys, t0, duration, step);
        for (i, (g, (sx, sy))) in grads.iter_mut().zip(spans).enumerate() {
            let k = 4 * i;
            *g = [
                [(xs[k + 1] - xs[k]) / sx, (xs[k + 3] - xs[k + 2]) / sy],
                [(ys[k + 1] - ys[k]) / sx, (ys[k + 3] - ys[k + 2]) / sy],
            ];
        }
    })
}

/// FTLE from a flow map over `duration`.
pub fn ftle_from_map(map: &FlowMap, duration: f64) -> FtleField {
    let g = map.grid;
    let (nx, ny) = (g.nx, g.ny);
    let (hx, hy) = (g.dx(), g.dy());
    let at = |i: usize, j: usize| j * nx + i;
    field_from_gradients(&g, duration, |j, grads| {
        for (i, f) in grads.iter_mut().enumerate() {
            *f = [
                [
                    diff(|k| map.x[at(k, j)], i, nx, hx),
                    diff(|k| map.x[at(i, k)], j, ny, hy),
                ],
                [
                    diff(|k| map.y[at(k, j)], i, nx, hx),
                    diff(|k| map.y[at(i, k)], j, ny, hy),
                ],
            ];
        }
    })
}

/// The FTLE field of `flow` on `grid` from `t0` over `duration`.
pub fn ftle<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    t0: f64,
    duration: f64,
    step: f64,
) -> FtleField {
    ftle_from_map(&flow_map(flow, grid, t0, duration, step), duration)
}

/// Checks the FTLE time parameters.
pub fn validate_times(t0: f64, duration: f64, step: f64) -> Result<(), InvalidField> {
    check_min("ftle.t0", t0, f64::NEG_INFINITY, false)?;
    if !duration.is_finite() || duration == 0.0 {
        return Err(invalid(
            "ftle.duration",
            format!("must be finite and non-zero, got {duration}"),
        ));
    }
    check_min("ftle.step", step, 0.0, true)?;
    if duration.abs() / step > 1e7 {
        return Err(invalid("ftle.step", "|duration| / step must be <= 1e7"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominant_eigen_of_known_matrices() {
        let (l, v) = dominant_eigen(3.0, 0.0, 1.0);
        assert_eq!(l, 3.0);
        assert_eq!(v, [1.0, 0.0]);
        let (l, v) = dominant_eigen(1.0, 0.0, 3.0);
        assert_eq!(l, 3.0);
        assert!((v[0].abs()) < 1e-15 && (v[1].abs() - 1.0).abs() < 1e-15);
        let (l, v) = dominant_eigen(2.0, 1.0, 2.0);
        assert!((l - 3.0).abs() < 1e-15);
        assert!((v[0] - v[1]).abs() < 1e-15);
    }

    #[test]
    fn the_stretch_measure_is_the_normalised_eigenvalue_over_t() {
        let grid = Grid::over(crate::flow::DoubleGyre::default().domain(), 3, 3);
        // lambda_max = exp(2 |T| sigma): with |T| = 2 and sigma = ln(lambda) / 4.
        let lambdas = [1.0, 2.0, 5.0, 3.0, 1.0, 1.0, 9.0, 4.0, 1.0];
        let f = FtleField {
            grid,
            duration: -2.0,
            sigma: lambdas.iter().map(|l: &f64| l.ln() / 4.0).collect(),
            xi: vec![[1.0, 0.0]; 9],
        };
        let g = f.clone().in_measure(Measure::Stretch);
        for (v, l) in g.sigma.iter().zip(lambdas) {
            // (l / 2 - 1 / 2) / (9 / 2 - 1 / 2)
            assert!((v - (l - 1.0) / 8.0).abs() < 1e-12, "{v} for lambda {l}");
        }
        assert_eq!(g.xi, f.xi);
        assert_eq!(f.clone().in_measure(Measure::Exponent), f);
    }

    #[test]
    fn grid_validation_names_fields() {
        let d = crate::flow::DoubleGyre::default().domain();
        assert_eq!(
            Grid::over(d, 2, 10).validate(&d).unwrap_err().field,
            "ftle.nx"
        );
        assert_eq!(
            Grid::over(d, 10, 1).validate(&d).unwrap_err().field,
            "ftle.ny"
        );
        let mut g = Grid::over(d, 10, 10);
        g.x_max = 2.5;
        assert_eq!(g.validate(&d).unwrap_err().field, "ftle.grid");
        assert_eq!(
            validate_times(0.0, 0.0, 0.05).unwrap_err().field,
            "ftle.duration"
        );
        assert_eq!(
            validate_times(f64::NAN, 1.0, 0.05).unwrap_err().field,
            "ftle.t0"
        );
    }
}

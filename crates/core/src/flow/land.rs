//! Land on a grid, for the planner: each node's distance to the coast or the grid's edge, and
//! the cost that keeps the plan off land ([`super::FlowField::keep_out`] of a gridded flow).
//!
//! # Distance
//!
//! On nodes `x_i = i dx`, `y_j = j dy` (model lengths) with a land mask, the distance of a node
//! is
//!
//! ```text
//! s = min( d_land - max(dx, dy) / 2,  i dx,  (nx - 1 - i) dx,  j dy,  (ny - 1 - j) dy )
//! ```
//!
//! with `d_land` the exact Euclidean distance to the nearest land node (0 on land, so `s < 0`
//! there): the coast runs half a cell from the land nodes. `d_land^2` is the squared distance
//! transform of Felzenszwalb & Huttenlocher (*Distance Transforms of Sampled Functions*, 2012),
//! one axis after the other: along each row, then each column, the lower envelope of the
//! parabolas `f[p] + (x - x_p)^2`, in `O(n)` per line. A grid without land gets `d_land` of
//! about `1e15` (the transform's stand-in for infinity), so the edge decides.
//!
//! # Keep-out cost
//!
//! With margin `m` and weight `w` (1 / model time, like the state cost `Q |x - g|^2`), the cost
//! at distance `s` and its derivatives through `s`'s gradient `ds` and Hessian `d2s`:
//!
//! ```text
//! z = (m - s) / m,   P = w z^3   (s < m; 0 beyond)
//! dP = -3 w z^2 / m ds,   d2P = 6 w z / m^2 ds ds' - 3 w z^2 / m d2s
//! ```

use super::{Mat2, Vec2};

/// The transform's stand-in for infinity: the squared distance of a node without land.
const FAR_SQUARED: f64 = 1e30;

/// Each node's distance to the coast or the edge, whichever is nearer (model length),
/// row-major (`j * nx + i`); negative on land. `land` is row-major over `nx x ny` nodes spaced
/// `dx`, `dy`.
pub fn coast_distance(land: &[bool], nx: usize, ny: usize, dx: f64, dy: f64) -> Vec<f64> {
    let mut d2: Vec<f64> = land
        .iter()
        .map(|&x| if x { 0.0 } else { FAR_SQUARED })
        .collect();
    let mut buf = Vec::new();
    for j in 0..ny {
        let row: Vec<f64> = d2[j * nx..(j + 1) * nx].to_vec();
        edt_1d(&row, dx, &mut buf);
        d2[j * nx..(j + 1) * nx].copy_from_slice(&buf);
    }
    for i in 0..nx {
        let col: Vec<f64> = (0..ny).map(|j| d2[j * nx + i]).collect();
        edt_1d(&col, dy, &mut buf);
        for j in 0..ny {
            d2[j * nx + i] = buf[j];
        }
    }
    let half = 0.5 * dx.max(dy);
    let mut out = vec![0.0; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let edge = (i as f64 * dx)
                .min((nx - 1 - i) as f64 * dx)
                .min(j as f64 * dy)
                .min((ny - 1 - j) as f64 * dy);
            // The coast runs half a cell from the land nodes.
            out[j * nx + i] = (d2[j * nx + i].sqrt() - half).min(edge);
        }
    }
    out
}

/// The 1-D squared distance transform of `f` (sample spacing `h`) into `out`: the lower
/// envelope of the parabolas `f[p] + (x - x_p)^2`.
fn edt_1d(f: &[f64], h: f64, out: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, 0.0);
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];
    let pos = |q: usize| q as f64 * h;
    let cross = |q: usize, p: usize| {
        ((f[q] + pos(q) * pos(q)) - (f[p] + pos(p) * pos(p))) / (2.0 * (pos(q) - pos(p)))
    };
    let mut k = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let mut s = cross(q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = cross(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for q in 0..n {
        while z[k + 1] < pos(q) {
            k += 1;
        }
        let p = v[k];
        out[q] = (pos(q) - pos(p)).powi(2) + f[p];
    }
}

/// The keep-out cost at distance `s` (gradient `ds`, Hessian `d2s`) with `margin` and
/// `weight`: `(P, dP, d2P)`, zero from the margin on.
pub fn keep_out_cost(s: f64, ds: Vec2, d2s: Mat2, margin: f64, weight: f64) -> (f64, Vec2, Mat2) {
    if s >= margin {
        return (0.0, [0.0; 2], [[0.0; 2]; 2]);
    }
    let z = (margin - s) / margin;
    let c1 = -3.0 * weight * z * z / margin;
    let c2 = 6.0 * weight * z / (margin * margin);
    let mut hess = [[0.0; 2]; 2];
    for a in 0..2 {
        for b in 0..2 {
            hess[a][b] = c2 * ds[a] * ds[b] + c1 * d2s[a][b];
        }
    }
    (weight * z * z * z, [c1 * ds[0], c1 * ds[1]], hess)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distances are f64 sums of a few squares: exact to rounding.
    const DIST_TOL: f64 = 1e-12;
    /// Central differences of the cost at step `FD_STEP`.
    const FD_STEP: f64 = 1e-6;
    const FD_TOL: f64 = 1e-5;

    #[test]
    fn distance_transform_is_exact_on_a_point() {
        let (nx, ny) = (9, 9);
        let mut land = vec![false; nx * ny];
        land[4 * nx + 4] = true;
        let d = coast_distance(&land, nx, ny, 0.1, 0.2);
        let at = |i: usize, j: usize| d[j * nx + i];
        // Half the larger spacing (0.2) from the land node to the coast.
        assert!((at(4, 4) + 0.1).abs() < DIST_TOL);
        assert!((at(5, 5) - ((0.01f64 + 0.04).sqrt() - 0.1)).abs() < DIST_TOL);
        assert!((at(4, 6) - (0.4 - 0.1)).abs() < DIST_TOL);
        // The edge is nearer than the land point here.
        assert_eq!(at(0, 4), 0.0);
        assert!((at(1, 4) - 0.1).abs() < DIST_TOL);
    }

    #[test]
    fn without_land_the_edge_decides() {
        let (nx, ny) = (5, 4);
        let d = coast_distance(&vec![false; nx * ny], nx, ny, 1.0, 2.0);
        assert_eq!(d[0], 0.0);
        assert_eq!(d[nx + 2], 2.0);
        assert_eq!(d[2 * nx + 2], 2.0);
    }

    #[test]
    fn the_cost_is_zero_beyond_the_margin_and_its_derivatives_are_exact() {
        let (m, w) = (0.5, 3.0);
        assert_eq!(
            keep_out_cost(0.6, [1.0, 0.0], [[0.0; 2]; 2], m, w),
            (0.0, [0.0; 2], [[0.0; 2]; 2])
        );
        assert_eq!(keep_out_cost(0.0, [1.0, 0.0], [[0.0; 2]; 2], m, w).0, w);
        // Along s(p) = |p|^2 / 2 (ds = p, d2s = I), P(p) = P(s(p)): compare with differences.
        let cost = |p: Vec2| {
            let s = 0.5 * (p[0] * p[0] + p[1] * p[1]);
            keep_out_cost(s, p, [[1.0, 0.0], [0.0, 1.0]], m, w)
        };
        let p = [0.3, 0.5];
        let (_, g, h) = cost(p);
        for a in 0..2 {
            let mut hi = p;
            let mut lo = p;
            hi[a] += FD_STEP;
            lo[a] -= FD_STEP;
            let (ph, gh, _) = cost(hi);
            let (pl, gl, _) = cost(lo);
            assert!(
                (g[a] - (ph - pl) / (2.0 * FD_STEP)).abs() < FD_TOL,
                "dP/dp{a}"
            );
            for b in 0..2 {
                let fd = (gh[b] - gl[b]) / (2.0 * FD_STEP);
                assert!((h[b][a] - fd).abs() < FD_TOL, "d2P/dp{b}dp{a}");
            }
        }
    }
}

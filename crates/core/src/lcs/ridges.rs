//! FTLE ridges (Lagrangian coherent structures) by the second-derivative criterion.
//!
//! With `xi` the dominant Cauchy-Green eigenvector (the direction of strongest stretching,
//! normal to the structure), a ridge point satisfies
//!
//! ```text
//! d sigma / d xi = grad(sigma) . xi = 0,   d2 sigma / d xi2 = xi' H(sigma) xi < 0,
//! sigma >= sigma_fraction * max(sigma)
//! ```
//!
//! Gradient and Hessian of sigma are central differences on the grid. Zero crossings of
//! `grad(sigma) . xi` are found on grid edges (the eigenvector's sign is aligned between the
//! two ends first), placed by linear interpolation, and joined cell by cell into polylines
//! (marching squares); polylines shorter than `min_points` are dropped; the border rows and
//! columns, with no second derivatives, carry none. Forward-time fields
//! give repelling structures, backward-time fields attracting ones.
//!
//! The same extraction gives the structures as the seed's code draws them
//! ([`RidgeKind::Contour`]): the level set `sigma_n = level` of the min-max normalised field
//! `sigma_n = (sigma - min) / (max - min)` (`ftle_calc.py` normalises each frame so, and
//! `sim_ftle.py` draws matplotlib's default contour levels of it, of which 0.15 is the lowest
//! for a field spanning `[0, 1]`): zero crossings of `sigma_n - level` on grid edges, joined
//! into polylines the same way, with no curvature or fraction-of-maximum condition.
//!
//! Geometry on ridges: whether a segment crosses one ([`segment_crosses`]), and the points where
//! a repelling and an attracting ridge cross ([`intersections`]), by segment intersection with
//! bounding boxes of runs of [`CHUNK`] segments; a point's Euclidean distance to the nearest
//! ridge ([`distance_to_ridges`], model length).

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::lcs::ftle::FtleField;

/// The lowest contour level matplotlib draws by default for a field spanning `[0, 1]` (its
/// levels are 0, 0.15, ..., 1.05), as the seed's `sim_ftle.py` draws the normalised FTLE.
pub const SEED_CONTOUR_LEVEL: f64 = 0.15;

/// What counts as a structure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RidgeKind {
    /// The second-derivative ridge of the module header (above `sigma_fraction` of the
    /// maximum; 0: every crest).
    Crest,
    /// The level set `sigma_n = level` of the min-max normalised field (the seed's drawing).
    Contour { level: f64 },
}

/// Ridge-extraction thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RidgeSettings {
    /// Crests (default) or contour lines.
    pub kind: RidgeKind,
    /// Keep crest points with sigma at least this fraction of the field's maximum. Default
    /// 0.5.
    pub sigma_fraction: f64,
    /// Drop polylines with fewer points. Default 8.
    pub min_points: usize,
}

impl Default for RidgeSettings {
    fn default() -> Self {
        Self {
            kind: RidgeKind::Crest,
            sigma_fraction: 0.5,
            min_points: 8,
        }
    }
}

/// One ridge: a polyline in model coordinates and the sigma along it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ridge {
    pub points: Vec<[f64; 2]>,
    pub sigma: Vec<f64>,
}

impl Ridge {
    /// Mean sigma along the ridge.
    pub fn mean_sigma(&self) -> f64 {
        self.sigma.iter().sum::<f64>() / self.sigma.len().max(1) as f64
    }
}

/// Per-node derivative data.
struct NodeData {
    /// `grad(sigma) . xi` with the node's own eigenvector.
    xi: [f64; 2],
    grad: [f64; 2],
    hess: [[f64; 2]; 2],
}

fn derivatives(f: &FtleField) -> Vec<NodeData> {
    let g = f.grid;
    let (nx, ny) = (g.nx, g.ny);
    let (hx, hy) = (g.dx(), g.dy());
    let s = |i: usize, j: usize| f.sigma[j * nx + i];
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (il, ir) = (i.saturating_sub(1), (i + 1).min(nx - 1));
            let (jd, ju) = (j.saturating_sub(1), (j + 1).min(ny - 1));
            let gx = (s(ir, j) - s(il, j)) / ((ir - il) as f64 * hx);
            let gy = (s(i, ju) - s(i, jd)) / ((ju - jd) as f64 * hy);
            let interior = i > 0 && i < nx - 1 && j > 0 && j < ny - 1;
            let hess = if interior {
                let sxx = (s(i + 1, j) - 2.0 * s(i, j) + s(i - 1, j)) / (hx * hx);
                let syy = (s(i, j + 1) - 2.0 * s(i, j) + s(i, j - 1)) / (hy * hy);
                let sxy = (s(i + 1, j + 1) - s(i + 1, j - 1) - s(i - 1, j + 1) + s(i - 1, j - 1))
                    / (4.0 * hx * hy);
                [[sxx, sxy], [sxy, syy]]
            } else {
                [[0.0; 2]; 2]
            };
            out.push(NodeData {
                xi: f.xi[j * nx + i],
                grad: [gx, gy],
                hess,
            });
        }
    }
    out
}

/// Where the crest condition holds on the edge `a`-`b` (nodes): the interpolation weight from
/// `a` and the sigma there, if a ridge crosses it above `level`.
fn crest_crossing(
    field: &FtleField,
    d: &[NodeData],
    level: f64,
    a: usize,
    b: usize,
) -> Option<(f64, f64)> {
    let (na, nb) = (&d[a], &d[b]);
    let flip = if na.xi[0] * nb.xi[0] + na.xi[1] * nb.xi[1] < 0.0 {
        -1.0
    } else {
        1.0
    };
    let xb = [flip * nb.xi[0], flip * nb.xi[1]];
    let fa = na.grad[0] * na.xi[0] + na.grad[1] * na.xi[1];
    let fb = nb.grad[0] * xb[0] + nb.grad[1] * xb[1];
    if fa == fb || fa.signum() == fb.signum() {
        return None;
    }
    let w = fa / (fa - fb);
    let sig = field.sigma[a] + w * (field.sigma[b] - field.sigma[a]);
    let curv = |n: &NodeData, x: [f64; 2]| {
        x[0] * (n.hess[0][0] * x[0] + n.hess[0][1] * x[1])
            + x[1] * (n.hess[1][0] * x[0] + n.hess[1][1] * x[1])
    };
    let c = (1.0 - w) * curv(na, na.xi) + w * curv(nb, xb);
    if sig < level || c >= 0.0 {
        return None;
    }
    Some((w, sig))
}

/// Extracts the ridges of `field`.
pub fn extract(field: &FtleField, s: &RidgeSettings) -> Vec<Ridge> {
    let g = field.grid;
    let (nx, ny) = (g.nx, g.ny);
    let d = derivatives(field);
    let level = s.sigma_fraction * field.max();
    let (lo, hi) = field
        .sigma
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    // Crossing on the edge between nodes a and b, if any: (point, sigma).
    let crossing = |a: usize, b: usize, pa: [f64; 2], pb: [f64; 2]| -> Option<([f64; 2], f64)> {
        let (w, sig) = match s.kind {
            RidgeKind::Crest => crest_crossing(field, &d, level, a, b)?,
            RidgeKind::Contour { level: l } => {
                let at = lo + l * (hi - lo);
                let (fa, fb) = (field.sigma[a] - at, field.sigma[b] - at);
                if !(fa.is_finite() && fb.is_finite()) || fa == fb || fa.signum() == fb.signum() {
                    return None;
                }
                (fa / (fa - fb), at)
            }
        };
        Some((
            [pa[0] + w * (pb[0] - pa[0]), pa[1] + w * (pb[1] - pa[1])],
            sig,
        ))
    };
    let node = |i: usize, j: usize| j * nx + i;
    let pos = |i: usize, j: usize| [g.x(i), g.y(j)];
    // Edge ids: horizontal (i, j)-(i+1, j) -> 2 * node, vertical (i, j)-(i, j+1) -> 2 * node + 1.
    let mut points: HashMap<usize, ([f64; 2], f64)> = HashMap::new();
    for j in 0..ny {
        for i in 0..nx {
            if i + 1 < nx {
                if let Some(c) = crossing(node(i, j), node(i + 1, j), pos(i, j), pos(i + 1, j)) {
                    points.insert(2 * node(i, j), c);
                }
            }
            if j + 1 < ny {
                if let Some(c) = crossing(node(i, j), node(i, j + 1), pos(i, j), pos(i, j + 1)) {
                    points.insert(2 * node(i, j) + 1, c);
                }
            }
        }
    }
    // Segments: cells with exactly two crossing edges.
    let mut adj: HashMap<usize, Vec<usize>> = HashMap::new();
    for j in 0..ny.saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            let edges = [
                2 * node(i, j),
                2 * node(i, j + 1),
                2 * node(i, j) + 1,
                2 * node(i + 1, j) + 1,
            ];
            let hit: Vec<usize> = edges
                .iter()
                .copied()
                .filter(|e| points.contains_key(e))
                .collect();
            if hit.len() == 2 {
                adj.entry(hit[0]).or_default().push(hit[1]);
                adj.entry(hit[1]).or_default().push(hit[0]);
            }
        }
    }
    // Chain segments into polylines, starting from ends (degree 1), then loops.
    let mut used: HashMap<usize, bool> = HashMap::new();
    let mut ridges = Vec::new();
    let mut starts: Vec<usize> = adj
        .iter()
        .filter(|(_, v)| v.len() == 1)
        .map(|(k, _)| *k)
        .collect();
    starts.sort_unstable();
    let mut rest: Vec<usize> = adj.keys().copied().collect();
    rest.sort_unstable();
    for start in starts.into_iter().chain(rest) {
        if used.get(&start).copied().unwrap_or(false) {
            continue;
        }
        let mut chain = vec![start];
        used.insert(start, true);
        let mut cur = start;
        loop {
            let next = adj[&cur]
                .iter()
                .copied()
                .find(|n| !used.get(n).copied().unwrap_or(false));
            match next {
                Some(n) => {
                    used.insert(n, true);
                    chain.push(n);
                    cur = n;
                }
                None => break,
            }
        }
        if chain.len() >= s.min_points {
            ridges.push(Ridge {
                points: chain.iter().map(|e| points[e].0).collect(),
                sigma: chain.iter().map(|e| points[e].1).collect(),
            });
        }
    }
    ridges.sort_by(|a, b| b.mean_sigma().total_cmp(&a.mean_sigma()));
    ridges
}

/// Intersection parameters `(s, r)` of the segments `p + s (q - p)` and `a + r (b - a)`,
/// half-open in both (`0 <= s, r < 1`), so a crossing through a shared vertex counts once.
pub fn segment_intersection(
    p: [f64; 2],
    q: [f64; 2],
    a: [f64; 2],
    b: [f64; 2],
) -> Option<(f64, f64)> {
    let d1 = [q[0] - p[0], q[1] - p[1]];
    let d2 = [b[0] - a[0], b[1] - a[1]];
    let den = d1[0] * d2[1] - d1[1] * d2[0];
    if den.abs() < 1e-300 {
        return None;
    }
    let e = [a[0] - p[0], a[1] - p[1]];
    let s = (e[0] * d2[1] - e[1] * d2[0]) / den;
    let r = (e[0] * d1[1] - e[1] * d1[0]) / den;
    ((0.0..1.0).contains(&s) && (0.0..1.0).contains(&r)).then_some((s, r))
}

/// Segments per bounding box in the ridge geometry.
pub const CHUNK: usize = 16;

/// `[x_min, y_min, x_max, y_max]` of points.
fn bbox(points: &[[f64; 2]]) -> [f64; 4] {
    points.iter().fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, p| {
            [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ]
        },
    )
}

fn overlap(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

/// Runs of at most [`CHUNK`] segments of each ridge (neighbouring runs share a point), with
/// their bounding boxes.
fn chunks(ridges: &[Ridge]) -> Vec<([f64; 4], &[[f64; 2]])> {
    let mut out = Vec::new();
    for r in ridges {
        let n = r.points.len();
        let mut i = 0;
        while i + 1 < n {
            let run = &r.points[i..(i + CHUNK + 1).min(n)];
            out.push((bbox(run), run));
            i += CHUNK;
        }
    }
    out
}

/// Whether the segment `p`-`q` crosses any of `ridges`.
pub fn segment_crosses(p: [f64; 2], q: [f64; 2], ridges: &[Ridge]) -> bool {
    let b = bbox(&[p, q]);
    chunks(ridges).iter().any(|(bb, run)| {
        overlap(&b, bb)
            && run
                .windows(2)
                .any(|w| segment_intersection(p, q, w[0], w[1]).is_some())
    })
}

/// The Euclidean distance from `p` to the nearest point of `ridges` (their polylines' segments),
/// infinite when there is none.
pub fn distance_to_ridges(p: [f64; 2], ridges: &[Ridge]) -> f64 {
    let mut best = f64::INFINITY;
    for r in ridges {
        for (k, a) in r.points.iter().enumerate() {
            let b = r.points.get(k + 1).unwrap_or(a);
            let d = [b[0] - a[0], b[1] - a[1]];
            let len2 = d[0] * d[0] + d[1] * d[1];
            let s = if len2 > 0.0 {
                (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = [a[0] + s * d[0] - p[0], a[1] + s * d[1] - p[1]];
            best = best.min(q[0].hypot(q[1]));
        }
    }
    best
}

/// The points where a ridge of `a` crosses a ridge of `b`.
pub fn intersections(a: &[Ridge], b: &[Ridge]) -> Vec<[f64; 2]> {
    let (ca, cb) = (chunks(a), chunks(b));
    let mut out = Vec::new();
    for (ba, ra) in &ca {
        for (_, rb) in cb.iter().filter(|(bb, _)| overlap(ba, bb)) {
            for s in ra.windows(2) {
                for t in rb.windows(2) {
                    if let Some((u, _)) = segment_intersection(s[0], s[1], t[0], t[1]) {
                        out.push([
                            s[0][0] + u * (s[1][0] - s[0][0]),
                            s[0][1] + u * (s[1][1] - s[0][1]),
                        ]);
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::FlowField;
    use crate::lcs::ftle::Grid;

    #[test]
    fn distance_to_a_polyline_by_hand() {
        let r = Ridge {
            points: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
            sigma: vec![1.0; 3],
        };
        let rs = [r];
        // Above the first segment's middle, beyond the corner, on the second segment's side.
        assert_eq!(distance_to_ridges([0.5, 0.3], &rs), 0.3);
        assert_eq!(distance_to_ridges([2.0, -1.0], &rs), 2f64.sqrt());
        assert_eq!(distance_to_ridges([1.25, 0.5], &rs), 0.25);
        assert_eq!(distance_to_ridges([1.0, 1.0], &rs), 0.0);
        assert_eq!(distance_to_ridges([0.0, 0.0], &[]), f64::INFINITY);
    }

    /// A synthetic field with a ridge along x = 1 (sigma = exp(-(x-1)^2 / w^2)), stretching
    /// along x: the ridge must come out as one vertical line at x = 1.
    #[test]
    fn finds_a_straight_synthetic_ridge() {
        let d = crate::flow::DoubleGyre::default().domain();
        let grid = Grid::over(d, 81, 41);
        let mut sigma = Vec::new();
        for _row in 0..grid.ny {
            for i in 0..grid.nx {
                let x = grid.x(i) + 0.0123;
                sigma.push((-(x - 1.0).powi(2) / 0.01).exp());
            }
        }
        let field = FtleField {
            grid,
            duration: 1.0,
            xi: vec![[1.0, 0.0]; sigma.len()],
            sigma,
        };
        let r = extract(&field, &RidgeSettings::default());
        assert_eq!(r.len(), 1, "{r:?}");
        // Every row but the two border rows (no second derivatives there).
        assert_eq!(r[0].points.len(), grid.ny - 2);
        for p in &r[0].points {
            assert!((p[0] + 0.0123 - 1.0).abs() < 2e-3, "{p:?}");
        }
    }

    fn line(from: [f64; 2], to: [f64; 2], n: usize) -> Ridge {
        let points: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let w = k as f64 / (n - 1) as f64;
                [
                    from[0] + w * (to[0] - from[0]),
                    from[1] + w * (to[1] - from[1]),
                ]
            })
            .collect();
        Ridge {
            sigma: vec![1.0; n],
            points,
        }
    }

    #[test]
    fn crossing_ridges_meet_once_where_the_lines_cross() {
        // x = 0.5 + 0.01 against y = 0.3, long enough to span several chunks.
        let a = [line([0.51, 0.0], [0.51, 1.0], 101)];
        let b = [
            line([0.0, 0.3], [2.0, 0.3], 77),
            line([0.0, 0.9], [0.4, 0.95], 9),
        ];
        let p = intersections(&a, &b);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!((p[0][0] - 0.51).abs() < 1e-12 && (p[0][1] - 0.3).abs() < 1e-12);
        assert!(segment_crosses([0.4, 0.5], [0.6, 0.52], &a));
        assert!(!segment_crosses([0.52, 0.5], [0.6, 0.52], &a));
        assert!(intersections(&a, &[]).is_empty());
    }
}

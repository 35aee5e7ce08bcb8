//! A current given on a grid: model output (HYCOM, CMEMS, ROMS, RTOFS), read at the edge.
//!
//! Nodes `x_i = x_0 + i dx`, `y_j = y_0 + j dy` (model frame: x east, y north, model lengths),
//! frames at model times `t_k = t_0 + k dt_f`, velocity in model units. The edge turns a file's
//! lat/lon (or projected metres), its CF time axis and its m/s into these through
//! [`crate::frames`] and hands the frames in through a [`FrameSource`]; this module reads no
//! file.
//!
//! # Interpolation
//!
//! Tensor-product Catmull-Rom cubics in `x`, `y` and `t`: in each cell the value is
//! `sum_{a,b,c} w_a(f_x) w_b(f_y) w_c(f_t) v[i-1+a, j-1+b, k-1+c]` with
//!
//! ```text
//! w_0 = (-f^3 + 2f^2 - f)/2   w_1 = (3f^3 - 5f^2 + 2)/2   w_2 = (-3f^3 + 4f^2 + f)/2   w_3 = (f^3 - f^2)/2
//! ```
//!
//! and the Jacobian and Hessian are the exact derivatives of that polynomial (`w'`, `w''`
//! divided by `dx`, `dy`). The interpolant is C1 in space and time; it is not C2: the
//! Hessian is the exact second derivative inside each cell and jumps across cell edges (at an
//! edge the cell above is used). Error (smooth field): `O(h^3)` in the velocity, `O(h^2)` in
//! the Jacobian, `O(h)` in the Hessian (`h` the spacing in space or time); it reproduces
//! quadratics exactly. At the ends of an axis a ghost node `3 v_0 - 3 v_1 + v_2` (cubic
//! extrapolation) keeps the stencil one-sided and the order unchanged.
//!
//! # Land and edges
//!
//! A node whose value is missing (fill, NaN) in the first frame is land; land nodes carry zero
//! velocity, so the current decays to zero across the coast. A point is on land where the
//! bilinear interpolation of the land indicator (1 land, 0 water) is at least 1/2: the coast
//! runs half-way between a land and a water node. [`FlowField::place`] tells land and outside
//! the grid apart from water; drifters ([`FlowField::advect`]) that reach land, leave the grid
//! or leave the data's time span become NaN, and velocity outside the grid or the resident
//! frames is NaN: nothing is extrapolated.
//!
//! The planner keeps off land by a cost, [`FlowField::keep_out`]: with `s(p)` the distance to
//! the coast or the grid's edge (a Catmull-Rom interpolant, C1, of the exact node distances of
//! [`super::land`], which also holds the cost), margin `m` and weight `w`,
//!
//! ```text
//! P(p) = w ((m - s) / m)^3   for s < m,   0 beyond
//! ```
//!
//! added to the MPC's state cost (1 / model time), with its exact gradient and Hessian.
//!
//! # Memory
//!
//! The flow keeps a window of frames: [`FlowField::cover`] makes the frames for a time span
//! resident (reading what is missing from the source, dropping the rest). Frames are shared
//! between clones and between windows while any holds them. The closed loop, the guidance and
//! the vehicle cover `[t, t + T_H]` before they plan or step; batch advection
//! ([`FlowField::advect`], the FTLE fields) advances all drifters together through time,
//! [`ADVECT_SEGMENT_FRAMES`] frame intervals at a time, so at most that many frames plus
//! five are read for it at once (the cubic stencil's three and one of slack at each end). One frame is `(nx + 2) (ny + 2)` pairs of f32.

use std::sync::{Arc, Mutex, Weak};

use rayon::prelude::*;

use super::{land, DataEnd, Domain, FlowField, Hess2, Mat2, Place, Vec2};
use crate::catmull_rom;
use crate::integrate::{rk4_step, rk4_steps, Stage};
use crate::validate::{check_min, invalid, InvalidField};

/// Frame intervals one segment of batch advection spans (frames read per segment: this + 5).
pub const ADVECT_SEGMENT_FRAMES: usize = 4;
/// How far (in steps) outside its ends a coordinate still counts as on the axis.
const AXIS_SLACK: f64 = 1e-9;
/// Drifters per parallel task in batch advection.
const ADVECT_CHUNK: usize = 4096;

/// A regular axis: node `i` at `start + i step`, `len` nodes, `step > 0`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Axis {
    pub start: f64,
    pub step: f64,
    pub len: usize,
}

impl Axis {
    /// The last node.
    pub fn end(&self) -> f64 {
        self.start + (self.len - 1) as f64 * self.step
    }

    /// Node `i`.
    pub fn at(&self, i: usize) -> f64 {
        self.start + i as f64 * self.step
    }

    /// Whether `x` is on the axis: between its ends, or outside by less than `AXIS_SLACK`
    /// steps (an end computed from coordinates in other units rounds a little inside).
    pub fn covers(&self, x: f64) -> bool {
        self.locate(x).is_some()
    }

    /// The cell `[i, i + 1]` holding `x` and the fraction in it, or `None` outside the axis.
    #[inline(always)]
    fn locate(&self, x: f64) -> Option<(usize, f64)> {
        let u = (x - self.start) / self.step;
        let last = (self.len - 1) as f64;
        // A node computed as `start + i step` may land a rounding error outside.
        if !(u >= -AXIS_SLACK && u <= last + AXIS_SLACK) {
            return None;
        }
        let u = u.clamp(0.0, last);
        let i = (u.floor() as usize).min(self.len - 2);
        Some((i, u - i as f64))
    }

    fn check(&self, name: &str) -> Result<(), InvalidField> {
        check_min(name, self.start, f64::NEG_INFINITY, false)?;
        check_min(name, self.step, 0.0, true)?;
        if self.len < 4 {
            return Err(invalid(
                name,
                format!("needs at least 4 nodes, got {}", self.len),
            ));
        }
        Ok(())
    }
}

/// The shape of a gridded current in the model frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Where the data come from, for messages (the file's path).
    pub name: String,
    /// East nodes (model length).
    pub x: Axis,
    /// North nodes (model length).
    pub y: Axis,
    /// Frame times (model time).
    pub t: Axis,
    /// Land at each node, row-major (`j * nx + i`).
    pub land: Vec<bool>,
}

impl Layout {
    /// Nodes per frame.
    pub fn nodes(&self) -> usize {
        self.x.len * self.y.len
    }

    /// Checks the axes and the mask.
    pub fn validate(&self) -> Result<(), InvalidField> {
        self.x.check("flow.x")?;
        self.y.check("flow.y")?;
        self.t.check("flow.time")?;
        if self.land.len() != self.nodes() {
            return Err(invalid("flow.land", "mask size differs from the grid"));
        }
        if self.land.iter().all(|&l| l) {
            return Err(invalid(
                "flow.file",
                format!("{}: every node is land or missing", self.name),
            ));
        }
        Ok(())
    }
}

/// How hard the planner is kept off land and the grid's edge ([`FlowField::keep_out`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KeepOut {
    /// Distance from the coast (or edge) where the cost starts (model length).
    pub margin: f64,
    /// The cost's value at the coast (1 / model time, like `Q |x - g|^2`).
    pub weight: f64,
}

/// Why a frame could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct FrameError(pub String);

/// Where the frames come from: implemented at the edge over a file.
pub trait FrameSource: Send + Sync + std::fmt::Debug {
    /// Frame `k` of the time axis: velocity (model units) east into `u` and north into `v`,
    /// row-major (`j * nx + i`), NaN where there is no water.
    fn read(&self, k: usize, u: &mut [f32], v: &mut [f32]) -> Result<(), FrameError>;
}

/// One time level with a ghost ring: `(nx + 2) x (ny + 2)` velocity pairs.
#[derive(Debug)]
pub struct Frame {
    uv: Vec<[f32; 2]>,
    max_speed: f64,
}

/// Row stride of a frame with its ghost ring.
fn stride(l: &Layout) -> usize {
    l.x.len + 2
}

/// Fills the ghost ring of a `(nx + 2) x (ny + 2)` field by cubic extrapolation.
fn fill_ghosts<T: Copy>(f: &mut [T], nx: usize, ny: usize, ex: impl Fn(T, T, T) -> T) {
    let w = nx + 2;
    for j in 1..=ny {
        let r = j * w;
        f[r] = ex(f[r + 1], f[r + 2], f[r + 3]);
        f[r + nx + 1] = ex(f[r + nx], f[r + nx - 1], f[r + nx - 2]);
    }
    for i in 0..w {
        f[i] = ex(f[w + i], f[2 * w + i], f[3 * w + i]);
        let (a, b, c) = (ny * w + i, (ny - 1) * w + i, (ny - 2) * w + i);
        f[(ny + 1) * w + i] = ex(f[a], f[b], f[c]);
    }
}

impl Frame {
    /// A frame from node values (land nodes and NaN become zero).
    pub fn new(l: &Layout, u: &[f32], v: &[f32]) -> Self {
        let (nx, ny, w) = (l.x.len, l.y.len, stride(l));
        let mut uv = vec![[0.0f32; 2]; w * (ny + 2)];
        let mut max_speed: f64 = 0.0;
        for j in 0..ny {
            for i in 0..nx {
                let n = j * nx + i;
                let (a, b) = (u[n], v[n]);
                if !l.land[n] && a.is_finite() && b.is_finite() {
                    uv[(j + 1) * w + i + 1] = [a, b];
                    max_speed = max_speed.max((a as f64).hypot(b as f64));
                }
            }
        }
        fill_ghosts(&mut uv, nx, ny, |a, b, c| {
            [
                3.0 * a[0] - 3.0 * b[0] + c[0],
                3.0 * a[1] - 3.0 * b[1] + c[1],
            ]
        });
        Frame { uv, max_speed }
    }
}

/// What the flow keeps for its whole life: the layout, the planner's land field, the source.
#[derive(Debug)]
struct Shared {
    layout: Layout,
    /// Distance to the nearest land node or grid edge at each node, ghost ring included.
    dist: Vec<f32>,
    keep_out: KeepOut,
    source: Arc<dyn FrameSource>,
    /// Frames alive anywhere (a window of any clone), by index: read once while held.
    cache: Mutex<Vec<Weak<Frame>>>,
}

/// A contiguous run of resident frames.
#[derive(Debug, Clone, Default)]
struct Window {
    first: usize,
    frames: Vec<Arc<Frame>>,
}

/// A gridded current: the layout and a window of resident frames. Cheap to clone (the frames
/// are shared).
#[derive(Debug, Clone)]
pub struct GriddedFlow {
    shared: Arc<Shared>,
    window: Window,
}

impl PartialEq for GriddedFlow {
    /// The same data: the same layout from the same source.
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.shared, &other.shared)
    }
}

/// The four frames (first index) and weights of a Catmull-Rom time interpolation at `t`,
/// ghost frames at the ends folded into the real ones; `None` outside the axis.
#[inline(always)]
fn time_stencil(a: &Axis, t: f64) -> Option<(usize, [f64; 4])> {
    let (k, f) = a.locate(t)?;
    let w = catmull_rom::weights(f);
    let n = a.len;
    // Ghost -1 = 3 v0 - 3 v1 + v2; ghost n = 3 v_{n-1} - 3 v_{n-2} + v_{n-3}.
    Some(if k == 0 {
        (0, [w[1] + 3.0 * w[0], w[2] - 3.0 * w[0], w[3] + w[0], 0.0])
    } else if k + 2 == n {
        (
            n - 4,
            [0.0, w[0] + w[3], w[1] - 3.0 * w[3], w[2] + 3.0 * w[3]],
        )
    } else {
        (k - 1, w)
    })
}

/// Node `n` of four frames blended in time with the weights `tw`.
#[inline(always)]
fn blend_node(fr: &[&Frame; 4], tw: &[f64; 4], n: usize) -> [f64; 2] {
    let (mut a, mut b) = (0.0, 0.0);
    for (f, wt) in fr.iter().zip(tw) {
        let x = f.uv[n];
        a += wt * x[0] as f64;
        b += wt * x[1] as f64;
    }
    [a, b]
}

/// The frames `first..first + 4` of a window, if resident.
#[inline(always)]
fn four(w: &Window, first: usize) -> Option<[&Frame; 4]> {
    let off = first.checked_sub(w.first)?;
    let f = w.frames.get(off..off + 4)?;
    Some([&f[0], &f[1], &f[2], &f[3]])
}

/// Value, Jacobian and (if `ORDER == 2`) Hessian of one bicubic patch of two components,
/// given the 4x4 stencil `g[row][col]` and the cell fractions.
#[inline(always)]
fn patch<const ORDER: u8>(
    g: &[[[f64; 2]; 4]; 4],
    fx: f64,
    fy: f64,
    dx: f64,
    dy: f64,
) -> (Vec2, Mat2, Hess2) {
    let (wx, dwx, ddwx) = catmull_rom::weights_and_derivatives(fx);
    let (wy, dwy, ddwy) = catmull_rom::weights_and_derivatives(fy);
    let mut v = [0.0; 2];
    let mut jac = [[0.0; 2]; 2];
    let mut hess = [[[0.0; 2]; 2]; 2];
    for c in 0..2 {
        let (mut a, mut ax, mut axx) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        for r in 0..4 {
            for q in 0..4 {
                let x = g[r][q][c];
                a[r] += wx[q] * x;
                if ORDER >= 1 {
                    ax[r] += dwx[q] * x;
                }
                if ORDER >= 2 {
                    axx[r] += ddwx[q] * x;
                }
            }
        }
        let (mut s, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for r in 0..4 {
            s += wy[r] * a[r];
            if ORDER >= 1 {
                sx += wy[r] * ax[r];
                sy += dwy[r] * a[r];
            }
            if ORDER >= 2 {
                sxx += wy[r] * axx[r];
                sxy += dwy[r] * ax[r];
                syy += ddwy[r] * a[r];
            }
        }
        v[c] = s;
        jac[c] = [sx / dx, sy / dy];
        hess[c] = [
            [sxx / (dx * dx), sxy / (dx * dy)],
            [sxy / (dx * dy), syy / (dy * dy)],
        ];
    }
    (v, jac, hess)
}

const NAN3: (Vec2, Mat2, Hess2) = ([f64::NAN; 2], [[f64::NAN; 2]; 2], [[[f64::NAN; 2]; 2]; 2]);

impl GriddedFlow {
    /// A gridded flow over `layout`, reading frames from `source`, keeping the planner off
    /// land by `keep_out`. No frame is resident until [`FlowField::cover`] asks.
    pub fn new(
        layout: Layout,
        source: Arc<dyn FrameSource>,
        keep_out: KeepOut,
    ) -> Result<Self, InvalidField> {
        layout.validate()?;
        check_min("flow.land_margin_m", keep_out.margin, 0.0, true)?;
        check_min("flow.land_weight", keep_out.weight, 0.0, false)?;
        let dist = distance_field(&layout);
        let cache = Mutex::new((0..layout.t.len).map(|_| Weak::new()).collect());
        Ok(Self {
            shared: Arc::new(Shared {
                layout,
                dist,
                keep_out,
                source,
                cache,
            }),
            window: Window::default(),
        })
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        &self.shared.layout
    }

    /// Whether `p` is on the grid: inside its nodes' rectangle, within rounding of its edges
    /// (a tolerance relative to the grid step, [`Axis::covers`]).
    pub fn covers(&self, p: Vec2) -> bool {
        let l = &self.shared.layout;
        l.x.covers(p[0]) && l.y.covers(p[1])
    }

    /// The planner's land cost settings.
    pub fn keep_out_settings(&self) -> KeepOut {
        self.shared.keep_out
    }

    /// The resident frames' indices (`first..first + len`).
    pub fn resident(&self) -> std::ops::Range<usize> {
        self.window.first..self.window.first + self.window.frames.len()
    }

    /// The frames a time span needs, `first..=last`, with one frame more on each side where
    /// the data have one: an RK4 stage time computed as `t + s h` may round across a frame
    /// boundary that the span's end `t + m h` did not (a drifter step of 0.1 over frames 0.05
    /// apart ends every segment on a boundary).
    fn frames_for(&self, t_from: f64, t_to: f64) -> Result<(usize, usize), DataEnd> {
        let a = &self.shared.layout.t;
        let (lo, hi) = (t_from.min(t_to), t_from.max(t_to));
        if !(lo >= a.start && hi <= a.end()) {
            return Err(DataEnd::OutsideSpan {
                t_from: lo,
                t_to: hi,
                start: a.start,
                end: a.end(),
            });
        }
        let (first, _) = time_stencil(a, lo).expect("inside the span");
        let (last, _) = time_stencil(a, hi).expect("inside the span");
        Ok((first.saturating_sub(1), (last + 4).min(a.len - 1)))
    }

    /// A window of frames `first..=last`, reusing those of `keep` and those alive elsewhere.
    fn window_of(&self, first: usize, last: usize, keep: &Window) -> Result<Window, DataEnd> {
        let sh = &self.shared;
        let mut frames = Vec::with_capacity(last + 1 - first);
        let mut scratch: Option<(Vec<f32>, Vec<f32>)> = None;
        for k in first..=last {
            if let Some(f) = k.checked_sub(keep.first).and_then(|o| keep.frames.get(o)) {
                frames.push(f.clone());
                continue;
            }
            let alive = sh.cache.lock().expect("frame cache")[k].upgrade();
            if let Some(f) = alive {
                frames.push(f);
                continue;
            }
            let n = sh.layout.nodes();
            let (u, v) = scratch.get_or_insert_with(|| (vec![0.0; n], vec![0.0; n]));
            sh.source.read(k, u, v).map_err(|e| DataEnd::ReadFailed {
                frame: k,
                message: e.0,
            })?;
            let f = Arc::new(Frame::new(&sh.layout, u, v));
            sh.cache.lock().expect("frame cache")[k] = Arc::downgrade(&f);
            tracing::debug!(frame = k, source = %sh.layout.name, "frame read");
            frames.push(f);
        }
        Ok(Window { first, frames })
    }

    /// Evaluates at `(p, t)` from window `w`.
    #[inline(always)]
    fn eval<const ORDER: u8>(&self, w: &Window, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let l = &self.shared.layout;
        let (Some((i, fx)), Some((j, fy)), Some((k0, tw))) =
            (l.x.locate(p[0]), l.y.locate(p[1]), time_stencil(&l.t, t))
        else {
            return NAN3;
        };
        let Some(fr) = four(w, k0) else {
            return NAN3;
        };
        let s = stride(l);
        // Ghost-ring index of node (i - 1, j - 1) is (j * s + i).
        let mut g = [[[0.0; 2]; 4]; 4];
        for (r, row) in g.iter_mut().enumerate() {
            let base = (j + r) * s + i;
            for (q, cell) in row.iter_mut().enumerate() {
                *cell = blend_node(&fr, &tw, base + q);
            }
        }
        patch::<ORDER>(&g, fx, fy, l.x.step, l.y.step)
    }

    /// The planner's distance to land or edge at `p`, with its gradient and Hessian.
    fn distance(&self, p: Vec2) -> Option<(f64, Vec2, Mat2)> {
        let l = &self.shared.layout;
        let (i, fx) = l.x.locate(p[0])?;
        let (j, fy) = l.y.locate(p[1])?;
        let s = stride(l);
        let mut g = [[[0.0; 2]; 4]; 4];
        for (r, row) in g.iter_mut().enumerate() {
            for (q, cell) in row.iter_mut().enumerate() {
                cell[0] = self.shared.dist[(j + r) * s + i + q] as f64;
            }
        }
        let (v, jac, h) = patch::<2>(&g, fx, fy, l.x.step, l.y.step);
        Some((v[0], jac[0], h[0]))
    }

    /// Whether `p` is on land (inside the grid).
    fn land_at(&self, p: Vec2) -> Option<bool> {
        let l = &self.shared.layout;
        let (i, fx) = l.x.locate(p[0])?;
        let (j, fy) = l.y.locate(p[1])?;
        let nx = l.x.len;
        let m = |ii: usize, jj: usize| if l.land[jj * nx + ii] { 1.0 } else { 0.0 };
        let v = (1.0 - fy) * ((1.0 - fx) * m(i, j) + fx * m(i + 1, j))
            + fy * ((1.0 - fx) * m(i, j + 1) + fx * m(i + 1, j + 1));
        Some(v >= 0.5)
    }

    /// The window's four frames blended in time at `t`, node by node ([`blend_node`], as
    /// [`Self::eval`] blends them for one point), into `out`; false if `t` is outside the
    /// window.
    fn blend_into(&self, w: &Window, t: f64, out: &mut Vec<[f64; 2]>) -> bool {
        let Some((k0, tw)) = time_stencil(&self.shared.layout.t, t) else {
            return false;
        };
        let Some(fr) = four(w, k0) else {
            return false;
        };
        out.clear();
        out.extend((0..fr[0].uv.len()).map(|n| blend_node(&fr, &tw, n)));
        true
    }

    /// The velocity at `p` in a frame blended by [`Self::blend_into`]: bitwise what
    /// [`Self::eval`] gives at the blend's time.
    #[inline(always)]
    fn velocity_in(&self, blended: &[[f64; 2]], p: Vec2) -> Vec2 {
        let l = &self.shared.layout;
        let (Some((i, fx)), Some((j, fy))) = (l.x.locate(p[0]), l.y.locate(p[1])) else {
            return [f64::NAN; 2];
        };
        let s = stride(l);
        let mut g = [[[0.0; 2]; 4]; 4];
        for (r, row) in g.iter_mut().enumerate() {
            let base = (j + r) * s + i;
            row.copy_from_slice(&blended[base..base + 4]);
        }
        patch::<0>(&g, fx, fy, l.x.step, l.y.step).0
    }

    /// Advances drifters by `n` RK4 steps of `h` from `t` through window `w`; a drifter that
    /// reaches land or leaves the grid or the window becomes NaN. Step by step: the frames are
    /// blended in time once per RK4 stage time for all drifters (three blends a step), and
    /// each drifter then reads one blended frame, not four.
    fn advect_window(&self, w: &Window, xs: &mut [f64], ys: &mut [f64], t: f64, h: f64, n: usize) {
        let mut stages: [Vec<[f64; 2]>; 3] = Default::default();
        for s in 0..n {
            let ts = t + s as f64 * h;
            let mut inside = true;
            for (b, st) in stages
                .iter_mut()
                .zip([Stage::Start, Stage::Mid, Stage::End])
            {
                inside &= self.blend_into(w, st.time(ts, h), b);
            }
            let [start, mid, end] = &stages;
            xs.par_chunks_mut(ADVECT_CHUNK)
                .zip(ys.par_chunks_mut(ADVECT_CHUNK))
                .for_each(|(cx, cy)| {
                    for (x, y) in cx.iter_mut().zip(cy.iter_mut()) {
                        if !x.is_finite() {
                            continue;
                        }
                        let mut p = [f64::NAN; 2];
                        if inside {
                            p = rk4_step([*x, *y], h, |q, st| {
                                let b = match st {
                                    Stage::Start => start,
                                    Stage::Mid => mid,
                                    Stage::End => end,
                                };
                                self.velocity_in(b, *q)
                            });
                        }
                        if self.land_at(p) != Some(false) {
                            p = [f64::NAN; 2];
                        }
                        *x = p[0];
                        *y = p[1];
                    }
                });
        }
    }
}

impl FlowField for GriddedFlow {
    #[inline]
    fn velocity(&self, p: Vec2, t: f64) -> Vec2 {
        self.eval::<0>(&self.window, p, t).0
    }

    #[inline]
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        let (v, j, _) = self.eval::<1>(&self.window, p, t);
        (v, j)
    }

    #[inline]
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        self.eval::<2>(&self.window, p, t)
    }

    fn domain(&self) -> Domain {
        let l = &self.shared.layout;
        Domain {
            x_min: l.x.start,
            x_max: l.x.end(),
            y_min: l.y.start,
            y_max: l.y.end(),
        }
    }

    /// The largest node speed of the resident frames (0 with none resident).
    fn max_speed(&self) -> f64 {
        self.window
            .frames
            .iter()
            .map(|f| f.max_speed)
            .fold(0.0, f64::max)
    }

    /// All drifters together through time, [`ADVECT_SEGMENT_FRAMES`] frame intervals at a
    /// time (frames read for the segment, dropped after it); NaN for a drifter that reaches
    /// land, leaves the grid, or leaves the data's time span.
    fn advect(&self, xs: &mut [f64], ys: &mut [f64], t0: f64, duration: f64, step: f64) {
        let (n, h) = rk4_steps(duration, step);
        let a = self.shared.layout.t;
        let per_segment =
            ((ADVECT_SEGMENT_FRAMES as f64 * a.step / h.abs()).floor() as usize).max(1);
        let mut done = 0;
        let mut w = self.window.clone();
        while done < n {
            let m = per_segment.min(n - done);
            let t = t0 + done as f64 * h;
            match self
                .frames_for(t, t + m as f64 * h)
                .and_then(|(f, l)| self.window_of(f, l, &w))
            {
                Ok(next) => w = next,
                Err(e) => {
                    if let DataEnd::ReadFailed { .. } = e {
                        tracing::error!(error = %e, "drifters stopped");
                    }
                    xs.iter_mut()
                        .chain(ys.iter_mut())
                        .for_each(|v| *v = f64::NAN);
                    return;
                }
            }
            self.advect_window(&w, xs, ys, t, h, m);
            done += m;
        }
    }

    fn place(&self, p: Vec2) -> Place {
        match self.land_at(p) {
            None => Place::OutsideGrid,
            Some(true) => Place::Land,
            Some(false) => Place::Water,
        }
    }

    fn keep_out(&self, p: Vec2) -> Option<(f64, Vec2, Mat2)> {
        let KeepOut { margin, weight } = self.shared.keep_out;
        if weight == 0.0 {
            return None;
        }
        let (s, g, h) = self.distance(p)?;
        Some(land::keep_out_cost(s, g, h, margin, weight))
    }

    fn data_span(&self) -> Option<(f64, f64)> {
        let a = &self.shared.layout.t;
        Some((a.start, a.end()))
    }

    fn cover(&mut self, t_from: f64, t_to: f64) -> Result<(), DataEnd> {
        let (first, last) = self.frames_for(t_from, t_to)?;
        let r = self.resident();
        if r.start <= first && last < r.end {
            return Ok(());
        }
        self.window = self.window_of(first, last, &self.window)?;
        Ok(())
    }
}

/// The planner's distances ([`land::coast_distance`], model length) on the ghost-ringed
/// layout, as f32, the ghost ring filled by cubic extrapolation.
fn distance_field(l: &Layout) -> Vec<f32> {
    let (nx, ny) = (l.x.len, l.y.len);
    let d = land::coast_distance(&l.land, nx, ny, l.x.step, l.y.step);
    let w = stride(l);
    let mut out = vec![0.0f32; w * (ny + 2)];
    for j in 0..ny {
        for i in 0..nx {
            out[(j + 1) * w + i + 1] = d[j * nx + i] as f32;
        }
    }
    fill_ghosts(&mut out, nx, ny, |a, b, c| 3.0 * a - 3.0 * b + c);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A source that evaluates a function of `(x, y, t)` at the nodes.
    #[derive(Debug)]
    struct Fn3 {
        layout: Layout,
        f: fn(f64, f64, f64) -> Vec2,
    }

    impl FrameSource for Fn3 {
        fn read(&self, k: usize, u: &mut [f32], v: &mut [f32]) -> Result<(), FrameError> {
            let l = &self.layout;
            for j in 0..l.y.len {
                for i in 0..l.x.len {
                    let w = (self.f)(l.x.at(i), l.y.at(j), l.t.at(k));
                    u[j * l.x.len + i] = w[0] as f32;
                    v[j * l.x.len + i] = w[1] as f32;
                }
            }
            Ok(())
        }
    }

    fn layout(nx: usize, ny: usize, nt: usize) -> Layout {
        Layout {
            name: "test".into(),
            x: Axis {
                start: -1.0,
                step: 2.0 / (nx - 1) as f64,
                len: nx,
            },
            y: Axis {
                start: 0.0,
                step: 1.0 / (ny - 1) as f64,
                len: ny,
            },
            t: Axis {
                start: 0.0,
                step: 0.5,
                len: nt,
            },
            land: vec![false; nx * ny],
        }
    }

    fn flow(l: Layout, f: fn(f64, f64, f64) -> Vec2) -> GriddedFlow {
        let src = Arc::new(Fn3 {
            layout: l.clone(),
            f,
        });
        let mut g = GriddedFlow::new(
            l,
            src,
            KeepOut {
                margin: 0.3,
                weight: 1.0,
            },
        )
        .unwrap();
        let (a, b) = g.data_span().unwrap();
        g.cover(a, b).unwrap();
        g
    }

    /// f32 storage rounds node values to this (relative to their size, about 1).
    const F32_TOL: f64 = 1e-6;

    #[test]
    fn reproduces_quadratics_in_space_and_time_with_exact_derivatives() {
        // Catmull-Rom reproduces quadratics; ghosts extrapolate them exactly too.
        let q = |x: f64, y: f64, t: f64| {
            [
                0.3 * x * x - 0.2 * x * y + 0.1 * t * t,
                y * y - 0.5 * x + 0.2 * t * y,
            ]
        };
        let g = flow(layout(9, 7, 6), q);
        for &(x, y, t) in &[
            (-0.99, 0.01, 0.0),
            (0.13, 0.57, 1.3),
            (0.99, 0.99, 2.5),
            (0.5, 0.5, 2.2),
        ] {
            let (v, j, h) = g.velocity_jacobian_hessian([x, y], t);
            let want = q(x, y, t);
            assert!((v[0] - want[0]).abs() < F32_TOL && (v[1] - want[1]).abs() < F32_TOL);
            let jw = [[0.6 * x - 0.2 * y, -0.2 * x], [-0.5, 2.0 * y + 0.2 * t]];
            let hw = [[[0.6, -0.2], [-0.2, 0.0]], [[0.0, 0.0], [0.0, 2.0]]];
            for a in 0..2 {
                for b in 0..2 {
                    assert!((j[a][b] - jw[a][b]).abs() < 1e-4, "J {a}{b} at {x},{y},{t}");
                    for c in 0..2 {
                        assert!((h[a][b][c] - hw[a][b][c]).abs() < 1e-3, "H at {x},{y},{t}");
                    }
                }
            }
        }
    }

    #[test]
    fn derivatives_are_those_of_the_interpolant() {
        let s =
            |x: f64, y: f64, t: f64| [(3.0 * x + t).sin() * y.cos(), (2.0 * y - x).cos() + 0.1 * t];
        let g = flow(layout(21, 11, 8), s);
        let e = 1e-6;
        for &(x, y, t) in &[(0.13, 0.37, 1.1), (-0.61, 0.72, 2.9)] {
            let (_, j, h) = g.velocity_jacobian_hessian([x, y], t);
            for k in 0..2 {
                let mut pp = [x, y];
                let mut pm = [x, y];
                pp[k] += e;
                pm[k] -= e;
                let (vp, jp) = g.velocity_jacobian(pp, t);
                let (vm, jm) = g.velocity_jacobian(pm, t);
                for i in 0..2 {
                    assert!(((vp[i] - vm[i]) / (2.0 * e) - j[i][k]).abs() < 1e-6);
                    for l in 0..2 {
                        assert!(((jp[i][l] - jm[i][l]) / (2.0 * e) - h[i][l][k]).abs() < 1e-4);
                    }
                }
            }
        }
    }

    #[test]
    fn outside_the_grid_or_the_frames_is_nan_and_cover_reports_the_span() {
        let mut g = flow(layout(9, 7, 6), |_, _, _| [1.0, 0.0]);
        assert!(g.velocity([1.01, 0.5], 1.0)[0].is_nan());
        assert!(g.velocity([0.0, 0.5], 2.6)[0].is_nan());
        assert_eq!(g.place([1.5, 0.5]), Place::OutsideGrid);
        let e = g.cover(2.0, 3.0).unwrap_err();
        assert!(
            matches!(e, DataEnd::OutsideSpan { end, .. } if end == 2.5),
            "{e:?}"
        );
        // A narrower window: frames outside it are not resident (the stencil 0..4 and one
        // frame of slack).
        g.window = Window::default();
        g.cover(0.0, 0.4).unwrap();
        assert_eq!(g.resident(), 0..5);
        assert!(g.velocity([0.0, 0.5], 2.2)[0].is_nan());
        assert!((g.velocity([0.0, 0.5], 0.2)[0] - 1.0).abs() < F32_TOL);
    }

    #[test]
    fn land_is_refused_and_drifters_stop_there() {
        let mut l = layout(11, 11, 6);
        for j in 0..11 {
            for i in 8..11 {
                l.land[j * 11 + i] = true; // x >= 0.6 is land, the coast at x = 0.5
            }
        }
        let g = flow(l, |_, _, _| [0.5, 0.0]);
        assert_eq!(g.place([0.45, 0.5]), Place::Water);
        assert_eq!(g.place([0.55, 0.5]), Place::Land);
        // Drifters heading east reach the coast and are marked; one heading nowhere stays.
        let (mut xs, mut ys) = (vec![0.0, -0.9], vec![0.5, 0.5]);
        g.advect(&mut xs, &mut ys, 0.0, 2.0, 0.05);
        assert!(xs[0].is_nan() && ys[0].is_nan());
        // The current decays to zero across the coast: the second drifter slows before it.
        assert!(xs[1].is_finite() && xs[1] > -0.9 && xs[1] < 0.5);
        // The planner's cost rises toward the coast.
        let near = g.keep_out([0.45, 0.5]).unwrap().0;
        let far = g.keep_out([0.0, 0.5]).unwrap().0;
        assert!(near > 0.0 && far == 0.0, "{near} {far}");
        let (_, grad, _) = g.keep_out([0.45, 0.5]).unwrap();
        assert!(grad[0] > 0.0, "the cost grows eastward, toward land");
    }

    #[test]
    fn the_distance_field_is_the_coast_distance_inside_a_ghost_ring() {
        let mut l = layout(9, 7, 4);
        l.x.step = 0.1;
        l.y.step = 0.2;
        l.land[3 * 9 + 4] = true;
        let d = distance_field(&l);
        let nodes = land::coast_distance(&l.land, 9, 7, 0.1, 0.2);
        let w = 11;
        for j in 0..7 {
            for i in 0..9 {
                assert_eq!(
                    d[(j + 1) * w + i + 1],
                    nodes[j * 9 + i] as f32,
                    "({i}, {j})"
                );
            }
        }
        // The ghost ring extrapolates the first three nodes of each row (cubic).
        let r = 4 * w;
        assert_eq!(d[r], 3.0 * d[r + 1] - 3.0 * d[r + 2] + d[r + 3]);
    }

    #[test]
    fn batch_advection_reads_frames_segment_by_segment() {
        let g = flow(layout(9, 7, 40), |_, _, _| [0.01, 0.0]);
        let empty = {
            let mut h = g.clone();
            h.window = Window::default();
            h
        };
        let (mut xs, mut ys) = (vec![0.0], vec![0.5]);
        empty.advect(&mut xs, &mut ys, 0.0, 19.0, 0.1);
        assert!((xs[0] - 0.19).abs() < 1e-6, "{}", xs[0]);
        // Past the data's end, drifters are NaN.
        let (mut xs, mut ys) = (vec![0.0], vec![0.5]);
        empty.advect(&mut xs, &mut ys, 0.0, 25.0, 0.1);
        assert!(xs[0].is_nan());
    }
}

//! FTLE time series by flow-map composition (after Brunton & Rowley 2010), two schemes.
//!
//! A series of `K` fields with start times `t_k = t0 + k h` (`h` = the frame step) and a common
//! integration time `T` shares almost all of its trajectories. Maps are composed on the grid:
//! `(B o A)(p) = B(A(p))`, with `B` evaluated at the off-grid point `A(p)` by bicubic
//! (Catmull-Rom) interpolation of its node values.
//!
//! **Slide** ([`slid`], the default): the group property carries one window to the next with
//! a short step at each end,
//!
//! ```text
//! Phi(t_k + h -> t_k + h + T) = S(t_k + T -> t_k + T + h) o Phi(t_k -> t_k + T) o S(t_k + h -> t_k)
//! ```
//!
//! two RK4 steps and one interpolation a node instead of `|T| / step` RK4 steps. Interpolating
//! the long, stretched map loses accuracy where it folds between nodes (on the ridges) and the
//! loss is carried from frame to frame, so a frame every `anchor_every` is integrated directly
//! and the others are slid from the nearest one, forward or backward. Error control (on by
//! default, [`DEFAULT_SLIDE_TOL`]): a node whose interpolation error estimate exceeds a
//! tolerance is integrated directly.
//!
//! **Doubling** ([`series`]): with `T = N h`, the `K + N - 1` short maps `S_i` of one frame
//! step are integrated once and
//!
//! ```text
//! Phi(t_k -> t_k + T) = S_{k + (N-1) d} o ... o S_{k + d} o S_k        (d = sign T)
//! ```
//!
//! is built from maps of `2^l` short steps, `D_{l+1}[i] = D_l[i + d 2^l] o D_l[i]`, composed
//! by the binary digits of `N` (150 = 128 + 16 + 4 + 2). No map longer than half the window
//! is interpolated (64 of the 150 short steps) and no error is carried between frames, so it stays close to direct
//! integration, but it costs about ten compositions a frame.
//!
//! `docs/ftle.md` gives both schemes' measured speed and difference from direct integration
//! (`scripts/bench-series`). The drifters must stay on the grid: the grid has to cover the
//! flow's whole domain (an invariant set of the double gyre), which is checked. Units: model
//! time and length, the model frame (x east, y north).

use rayon::prelude::*;

use crate::catmull_rom;
use crate::flow::FlowField;
use crate::lcs::ftle::{flow_map, ftle_from_map, FlowMap, FtleField, Grid};
use crate::validate::{invalid, InvalidField};

/// Relative tolerance for `T / h` to count as a whole number, and for the grid to match the domain.
const WHOLE_TOL: f64 = 1e-9;

/// How a composed series is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scheme {
    /// [`slid`]: windows slid one frame step at a time from directly integrated anchors,
    /// nodes whose interpolation is in doubt integrated directly.
    Slide(SlideSettings),
    /// [`series`]: short maps doubled and composed by the binary digits of `|T| / h`.
    Doubling,
}

/// Settings of [`Scheme::Slide`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlideSettings {
    /// Integrate every this many frames directly (the others are slid from the nearest one).
    /// Default [`DEFAULT_ANCHOR_EVERY`].
    pub anchor_every: usize,
    /// Error control: a node whose interpolation error estimate
    /// ([`Sampler::at_spread`], model length) exceeds this is integrated directly over its
    /// whole window instead of slid. Default [`DEFAULT_SLIDE_TOL`]; `None`: every node is
    /// slid (fastest, with errors of several percent on the ridges).
    pub tol: Option<f64>,
}

/// Default [`SlideSettings::tol`] (model length). `docs/ftle.md` gives the speed and the error
/// against direct fields at each tolerance (`scripts/bench-series`).
pub const DEFAULT_SLIDE_TOL: f64 = 1e-4;

/// Default [`SlideSettings::anchor_every`]: at most 25 slides from a directly integrated
/// frame (`docs/ftle.md` gives the speed and error). The error depends on the spacing,
/// not on the length of the series.
pub const DEFAULT_ANCHOR_EVERY: usize = 50;

impl Default for SlideSettings {
    fn default() -> Self {
        SlideSettings {
            anchor_every: DEFAULT_ANCHOR_EVERY,
            tol: Some(DEFAULT_SLIDE_TOL),
        }
    }
}

/// Checks that a composed series is possible with `scheme`.
pub fn validate_scheme<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    duration: f64,
    frame_step: f64,
    scheme: Scheme,
) -> Result<(), InvalidField> {
    match scheme {
        Scheme::Doubling => validate(flow, grid, duration, frame_step).map(|_| ()),
        Scheme::Slide(s) => {
            if s.anchor_every == 0 {
                return Err(invalid("ftle.anchor_every", "must be at least 1"));
            }
            if let Some(tol) = s.tol {
                if !(tol.is_finite() && tol > 0.0) {
                    return Err(invalid(
                        "ftle.slide_tol",
                        format!("must be finite and positive, got {tol}"),
                    ));
                }
            }
            check_frame_step(frame_step)?;
            validate_grid(flow, grid)
        }
    }
}

fn check_frame_step(frame_step: f64) -> Result<(), InvalidField> {
    if !(frame_step.is_finite() && frame_step > 0.0) {
        return Err(invalid(
            "ftle.frame_step",
            "composition needs a positive frame step",
        ));
    }
    Ok(())
}

/// A consumer of finished frames: `emit(k, field)` for frame `k`, in no particular order.
/// (A series of large fields is not collected: 100 frames at 501 x 251 with eigenvectors are
/// 300 MB.)
pub type Emit<'a> = &'a mut dyn FnMut(usize, FtleField);

/// The series of `spec` by `scheme` (call [`validate_scheme`] first); `progress(done, total)`
/// as the work proceeds. Returns how many nodes the slide scheme integrated directly in its
/// slid frames (0 for doubling).
pub fn composed<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    spec: &SeriesSpec,
    scheme: Scheme,
    progress: &mut dyn FnMut(usize, usize),
    emit: Emit,
) -> usize {
    match scheme {
        Scheme::Doubling => {
            series(flow, grid, spec, progress, emit);
            0
        }
        Scheme::Slide(s) => slid(flow, grid, spec, &s, progress, emit),
    }
}

/// [`composed`] collected in frame order (for small grids and tests).
pub fn collect<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    spec: &SeriesSpec,
    scheme: Scheme,
) -> Vec<FtleField> {
    let mut out: Vec<Option<FtleField>> = vec![None; spec.frames];
    composed(flow, grid, spec, scheme, &mut |_, _| {}, &mut |k, f| {
        out[k] = Some(f)
    });
    out.into_iter()
        .map(|f| f.expect("every frame is emitted once"))
        .collect()
}

/// Checks that a doubled series is possible; returns `N = T / h`.
pub fn validate<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    duration: f64,
    frame_step: f64,
) -> Result<usize, InvalidField> {
    check_frame_step(frame_step)?;
    let n = (duration.abs() / frame_step).round();
    if n < 1.0 || (duration.abs() / frame_step - n).abs() > WHOLE_TOL * n.max(1.0) {
        return Err(invalid(
            "ftle.duration",
            format!("composition needs |T| / frame_step whole, got {duration} / {frame_step}"),
        ));
    }
    validate_grid(flow, grid)?;
    Ok(n as usize)
}

/// Composition evaluates maps between nodes wherever the drifters go, so the grid must be the
/// flow's whole domain (an invariant set of the double gyre).
fn validate_grid<F: FlowField + ?Sized>(flow: &F, grid: &Grid) -> Result<(), InvalidField> {
    let d = flow.domain();
    let scale = (d.x_max - d.x_min).max(d.y_max - d.y_min);
    let off = [
        grid.x_min - d.x_min,
        grid.x_max - d.x_max,
        grid.y_min - d.y_min,
        grid.y_max - d.y_max,
    ];
    if off.iter().any(|o| o.abs() > WHOLE_TOL * scale) {
        return Err(invalid(
            "ftle.x_range",
            "composition needs the grid to cover the whole flow domain (drifters leave a part of it)",
        ));
    }
    Ok(())
}

/// Bicubic (Catmull-Rom) evaluation of a flow map between its nodes, with the grid's
/// constants hoisted out of the per-point work.
struct Sampler<'a> {
    map: &'a FlowMap,
    x_min: f64,
    y_min: f64,
    inv_dx: f64,
    inv_dy: f64,
    u_max: f64,
    v_max: f64,
}

impl<'a> Sampler<'a> {
    fn new(map: &'a FlowMap) -> Self {
        let g = &map.grid;
        Sampler {
            map,
            x_min: g.x_min,
            y_min: g.y_min,
            inv_dx: 1.0 / g.dx(),
            inv_dy: 1.0 / g.dy(),
            u_max: (g.nx - 1) as f64,
            v_max: (g.ny - 1) as f64,
        }
    }

    /// The map at `(x, y)` (node indices clamped at the border).
    #[inline(always)]
    fn at(&self, x: f64, y: f64) -> (f64, f64) {
        let (ox, oy, _) = self.at_spread(x, y);
        (ox, oy)
    }

    /// [`Sampler::at`] and an estimate of its error: Catmull-Rom interpolation is exact on
    /// quadratics, and on a cubic with third difference `D` over the stencil it errs by at
    /// most `|D| / 62` (at the fraction 0.21). The estimate is the largest third difference,
    /// along x in each stencil row and along y across the row values, over both coordinates,
    /// divided by [`THIRD_DIFF_TO_ERROR`]. Large where the map folds between the nodes (on the
    /// ridges).
    #[inline(always)]
    fn at_spread(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let g = &self.map.grid;
        let (nx, ny) = (g.nx, g.ny);
        let u = ((x - self.x_min) * self.inv_dx).clamp(0.0, self.u_max);
        let v = ((y - self.y_min) * self.inv_dy).clamp(0.0, self.v_max);
        let (i, j) = ((u as usize).min(nx - 2), (v as usize).min(ny - 2));
        let (wu, wv) = (
            catmull_rom::weights(u - i as f64),
            catmull_rom::weights(v - j as f64),
        );
        let (mx, my) = (&self.map.x, &self.map.y);
        let third = |r: [f64; 4]| (r[0] - 3.0 * r[1] + 3.0 * r[2] - r[3]).abs();
        let dot = |w: &[f64; 4], r: [f64; 4]| w[0] * r[0] + w[1] * r[1] + w[2] * r[2] + w[3] * r[3];
        let (mut sx, mut sy) = ([0.0; 4], [0.0; 4]);
        let mut d3: f64 = 0.0;
        if i >= 1 && i + 2 < nx && j >= 1 && j + 2 < ny {
            // Interior: four rows of four nodes, one bounds check each.
            for b in 0..4 {
                let k = (j + b - 1) * nx + i - 1;
                let (rx, ry) = (&mx[k..k + 4], &my[k..k + 4]);
                let rx = [rx[0], rx[1], rx[2], rx[3]];
                let ry = [ry[0], ry[1], ry[2], ry[3]];
                (sx[b], sy[b]) = (dot(&wu, rx), dot(&wu, ry));
                d3 = d3.max(third(rx)).max(third(ry));
            }
        } else {
            let clamp = |k: isize, n: usize| k.clamp(0, n as isize - 1) as usize;
            for b in 0..4 {
                let row = clamp(j as isize + b as isize - 1, ny) * nx;
                let at = |a: isize| row + clamp(i as isize + a - 1, nx);
                let rx = [mx[at(0)], mx[at(1)], mx[at(2)], mx[at(3)]];
                let ry = [my[at(0)], my[at(1)], my[at(2)], my[at(3)]];
                (sx[b], sy[b]) = (dot(&wu, rx), dot(&wu, ry));
                d3 = d3.max(third(rx)).max(third(ry));
            }
        }
        d3 = d3.max(third(sx)).max(third(sy));
        (dot(&wv, sx), dot(&wv, sy), d3 / THIRD_DIFF_TO_ERROR)
    }
}

#[cfg(target_arch = "x86_64")]
impl Sampler<'_> {
    /// [`Sampler::at_spread`] with each stencil row as one 4-wide AVX vector. Its error
    /// estimate takes the third differences of the stencil interpolated to the point (across
    /// columns at its y, across rows at its x) rather than the largest over the stencil's
    /// rows. Border stencils go to the scalar code.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn at_spread_avx2(&self, x: f64, y: f64) -> (f64, f64, f64) {
        use std::arch::x86_64::*;
        let g = &self.map.grid;
        let (nx, ny) = (g.nx, g.ny);
        let u = ((x - self.x_min) * self.inv_dx).clamp(0.0, self.u_max);
        let v = ((y - self.y_min) * self.inv_dy).clamp(0.0, self.v_max);
        let (i, j) = ((u as usize).min(nx - 2), (v as usize).min(ny - 2));
        if !(i >= 1 && i + 2 < nx && j >= 1 && j + 2 < ny) {
            return self.at_spread(x, y);
        }
        let (wu, wv) = (
            catmull_rom::weights(u - i as f64),
            catmull_rom::weights(v - j as f64),
        );
        let (mx, my) = (&self.map.x, &self.map.y);
        let k0 = (j - 1) * nx + i - 1;
        // The last row's four nodes end inside both arrays (i + 2 < nx, j + 2 < ny).
        assert!(k0 + 3 * nx + 4 <= mx.len().min(my.len()));
        const K: [f64; 4] = [1.0, -3.0, 3.0, -1.0];
        let (mut cx, mut cy) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        let (mut tx, mut ty) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        for b in 0..4 {
            let k = k0 + b * nx;
            // SAFETY: k + 4 <= k0 + 3 nx + 4, within both arrays (asserted above).
            let (rx, ry) = (
                _mm256_loadu_pd(mx.as_ptr().add(k)),
                _mm256_loadu_pd(my.as_ptr().add(k)),
            );
            let (w, t) = (_mm256_set1_pd(wv[b]), _mm256_set1_pd(K[b]));
            cx = _mm256_fmadd_pd(w, rx, cx);
            cy = _mm256_fmadd_pd(w, ry, cy);
            tx = _mm256_fmadd_pd(t, rx, tx);
            ty = _mm256_fmadd_pd(t, ry, ty);
        }
        let wu = _mm256_loadu_pd(wu.as_ptr());
        let kx = _mm256_loadu_pd(K.as_ptr());
        // Four dot products at once: lanes of (wu.cx, wu.cy, K.cx, K.cy) ...
        let hsum = |a: __m256d| -> f64 {
            let s = _mm_add_pd(_mm256_castpd256_pd128(a), _mm256_extractf128_pd::<1>(a));
            _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
        };
        let ox = hsum(_mm256_mul_pd(wu, cx));
        let oy = hsum(_mm256_mul_pd(wu, cy));
        let d3 = hsum(_mm256_mul_pd(kx, cx))
            .abs()
            .max(hsum(_mm256_mul_pd(kx, cy)).abs())
            .max(hsum(_mm256_mul_pd(wu, tx)).abs())
            .max(hsum(_mm256_mul_pd(wu, ty)).abs());
        (ox, oy, d3 / THIRD_DIFF_TO_ERROR)
    }
}

/// Catmull-Rom's largest error on a cubic is its third difference over this (see
/// [`Sampler::at_spread`]).
const THIRD_DIFF_TO_ERROR: f64 = 62.0;

/// `then` evaluated at `(x, y)` by bicubic interpolation.
#[cfg(test)]
fn interp(then: &FlowMap, x: f64, y: f64) -> (f64, f64) {
    Sampler::new(then).at(x, y)
}

/// `then o first`: each node's image under `first`, carried on by `then`.
pub fn compose(first: &FlowMap, then: &FlowMap) -> FlowMap {
    let mut out = FlowMap {
        grid: first.grid,
        x: Vec::new(),
        y: Vec::new(),
    };
    compose_into(first, then, &mut out);
    out
}

/// [`compose`] into `out`, reusing its buffers (large maps are costly to allocate afresh).
pub fn compose_into(first: &FlowMap, then: &FlowMap, out: &mut FlowMap) {
    let n = first.x.len();
    out.grid = first.grid;
    out.x.resize(n, 0.0);
    out.y.resize(n, 0.0);
    let chunk = first.grid.nx * 8;
    let then = Sampler::new(then);
    out.x
        .par_chunks_mut(chunk)
        .zip(out.y.par_chunks_mut(chunk))
        .enumerate()
        .for_each(|(c, (cx, cy))| {
            let (fx, fy) = (&first.x[c * chunk..], &first.y[c * chunk..]);
            for (k, (ox, oy)) in cx.iter_mut().zip(cy.iter_mut()).enumerate() {
                (*ox, *oy) = then.at(fx[k], fy[k]);
            }
        });
}

/// The frames of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesSpec {
    /// Start time of frame 0.
    pub t0: f64,
    /// Number of frames `K`.
    pub frames: usize,
    /// Time between frame starts, and the short maps' length `h` (> 0).
    pub frame_step: f64,
    /// Integration time `T` (< 0 backward); `|T| / h` whole.
    pub duration: f64,
    /// RK4 step of the short maps (at most).
    pub step: f64,
}

/// The `frames` FTLE fields starting at `t0 + k frame_step`, each over `duration`, by
/// doubled compositions of short flow maps, to `emit` in frame order. `progress(done,
/// total)` is called as the work proceeds. Call [`validate`] first.
pub fn series<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    spec: &SeriesSpec,
    progress: &mut dyn FnMut(usize, usize),
    emit: Emit,
) {
    let SeriesSpec {
        t0,
        frames,
        frame_step,
        duration,
        step,
    } = *spec;
    let n = (duration.abs() / frame_step).round() as usize;
    let h = frame_step * duration.signum();
    let d: isize = if duration > 0.0 { 1 } else { -1 };
    // Short map indices i cover every window; stored at m = i - base.
    let base: isize = if d > 0 { 0 } else { -(n as isize - 1) };
    let count = frames + n - 1;
    let bits: Vec<usize> = (0..usize::BITS as usize)
        .rev()
        .filter(|b| n >> b & 1 == 1)
        .collect();
    let top = bits[0];
    let total = count + top + frames;
    let mut done = 0;
    let mut level: Vec<Option<FlowMap>> = (0..count)
        .map(|m| {
            let i = base + m as isize;
            let map = flow_map(flow, grid, t0 + i as f64 * frame_step, h, step);
            done += 1;
            progress(done, total);
            Some(map)
        })
        .collect();
    // Offsets (in short steps along d) of each binary digit's map within a window.
    let mut offsets = Vec::with_capacity(bits.len());
    let mut o = 0usize;
    for &b in &bits {
        offsets.push(o);
        o += 1 << b;
    }
    let start = |k: usize| (k as isize - base) as usize;
    let at = |m: usize, off: usize| (m as isize + d * off as isize) as usize;
    // kept[q][k]: the map of digit q for frame k.
    let mut kept: Vec<Vec<FlowMap>> = vec![Vec::new(); bits.len()];
    // Buffers of the level before last, reused for the next level.
    let mut pool: Vec<FlowMap> = Vec::new();
    for l in 0..=top {
        if let Some(q) = bits.iter().position(|&b| b == l) {
            kept[q] = (0..frames)
                .map(|k| {
                    level[at(start(k), offsets[q])]
                        .clone()
                        .expect("a window's maps exist")
                })
                .collect();
        }
        if l == top {
            break;
        }
        // D_{l+1}[m] = D_l[m + d 2^l] o D_l[m], wherever both exist.
        let span = 1usize << l;
        let next: Vec<Option<FlowMap>> = (0..level.len())
            .map(|m| {
                let j = m as isize + d * span as isize;
                let then = usize::try_from(j)
                    .ok()
                    .and_then(|j| level.get(j)?.as_ref())?;
                let first = level[m].as_ref()?;
                let mut out = pool.pop().unwrap_or_else(|| FlowMap {
                    grid: *grid,
                    x: Vec::new(),
                    y: Vec::new(),
                });
                compose_into(first, then, &mut out);
                Some(out)
            })
            .collect();
        pool.extend(std::mem::replace(&mut level, next).into_iter().flatten());
        done += 1;
        progress(done, total);
    }
    drop(level);
    for k in 0..frames {
        let mut map = kept[0][k].clone();
        let mut tmp = kept[0][k].clone();
        for q in 1..bits.len() {
            compose_into(&map, &kept[q][k], &mut tmp);
            std::mem::swap(&mut map, &mut tmp);
        }
        done += 1;
        progress(done, total);
        emit(k, ftle_from_map(&map, duration));
    }
}

/// Work of one slide, per chunk of rows.
#[derive(Default)]
struct ChunkWork {
    xs: Vec<f64>,
    ys: Vec<f64>,
    redo: Vec<usize>,
}

/// What every chunk of one slide shares.
struct Slide<'a, F: ?Sized> {
    flow: &'a F,
    sampler: Sampler<'a>,
    /// Start of the new window.
    t_to: f64,
    /// Start of the old window.
    t_from: f64,
    /// `t_to - t_from`.
    delta: f64,
    duration: f64,
    step: f64,
    tol: f64,
}

/// Slides the nodes `first..first + xs.len()` (see [`slide_into`]); returns how many were
/// integrated directly.
#[inline(always)]
fn slide_kernel<const AVX: bool, F: FlowField + ?Sized>(
    s: &Slide<F>,
    first: usize,
    xs: &mut [f64],
    ys: &mut [f64],
    work: &mut ChunkWork,
) -> usize {
    let grid = s.sampler.map.grid;
    let d = s.flow.domain();
    for (k, (px, py)) in xs.iter_mut().zip(ys.iter_mut()).enumerate() {
        let p = first + k;
        (*px, *py) = (grid.x(p % grid.nx), grid.y(p / grid.nx));
    }
    s.flow.advect(xs, ys, s.t_to, -s.delta, s.step);
    work.redo.clear();
    for (k, (px, py)) in xs.iter_mut().zip(ys.iter_mut()).enumerate() {
        #[cfg(target_arch = "x86_64")]
        let (x, y, spread) = if AVX {
            // SAFETY: AVX is only set by `slide_kernel_avx2`, which runs where the CPU has
            // AVX2 and FMA.
            unsafe { s.sampler.at_spread_avx2(*px, *py) }
        } else {
            s.sampler.at_spread(*px, *py)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let (x, y, spread) = s.sampler.at_spread(*px, *py);
        *px = x.clamp(d.x_min, d.x_max);
        *py = y.clamp(d.y_min, d.y_max);
        if spread > s.tol || spread.is_nan() {
            work.redo.push(k);
        }
    }
    s.flow
        .advect(xs, ys, s.t_from + s.duration, s.delta, s.step);
    if !work.redo.is_empty() {
        work.xs.clear();
        work.ys.clear();
        for &k in &work.redo {
            let p = first + k;
            work.xs.push(grid.x(p % grid.nx));
            work.ys.push(grid.y(p / grid.nx));
        }
        s.flow
            .advect(&mut work.xs, &mut work.ys, s.t_to, s.duration, s.step);
        for (n, &k) in work.redo.iter().enumerate() {
            xs[k] = work.xs[n];
            ys[k] = work.ys[n];
        }
    }
    work.redo.len()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn slide_kernel_avx2<F: FlowField + ?Sized>(
    s: &Slide<F>,
    first: usize,
    xs: &mut [f64],
    ys: &mut [f64],
    work: &mut ChunkWork,
) -> usize {
    slide_kernel::<true, F>(s, first, xs, ys, work)
}

/// `out` = the window of `from` (the grid's map from `t_from` over `duration`) slid by
/// `delta` in start time:
///
/// ```text
/// Phi(t + delta -> t + delta + T) = S(t + T -> t + T + delta) o Phi(t -> t + T) o S(t + delta -> t)
/// ```
///
/// Per node: one short RK4 advection back to `t_from`, `from` evaluated there by bicubic
/// interpolation (clamped into the flow's domain, which the drifters never leave), one short
/// advection on from `t_from + duration`. A node whose interpolation error estimate
/// ([`Sampler::at_spread`]) exceeds `tol` (the map folds between the nodes there), or is NaN,
/// is integrated directly over the whole window instead. Rows run in parallel; the interpolation is compiled for AVX2 + FMA
/// where the CPU has them (the two builds differ in the last bits, each deterministic).
/// Returns how many nodes were integrated directly.
#[allow(clippy::too_many_arguments)]
fn slide_into<F: FlowField + ?Sized>(
    flow: &F,
    from: &FlowMap,
    t_from: f64,
    duration: f64,
    delta: f64,
    step: f64,
    tol: f64,
    out: &mut FlowMap,
) -> usize {
    let grid = from.grid;
    let n = grid.nx * grid.ny;
    out.grid = grid;
    out.x.resize(n, 0.0);
    out.y.resize(n, 0.0);
    let chunk = grid.nx * 8;
    let s = Slide {
        flow,
        sampler: Sampler::new(from),
        t_to: t_from + delta,
        t_from,
        delta,
        duration,
        step,
        tol,
    };
    #[cfg(target_arch = "x86_64")]
    let fast =
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
    out.x
        .par_chunks_mut(chunk)
        .zip(out.y.par_chunks_mut(chunk))
        .enumerate()
        .map_init(ChunkWork::default, |work, (c, (cx, cy))| {
            let first = c * chunk;
            #[cfg(target_arch = "x86_64")]
            if fast {
                // SAFETY: the CPU supports AVX2 and FMA (checked above).
                return unsafe { slide_kernel_avx2(&s, first, cx, cy, work) };
            }
            slide_kernel::<false, F>(&s, first, cx, cy, work)
        })
        .sum()
}

/// The `frames` FTLE fields by sliding windows from anchors: the frames are cut into runs of
/// `anchor_every`; the middle frame of each run is integrated directly and the others are
/// slid from it one frame step at a time ([`slide_into`]), forward and backward. Each slide
/// costs two RK4 steps and one interpolation a node instead of `|T| / step` RK4 steps, plus
/// the direct integration of the nodes where interpolation is in doubt. Frames go to `emit`
/// as they are done; returns how many nodes were integrated directly in slid frames. Call
/// [`validate_scheme`] first.
pub fn slid<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    spec: &SeriesSpec,
    settings: &SlideSettings,
    progress: &mut dyn FnMut(usize, usize),
    emit: Emit,
) -> usize {
    let SeriesSpec {
        t0,
        frames,
        frame_step: h,
        duration,
        step,
    } = *spec;
    let run = settings.anchor_every.max(1);
    let tol = settings.tol.unwrap_or(f64::INFINITY);
    let time = |k: usize| t0 + k as f64 * h;
    let mut done = 0;
    let mut redone = 0;
    let mut tmp = FlowMap {
        grid: *grid,
        x: Vec::new(),
        y: Vec::new(),
    };
    for start in (0..frames).step_by(run) {
        let end = (start + run).min(frames);
        let anchor = start + (end - start - 1) / 2;
        let direct = flow_map(flow, grid, time(anchor), duration, step);
        done += 1;
        progress(done, frames);
        emit(anchor, ftle_from_map(&direct, duration));
        let forward: Vec<usize> = (anchor + 1..end).collect();
        let backward: Vec<usize> = (start..anchor).rev().collect();
        for (ks, dir) in [(forward, h), (backward, -h)] {
            // The first slide of each direction reads the anchor itself (no copy of it).
            let mut cur: Option<FlowMap> = None;
            for k in ks {
                let from = time(k) - dir;
                let src = cur.as_ref().unwrap_or(&direct);
                redone += slide_into(flow, src, from, duration, dir, step, tol, &mut tmp);
                let spare = cur.take().unwrap_or_else(|| FlowMap {
                    grid: *grid,
                    x: Vec::new(),
                    y: Vec::new(),
                });
                let map = std::mem::replace(&mut tmp, spare);
                done += 1;
                progress(done, frames);
                emit(k, ftle_from_map(&map, duration));
                cur = Some(map);
            }
        }
    }
    redone
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::DoubleGyre;
    use crate::lcs::ftle::{ftle, DEFAULT_STEP};

    #[test]
    fn interpolation_reproduces_quadratic_maps() {
        let g = Grid::over(DoubleGyre::default().domain(), 41, 21);
        let f = |x: f64, y: f64| (0.3 * x * x - 0.2 * x * y + y, 0.1 * y * y + x);
        let mut m = FlowMap {
            grid: g,
            x: vec![0.0; 41 * 21],
            y: vec![0.0; 41 * 21],
        };
        for j in 0..21 {
            for i in 0..41 {
                (m.x[j * 41 + i], m.y[j * 41 + i]) = f(g.x(i), g.y(j));
            }
        }
        for (x, y) in [(0.333, 0.517), (1.71, 0.12), (0.9, 0.9)] {
            let (a, b) = interp(&m, x, y);
            let (ea, eb) = f(x, y);
            assert!((a - ea).abs() < 1e-12 && (b - eb).abs() < 1e-12, "{x} {y}");
        }
    }

    /// A map with a cubic term along x (and along y in its y coordinate), on a grid.
    fn cubic_map(g: Grid, c: f64) -> FlowMap {
        let (nx, ny) = (g.nx, g.ny);
        let mut m = FlowMap {
            grid: g,
            x: vec![0.0; nx * ny],
            y: vec![0.0; nx * ny],
        };
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = (g.x(i), g.y(j));
                (m.x[j * nx + i], m.y[j * nx + i]) = (c * x * x * x + y, x - c * y * y * y);
            }
        }
        m
    }

    #[test]
    fn the_error_estimate_bounds_the_error_on_cubics() {
        let g = Grid::over(DoubleGyre::default().domain(), 41, 21);
        let c = 0.7;
        let m = cubic_map(g, c);
        let s = Sampler::new(&m);
        for (x, y) in [
            (0.3331, 0.5172),
            (1.7123, 0.4121),
            (0.9, 0.61),
            (1.0021, 0.2),
        ] {
            let (a, b, est) = s.at_spread(x, y);
            let err = (a - (c * x * x * x + y))
                .abs()
                .max((b - (x - c * y * y * y)).abs());
            assert!(
                err <= est * (1.0 + 1e-9),
                "{x} {y}: error {err} > estimate {est}"
            );
            // Third difference of c x^3 over spacing dx is 6 c dx^3 (the larger of x and y).
            let d3 = 6.0 * c * g.dx().max(g.dy()).powi(3);
            assert!((est - d3 / THIRD_DIFF_TO_ERROR).abs() < 1e-12, "{est}");
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: checked just above.
                let (va, vb, vest) = unsafe { s.at_spread_avx2(x, y) };
                assert!((va - a).abs() < 1e-12 && (vb - b).abs() < 1e-12, "{x} {y}");
                assert!((vest - est).abs() < 1e-12, "{x} {y}: {vest} {est}");
            }
        }
    }

    #[test]
    fn a_one_step_window_is_the_direct_field() {
        // N = 1: no interpolation at all, so bitwise the direct field.
        let flow = DoubleGyre::default();
        let g = Grid::over(flow.domain(), 21, 11);
        let spec = SeriesSpec {
            t0: 0.0,
            frames: 3,
            frame_step: 0.5,
            duration: -0.5,
            step: DEFAULT_STEP,
        };
        let s = collect(&flow, &g, &spec, Scheme::Doubling);
        for (k, f) in s.iter().enumerate() {
            let direct = ftle(&flow, &g, k as f64 * 0.5, -0.5, DEFAULT_STEP);
            assert_eq!(f.sigma, direct.sigma);
        }
    }

    #[test]
    fn refuses_partial_grids_and_fractional_windows() {
        let flow = DoubleGyre::default();
        let g = Grid::over(flow.domain(), 21, 11);
        assert_eq!(validate(&flow, &g, 15.0, 0.1).unwrap(), 150);
        assert_eq!(validate(&flow, &g, -15.0, 0.1).unwrap(), 150);
        assert_eq!(
            validate(&flow, &g, 1.05, 0.1).unwrap_err().field,
            "ftle.duration"
        );
        let mut part = g;
        part.x_max = 1.0;
        assert_eq!(
            validate(&flow, &part, 15.0, 0.1).unwrap_err().field,
            "ftle.x_range"
        );
    }
}

//! FTLE time series by flow-map composition (after Brunton & Rowley 2010).
//!
//! A series of `K` fields with start times `t_k = t0 + k h` (`h` = the frame step) and a common
//! integration time `T = N h` shares almost all of its trajectories. Composition integrates each
//! of the `K + N - 1` short maps `S_i` (the grid advected from `t0 + i h` over `h`, direction
//! `sign T`) once, and builds every window from them:
//!
//! ```text
//! Phi(t_k -> t_k + T) = S_{k + (N-1) d} o ... o S_{k + d} o S_k        (d = sign T)
//! ```
//!
//! Maps are composed on the grid: `(B o A)(p) = B(A(p))`, with `B` evaluated at the off-grid
//! point `A(p)` by bicubic (Catmull-Rom) interpolation of its node values. Instead of `N - 1`
//! compositions per window, maps of `2^l` short steps are built by doubling,
//! `D_{l+1}[i] = D_l[i + d 2^l] o D_l[i]`, and each window is the composition of the doubled
//! maps of the binary digits of `N` (150 = 128 + 16 + 4 + 2: four compositions per frame).
//!
//! Error: each composition interpolates a map whose gradient grows like `exp(sigma t)`, so the
//! composed field is close to the directly integrated one away from the ridges and departs
//! from it on them; `docs/ftle.md` states the measured difference. The drifters must stay on
//! the grid: the grid has to cover the flow's whole domain (an invariant set of the double
//! gyre), which is checked.

use rayon::prelude::*;

use crate::config::{invalid, InvalidField};
use crate::flow::FlowField;
use crate::ftle::{flow_map, ftle_from_map, FlowMap, FtleField, Grid};

/// Relative tolerance for `T / h` to count as a whole number, and for the grid to match the domain.
const WHOLE_TOL: f64 = 1e-9;

/// Checks that a composed series is possible; returns `N = T / h`.
pub fn validate<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    duration: f64,
    frame_step: f64,
) -> Result<usize, InvalidField> {
    if !(frame_step.is_finite() && frame_step > 0.0) {
        return Err(invalid(
            "ftle.frame_step",
            "composition needs a positive frame step",
        ));
    }
    let n = (duration.abs() / frame_step).round();
    if n < 1.0 || (duration.abs() / frame_step - n).abs() > WHOLE_TOL * n.max(1.0) {
        return Err(invalid(
            "ftle.duration",
            format!("composition needs |T| / frame_step whole, got {duration} / {frame_step}"),
        ));
    }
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
    Ok(n as usize)
}

/// Catmull-Rom weights for the fractional offset `f` in [0, 1).
fn weights(f: f64) -> [f64; 4] {
    let f2 = f * f;
    let f3 = f2 * f;
    [
        0.5 * (-f3 + 2.0 * f2 - f),
        0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
        0.5 * (-3.0 * f3 + 4.0 * f2 + f),
        0.5 * (f3 - f2),
    ]
}

/// `then` evaluated at `(x, y)` by bicubic interpolation (indices clamped at the border).
fn interp(then: &FlowMap, x: f64, y: f64) -> (f64, f64) {
    let g = &then.grid;
    let (nx, ny) = (g.nx, g.ny);
    let u = ((x - g.x_min) / g.dx()).clamp(0.0, (nx - 1) as f64);
    let v = ((y - g.y_min) / g.dy()).clamp(0.0, (ny - 1) as f64);
    let (i, j) = ((u as usize).min(nx - 2), (v as usize).min(ny - 2));
    let (wu, wv) = (weights(u - i as f64), weights(v - j as f64));
    let clamp = |k: isize, n: usize| k.clamp(0, n as isize - 1) as usize;
    let (mut ox, mut oy) = (0.0, 0.0);
    for (b, wb) in wv.iter().enumerate() {
        let row = clamp(j as isize + b as isize - 1, ny) * nx;
        let (mut rx, mut ry) = (0.0, 0.0);
        for (a, wa) in wu.iter().enumerate() {
            let k = row + clamp(i as isize + a as isize - 1, nx);
            rx += wa * then.x[k];
            ry += wa * then.y[k];
        }
        ox += wb * rx;
        oy += wb * ry;
    }
    (ox, oy)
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
    out.x
        .par_chunks_mut(chunk)
        .zip(out.y.par_chunks_mut(chunk))
        .enumerate()
        .for_each(|(c, (cx, cy))| {
            for (k, (ox, oy)) in cx.iter_mut().zip(cy.iter_mut()).enumerate() {
                let p = c * chunk + k;
                (*ox, *oy) = interp(then, first.x[p], first.y[p]);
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
/// composition of short flow maps. `progress(done, total)` is called as the work proceeds.
/// Call [`validate`] first.
pub fn series<F: FlowField + ?Sized>(
    flow: &F,
    grid: &Grid,
    spec: &SeriesSpec,
    progress: &mut dyn FnMut(usize, usize),
) -> Vec<FtleField> {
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
    (0..frames)
        .map(|k| {
            let mut map = kept[0][k].clone();
            let mut tmp = kept[0][k].clone();
            for q in 1..bits.len() {
                compose_into(&map, &kept[q][k], &mut tmp);
                std::mem::swap(&mut map, &mut tmp);
            }
            done += 1;
            progress(done, total);
            ftle_from_map(&map, duration)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::DoubleGyre;
    use crate::ftle::{ftle, DEFAULT_STEP};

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
        let s = series(&flow, &g, &spec, &mut |_, _| {});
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

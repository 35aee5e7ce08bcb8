//! A terminal cost-to-go for the MPC: the relative value function of the same stage cost over
//! an infinite horizon, on a grid of `(x, y, phase)` for a time-periodic flow.
//!
//! # What it is
//!
//! The MPC of [`super`] truncates the mission at `T_H`. Its terminal cost `Q_f |x_N - g|^2`
//! says nothing about where the current will carry the vehicle after the horizon, so a short
//! horizon plans myopically. The cost-to-go of the remaining (infinite) mission is what a
//! terminal cost should be. For a flow periodic in time with period `P` (the double gyre:
//! `P = 2 pi / omega`) and `P = n dt` (a whole number of control steps), it is a function of
//! `(x, phase)` only, up to a term linear in time:
//!
//! ```text
//! V(x, t) = h(x, p(t)) + rho (t_end - t) + const,     p(t) = (t / dt) mod n
//! ```
//!
//! `rho` (cost per model time) is the average cost of the best periodic behaviour (keeping
//! station at the goal in the current costs thrust), `h` the relative value. The constant and
//! the linear term do not depend on `x`, so the MPC's minimiser with the terminal cost
//! `h(x_N, p(t_N))` is the one with the true cost-to-go.
//!
//! # How it is computed
//!
//! Relative value iteration of the discrete Bellman equation of the MPC's own discretisation
//! (stage cost, RK4 map `Phi` with `model_substeps`, thrust limit), semi-Lagrangian on the grid:
//!
//! ```text
//! h_p(x) + rho dt = min_{u in U} [ dt (Q |x - g|^2 + R |u|^2) + h_{p+1 mod n}(Phi(x, u, p dt)) ]
//! ```
//!
//! swept backwards over whole periods from `h = 0`; after each period the table is shifted so
//! that `h_0` at the grid node nearest the goal is 0 (the shift is `rho P`), until `h_0` changes
//! by at most `tol` over the grid between two periods (or `max_periods`). The minimum over `U` is
//! taken over a `controls x controls` lattice on the thrust box (projected on the disc for
//! round thrust), then `refinements` times over a 3x3 lattice of half the spacing around the
//! best point so far. Inside the iteration `h_{p+1}(Phi)` is interpolated bilinearly: a
//! monotone scheme (each value a convex combination of nodes), which converges; with the
//! cubic inside the minimum the iteration picked the cubic's undershoots and diverged
//! (measured). What the MPC reads off the nodes is the bicubic Catmull-Rom interpolant
//! ([`crate::catmull_rom`]) of the same nodes, so it has an exact gradient and Hessian in `x`;
//! between phases it is blended linearly (`p(t)` is rarely fractional: the MPC's `t_N` are
//! whole steps). Stencils at the grid's edge repeat the edge nodes. Outside the grid the MPC
//! reads the first-order extension from the nearest edge point (C1 across the edge); the
//! iteration moves a point outside onto the edge. The grid is the flow's domain plus
//! `margin_cells` cells on each side.
//!
//! # What it predicts
//!
//! With the minimising control of the last sweep `u_p(x)` (the table's policy), the same
//! relative iteration gives that policy's energy `e_p(x)` and its average rate `sigma`:
//!
//! ```text
//! e_p(x) + sigma dt = dt |u_p(x)|^2 + e_{p+1 mod n}(Phi(x, u_p(x), p dt))
//! ```
//!
//! so that what is left to pay from `x` at `t` to a mission's end `t_end`, the vehicle ending
//! near the goal, is predicted as ([`ValueTable::to_go`])
//!
//! ```text
//! cost   = h(x, p(t)) - h(g, p(t_end)) + rho (t_end - t)
//! energy = e(x, p(t)) - e(g, p(t_end)) + sigma (t_end - t)
//! ```
//!
//! in the units of the closed loop's `j_total` and `energy` ([`crate::metrics`]).
//!
//! Units: `h` in the cost's units (`Q` length^2 time); `rho` in cost per model time; `e` in
//! thrust^2 time, `sigma` per model time. Frame:
//! model coordinates ([`crate::flow`]). Deterministic: the grid loop runs in parallel (rayon),
//! each node written by one task from the previous phase's table, so the same inputs give
//! bitwise the same table.

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{MpcSettings, Thrust};
use crate::catmull_rom;
use crate::dynamics::{linearize, step};
use crate::flow::{Flow, FlowField, Mat2, Vec2};
use crate::validate::{check_min, invalid, variant_from_str, InvalidField};

/// Which terminal cost the MPC adds to `Q_f |x_N - g|^2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TerminalKind {
    /// None: the seed's problem.
    None,
    /// The relative value function of this module ([`ValueTable`]).
    Value,
}

impl std::str::FromStr for TerminalKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        variant_from_str(s)
    }
}

/// `[mpc.terminal]`: the terminal cost-to-go and the grid its table is computed on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerminalSettings {
    /// `none` or `value`. Default `none`.
    pub kind: TerminalKind,
    /// Grid cells across the flow domain's width (the cell is square). Default 64.
    pub cells: usize,
    /// Extra cells on every side of the flow's domain. Default 1. Measured at R/Q 100: with
    /// none, plans from the corner (2, 1) end just outside the grid, where the value is
    /// extended, and 4 of the 800 steps hit the SQP's iteration cap; with 1 or 2 cells none
    /// do. With 4 cells (on a 32-cell grid) the iteration had not converged after 60 periods:
    /// beyond the domain's edges (streamlines of the double gyre) lie the mirrored gyres, and
    /// a node deep in one that the vehicle cannot leave against the current has a value that
    /// grows without bound, a cliff the cubic turns into huge derivatives inside.
    pub margin_cells: usize,
    /// Controls per axis of the first lattice of the minimisation (odd). Default 7.
    pub controls: usize,
    /// Refinements of the control lattice (3x3 at half the spacing each). Default 4.
    pub refinements: usize,
    /// Periods swept at most. Default 60.
    pub max_periods: usize,
    /// Convergence: the largest change of `h_0` over the grid between two periods (cost
    /// units). Default 1e-6.
    pub tol: f64,
}

impl Default for TerminalSettings {
    fn default() -> Self {
        Self {
            kind: TerminalKind::None,
            cells: 64,
            margin_cells: 1,
            controls: 7,
            refinements: 4,
            max_periods: 60,
            tol: 1e-6,
        }
    }
}

impl TerminalSettings {
    /// Whether these are the defaults (run documents then omit them).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        if !(4..=2000).contains(&self.cells) {
            return Err(invalid("mpc.terminal.cells", "must be in 4..=2000"));
        }
        if self.margin_cells > 200 {
            return Err(invalid("mpc.terminal.margin_cells", "must be <= 200"));
        }
        if !(3..=101).contains(&self.controls) || self.controls.is_multiple_of(2) {
            return Err(invalid(
                "mpc.terminal.controls",
                "must be odd and in 3..=101",
            ));
        }
        if self.refinements > 30 {
            return Err(invalid("mpc.terminal.refinements", "must be <= 30"));
        }
        if !(1..=100_000).contains(&self.max_periods) {
            return Err(invalid("mpc.terminal.max_periods", "must be in 1..=100000"));
        }
        check_min("mpc.terminal.tol", self.tol, 0.0, true)
    }
}

/// Everything a table depends on: a table is used only for the key it was built for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValueKey {
    /// The flow planned in.
    pub flow: Flow,
    /// `mpc.dt`, `mpc.q`, `R = mpc.r_over_q * mpc.q`, `mpc.umax`, `mpc.thrust`,
    /// `mpc.model_substeps`.
    pub dt: f64,
    pub q: f64,
    pub r: f64,
    pub umax: f64,
    pub thrust: Thrust,
    pub model_substeps: usize,
    /// The goal `g`.
    pub goal: Vec2,
    /// The grid and the iteration (`kind` is always `value` here).
    pub grid: TerminalSettings,
}

impl ValueKey {
    /// The key of the table the MPC `s` needs in `flow` towards `goal`.
    pub fn new(flow: &Flow, s: &MpcSettings, goal: Vec2) -> Self {
        let mut grid = s.terminal.clone();
        grid.kind = TerminalKind::Value;
        Self {
            flow: flow.clone(),
            dt: s.dt,
            q: s.q,
            r: s.r(),
            umax: s.umax,
            thrust: s.thrust,
            model_substeps: s.model_substeps,
            goal,
            grid,
        }
    }
}

/// Why a table cannot be built or assembled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TerminalError {
    /// The flow has no periodic forcing (a gridded file).
    #[error("the value table needs a time-periodic flow (the double gyre); `{kind}` is not")]
    NotPeriodic { kind: &'static str },
    /// The forcing period is not a whole number of control steps.
    #[error("invalid `mpc.dt`: the flow's period {period} is not a whole number of steps of {dt}")]
    PeriodNotSteps { period: f64, dt: f64 },
    /// The grid would be too large.
    #[error("invalid `mpc.terminal.cells`: the table would have {nodes} values (at most {max})")]
    TooLarge { nodes: usize, max: usize },
    /// Assembled parts that do not fit together (a damaged file).
    #[error("value table: {0}")]
    Malformed(String),
    /// The iteration produced a non-finite value.
    #[error("the value iteration produced a non-finite value")]
    NonFinite,
}

/// The most values a table may hold (memory stays bounded: 8 bytes each).
pub const MAX_VALUES: usize = 50_000_000;

/// The grid of a table: nodes `(x0 + i h, y0 + j h)`, `i < nx`, `j < ny`, and `phases` phases
/// of the period (one for a steady flow).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValueGrid {
    pub x0: f64,
    pub y0: f64,
    pub h: f64,
    pub nx: usize,
    pub ny: usize,
    pub phases: usize,
}

impl ValueGrid {
    /// The grid of `key` for its flow, or why it cannot be built.
    pub fn of(key: &ValueKey) -> Result<Self, TerminalError> {
        let omega = key.flow.forcing_omega().ok_or(TerminalError::NotPeriodic {
            kind: key.flow.kind(),
        })?;
        let phases = if omega == 0.0 {
            1
        } else {
            let period = 2.0 * std::f64::consts::PI / omega;
            let n = (period / key.dt).round();
            if n < 1.0 || (n * key.dt - period).abs() > 1e-9 * period {
                return Err(TerminalError::PeriodNotSteps { period, dt: key.dt });
            }
            n as usize
        };
        let d = key.flow.domain();
        let h = (d.x_max - d.x_min) / key.grid.cells as f64;
        let cells_y = ((d.y_max - d.y_min) / h).round().max(1.0) as usize;
        let m = key.grid.margin_cells;
        let g = Self {
            x0: d.x_min - m as f64 * h,
            y0: d.y_min - m as f64 * h,
            h,
            nx: key.grid.cells + 1 + 2 * m,
            ny: cells_y + 1 + 2 * m,
            phases,
        };
        let nodes = g.len();
        if nodes > MAX_VALUES {
            return Err(TerminalError::TooLarge {
                nodes,
                max: MAX_VALUES,
            });
        }
        Ok(g)
    }

    /// Values in one phase's table.
    pub fn per_phase(&self) -> usize {
        self.nx * self.ny
    }

    /// Values in the whole table.
    pub fn len(&self) -> usize {
        self.per_phase() * self.phases
    }

    /// Whether the table is empty (never, for a built grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Node `(i, j)`'s position.
    pub fn node(&self, i: usize, j: usize) -> Vec2 {
        [self.x0 + i as f64 * self.h, self.y0 + j as f64 * self.h]
    }
}

/// The relative value function `h(x, phase)` and the average cost `rho`.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueTable {
    key: ValueKey,
    grid: ValueGrid,
    /// `h_p` at node `(i, j)` is `values[(p ny + j) nx + i]`.
    values: Vec<f64>,
    rho: f64,
    periods: usize,
    change: f64,
    /// The energy `e_p` of the table's policy at node `(i, j)`, laid out as `values`.
    energy: Vec<f64>,
    /// The policy's average energy per model time `sigma`.
    energy_rate: f64,
    /// `h` and `e` at phase `p` on the policy's periodic orbit about the goal, where a
    /// mission ends ([`ValueTable::to_go`]): `ends[p] = (h_p(o_p), e_p(o_p))`.
    ends: Vec<(f64, f64)>,
}

/// What a table predicts from a state to a mission's end: cost (as `j_total`) and energy (as
/// `energy`, `sum |u|^2 dt`) of the steps still to fly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ToGo {
    pub cost: f64,
    pub energy: f64,
}

/// How the iteration ended, beside the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueStats {
    /// Periods swept.
    pub periods: usize,
    /// The last period's largest change of `h_0` (cost units).
    pub change: f64,
    /// The average cost per model time `rho`.
    pub rho: f64,
    /// The policy's average energy per model time `sigma`.
    pub energy_rate: f64,
}

impl ValueTable {
    /// Reassembles a table from its parts (a file); checks that they fit the key.
    pub fn from_parts(
        key: ValueKey,
        grid: ValueGrid,
        values: Vec<f64>,
        energy: Vec<f64>,
        stats: ValueStats,
    ) -> Result<Self, TerminalError> {
        let want = ValueGrid::of(&key)?;
        if grid != want {
            return Err(TerminalError::Malformed(format!(
                "grid {grid:?} is not the key's {want:?}"
            )));
        }
        if values.len() != grid.len() || energy.len() != grid.len() {
            return Err(TerminalError::Malformed(format!(
                "{} values and {} energies for a grid of {}",
                values.len(),
                energy.len(),
                grid.len()
            )));
        }
        if !values.iter().chain(&energy).all(|v| v.is_finite())
            || !stats.rho.is_finite()
            || !stats.energy_rate.is_finite()
        {
            return Err(TerminalError::NonFinite);
        }
        let ends = orbit_ends(&key, &grid, &values, &energy);
        Ok(Self {
            key,
            grid,
            values,
            rho: stats.rho,
            periods: stats.periods,
            change: stats.change,
            energy,
            energy_rate: stats.energy_rate,
            ends,
        })
    }

    /// What the table was built for.
    pub fn key(&self) -> &ValueKey {
        &self.key
    }

    /// Its grid.
    pub fn grid(&self) -> &ValueGrid {
        &self.grid
    }

    /// The node values, phase by phase, row by row (`y`), `x` fastest.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The policy's energy `e_p` at the nodes, laid out as [`ValueTable::values`].
    pub fn energies(&self) -> &[f64] {
        &self.energy
    }

    /// How the iteration ended.
    pub fn stats(&self) -> ValueStats {
        ValueStats {
            periods: self.periods,
            change: self.change,
            rho: self.rho,
            energy_rate: self.energy_rate,
        }
    }

    /// What is left to pay from `x` at model time `t` to the mission's end `t_end`, if the
    /// vehicle then holds station at the goal (see the [module](self)):
    /// `cost = h(x, p(t)) - h(g, p(t_end)) + rho (t_end - t)`, and the same of the policy's
    /// energy `e` with its rate `sigma`.
    pub fn to_go(&self, x: Vec2, t: f64, t_end: f64) -> ToGo {
        let left = t_end - t;
        let (p0, p1, w) = self.phase(t_end);
        let end = |f: fn(&(f64, f64)) -> f64| (1.0 - w) * f(&self.ends[p0]) + w * f(&self.ends[p1]);
        ToGo {
            cost: self.value(x, t) - end(|e| e.0) + self.rho * left,
            energy: self.read(&self.energy, x, t) - end(|e| e.1) + self.energy_rate * left,
        }
    }

    /// What from `x` at `t` costs more than holding station at the goal from `t` on:
    /// `h(x, p(t)) - h(g, p(t))` and the same of the energy (a mission's end that is far
    /// off cancels out).
    pub fn over_holding(&self, x: Vec2, t: f64) -> ToGo {
        let g = self.key.goal;
        ToGo {
            cost: self.value(x, t) - self.value(g, t),
            energy: self.read(&self.energy, x, t) - self.read(&self.energy, g, t),
        }
    }

    /// The goal it steers to.
    pub fn goal(&self) -> Vec2 {
        self.key.goal
    }

    /// The phase `(t / dt) mod n` as the two tables and the weight of the second.
    fn phase(&self, t: f64) -> (usize, usize, f64) {
        let n = self.grid.phases;
        let f = (t / self.key.dt).rem_euclid(n as f64);
        let p0 = (f.floor() as usize).min(n - 1);
        let w = (f - p0 as f64).clamp(0.0, 1.0);
        (p0, (p0 + 1) % n, w)
    }

    /// `h(x, p(t))` with its gradient and Hessian in `x`.
    pub fn eval(&self, x: Vec2, t: f64) -> (f64, Vec2, Mat2) {
        let (p0, p1, w) = self.phase(t);
        let a = patch(&self.grid, self.phase_values(p0), x);
        if w == 0.0 {
            return a;
        }
        let b = patch(&self.grid, self.phase_values(p1), x);
        let mix = |u: f64, v: f64| (1.0 - w) * u + w * v;
        (
            mix(a.0, b.0),
            [mix(a.1[0], b.1[0]), mix(a.1[1], b.1[1])],
            [
                [mix(a.2[0][0], b.2[0][0]), mix(a.2[0][1], b.2[0][1])],
                [mix(a.2[1][0], b.2[1][0]), mix(a.2[1][1], b.2[1][1])],
            ],
        )
    }

    /// `h(x, p(t))` alone.
    pub fn value(&self, x: Vec2, t: f64) -> f64 {
        self.read(&self.values, x, t)
    }

    /// The interpolant of the node values `v` (`values` or `energy`) at `(x, p(t))`.
    fn read(&self, v: &[f64], x: Vec2, t: f64) -> f64 {
        let (p0, p1, w) = self.phase(t);
        let m = self.grid.per_phase();
        let at = |p: usize| patch(&self.grid, &v[p * m..(p + 1) * m], x).0;
        let a = at(p0);
        if w == 0.0 {
            return a;
        }
        (1.0 - w) * a + w * at(p1)
    }

    /// The right-hand side of the Bellman equation at `(x, phase p)` for the control `u`:
    /// `dt (Q |x - g|^2 + R |u|^2) + h_{p+1}(Phi(x, u, p dt)) - rho dt`, with `h_{p+1}`
    /// interpolated bilinearly as in the iteration (its minimum over `u` equals `h_p(x)` at
    /// the nodes, up to the iteration's convergence and the control lattice).
    pub fn bellman_rhs(&self, x: Vec2, p: usize, u: Vec2) -> f64 {
        let k = &self.key;
        let n = self.grid.phases;
        let t = p as f64 * k.dt;
        let next = step(&k.flow, x, u, t, k.dt, k.model_substeps);
        let e = [x[0] - k.goal[0], x[1] - k.goal[1]];
        k.dt * (k.q * (e[0] * e[0] + e[1] * e[1]) + k.r * (u[0] * u[0] + u[1] * u[1]))
            + value_linear(&self.grid, self.phase_values((p + 1) % n), next)
            - self.rho * k.dt
    }

    fn phase_values(&self, p: usize) -> &[f64] {
        let m = self.grid.per_phase();
        &self.values[p * m..(p + 1) * m]
    }
}

/// The cell and fractions of `x` on the grid (moved onto the grid if outside), and whether it
/// was inside.
#[inline(always)]
fn locate(g: &ValueGrid, x: Vec2) -> (usize, usize, f64, f64, bool) {
    let fx = (x[0] - g.x0) / g.h;
    let fy = (x[1] - g.y0) / g.h;
    let (mx, my) = ((g.nx - 1) as f64, (g.ny - 1) as f64);
    let inside = (0.0..=mx).contains(&fx) && (0.0..=my).contains(&fy);
    let fx = if fx.is_nan() { 0.0 } else { fx.clamp(0.0, mx) };
    let fy = if fy.is_nan() { 0.0 } else { fy.clamp(0.0, my) };
    let i = (fx.floor() as usize).min(g.nx - 2);
    let j = (fy.floor() as usize).min(g.ny - 2);
    (i, j, fx - i as f64, fy - j as f64, inside)
}

/// The 4x4 stencil around cell `(i, j)`, edge nodes repeated.
#[inline(always)]
fn stencil(g: &ValueGrid, v: &[f64], i: usize, j: usize) -> [[f64; 4]; 4] {
    let mut s = [[0.0; 4]; 4];
    for (r, row) in s.iter_mut().enumerate() {
        let jj = (j + r).saturating_sub(1).min(g.ny - 1);
        for (c, e) in row.iter_mut().enumerate() {
            let ii = (i + c).saturating_sub(1).min(g.nx - 1);
            *e = v[jj * g.nx + ii];
        }
    }
    s
}

/// The bilinear interpolant's value at `x`: the value iteration's (monotone: a convex
/// combination of nodes, so the iteration is a contraction of differences and cannot feed on
/// the cubic's overshoot; measured: with the cubic inside the minimum the iteration diverged).
#[inline(always)]
fn value_linear(g: &ValueGrid, v: &[f64], x: Vec2) -> f64 {
    let (i, j, fx, fy, _) = locate(g, x);
    let at = |ii: usize, jj: usize| v[jj * g.nx + ii];
    let lo = (1.0 - fx) * at(i, j) + fx * at(i + 1, j);
    let hi = (1.0 - fx) * at(i, j + 1) + fx * at(i + 1, j + 1);
    (1.0 - fy) * lo + fy * hi
}

/// The interpolant's value, gradient and Hessian at `x`; outside the grid its first-order
/// extension from the nearest point of the grid's edge (value continued along the edge's
/// gradient, zero Hessian): C1 across the edge, so that a plan ending just outside gets a
/// consistent gradient (measured: with a constant extension, steps from the corner (2, 1)
/// at R/Q 100 hit the SQP's iteration cap).
fn patch(g: &ValueGrid, v: &[f64], x: Vec2) -> (f64, Vec2, Mat2) {
    let edge = [
        x[0].clamp(g.x0, g.x0 + (g.nx - 1) as f64 * g.h),
        x[1].clamp(g.y0, g.y0 + (g.ny - 1) as f64 * g.h),
    ];
    if edge == x || x.iter().any(|c| c.is_nan()) {
        return patch_inside(g, v, x);
    }
    let (f, d, _) = patch_inside(g, v, edge);
    let step = [x[0] - edge[0], x[1] - edge[1]];
    (f + d[0] * step[0] + d[1] * step[1], d, [[0.0; 2]; 2])
}

/// [`patch`] at a point of the grid (moved onto it if not).
fn patch_inside(g: &ValueGrid, v: &[f64], x: Vec2) -> (f64, Vec2, Mat2) {
    let (i, j, fx, fy, _) = locate(g, x);
    let s = stencil(g, v, i, j);
    let (wx, dwx, ddwx) = catmull_rom::weights_and_derivatives(fx);
    let (wy, dwy, ddwy) = catmull_rom::weights_and_derivatives(fy);
    let (mut a, mut ax, mut axx) = ([0.0; 4], [0.0; 4], [0.0; 4]);
    for r in 0..4 {
        for c in 0..4 {
            a[r] += wx[c] * s[r][c];
            ax[r] += dwx[c] * s[r][c];
            axx[r] += ddwx[c] * s[r][c];
        }
    }
    let (mut f, mut fx_, mut fy_, mut fxx, mut fxy, mut fyy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for r in 0..4 {
        f += wy[r] * a[r];
        fx_ += wy[r] * ax[r];
        fy_ += dwy[r] * a[r];
        fxx += wy[r] * axx[r];
        fxy += dwy[r] * ax[r];
        fyy += ddwy[r] * a[r];
    }
    let (h, h2) = (g.h, g.h * g.h);
    (
        f,
        [fx_ / h, fy_ / h],
        [[fxx / h2, fxy / h2], [fxy / h2, fyy / h2]],
    )
}

/// The control lattice's points `-umax + a (2 umax) / (m - 1)`, projected on the thrust set.
fn project(u: Vec2, umax: f64, thrust: Thrust) -> Vec2 {
    match thrust {
        Thrust::Box => [u[0].clamp(-umax, umax), u[1].clamp(-umax, umax)],
        Thrust::Round => {
            let m = u[0].hypot(u[1]);
            if m > umax {
                [u[0] * umax / m, u[1] * umax / m]
            } else {
                u
            }
        }
    }
}

/// The minimum over the control set of the Bellman right-hand side (without `- rho dt`) at
/// node `x`, phase time `t`, with the next phase's table `next`; returns the value and the
/// minimising control.
fn minimise(key: &ValueKey, g: &ValueGrid, next: &[f64], x: Vec2, t: f64) -> (f64, Vec2) {
    let e = [x[0] - key.goal[0], x[1] - key.goal[1]];
    let state = key.dt * key.q * (e[0] * e[0] + e[1] * e[1]);
    // The search runs on the map linearised in u about u = 0 (exact in x: Phi(x, 0) and
    // B = dPhi/du of the RK4 step); the value is then taken on the exact map at the control
    // found.
    let lin = linearize(&key.flow, x, [0.0; 2], t, key.dt, key.model_substeps);
    let (y0, b) = (lin.next, lin.b);
    let control = |u: Vec2| key.dt * key.r * (u[0] * u[0] + u[1] * u[1]);
    let approx = |u: Vec2| {
        let y = [
            y0[0] + b[0][0] * u[0] + b[0][1] * u[1],
            y0[1] + b[1][0] * u[0] + b[1][1] * u[1],
        ];
        control(u) + value_linear(g, next, y)
    };
    let m = key.grid.controls;
    let umax = key.umax;
    let mut spacing = 2.0 * umax / (m - 1) as f64;
    let mut best = (f64::INFINITY, [0.0; 2]);
    for a in 0..m {
        for b in 0..m {
            let u = project(
                [-umax + a as f64 * spacing, -umax + b as f64 * spacing],
                umax,
                key.thrust,
            );
            let c = approx(u);
            if c < best.0 {
                best = (c, u);
            }
        }
    }
    for _ in 0..key.grid.refinements {
        spacing *= 0.5;
        let centre = best.1;
        for a in -1i32..=1 {
            for b in -1i32..=1 {
                if a == 0 && b == 0 {
                    continue;
                }
                let u = project(
                    [
                        centre[0] + a as f64 * spacing,
                        centre[1] + b as f64 * spacing,
                    ],
                    umax,
                    key.thrust,
                );
                let c = approx(u);
                if c < best.0 {
                    best = (c, u);
                }
            }
        }
    }
    let u = best.1;
    let y = step(&key.flow, x, u, t, key.dt, key.model_substeps);
    (state + control(u) + value_linear(g, next, y), u)
}

/// Builds the table for `key` by relative value iteration (see the [module](self)).
/// `progress(done, total)` after every phase swept (`total` = `max_periods` x phases; `done`
/// jumps to `total` at convergence).
pub fn build(
    key: ValueKey,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ValueTable, TerminalError> {
    let g = ValueGrid::of(&key)?;
    // The reference node: the one nearest the goal.
    let (ri, rj, fx, fy, _) = locate(&g, key.goal);
    let reference = (rj + usize::from(fy > 0.5)) * g.nx + ri + usize::from(fx > 0.5);
    // The value, and beside it the minimising control at every node of the last sweep: the
    // policy whose energy is evaluated after.
    let value = relative_iteration(&key, &g, reference, progress, |next, x, t, _| {
        minimise(&key, &g, next, x, t)
    })?;
    tracing::debug!(
        periods = value.periods,
        change = value.change,
        "value iteration"
    );
    let controls = value.side;
    // The policy's energy: the same iteration with the minimum replaced by that control.
    let energy = relative_iteration(&key, &g, reference, &mut |_, _| {}, |next, x, t, at| {
        let u = controls[at];
        let y = step(&key.flow, x, u, t, key.dt, key.model_substeps);
        (
            key.dt * (u[0] * u[0] + u[1] * u[1]) + value_linear(&g, next, y),
            (),
        )
    })?;
    let ends = orbit_ends(&key, &g, &value.values, &energy.values);
    Ok(ValueTable {
        key,
        grid: g,
        values: value.values,
        rho: value.rate,
        periods: value.periods,
        change: value.change,
        energy: energy.values,
        energy_rate: energy.rate,
        ends,
    })
}

/// What [`relative_iteration`] ends with.
struct Relative<T> {
    /// `f_p` at the nodes, laid out as [`ValueTable::values`], phases made continuous.
    values: Vec<f64>,
    /// What the node function gave beside each value, of the last sweep.
    side: Vec<T>,
    /// The average per model time (the last period's shift over the period).
    rate: f64,
    periods: usize,
    /// The last period's largest change of `f_0`.
    change: f64,
}

/// The relative iteration of `f_p(x) + rate dt = node(f_{p+1}, x, p dt)` (`node` also gives
/// something to keep beside the value; its last argument is the node's index in the table),
/// swept backwards over whole periods from `f = 0`: after each period the table is shifted so
/// that `f_0` at the `reference` node is 0 (the shift is `rate P`), until `f_0` changes by at
/// most `tol` between two periods or `max_periods`; then `f_p += rate p dt` makes the phases
/// continuous through the wrap-around. `progress(done, total)` after every phase swept.
fn relative_iteration<T: Copy + Default + Send + Sync>(
    key: &ValueKey,
    g: &ValueGrid,
    reference: usize,
    progress: &mut dyn FnMut(usize, usize),
    node: impl Fn(&[f64], Vec2, f64, usize) -> (f64, T) + Sync,
) -> Result<Relative<T>, TerminalError> {
    let n = g.phases;
    let m = g.per_phase();
    let mut values = vec![0.0; g.len()];
    let mut side = vec![T::default(); g.len()];
    let total = key.grid.max_periods * n;
    let mut previous = vec![0.0; m];
    let mut next = vec![0.0; m];
    let (mut periods, mut change, mut shift) = (0, f64::INFINITY, 0.0);
    for period in 0..key.grid.max_periods {
        for p in (0..n).rev() {
            let t = p as f64 * key.dt;
            // Phase p is written from phase p + 1 (phase 0 of the previous sweep for p = n - 1).
            let q = (p + 1) % n;
            next.copy_from_slice(&values[q * m..(q + 1) * m]);
            let out = &mut values[p * m..(p + 1) * m];
            let kept = &mut side[p * m..(p + 1) * m];
            let next = &next[..];
            out.par_chunks_mut(g.nx)
                .zip(kept.par_chunks_mut(g.nx))
                .enumerate()
                .for_each(|(j, (row, row_side))| {
                    for (i, (v, s)) in row.iter_mut().zip(row_side).enumerate() {
                        (*v, *s) = node(next, g.node(i, j), t, p * m + j * g.nx + i);
                    }
                });
            progress(period * n + (n - p), total);
        }
        if !values.iter().all(|v| v.is_finite()) {
            return Err(TerminalError::NonFinite);
        }
        shift = values[reference];
        values.iter_mut().for_each(|v| *v -= shift);
        change = values[..m]
            .iter()
            .zip(&previous)
            .fold(0.0f64, |c, (a, b)| c.max((a - b).abs()));
        previous.copy_from_slice(&values[..m]);
        periods = period + 1;
        if change <= key.grid.tol {
            break;
        }
    }
    progress(total, total);
    // rate P is the last period's shift; f_p = V_p + rate p dt makes the phases continuous.
    let rate = shift / (n as f64 * key.dt);
    for p in 0..n {
        let add = rate * p as f64 * key.dt;
        values[p * m..(p + 1) * m]
            .iter_mut()
            .for_each(|v| *v += add);
    }
    Ok(Relative {
        values,
        side,
        rate,
        periods,
        change,
    })
}

/// Periods the policy is flown from the goal before its orbit is read ([`orbit_ends`]).
const ORBIT_PERIODS: usize = 20;

/// `(h_p, e_p)` along the table's policy's periodic orbit about the goal: the policy (the
/// Bellman minimum of [`minimise`] at the state itself) flown from the goal at phase 0 for
/// [`ORBIT_PERIODS`] periods, read over the last one. A mission that ends there leaves
/// `h(o_{p(t_end)})` unpaid, not `h(g)`: the two differ where the current keeps the vehicle
/// off the goal (measured: with `h(g)` at R/Q 100 the energy predicted for the last quarter of
/// the seed's mission was negative).
fn orbit_ends(key: &ValueKey, g: &ValueGrid, values: &[f64], energy: &[f64]) -> Vec<(f64, f64)> {
    let n = g.phases;
    let m = g.per_phase();
    let mut x = key.goal;
    let mut ends = vec![(0.0, 0.0); n];
    for period in 0..ORBIT_PERIODS {
        for p in 0..n {
            if period + 1 == ORBIT_PERIODS {
                ends[p] = (
                    value_linear(g, &values[p * m..(p + 1) * m], x),
                    value_linear(g, &energy[p * m..(p + 1) * m], x),
                );
            }
            let t = p as f64 * key.dt;
            let next = &values[((p + 1) % n) * m..((p + 1) % n + 1) * m];
            let u = minimise(key, g, next, x, t).1;
            x = step(&key.flow, x, u, t, key.dt, key.model_substeps);
        }
    }
    ends
}

/// A shared table (the controller holds one; many runs may share it).
pub type SharedTable = Arc<ValueTable>;

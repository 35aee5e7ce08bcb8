//! The active-set shortcut: the SQP subproblem solved by one Riccati recursion when a guessed
//! set of active thrust bounds is the right one.
//!
//! The QP of [`super::qp`] (box thrust) over `w_k = (dx_k, du_k)`:
//!
//! ```text
//! minimize    sum_k 1/2 w_k' H_k w_k + g_k' w_k + 1/2 dx_N' H_N dx_N + g_N' dx_N
//! subject to  dx_{k+1} = A_k dx_k + B_k du_k + c_k,   dx_0 = 0
//!             -umax <= u_k + du_k <= umax
//! ```
//!
//! With the bounds of a guessed active set held as equalities (`du_{k,i} = +-umax - u_{k,i}`),
//! the QP is an equality-constrained LQ problem solved exactly by a backward Riccati recursion
//! and a forward pass (O(N) 2x2 algebra). The candidate is accepted only if it satisfies the
//! KKT conditions of the inequality-constrained QP: every free control inside its bounds and
//! every active bound's multiplier non-negative. The QP is convex, so an accepted candidate
//! *is* the QP's solution, the same one Clarabel would return. A refused candidate revises
//! the active set (primal-dual active-set method: violated bounds join, bounds with negative
//! multipliers leave) for a few more tries; if none is accepted the caller solves the QP with
//! Clarabel. First guess: the bounds the current iterate sits on (an SQP step lands on its
//! QP's active bounds).

use crate::dynamics::{Linearization, Mat4};
use crate::flow::{Mat2, Vec2};

/// A control this close to a bound is guessed active.
pub const ACTIVE_GUESS_TOL: f64 = 1e-7;
/// Slack allowed in the acceptance test (multiplier signs, bound overshoot).
pub const ACCEPT_TOL: f64 = 1e-10;

/// The QP data per interval, in the layout of the stage blocks.
pub struct StageData<'a> {
    /// Hessian blocks over `w_k = (x_k, u_k)`, `k = 0..=N` (x part of block 0 and u part of
    /// block N unused), positive definite on the parts used.
    pub h: &'a [Mat4],
    /// Gradients over `w_k`, `k = 0..=N`.
    pub g: &'a [[f64; 4]],
    /// Dynamics linearizations, `k = 0..N`.
    pub lin: &'a [Linearization],
    /// Defects `c_k = Phi_k - x_{k+1}`.
    pub defect: &'a [Vec2],
    /// Current controls.
    pub u: &'a [Vec2],
    /// Thrust limit (box).
    pub umax: f64,
}

/// The accepted solution, in plain per-stage form.
pub struct Solution {
    /// `du_k`.
    pub du: Vec<Vec2>,
    /// `dx_{k+1}`, `k = 0..N`.
    pub dx_next: Vec<Vec2>,
    /// Dynamics multipliers `lambda_k`.
    pub lambda: Vec<Vec2>,
    /// Bound multipliers per interval `[upper_x, lower_x, upper_y, lower_y]`.
    pub nu: Vec<[f64; 4]>,
}

fn mul(a: &Mat2, b: &Mat2) -> Mat2 {
    let mut c = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    c
}

fn tr(a: &Mat2) -> Mat2 {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

fn mv(a: &Mat2, v: Vec2) -> Vec2 {
    [
        a[0][0] * v[0] + a[0][1] * v[1],
        a[1][0] * v[0] + a[1][1] * v[1],
    ]
}

fn add(a: &Mat2, b: &Mat2) -> Mat2 {
    [
        [a[0][0] + b[0][0], a[0][1] + b[0][1]],
        [a[1][0] + b[1][0], a[1][1] + b[1][1]],
    ]
}

/// Sub-blocks of a stage Hessian: (xx, ux, uu) with `ux[i][j] = d2 / du_i dx_j`.
fn blocks(h: &Mat4) -> (Mat2, Mat2, Mat2) {
    let xx = [[h[0][0], h[0][1]], [h[1][0], h[1][1]]];
    let ux = [[h[2][0], h[2][1]], [h[3][0], h[3][1]]];
    let uu = [[h[2][2], h[2][3]], [h[3][2], h[3][3]]];
    (xx, ux, uu)
}

/// Which bound, if any, each control component is guessed to sit on: +1 upper, -1 lower.
fn guess(u: Vec2, umax: f64) -> [i8; 2] {
    let mut s = [0i8; 2];
    for i in 0..2 {
        if umax - u[i] <= ACTIVE_GUESS_TOL {
            s[i] = 1;
        } else if umax + u[i] <= ACTIVE_GUESS_TOL {
            s[i] = -1;
        }
    }
    s
}

/// Solves the QP by primal-dual active-set iterations (at most `max_tries` Riccati solves)
/// from the guess "the bounds the controls sit on"; `None` if no tried active set satisfied
/// the QP's KKT conditions, in which case the QP must go to Clarabel.
pub fn solve(d: &StageData<'_>, max_tries: usize) -> Option<Solution> {
    let mut active: Vec<[i8; 2]> = d.u.iter().map(|&u| guess(u, d.umax)).collect();
    for _ in 0..max_tries {
        match solve_with(d, &mut active) {
            Attempt::Accepted(sol) => return Some(sol),
            Attempt::Revised => continue,
            Attempt::Stuck => return None,
        }
    }
    None
}

/// The outcome of one Riccati solve with a fixed active set.
enum Attempt {
    /// The KKT conditions hold: the QP's solution.
    Accepted(Solution),
    /// They do not; the active set was revised for another try.
    Revised,
    /// They do not and the revision changed nothing (or the reduced problem is singular).
    Stuck,
}

/// The equality-constrained LQ problem's solution with the bounds of `active` held: the
/// steps, the dynamics multipliers and each interval's stationarity residual in `du`,
/// `r_k = Huu du + Hux dx + g_u + B' lambda` (the held bounds' multipliers are `-r` on an
/// upper bound, `r` on a lower one; on free components it is 0 up to rounding).
pub(super) struct Lq {
    pub du: Vec<Vec2>,
    pub dx_next: Vec<Vec2>,
    pub lambda: Vec<Vec2>,
    pub r: Vec<Vec2>,
}

/// One backward Riccati recursion and forward pass for the QP's data `d` with the bounds of
/// `active` held as equalities (all free: the unconstrained LQ problem). `None` if a reduced
/// Hessian is not positive definite.
pub(super) fn solve_lq(d: &StageData<'_>, active: &[[i8; 2]]) -> Option<Lq> {
    let n = d.u.len();
    // Backward pass: V_{k+1}(dx) = 1/2 dx' P dx + p' dx.
    let mut p_mat = vec![[[0.0; 2]; 2]; n + 1];
    let mut p_vec = vec![[0.0; 2]; n + 1];
    let (hxx_n, _, _) = blocks(&d.h[n]);
    p_mat[n] = hxx_n;
    p_vec[n] = [d.g[n][0], d.g[n][1]];
    let mut gain = vec![[[0.0; 2]; 2]; n];
    let mut feed = vec![[0.0; 2]; n];
    for k in (0..n).rev() {
        let (hxx, hux, huu) = blocks(&d.h[k]);
        let (a, b, c) = (&d.lin[k].a, &d.lin[k].b, d.defect[k]);
        let (pm, pv) = (&p_mat[k + 1], p_vec[k + 1]);
        let pc = mv(pm, c);
        let s = [pc[0] + pv[0], pc[1] + pv[1]];
        let at = tr(a);
        let bt = tr(b);
        let qxx = add(&hxx, &mul(&at, &mul(pm, a)));
        let qux = add(&hux, &mul(&bt, &mul(pm, a)));
        let quu = add(&huu, &mul(&bt, &mul(pm, b)));
        let qx = {
            let v = mv(&at, s);
            [d.g[k][0] + v[0], d.g[k][1] + v[1]]
        };
        let qu = {
            let v = mv(&bt, s);
            [d.g[k][2] + v[0], d.g[k][3] + v[1]]
        };
        // Fixed components and the free set.
        let mut f = [0.0; 2];
        for i in 0..2 {
            f[i] = match active[k][i] {
                1 => d.umax - d.u[k][i],
                -1 => -d.umax - d.u[k][i],
                _ => 0.0,
            };
        }
        let free: Vec<usize> = (0..2).filter(|&i| active[k][i] == 0).collect();
        let quf = mv(&quu, f);
        let qu_f = [qu[0] + quf[0], qu[1] + quf[1]];
        // du = K dx + kff with K, kff zero on fixed rows except kff = f there.
        let mut kg = [[0.0; 2]; 2];
        let mut kff = f;
        match free.len() {
            2 => {
                let det = quu[0][0] * quu[1][1] - quu[0][1] * quu[1][0];
                if !(det > 0.0 && quu[0][0] > 0.0) {
                    return None;
                }
                let inv = [
                    [quu[1][1] / det, -quu[0][1] / det],
                    [-quu[1][0] / det, quu[0][0] / det],
                ];
                kg = mul(&inv, &qux);
                for row in kg.iter_mut() {
                    for e in row.iter_mut() {
                        *e = -*e;
                    }
                }
                let kv = mv(&inv, qu_f);
                kff = [-kv[0], -kv[1]];
            }
            1 => {
                let i = free[0];
                if quu[i][i].is_nan() || quu[i][i] <= 0.0 {
                    return None;
                }
                kg[i] = [-qux[i][0] / quu[i][i], -qux[i][1] / quu[i][i]];
                kff[i] = -qu_f[i] / quu[i][i];
            }
            _ => {}
        }
        // V_k: substitute du = K dx + kff into the stage's quadratic.
        let kt = tr(&kg);
        let quxt = tr(&qux);
        let mut pk = add(
            &add(&qxx, &mul(&kt, &qux)),
            &add(&mul(&quxt, &kg), &mul(&kt, &mul(&quu, &kg))),
        );
        let sym = 0.5 * (pk[0][1] + pk[1][0]);
        pk[0][1] = sym;
        pk[1][0] = sym;
        let t1 = mv(&kt, qu);
        let t2 = mv(&quxt, kff);
        let t3 = mv(&kt, mv(&quu, kff));
        p_mat[k] = pk;
        p_vec[k] = [qx[0] + t1[0] + t2[0] + t3[0], qx[1] + t1[1] + t2[1] + t3[1]];
        gain[k] = kg;
        feed[k] = kff;
    }
    // Forward pass and the multipliers.
    let mut lq = Lq {
        du: vec![[0.0; 2]; n],
        dx_next: vec![[0.0; 2]; n],
        lambda: vec![[0.0; 2]; n],
        r: vec![[0.0; 2]; n],
    };
    let mut dx = [0.0; 2];
    for k in 0..n {
        let kd = mv(&gain[k], dx);
        let du = [kd[0] + feed[k][0], kd[1] + feed[k][1]];
        let (a, b) = (&d.lin[k].a, &d.lin[k].b);
        let ad = mv(a, dx);
        let bd = mv(b, du);
        let next = [
            ad[0] + bd[0] + d.defect[k][0],
            ad[1] + bd[1] + d.defect[k][1],
        ];
        let pn = mv(&p_mat[k + 1], next);
        let lam = [pn[0] + p_vec[k + 1][0], pn[1] + p_vec[k + 1][1]];
        let (_, hux, huu) = blocks(&d.h[k]);
        let a1 = mv(&huu, du);
        let a2 = mv(&hux, dx);
        let a3 = mv(&tr(b), lam);
        lq.r[k] = [
            a1[0] + a2[0] + d.g[k][2] + a3[0],
            a1[1] + a2[1] + d.g[k][3] + a3[1],
        ];
        lq.du[k] = du;
        lq.dx_next[k] = next;
        lq.lambda[k] = lam;
        dx = next;
    }
    Some(lq)
}

/// One Riccati solve with `active` held; on failure, revises `active` the primal-dual
/// active-set way (free controls past a bound become active, active bounds with negative
/// multipliers become free).
fn solve_with(d: &StageData<'_>, active: &mut [[i8; 2]]) -> Attempt {
    let n = d.u.len();
    let Some(lq) = solve_lq(d, active) else {
        return Attempt::Stuck;
    };
    // The acceptance test: stationarity in du with the bound multipliers,
    // r + nu_up - nu_lo = 0, signs and bounds.
    let mut nu = vec![[0.0; 4]; n];
    let mut ok = true;
    let mut revised = active.to_vec();
    for k in 0..n {
        let (r, du) = (lq.r[k], lq.du[k]);
        for i in 0..2 {
            let next_state = match active[k][i] {
                1 if -r[i] < -ACCEPT_TOL => 0,
                -1 if r[i] < -ACCEPT_TOL => 0,
                0 if d.u[k][i] + du[i] > d.umax + ACCEPT_TOL => 1,
                0 if d.u[k][i] + du[i] < -d.umax - ACCEPT_TOL => -1,
                same => same,
            };
            if next_state != active[k][i] {
                revised[k][i] = next_state;
                ok = false;
            }
            match active[k][i] {
                1 => nu[k][2 * i] = (-r[i]).max(0.0),
                -1 => nu[k][2 * i + 1] = r[i].max(0.0),
                _ => {}
            }
        }
    }
    if ok {
        return Attempt::Accepted(Solution {
            du: lq.du,
            dx_next: lq.dx_next,
            lambda: lq.lambda,
            nu,
        });
    }
    if revised == active {
        return Attempt::Stuck;
    }
    active.copy_from_slice(&revised);
    Attempt::Revised
}

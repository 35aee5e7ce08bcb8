//! A structure-exploiting interior-point method for the SQP's QP: each Newton system is one
//! Riccati recursion ([`super::riccati::solve_lq`]), box and round thrust alike.
//!
//! The QP of [`super::riccati`] over `w_k = (dx_k, du_k)`, with the thrust limit as
//! inequalities `c_j(du) + s_j = b_j`, `s_j >= 0`, per interval:
//!
//! ```text
//! box:    +du_i + s = umax - u_i,   -du_i + s = umax + u_i          (4 rows; duals z >= 0)
//! round:  |u + du|^2 + s = umax^2                                 (1 row; convex in du)
//! ```
//!
//! Primal-dual, Mehrotra predictor-corrector. With `W = Z S^-1`, the residuals `r_s = c + s - b`
//! and `r_c = s z - sigma mu` (corrector: plus `ds_aff dz_aff`), eliminating `ds` and `dz`
//! leaves the LQ problem
//!
//! ```text
//! minimize  sum_k 1/2 dw_k' Ht_k dw_k + q_k' dw_k   s.t.  dx_{k+1} = A_k dx_k + B_k du_k
//! Ht = H + G' W G (+ 2 z I on du for round)      q = H w + g + G' z - G' S^-1 (r_c - Z r_s)
//! ```
//!
//! (`G = dc/ddu`), whose Riccati solution gives `dw` and the new dynamics multipliers; then
//! `ds = -r_s - G ddu`, `dz = -(r_c + z ds) / s`, and a step of [`TO_BOUNDARY`] of the way
//! to the boundary. The iterate starts from `du = 0` with the dynamics met (the defects carried by
//! `dx`), and every step keeps them met, so only the stationarity, the inequality residuals
//! and the complementarity are driven to zero: converged when `|r_d|_inf <= TOL_RESIDUAL
//! (1 + |g|_inf)`, `|r_s|_inf <= TOL_RESIDUAL (1 + b_max)` and `mu <= TOL_MU (1 + |g|_inf)`.
//! Mehrotra's centring is `sigma = (mu_aff / mu)^3`; for round thrust it is floored so that
//! the target `sigma mu` stays above a tenth of the stopping level (without the floor 8 of 400
//! random round-thrust QPs did not converge: `W` grew until the stationarity could not be met
//! in floating point).
//! The Hessian blocks must be convex (the SQP's convexified ones).
//!
//! Round thrust: near the solution `W` grows without bound on an active limit, and `G' W G`
//! is a rank-one term along `v = u + du`. Formed in `(x, y)` its 2x2 determinant would cancel
//! terms of order `W^2` (measured: the stationarity residual stalled at 1e-7 and then grew as
//! `mu` fell). Each interval's control is therefore solved for in the frame of `v`
//! (`du = R dv`, the first axis along `v`), where the term is diagonal.
//!
//! The bound multipliers come out in the SQP's layout: box `[upper_x, lower_x, upper_y,
//! lower_y]`; round as the second-order cone's dual of Clarabel's form `(umax, u + du) in
//! SOC(3)`, `(2 z umax, -2 z (u + du))`.
//!
//! Units: those of the QP (cost units; model length, time, velocity); frame: model.

use super::riccati::{solve_lq, StageData};
use super::Thrust;
use crate::dynamics::Mat4;
use crate::flow::{Mat2, Vec2};

/// Iteration cap; a QP not converged by then goes to the general solver.
pub const MAX_ITERATIONS: u32 = 60;
/// Stationarity and inequality-residual tolerance, relative to `1 + |g|_inf` and `1 + b_max`.
pub const TOL_RESIDUAL: f64 = 1e-10;
/// Complementarity tolerance (`mu = s'z / m`), relative to `1 + |g|_inf`.
pub const TOL_MU: f64 = 1e-12;
/// Fraction of the way to the boundary a step goes. IPOPT's `max(0.99, 1 - mu)` took one or
/// two iterations fewer on the seed's closed loop, but with it 2 of the seed sweep's 6 632
/// QPs (box) and 10 of 2 159 (round) did not converge; with 0.99, none.
const TO_BOUNDARY: f64 = 0.99;

/// The QP's solution in the SQP's per-stage form.
pub struct IpmSolution {
    pub du: Vec<Vec2>,
    pub dx_next: Vec<Vec2>,
    pub lambda: Vec<Vec2>,
    /// Thrust multipliers, 4 per interval (box) or 3 (round).
    pub nu: Vec<f64>,
    pub iterations: u32,
}

/// The inequality rows of an interval with control `u` at the step `du`: `(c_j, b_j, G_j)`
/// (box: four; round: the first alone).
fn rows(thrust: Thrust, u: Vec2, umax: f64, du: Vec2) -> ([f64; 4], [f64; 4], [Vec2; 4]) {
    match thrust {
        Thrust::Box => (
            [du[0], -du[0], du[1], -du[1]],
            [umax - u[0], umax + u[0], umax - u[1], umax + u[1]],
            [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
        ),
        Thrust::Round => {
            let v = [u[0] + du[0], u[1] + du[1]];
            (
                [v[0] * v[0] + v[1] * v[1], 0.0, 0.0, 0.0],
                [umax * umax, 0.0, 0.0, 0.0],
                [[2.0 * v[0], 2.0 * v[1]], [0.0; 2], [0.0; 2], [0.0; 2]],
            )
        }
    }
}

/// The largest step in `(0, 1]` keeping `v + a dv >= 0`, times `tau` when it binds.
fn step_to_boundary(v: &[f64], dv: &[f64], tau: f64) -> f64 {
    let mut a: f64 = 1.0;
    for (x, d) in v.iter().zip(dv) {
        if *d < 0.0 {
            a = a.min(-tau * x / d);
        }
    }
    a
}

const IDENTITY: Mat2 = [[1.0, 0.0], [0.0, 1.0]];

/// The rotation whose first column is `v / |v|` (the identity for `v = 0`).
fn frame_of(v: Vec2) -> Mat2 {
    let len = v[0].hypot(v[1]);
    if len > 0.0 {
        let (c, s) = (v[0] / len, v[1] / len);
        [[c, -s], [s, c]]
    } else {
        IDENTITY
    }
}

/// `R v`.
fn r_v(r: &Mat2, v: Vec2) -> Vec2 {
    [
        r[0][0] * v[0] + r[0][1] * v[1],
        r[1][0] * v[0] + r[1][1] * v[1],
    ]
}

/// `R' v`.
fn rt_v(r: &Mat2, v: Vec2) -> Vec2 {
    [
        r[0][0] * v[0] + r[1][0] * v[1],
        r[0][1] * v[0] + r[1][1] * v[1],
    ]
}

/// `B R`.
fn mul_rot(b: &Mat2, r: &Mat2) -> Mat2 {
    let mut c = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            c[i][j] = b[i][0] * r[0][j] + b[i][1] * r[1][j];
        }
    }
    c
}

/// A stage block over `(x, u)` with `u = R v`: `T' H T`, `T = diag(I, R)` (the `xx` block
/// unchanged, `xu` times `R`, `uu` as `R' uu R`).
fn rotate_block(h: &Mat4, r: &Mat2) -> Mat4 {
    let mut out = *h;
    for a in 0..4 {
        for b in 0..2 {
            // Columns of u: (H T)[a][2 + b].
            out[a][2 + b] = h[a][2] * r[0][b] + h[a][3] * r[1][b];
        }
    }
    let hr = out;
    for a in 0..2 {
        for b in 0..4 {
            // Rows of u: (T' (H T))[2 + a][b].
            out[2 + a][b] = r[0][a] * hr[2][b] + r[1][a] * hr[3][b];
        }
    }
    out
}

/// `H_k w_k` for the stage's `(dx_k, du_k)`.
fn hw(h: &Mat4, dx: Vec2, du: Vec2) -> [f64; 4] {
    let w = [dx[0], dx[1], du[0], du[1]];
    let mut out = [0.0; 4];
    for (r, o) in out.iter_mut().enumerate() {
        *o = (0..4).map(|c| h[r][c] * w[c]).sum();
    }
    out
}

/// Solves the QP `d` with the thrust limit `thrust`; `None` if it has not converged within
/// [`MAX_ITERATIONS`] or a Newton system is singular.
pub fn solve(d: &StageData<'_>, thrust: Thrust) -> Option<IpmSolution> {
    let n = d.u.len();
    let umax = d.umax;
    let per = match thrust {
        Thrust::Box => 4,
        Thrust::Round => 1,
    };
    let m = (per * n) as f64;
    let g_scale = 1.0
        + d.g
            .iter()
            .flat_map(|g| g.iter())
            .fold(0.0f64, |a, v| a.max(v.abs()));
    let b_scale = 1.0
        + match thrust {
            Thrust::Box => 2.0 * umax,
            Thrust::Round => umax * umax,
        };
    // The start: no control step, the dynamics met.
    let mut du = vec![[0.0; 2]; n];
    let mut dx = vec![[0.0; 2]; n + 1];
    for k in 0..n {
        let (a, c) = (&d.lin[k].a, d.defect[k]);
        dx[k + 1] = [
            a[0][0] * dx[k][0] + a[0][1] * dx[k][1] + c[0],
            a[1][0] * dx[k][0] + a[1][1] * dx[k][1] + c[1],
        ];
    }
    let floor = 0.1 * (b_scale - 1.0).max(f64::MIN_POSITIVE);
    let mut s = vec![0.0; per * n];
    let mut z = vec![1.0; per * n];
    for k in 0..n {
        let (c, b, _) = rows(thrust, d.u[k], umax, du[k]);
        for j in 0..per {
            s[per * k + j] = (b[j] - c[j]).max(floor);
        }
    }
    let mut lambda = vec![[0.0; 2]; n];
    let zero_defect = vec![[0.0; 2]; n];
    let none_active = vec![[0i8; 2]; n];
    let mut h_t = d.h.to_vec();
    let mut lin_t = d.lin.to_vec();
    let mut rot = vec![IDENTITY; n];
    let mut q = vec![[0.0; 4]; n + 1];
    for iteration in 0..MAX_ITERATIONS {
        // Residuals at the iterate.
        let mut r_s = vec![0.0; per * n];
        let mut jac = vec![[0.0; 2]; per * n];
        for k in 0..n {
            let (c, b, gj) = rows(thrust, d.u[k], umax, du[k]);
            for j in 0..per {
                r_s[per * k + j] = c[j] + s[per * k + j] - b[j];
                jac[per * k + j] = gj[j];
            }
        }
        let mu = s.iter().zip(&z).map(|(a, b)| a * b).sum::<f64>() / m;
        // Stationarity: per stage, H w + g + [A' lambda_k - lambda_{k-1}; B' lambda_k + G' z].
        let mut grad = vec![[0.0; 4]; n + 1];
        let mut r_d: f64 = 0.0;
        for k in 0..=n {
            let w_u = if k < n { du[k] } else { [0.0; 2] };
            let hv = hw(&d.h[k], dx[k], w_u);
            for r in 0..4 {
                grad[k][r] = hv[r] + d.g[k][r];
            }
            if k < n {
                for j in 0..per {
                    let (gj, zj) = (jac[per * k + j], z[per * k + j]);
                    grad[k][2] += gj[0] * zj;
                    grad[k][3] += gj[1] * zj;
                }
            }
            if iteration > 0 {
                let mut res = [0.0; 4];
                if k >= 1 {
                    for i in 0..2 {
                        let mut v = grad[k][i] - lambda[k - 1][i];
                        if k < n {
                            let a = &d.lin[k].a;
                            v += a[0][i] * lambda[k][0] + a[1][i] * lambda[k][1];
                        }
                        res[i] = v;
                    }
                }
                if k < n {
                    let b = &d.lin[k].b;
                    for i in 0..2 {
                        res[2 + i] =
                            grad[k][2 + i] + b[0][i] * lambda[k][0] + b[1][i] * lambda[k][1];
                    }
                }
                r_d = res.iter().fold(r_d, |a, v| a.max(v.abs()));
            }
        }
        let r_s_max = r_s.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if !(mu.is_finite() && r_d.is_finite()) {
            return None;
        }
        if iteration > 0
            && r_d <= TOL_RESIDUAL * g_scale
            && r_s_max <= TOL_RESIDUAL * b_scale
            && mu <= TOL_MU * g_scale
        {
            let mut nu = vec![0.0; super::qp::thrust_rows(thrust) * n];
            for k in 0..n {
                match thrust {
                    Thrust::Box => nu[4 * k..4 * k + 4].copy_from_slice(&z[4 * k..4 * k + 4]),
                    Thrust::Round => {
                        let v = [d.u[k][0] + du[k][0], d.u[k][1] + du[k][1]];
                        let zk = z[k];
                        nu[3 * k..3 * k + 3].copy_from_slice(&[
                            2.0 * zk * umax,
                            -2.0 * zk * v[0],
                            -2.0 * zk * v[1],
                        ]);
                    }
                }
            }
            return Some(IpmSolution {
                du,
                dx_next: dx[1..].to_vec(),
                lambda,
                nu,
                iterations: iteration,
            });
        }
        // The Newton system's Hessian: Ht = H + G' W G (+ 2 z I for round), in each
        // interval's control frame `R` (the identity for box).
        let round_frame = thrust == Thrust::Round;
        for k in 0..n {
            rot[k] = match thrust {
                Thrust::Box => IDENTITY,
                Thrust::Round => frame_of([d.u[k][0] + du[k][0], d.u[k][1] + du[k][1]]),
            };
            let r_k = &rot[k];
            let mut add = [[0.0; 2]; 2];
            for j in 0..per {
                let (gj, w) = (rt_v(r_k, jac[per * k + j]), z[per * k + j] / s[per * k + j]);
                for r in 0..2 {
                    for c in 0..2 {
                        add[r][c] += w * gj[r] * gj[c];
                    }
                }
                if thrust == Thrust::Round {
                    add[0][0] += 2.0 * z[per * k + j];
                    add[1][1] += 2.0 * z[per * k + j];
                }
                if thrust == Thrust::Round {
                    // Exactly diagonal in the frame of v.
                    add[0][1] = 0.0;
                    add[1][0] = 0.0;
                }
            }
            // Box thrust keeps the (x, y) frame: its blocks and `B` are the QP's own.
            h_t[k] = if round_frame {
                rotate_block(&d.h[k], r_k)
            } else {
                d.h[k]
            };
            for r in 0..2 {
                for c in 0..2 {
                    h_t[k][2 + r][2 + c] += add[r][c];
                }
            }
            if round_frame {
                lin_t[k].b = mul_rot(&d.lin[k].b, r_k);
            }
        }
        h_t[n] = d.h[n];
        // One Newton direction for the complementarity target `r_c`.
        let direction = |r_c: &[f64], q: &mut Vec<[f64; 4]>| {
            for k in 0..=n {
                q[k] = grad[k];
                if k < n {
                    for j in 0..per {
                        let i = per * k + j;
                        let f = (r_c[i] - z[i] * r_s[i]) / s[i];
                        q[k][2] -= jac[i][0] * f;
                        q[k][3] -= jac[i][1] * f;
                    }
                    let qu = rt_v(&rot[k], [q[k][2], q[k][3]]);
                    q[k][2] = qu[0];
                    q[k][3] = qu[1];
                }
            }
            let data = StageData {
                h: &h_t,
                g: q,
                lin: &lin_t,
                defect: &zero_defect,
                u: d.u,
                umax,
            };
            let mut lq = solve_lq(&data, &none_active)?;
            for k in 0..n {
                lq.du[k] = r_v(&rot[k], lq.du[k]);
            }
            let mut ds = vec![0.0; per * n];
            let mut dz = vec![0.0; per * n];
            for k in 0..n {
                for j in 0..per {
                    let i = per * k + j;
                    ds[i] = -r_s[i] - (jac[i][0] * lq.du[k][0] + jac[i][1] * lq.du[k][1]);
                    dz[i] = -(r_c[i] + z[i] * ds[i]) / s[i];
                }
            }
            Some((lq, ds, dz))
        };
        // Predictor.
        let r_aff: Vec<f64> = s.iter().zip(&z).map(|(a, b)| a * b).collect();
        let (_, ds_a, dz_a) = direction(&r_aff, &mut q)?;
        let a_aff = step_to_boundary(&s, &ds_a, 1.0).min(step_to_boundary(&z, &dz_a, 1.0));
        let mu_aff = s
            .iter()
            .zip(&ds_a)
            .zip(z.iter().zip(&dz_a))
            .map(|((si, dsi), (zi, dzi))| (si + a_aff * dsi) * (zi + a_aff * dzi))
            .sum::<f64>()
            / m;
        // Mehrotra's centring; for round thrust its target no lower than a tenth of the
        // stopping level: below that `W = z / s` only grows and the stationarity can no
        // longer be met in floating point (measured on random QPs). Box thrust converged
        // without it on every QP measured, and keeps the algorithm measured on the sweep.
        let centring_floor = match thrust {
            Thrust::Box => 0.0,
            Thrust::Round => (0.1 * TOL_MU * g_scale / mu).min(1.0),
        };
        let sigma = (mu_aff / mu).clamp(0.0, 1.0).powi(3).max(centring_floor);
        // Corrector.
        let r_c: Vec<f64> = (0..s.len())
            .map(|i| s[i] * z[i] + ds_a[i] * dz_a[i] - sigma * mu)
            .collect();
        let (lq, ds, dz) = direction(&r_c, &mut q)?;
        let a_s = step_to_boundary(&s, &ds, TO_BOUNDARY);
        let a = a_s.min(step_to_boundary(&z, &dz, TO_BOUNDARY));
        for k in 0..n {
            for i in 0..2 {
                du[k][i] += a * lq.du[k][i];
                dx[k + 1][i] += a * lq.dx_next[k][i];
                lambda[k][i] += a * (lq.lambda[k][i] - lambda[k][i]);
            }
        }
        for i in 0..s.len() {
            s[i] += a * ds[i];
            z[i] += a * dz[i];
        }
    }
    None
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::dynamics::Linearization;
    use crate::mpc::qp::{var, QpSettings, StageQp};
    use crate::random::SplitMix64;

    /// Objectives of the interior point and of Clarabel (at tightened tolerances) agree to
    /// this, relative to `1 + |f|`.
    const OBJECTIVE_REL: f64 = 1e-8;
    /// The interior point's constraint violation (dynamics, thrust limit) at most this.
    const FEASIBLE_TOL: f64 = 1e-10;
    /// Its KKT residual (stationarity with its own multipliers, complementarity, dual signs)
    /// at most this, relative to `1 + |g|_inf`.
    const KKT_REL: f64 = 1e-8;
    /// Clarabel's tolerances in the reference solve (its defaults are 1e-8).
    const CLARABEL_TOL: f64 = 1e-11;

    /// The QP's objective at `(du, dx)` and its largest constraint violation (dynamics and
    /// thrust limit).
    pub(crate) fn qp_objective(
        d: &StageData<'_>,
        thrust: Thrust,
        du: &[Vec2],
        dx_next: &[Vec2],
    ) -> (f64, f64) {
        let n = du.len();
        let (mut f, mut viol) = (0.0, 0.0f64);
        for k in 0..=n {
            let x = if k == 0 { [0.0; 2] } else { dx_next[k - 1] };
            let u = if k < n { du[k] } else { [0.0; 2] };
            let w = [x[0], x[1], u[0], u[1]];
            for r in 0..4 {
                f += d.g[k][r] * w[r];
                for c in 0..4 {
                    f += 0.5 * w[r] * d.h[k][r][c] * w[c];
                }
            }
            if k < n {
                let (a, b, c) = (&d.lin[k].a, &d.lin[k].b, d.defect[k]);
                for i in 0..2 {
                    let next =
                        a[i][0] * x[0] + a[i][1] * x[1] + b[i][0] * u[0] + b[i][1] * u[1] + c[i];
                    viol = viol.max((next - dx_next[k][i]).abs());
                }
                let v = [d.u[k][0] + u[0], d.u[k][1] + u[1]];
                viol = viol.max(match thrust {
                    Thrust::Box => (v[0].abs() - d.umax).max(v[1].abs() - d.umax),
                    Thrust::Round => v[0].hypot(v[1]) - d.umax,
                });
            }
        }
        (f, viol)
    }

    /// A random QP of `n` intervals: convex stage blocks, dynamics near the identity, defects,
    /// controls inside the limit (some on it), the thrust limit `umax`.
    struct RandomQp {
        h: Vec<Mat4>,
        g: Vec<[f64; 4]>,
        lin: Vec<Linearization>,
        defect: Vec<Vec2>,
        u: Vec<Vec2>,
        umax: f64,
    }

    fn random_qp(seed: u64, n: usize, thrust: Thrust) -> RandomQp {
        let mut r = SplitMix64(seed);
        let mut uni = |a: f64, b: f64| a + (b - a) * r.next_f64();
        let umax = uni(0.05, 1.0);
        let mut h = Vec::with_capacity(n + 1);
        let mut g = Vec::with_capacity(n + 1);
        for _ in 0..=n {
            // M M' + eps I, scaled.
            let mut m = [[0.0; 4]; 4];
            for row in m.iter_mut() {
                for e in row.iter_mut() {
                    *e = uni(-1.0, 1.0);
                }
            }
            let scale = uni(1e-3, 1.0);
            let mut b = [[0.0; 4]; 4];
            for i in 0..4 {
                for j in 0..4 {
                    b[i][j] = scale * (0..4).map(|l| m[i][l] * m[j][l]).sum::<f64>();
                }
                b[i][i] += 1e-4;
            }
            h.push(b);
            g.push([
                uni(-1.0, 1.0),
                uni(-1.0, 1.0),
                uni(-1.0, 1.0),
                uni(-1.0, 1.0),
            ]);
        }
        let mut lin = Vec::with_capacity(n);
        let mut defect = Vec::with_capacity(n);
        let mut u = Vec::with_capacity(n);
        for _ in 0..n {
            let a = [
                [1.0 + uni(-0.2, 0.2), uni(-0.2, 0.2)],
                [uni(-0.2, 0.2), 1.0 + uni(-0.2, 0.2)],
            ];
            let dt = uni(0.05, 0.2);
            let b = [[dt, uni(-0.02, 0.02)], [uni(-0.02, 0.02), dt]];
            lin.push(Linearization {
                next: [0.0; 2],
                a,
                b,
            });
            defect.push([uni(-0.01, 0.01), uni(-0.01, 0.01)]);
            let on_limit = uni(0.0, 1.0) < 0.3;
            let v = match thrust {
                Thrust::Box => {
                    let mut v = [uni(-umax, umax), uni(-umax, umax)];
                    if on_limit {
                        v[0] = umax.copysign(v[0]);
                    }
                    v
                }
                Thrust::Round => {
                    let (angle, rad) = (uni(0.0, std::f64::consts::TAU), uni(0.0, 1.0));
                    let rad = if on_limit { 1.0 } else { rad } * umax;
                    [rad * angle.cos(), rad * angle.sin()]
                }
            };
            u.push(v);
        }
        RandomQp {
            h,
            g,
            lin,
            defect,
            u,
            umax,
        }
    }

    fn data(q: &RandomQp) -> StageData<'_> {
        StageData {
            h: &q.h,
            g: &q.g,
            lin: &q.lin,
            defect: &q.defect,
            u: &q.u,
            umax: q.umax,
        }
    }

    /// The same QP solved by Clarabel at tightened tolerances: `(du, dx_next)`.
    fn clarabel(q: &RandomQp, thrust: Thrust) -> (Vec<Vec2>, Vec<Vec2>) {
        let n = q.u.len();
        let settings = QpSettings {
            tol_gap_abs: CLARABEL_TOL,
            tol_gap_rel: CLARABEL_TOL,
            tol_feas: CLARABEL_TOL,
            max_iter: 200,
            ..Default::default()
        };
        let mut qp = StageQp::new(n, thrust, q.umax, false, &settings);
        for k in 0..=n {
            qp.set_hessian_block(k, &q.h[k]);
            let g = qp.gradient_mut();
            for r in 0..4 {
                if let Some(v) = var(k, r, n) {
                    g[v] = q.g[k][r];
                }
            }
        }
        for k in 0..n {
            qp.set_dynamics(k, &q.lin[k], q.defect[k]);
        }
        qp.set_controls(&q.u);
        let sol = qp.solve().expect("Clarabel solves the random QP");
        let at = |k: usize, r: usize| sol.step[var(k, r, n).unwrap()];
        (
            (0..n).map(|k| [at(k, 2), at(k, 3)]).collect(),
            (0..n).map(|k| [at(k + 1, 0), at(k + 1, 1)]).collect(),
        )
    }

    /// The interior point's KKT residual with its own multipliers (in the SQP's layout):
    /// stationarity in `dx` and `du`, dual signs and complementarity, relative to
    /// `1 + |g|_inf`.
    fn kkt(d: &StageData<'_>, thrust: Thrust, s: &IpmSolution) -> f64 {
        let n = s.du.len();
        let scale = 1.0 + d.g.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut r: f64 = 0.0;
        for k in 0..=n {
            let x = if k == 0 { [0.0; 2] } else { s.dx_next[k - 1] };
            let u = if k < n { s.du[k] } else { [0.0; 2] };
            let w = [x[0], x[1], u[0], u[1]];
            let hg: Vec<f64> = (0..4)
                .map(|a| d.g[k][a] + (0..4).map(|b| d.h[k][a][b] * w[b]).sum::<f64>())
                .collect();
            if k >= 1 {
                for i in 0..2 {
                    let mut v = hg[i] - s.lambda[k - 1][i];
                    if k < n {
                        let a = &d.lin[k].a;
                        v += a[0][i] * s.lambda[k][0] + a[1][i] * s.lambda[k][1];
                    }
                    r = r.max(v.abs());
                }
            }
            if k < n {
                let b = &d.lin[k].b;
                let v = [d.u[k][0] + u[0], d.u[k][1] + u[1]];
                for i in 0..2 {
                    let mut st = hg[2 + i] + b[0][i] * s.lambda[k][0] + b[1][i] * s.lambda[k][1];
                    match thrust {
                        Thrust::Box => {
                            let (up, lo) = (s.nu[4 * k + 2 * i], s.nu[4 * k + 2 * i + 1]);
                            st += up - lo;
                            r = r.max((-up).max(-lo));
                            r = r.max((up * (d.umax - v[i])).abs());
                            r = r.max((lo * (d.umax + v[i])).abs());
                        }
                        Thrust::Round => st -= s.nu[3 * k + 1 + i],
                    }
                    r = r.max(st.abs());
                }
                if thrust == Thrust::Round {
                    let z = &s.nu[3 * k..3 * k + 3];
                    r = r.max(z[1].hypot(z[2]) - z[0]);
                    r = r.max((z[0] * d.umax + z[1] * v[0] + z[2] * v[1]).abs());
                }
            }
        }
        r / scale
    }

    /// Random QPs checked, of each thrust shape (fixed seeds: deterministic).
    const RANDOM_QPS: u64 = 300;

    /// Every random QP, box and round, 2 to 31 intervals: the interior point converges, is
    /// feasible, meets its KKT conditions, and its objective is Clarabel's.
    #[test]
    fn random_qps_are_solved_as_clarabel_solves_them() {
        for thrust in [Thrust::Box, Thrust::Round] {
            for seed in 0..RANDOM_QPS {
                let n = 2 + (seed as usize % 30);
                let q = random_qp(seed * 7919 + 13, n, thrust);
                let d = data(&q);
                let s = solve(&d, thrust)
                    .unwrap_or_else(|| panic!("{thrust:?} seed {seed}: not converged"));
                let (f, viol) = qp_objective(&d, thrust, &s.du, &s.dx_next);
                let (c_du, c_dx) = clarabel(&q, thrust);
                let (f_c, _) = qp_objective(&d, thrust, &c_du, &c_dx);
                assert!(
                    viol <= FEASIBLE_TOL,
                    "{thrust:?} seed {seed}: violation {viol}"
                );
                let res = kkt(&d, thrust, &s);
                assert!(res <= KKT_REL, "{thrust:?} seed {seed}: KKT residual {res}");
                assert!(
                    (f - f_c).abs() <= OBJECTIVE_REL * (1.0 + f.abs()),
                    "{thrust:?} seed {seed}: objective {f} against Clarabel's {f_c}"
                );
            }
        }
    }
}

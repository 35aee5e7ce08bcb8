//! Current models: the background flow `v(x, t)` a vehicle drifts in.
//!
//! Frame: model coordinates, `x` = east, `y` = north, dimensionless lengths and times
//! (the MAVLink edge scales them to metres and seconds; see `docs/frames.md`).
//!
//! Every model gives, analytically, the velocity `v`, its spatial Jacobian `dv/dx`
//! (`jac[i][j] = d v_i / d x_j`) and its second derivatives
//! (`hess[i][j][k] = d^2 v_i / d x_j d x_k`). The derivatives feed the exact sensitivities of
//! the discrete dynamics ([`crate::dynamics`]) and the exact Hessian of the MPC's Lagrangian.
//!
//! # The double gyre (Shadden, Lekien & Marsden 2005)
//!
//! Stream function `psi(x, y, t) = A sin(pi f(x, t)) sin(pi y)`, with
//! `f(x, t) = a(t) x^2 + b(t) x`, `a = eps sin(omega t)`, `b = 1 - 2 eps sin(omega t)`, on
//! the domain `[0, 2] x [0, 1]`. Velocity `v = (-dpsi/dy, dpsi/dx)`:
//!
//! ```text
//! v_x = -pi A sin(pi f) cos(pi y)
//! v_y =  pi A cos(pi f) sin(pi y) df/dx,      df/dx = 2 a x + b
//! ```
//!
//! The seed paper prints `v_y` without the `df/dx` factor; its own code and Shadden 2005 keep
//! it, and so do we (without it the field is not divergence-free for `eps != 0`).

/// A point or vector in model coordinates: `[x (east), y (north)]`.
pub type Vec2 = [f64; 2];
/// A 2x2 matrix, row-major: `m[i][j]`.
pub type Mat2 = [[f64; 2]; 2];
/// Second derivatives of a 2-vector field: `h[i][j][k] = d^2 v_i / d x_j d x_k`.
pub type Hess2 = [[[f64; 2]; 2]; 2];

/// An axis-aligned rectangle in model coordinates.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Domain {
    pub x_min: f64,
    pub x_max: f64,
    pub y_min: f64,
    pub y_max: f64,
}

impl Domain {
    /// Whether `p` lies in the closed rectangle.
    pub fn contains(&self, p: Vec2) -> bool {
        p[0] >= self.x_min && p[0] <= self.x_max && p[1] >= self.y_min && p[1] <= self.y_max
    }
}

/// A time-dependent 2-D velocity field with analytic first and second spatial derivatives.
///
/// Implementations are pure: the same `(p, t)` gives bitwise the same answer.
pub trait FlowField: Sync {
    /// Velocity `v(p, t)`.
    fn velocity(&self, p: Vec2, t: f64) -> Vec2;
    /// Velocity and its Jacobian `dv/dx` at `(p, t)`.
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2);
    /// Velocity, Jacobian and second derivatives at `(p, t)`.
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2);
    /// Where the model is defined.
    fn domain(&self) -> Domain;
    /// The largest speed the field reaches (for scaling and sanity checks).
    fn max_speed(&self) -> f64;
}

/// The periodically forced double gyre. Defaults are the seed paper's (Shadden 2005).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DoubleGyre {
    /// Velocity amplitude `A` (model length / model time). Default 0.1.
    pub amplitude: f64,
    /// Amplitude of the gyres' lateral oscillation `eps` (dimensionless). Default 0.25.
    pub epsilon: f64,
    /// Angular frequency of the oscillation `omega` (rad / model time). Default 2 pi / 10.
    pub omega: f64,
}

impl Default for DoubleGyre {
    fn default() -> Self {
        Self {
            amplitude: 0.1,
            epsilon: 0.25,
            omega: 2.0 * std::f64::consts::PI / 10.0,
        }
    }
}

/// The time-dependent part of the double gyre at one instant: `f = a x^2 + b x`.
///
/// Hoisting it out of a loop over many points (FTLE drifters) saves one `sin` per point.
#[derive(Debug, Clone, Copy)]
pub struct GyreInstant {
    /// `pi A`.
    pub pi_a: f64,
    /// `a(t) = eps sin(omega t)`.
    pub a: f64,
    /// `b(t) = 1 - 2 eps sin(omega t)`.
    pub b: f64,
}

impl DoubleGyre {
    /// The time coefficients at `t`.
    #[inline]
    pub fn instant(&self, t: f64) -> GyreInstant {
        let s = (self.omega * t).sin();
        GyreInstant {
            pi_a: std::f64::consts::PI * self.amplitude,
            a: self.epsilon * s,
            b: 1.0 - 2.0 * self.epsilon * s,
        }
    }

    /// The stream function `psi(p, t)`.
    pub fn stream_function(&self, p: Vec2, t: f64) -> f64 {
        let g = self.instant(t);
        let f = g.a * p[0] * p[0] + g.b * p[0];
        let pi = std::f64::consts::PI;
        self.amplitude * (pi * f).sin() * (pi * p[1]).sin()
    }
}

impl GyreInstant {
    /// Velocity at `p` at this instant.
    #[inline(always)]
    pub fn velocity(&self, p: Vec2) -> Vec2 {
        let pi = std::f64::consts::PI;
        let f = self.a * p[0] * p[0] + self.b * p[0];
        let df = 2.0 * self.a * p[0] + self.b;
        let (sf, cf) = (pi * f).sin_cos();
        let (sy, cy) = (pi * p[1]).sin_cos();
        [-self.pi_a * sf * cy, self.pi_a * cf * sy * df]
    }
}

impl FlowField for DoubleGyre {
    fn velocity(&self, p: Vec2, t: f64) -> Vec2 {
        self.instant(t).velocity(p)
    }

    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        let (v, j, _) = gyre_derivatives::<false>(&self.instant(t), p);
        (v, j)
    }

    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        gyre_derivatives::<true>(&self.instant(t), p)
    }

    fn domain(&self) -> Domain {
        Domain {
            x_min: 0.0,
            x_max: 2.0,
            y_min: 0.0,
            y_max: 1.0,
        }
    }

    fn max_speed(&self) -> f64 {
        // |v_x| <= pi A; |v_y| <= pi A max|df/dx| = pi A (1 + 2 eps) on [0, 2].
        std::f64::consts::PI * self.amplitude.abs() * (1.0 + 2.0 * self.epsilon.abs())
    }
}

/// Velocity, Jacobian and (if `HESS`) second derivatives of the double gyre.
#[inline(always)]
fn gyre_derivatives<const HESS: bool>(g: &GyreInstant, p: Vec2) -> (Vec2, Mat2, Hess2) {
    let pi = std::f64::consts::PI;
    let pa = g.pi_a;
    let (x, y) = (p[0], p[1]);
    let f = g.a * x * x + g.b * x;
    let f1 = 2.0 * g.a * x + g.b; // df/dx
    let f2 = 2.0 * g.a; // d2f/dx2
    let (s, c) = (pi * f).sin_cos();
    let (sy, cy) = (pi * y).sin_cos();

    let v = [-pa * s * cy, pa * c * sy * f1];
    // d/dx of (c f'' - pi s f'^2), used by vy_x and vy_xy
    let w = c * f2 - pi * s * f1 * f1;
    let jac = [
        [-pa * pi * c * f1 * cy, pa * pi * s * sy],
        [pa * sy * w, pa * pi * c * cy * f1],
    ];
    let mut hess = [[[0.0; 2]; 2]; 2];
    if HESS {
        let vx_xx = pa * pi * cy * (pi * s * f1 * f1 - c * f2);
        let vx_xy = pa * pi * pi * c * f1 * sy;
        let vx_yy = pa * pi * pi * s * cy;
        let vy_xx = pa * sy * (-3.0 * pi * s * f1 * f2 - pi * pi * c * f1 * f1 * f1);
        let vy_xy = pa * pi * cy * w;
        let vy_yy = -pa * pi * pi * c * sy * f1;
        hess = [
            [[vx_xx, vx_xy], [vx_xy, vx_yy]],
            [[vy_xx, vy_xy], [vy_xy, vy_yy]],
        ];
    }
    (v, jac, hess)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative step of the finite differences the analytic derivatives are checked against.
    const FD_STEP: f64 = 1e-6;
    /// Agreement required between an analytic derivative and its central difference.
    const FD_TOL: f64 = 1e-7;

    fn samples() -> Vec<(Vec2, f64)> {
        let mut out = Vec::new();
        for i in 0..7 {
            for j in 0..5 {
                let p = [0.05 + 0.31 * i as f64, 0.07 + 0.21 * j as f64];
                out.push((p, 0.37 * (i * 5 + j) as f64));
            }
        }
        out
    }

    #[test]
    fn velocity_is_the_rotated_gradient_of_psi() {
        let g = DoubleGyre::default();
        for (p, t) in samples() {
            let h = FD_STEP;
            let dpsi_dx = (g.stream_function([p[0] + h, p[1]], t)
                - g.stream_function([p[0] - h, p[1]], t))
                / (2.0 * h);
            let dpsi_dy = (g.stream_function([p[0], p[1] + h], t)
                - g.stream_function([p[0], p[1] - h], t))
                / (2.0 * h);
            let v = g.velocity(p, t);
            assert!((v[0] + dpsi_dy).abs() < FD_TOL, "v_x at {p:?}, t={t}");
            assert!((v[1] - dpsi_dx).abs() < FD_TOL, "v_y at {p:?}, t={t}");
        }
    }

    #[test]
    fn divergence_free() {
        let g = DoubleGyre::default();
        for (p, t) in samples() {
            let (_, j) = g.velocity_jacobian(p, t);
            assert!((j[0][0] + j[1][1]).abs() < 1e-14, "div at {p:?}");
        }
    }

    #[test]
    fn jacobian_and_hessian_match_finite_differences() {
        let g = DoubleGyre::default();
        for (p, t) in samples() {
            let (v0, j, hs) = g.velocity_jacobian_hessian(p, t);
            assert_eq!(v0, g.velocity(p, t));
            for k in 0..2 {
                let mut pp = p;
                let mut pm = p;
                pp[k] += FD_STEP;
                pm[k] -= FD_STEP;
                let (vp, jp) = g.velocity_jacobian(pp, t);
                let (vm, jm) = g.velocity_jacobian(pm, t);
                for i in 0..2 {
                    let fd = (vp[i] - vm[i]) / (2.0 * FD_STEP);
                    assert!((fd - j[i][k]).abs() < FD_TOL, "J[{i}][{k}] at {p:?}");
                    for l in 0..2 {
                        let fd2 = (jp[i][l] - jm[i][l]) / (2.0 * FD_STEP);
                        assert!(
                            (fd2 - hs[i][l][k]).abs() < 1e-6,
                            "H[{i}][{l}][{k}] at {p:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn no_normal_flow_through_the_walls() {
        let g = DoubleGyre::default();
        for k in 0..=20 {
            let s = k as f64 / 20.0;
            for t in [0.0, 1.3, 2.5, 7.9] {
                assert!(g.velocity([0.0, s], t)[0].abs() < 1e-15, "west wall");
                assert!(g.velocity([2.0, s], t)[0].abs() < 1e-14, "east wall");
                assert!(g.velocity([2.0 * s, 0.0], t)[1].abs() < 1e-15, "south wall");
                assert!(g.velocity([2.0 * s, 1.0], t)[1].abs() < 1e-14, "north wall");
            }
        }
    }

    #[test]
    fn corners_are_fixed_points() {
        let g = DoubleGyre::default();
        for c in [[0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [2.0, 1.0]] {
            for t in [0.0, 0.7, 3.3] {
                let v = g.velocity(c, t);
                assert!(
                    v[0].abs() < 1e-14 && v[1].abs() < 1e-14,
                    "corner {c:?}: {v:?}"
                );
            }
        }
    }

    #[test]
    fn max_speed_bounds_the_samples() {
        let g = DoubleGyre::default();
        let bound = g.max_speed();
        let mut seen: f64 = 0.0;
        for i in 0..=200 {
            for j in 0..=100 {
                for t in [0.0, 2.5, 5.0, 7.5] {
                    let v = g.velocity([i as f64 / 100.0, j as f64 / 100.0], t);
                    seen = seen.max(v[0].hypot(v[1]));
                }
            }
        }
        assert!(seen <= bound + 1e-12);
        assert!(
            seen > std::f64::consts::PI * 0.1 * 0.99,
            "flow reaches pi A: {seen}"
        );
    }
}

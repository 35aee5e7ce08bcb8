//! Catmull-Rom cubic weights, written once: the gridded current interpolates with them in `x`,
//! `y` and `t` ([`crate::flow::gridded`]) and the composed flow maps in their grid's two axes
//! ([`crate::lcs::compose`]).
//!
//! On a uniform axis with nodes `v_0 .. v_3` around the cell `[x_1, x_2]`, the value at the
//! fraction `f = (x - x_1) / h` in `[0, 1)` is `sum_a w_a(f) v_a` with
//!
//! ```text
//! w_0 = (-f^3 + 2f^2 - f)/2   w_1 = (3f^3 - 5f^2 + 2)/2   w_2 = (-3f^3 + 4f^2 + f)/2   w_3 = (f^3 - f^2)/2
//! ```
//!
//! the cubic Hermite with the centred tangents `(v_2 - v_0)/2`, `(v_3 - v_1)/2`: C1 across
//! cells, exact on quadratics. The derivative weights `w'_a`, `w''_a` are with respect to `f`
//! (divide by `h`, `h^2` for the axis' units). Dimensionless, no frame.

/// The weights `w_0 .. w_3` at the fraction `f` in `[0, 1)`.
#[inline(always)]
pub fn weights(f: f64) -> [f64; 4] {
    let f2 = f * f;
    let f3 = f2 * f;
    [
        0.5 * (-f3 + 2.0 * f2 - f),
        0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
        0.5 * (-3.0 * f3 + 4.0 * f2 + f),
        0.5 * (f3 - f2),
    ]
}

/// The weights at `f` and their first and second derivatives with respect to `f`:
/// `(w, w', w'')`.
#[inline(always)]
pub fn weights_and_derivatives(f: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let f2 = f * f;
    (
        weights(f),
        [
            0.5 * (-3.0 * f2 + 4.0 * f - 1.0),
            0.5 * (9.0 * f2 - 10.0 * f),
            0.5 * (-9.0 * f2 + 8.0 * f + 1.0),
            0.5 * (3.0 * f2 - 2.0 * f),
        ],
        [
            0.5 * (-6.0 * f + 4.0),
            0.5 * (18.0 * f - 10.0),
            0.5 * (-18.0 * f + 8.0),
            0.5 * (6.0 * f - 2.0),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rounding allowed on sums of four weights of order one.
    const ROUNDING: f64 = 1e-14;
    /// Rounding allowed on the weights applied to node values of order ten.
    const NODE_ROUNDING: f64 = 1e-13;
    /// Step of the central differences the derivative weights are checked against.
    const FD_STEP: f64 = 1e-5;
    /// The first difference's error: `O(FD_STEP^2)` truncation plus rounding over `FD_STEP`.
    const FD1_TOL: f64 = 1e-6;
    /// The second difference's: no truncation on a cubic, rounding over `FD_STEP^2` (~1e-5).
    const FD2_TOL: f64 = 1e-4;

    fn dot(w: &[f64; 4], v: &[f64; 4]) -> f64 {
        w.iter().zip(v).map(|(a, b)| a * b).sum()
    }

    #[test]
    fn the_weights_interpolate_the_nodes_and_reproduce_quadratics() {
        assert_eq!(weights(0.0), [0.0, 1.0, 0.0, 0.0]);
        // Nodes at -1, 0, 1, 2 of q(x) = 3 - 2x + 5x^2.
        let q = |x: f64| 3.0 - 2.0 * x + 5.0 * x * x;
        let v = [q(-1.0), q(0.0), q(1.0), q(2.0)];
        for k in 0..10 {
            let f = k as f64 / 10.0;
            let (w, dw, ddw) = weights_and_derivatives(f);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < ROUNDING, "{f}");
            assert!(dw.iter().sum::<f64>().abs() < ROUNDING, "{f}");
            assert!(ddw.iter().sum::<f64>().abs() < ROUNDING, "{f}");
            assert!((dot(&w, &v) - q(f)).abs() < NODE_ROUNDING, "{f}");
            assert!(
                (dot(&dw, &v) - (-2.0 + 10.0 * f)).abs() < NODE_ROUNDING,
                "{f}"
            );
            assert!((dot(&ddw, &v) - 10.0).abs() < NODE_ROUNDING, "{f}");
            assert_eq!(w, weights(f));
        }
    }

    #[test]
    fn the_derivative_weights_are_the_weights_derivatives() {
        for k in 1..10 {
            let f = k as f64 / 10.0;
            let (_, dw, ddw) = weights_and_derivatives(f);
            let (lo, mid, hi) = (weights(f - FD_STEP), weights(f), weights(f + FD_STEP));
            for a in 0..4 {
                let d1 = (hi[a] - lo[a]) / (2.0 * FD_STEP);
                let d2 = (hi[a] - 2.0 * mid[a] + lo[a]) / (FD_STEP * FD_STEP);
                assert!((d1 - dw[a]).abs() < FD1_TOL, "w'_{a}({f})");
                assert!((d2 - ddw[a]).abs() < FD2_TOL, "w''_{a}({f})");
            }
        }
    }
}

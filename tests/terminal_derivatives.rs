//! The terminal value `h(x, p(t))` the SQP reads has the gradient and Hessian it reports:
//! checked against central differences of its value, at random points of the flow's domain
//! and random times (between the phases too), and at the domain's edge.

use flowguide_core::flow::Flow;
use flowguide_core::mpc::terminal::build;
use flowguide_core::mpc::{MpcSettings, TerminalKind, ValueKey};
use flowguide_core::random::SplitMix64;

/// Step of the central differences (model length).
const FD_STEP: f64 = 1e-6;
/// The gradient's difference: `O(FD_STEP^2)` truncation times third derivatives of up to
/// ~1e4 (the cubic's on a 1/32 grid), plus rounding of values ~10 over `FD_STEP`: ~1e-8,
/// relative to the size of the gradient.
const GRAD_TOL: f64 = 1e-6;
/// The Hessian from differences of the gradient: the same over `FD_STEP`.
const HESS_TOL: f64 = 1e-4;
/// Rounding of a value of order ten.
const ROUNDING: f64 = 1e-12;
/// The gradient's change over 1e-9 inside the edge (Hessians up to ~1e4 on a 1/16 grid).
const EDGE_TOL: f64 = 1e-4;
/// Points checked.
const POINTS: usize = 200;

#[test]
fn gradient_and_hessian_match_finite_differences() {
    let mut s = MpcSettings::default();
    s.terminal.kind = TerminalKind::Value;
    let table = build(
        ValueKey::new(&Flow::default(), &s, [0.5, 0.5]),
        &mut |_, _| {},
    )
    .unwrap();
    let h = table.grid().h;
    let mut rng = SplitMix64(11);
    let mut checked = 0;
    for _ in 0..POINTS {
        let x = [2.0 * rng.next_f64(), rng.next_f64()];
        let t = 20.0 * rng.next_f64();
        // The cubic is C1 across cells, its second derivative is not: keep the differences
        // inside one cell.
        let frac = |v: f64| (v / h - (v / h).floor()).min((v / h).ceil() - v / h);
        if frac(x[0]) * h < 10.0 * FD_STEP || frac(x[1]) * h < 10.0 * FD_STEP {
            continue;
        }
        checked += 1;
        let (_, g, hess) = table.eval(x, t);
        let scale = 1.0 + g[0].abs().max(g[1].abs());
        let hscale = 1.0 + hess.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..2 {
            let mut lo = x;
            let mut hi = x;
            lo[i] -= FD_STEP;
            hi[i] += FD_STEP;
            let d = (table.value(hi, t) - table.value(lo, t)) / (2.0 * FD_STEP);
            assert!(
                (d - g[i]).abs() <= GRAD_TOL * scale,
                "d/dx_{i} at {x:?}, t {t}: {} vs {d}",
                g[i]
            );
            let (gl, gh) = (table.eval(lo, t).1, table.eval(hi, t).1);
            for j in 0..2 {
                let d = (gh[j] - gl[j]) / (2.0 * FD_STEP);
                assert!(
                    (d - hess[j][i]).abs() <= HESS_TOL * hscale,
                    "d2/dx_{j}dx_{i} at {x:?}, t {t}: {} vs {d}",
                    hess[j][i]
                );
            }
        }
        assert_eq!(hess[0][1], hess[1][0], "symmetric");
    }
    assert!(checked >= POINTS / 2, "only {checked} points checked");
}

#[test]
fn outside_the_grid_the_value_is_the_edges_first_order_extension() {
    let mut s = MpcSettings::default();
    s.terminal.kind = TerminalKind::Value;
    s.terminal.cells = 16;
    let table = build(
        ValueKey::new(&Flow::default(), &s, [0.5, 0.5]),
        &mut |_, _| {},
    )
    .unwrap();
    let t = 3.0;
    let g = *table.grid();
    let (x0, x1) = (g.x0, g.x0 + (g.nx - 1) as f64 * g.h);
    let (y0, y1) = (g.y0, g.y0 + (g.ny - 1) as f64 * g.h);
    for (out, edge) in [
        ([x1 + 0.3, 0.4], [x1, 0.4]),
        ([0.7, y0 - 0.2], [0.7, y0]),
        ([x0 - 0.1, y1 + 0.2], [x0, y1]),
    ] {
        let (v, g, hess) = table.eval(out, t);
        let (ve, ge, _) = table.eval(edge, t);
        let extended = ve + ge[0] * (out[0] - edge[0]) + ge[1] * (out[1] - edge[1]);
        assert!(
            (v - extended).abs() <= ROUNDING * (1.0 + v.abs()),
            "{out:?}"
        );
        assert_eq!(g, ge, "{out:?}");
        assert_eq!(hess, [[0.0; 2]; 2]);
        assert!((table.value(out, t) - v).abs() <= ROUNDING * (1.0 + v.abs()));
        // C1 across the edge: the gradient just inside is the extension's.
        let inside = [
            edge[0] + (edge[0] - out[0]).signum() * 1e-9,
            edge[1] + (edge[1] - out[1]).signum() * 1e-9,
        ];
        let gi = table.eval(inside, t).1;
        for i in 0..2 {
            assert!(
                (gi[i] - g[i]).abs() <= EDGE_TOL * (1.0 + g[i].abs()),
                "{out:?}"
            );
        }
    }
}

//! The MPC's terminal value table satisfies the discrete Bellman equation it was built from,
//! checked by an independent, finer minimisation over the controls; and the same inputs give
//! bitwise the same table.
//!
//! `h_p(x) + rho dt = min_u [ dt (Q |x - g|^2 + R |u|^2) + h_{p+1}(Phi(x, u, p dt)) ]`

use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::mpc::terminal::build;
use flowguide_core::mpc::{MpcSettings, TerminalKind, ValueKey, ValueTable};
use flowguide_core::random::SplitMix64;

/// Controls per axis of the check's own lattice over the thrust box (the table's first
/// lattice has 7, refined around its best point).
const CHECK_CONTROLS: usize = 81;
/// At a node the equation holds up to the iteration's convergence (`tol` = 1e-6) and the gap
/// between the table's search (a refined lattice on the map linearised in `u`) and the check's
/// finer lattice on the exact map: both of the order of the cost's change over a lattice
/// spacing of the controls, `dt R umax (umax / 40)` ~ 1e-4 at R = 2.
const NODE_TOL: f64 = 2e-4;
/// Off the nodes the table is read by the cubic, the right-hand side by the bilinear
/// interpolant of the iteration: their difference is the interpolation error of a value
/// function with kinks (where two ways to the goal cost the same), O(h) with h = 1/16 and
/// slopes up to ~10: allowed as a fraction of the value's range over the domain.
const OFF_NODE_REL_TOL: f64 = 0.02;
/// Rounding of the interpolant at a node (the node's position is itself rounded).
const ROUNDING: f64 = 1e-12;
/// Points of each kind checked.
const POINTS: usize = 60;

fn key() -> ValueKey {
    let mut s = MpcSettings::default();
    s.terminal.kind = TerminalKind::Value;
    s.terminal.cells = 32;
    ValueKey::new(&Flow::default(), &s, [0.5, 0.5])
}

/// `min_u` of the Bellman right-hand side over the check's lattice.
fn rhs_min(table: &ValueTable, x: Vec2, p: usize) -> f64 {
    let umax = table.key().umax;
    let mut best = f64::INFINITY;
    for a in 0..CHECK_CONTROLS {
        for b in 0..CHECK_CONTROLS {
            let f = |i: usize| -umax + 2.0 * umax * i as f64 / (CHECK_CONTROLS - 1) as f64;
            best = best.min(table.bellman_rhs(x, p, [f(a), f(b)]));
        }
    }
    best
}

#[test]
fn the_table_satisfies_the_bellman_equation() {
    let table = build(key(), &mut |_, _| {}).unwrap();
    let g = *table.grid();
    let s = table.stats();
    assert!(s.change <= table.key().grid.tol, "not converged: {s:?}");
    let values = table.values();
    let range = values.iter().cloned().fold(f64::MIN, f64::max)
        - values.iter().cloned().fold(f64::MAX, f64::min);
    let mut rng = SplitMix64(7);
    let below = |n: usize, r: &mut SplitMix64| (r.next_f64() * n as f64) as usize;
    let (mut worst_node, mut worst_off) = (0.0f64, 0.0f64);
    for _ in 0..POINTS {
        // A node, its phase, and the value stored there.
        let i = below(g.nx, &mut rng);
        let j = below(g.ny, &mut rng);
        let p = below(g.phases, &mut rng);
        let x = g.node(i, j);
        let t = p as f64 * table.key().dt;
        let stored = values[(p * g.ny + j) * g.nx + i];
        let at = table.value(x, t);
        assert!(
            (at - stored).abs() <= ROUNDING * stored.abs().max(1.0),
            "the interpolant meets the nodes: {at} vs {stored}"
        );
        let d = (stored - rhs_min(&table, x, p)).abs();
        worst_node = worst_node.max(d);
        assert!(d <= NODE_TOL, "node ({i}, {j}) phase {p}: off by {d}");
        // A point between the nodes of the flow's domain.
        let x = [2.0 * rng.next_f64(), rng.next_f64()];
        let d = (table.value(x, t) - rhs_min(&table, x, p)).abs();
        worst_off = worst_off.max(d);
        assert!(
            d <= OFF_NODE_REL_TOL * range,
            "{x:?} phase {p}: off by {d} (range {range})"
        );
    }
    println!("worst at the nodes {worst_node:.3e}, off them {worst_off:.3e} (range {range:.3})");
}

#[test]
fn the_same_inputs_give_bitwise_the_same_table() {
    let a = build(key(), &mut |_, _| {}).unwrap();
    let b = build(key(), &mut |_, _| {}).unwrap();
    let bits = |t: &ValueTable| t.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.stats().rho.to_bits(), b.stats().rho.to_bits());
}

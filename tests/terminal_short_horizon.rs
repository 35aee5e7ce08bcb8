//! With the terminal value table, T_H = 2 flies the seed's case (80 model time from (2, 1) to
//! (0.5, 0.5), R/Q = 2) at a lower closed-loop cost than plain T_H = 2.
//!
//! Measured (docs/cost-to-go.md): 7.86 with the table, 12.84 without (a whole-mission
//! optimum of 7.853 is quoted by issue 25). The assertion asks for a tenth less, a quarter of
//! the measured gap.

use std::sync::Arc;

use flowguide_core::flow::Flow;
use flowguide_core::mpc::terminal::build;
use flowguide_core::mpc::{MpcSettings, NoClock, TerminalKind, ValueKey};
use flowguide_core::sim::{simulate, simulate_with, Scenario};

/// The least saving asked of the table, as a fraction of plain T_H = 2's cost.
const MIN_SAVING: f64 = 0.10;

#[test]
fn the_value_table_makes_t_h_2_cheaper() {
    let flow = Flow::default();
    let sc = Scenario::default();
    let plain = MpcSettings {
        horizon: 2.0,
        ..Default::default()
    };
    let mut valued = plain.clone();
    valued.terminal.kind = TerminalKind::Value;
    let table = build(ValueKey::new(&flow, &valued, sc.goal), &mut |_, _| {}).unwrap();
    let a = simulate(&flow, &plain, &sc, &NoClock, false, &mut |_, _| {});
    let b = simulate_with(
        &flow,
        None::<&Flow>,
        &valued,
        &sc,
        Some(Arc::new(table)),
        &NoClock,
        false,
        &mut |_, _| {},
    );
    let (j_plain, j_value) = (a.summary.j_total, b.summary.j_total);
    assert_eq!(b.summary.fallbacks, 0);
    assert!(
        j_value < (1.0 - MIN_SAVING) * j_plain,
        "with the table {j_value}, without {j_plain}"
    );
}

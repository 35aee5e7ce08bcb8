//! Every QP of the closed loop is answered by a structured solver: the active-set shortcut or
//! the Riccati interior point, none by Clarabel, box and round thrust; and the closed loop
//! flies as it does with every QP solved by Clarabel.
//!
//! The box case is the seed sweep's run with the most QPs the shortcut refused (T_H 9, R/Q
//! 0.01: 88 of 1 592 before the interior point, docs/benchmarks.md); round thrust has no
//! shortcut, so the interior point answers all of its QPs.

use flowguide_core::flow::Flow;
use flowguide_core::mpc::{MpcSettings, NoClock, Thrust};
use flowguide_core::sim::{simulate, Scenario, Summary};

/// The closed loop's `j_total` with the structured solvers against Clarabel alone (relative),
/// box thrust: Clarabel's answers are exact to its tolerances (1e-8) only.
const J_AGREE_REL_BOX: f64 = 1e-6;
/// The same for round thrust, where every QP differs (measured: J 8.570186 against
/// Clarabel's 8.570333, 1.7e-5 relative; Clarabel's QP objectives above the interior point's
/// by up to 9.7e-6 relative, the unit test `ipm_returns_clarabels_solution`).
const J_AGREE_REL_ROUND: f64 = 1e-4;

fn run(s: &MpcSettings) -> Summary {
    simulate(
        &Flow::default(),
        s,
        &Scenario::default(),
        &NoClock,
        false,
        &mut |_, _| {},
    )
    .summary
}

fn check(s: MpcSettings, j_agree_rel: f64) {
    let fast = run(&s);
    let clarabel = run(&MpcSettings {
        qp_shortcut: false,
        ..s.clone()
    });
    assert_eq!(fast.fallbacks, 0);
    assert!(fast.qp_ipm_total > 0, "{fast:?}");
    assert_eq!(
        fast.qp_shortcuts_total + fast.qp_ipm_total,
        fast.qps_total,
        "Clarabel answered some QPs"
    );
    assert_eq!(clarabel.qp_shortcuts_total + clarabel.qp_ipm_total, 0);
    let rel = (fast.j_total - clarabel.j_total).abs() / clarabel.j_total;
    assert!(
        rel <= j_agree_rel,
        "J {} against Clarabel's {} ({rel:e})",
        fast.j_total,
        clarabel.j_total
    );
}

#[test]
fn box_thrust_where_the_shortcut_refuses() {
    check(
        MpcSettings {
            horizon: 9.0,
            r_over_q: 0.01,
            ..Default::default()
        },
        J_AGREE_REL_BOX,
    );
}

#[test]
fn round_thrust() {
    check(
        MpcSettings {
            thrust: Thrust::Round,
            ..Default::default()
        },
        J_AGREE_REL_ROUND,
    );
}

//! The warm start and its switch: with `mpc.warm_start = false` every solve is the cold solve
//! a fresh controller makes from the same state and time; with it on, the shifted plan saves
//! SQP iterations.

use flowguide_core::dynamics::step;
use flowguide_core::flow::DoubleGyre;
use flowguide_core::mpc::{Controller, MpcSettings, NoClock};

/// Closed-loop steps compared (the transit from the seed's start).
const STEPS: usize = 40;

fn settings(warm_start: bool) -> MpcSettings {
    MpcSettings {
        warm_start,
        ..Default::default()
    }
}

#[test]
fn without_warm_start_each_solve_is_a_fresh_cold_solve() {
    let flow = DoubleGyre::default();
    let s = settings(false);
    let goal = [0.5, 0.5];
    let mut ctl = Controller::new(&s, goal);
    let mut x = [2.0, 1.0];
    for m in 0..STEPS {
        let t = m as f64 * s.dt;
        let plan = ctl.plan(&flow, x, t, &NoClock);
        let fresh = Controller::new(&s, goal).plan(&flow, x, t, &NoClock);
        assert_eq!(plan, fresh, "step {m}");
        x = step(&flow, x, plan.first_control(), t, s.dt, 10);
    }
}

#[test]
fn the_warm_start_saves_iterations_on_the_same_trajectory() {
    let flow = DoubleGyre::default();
    let goal = [0.5, 0.5];
    let (warm_s, cold_s) = (settings(true), settings(false));
    let (mut warm, mut cold) = (
        Controller::new(&warm_s, goal),
        Controller::new(&cold_s, goal),
    );
    let (mut it_warm, mut it_cold) = (0u32, 0u32);
    let mut x = [2.0, 1.0];
    for m in 0..STEPS {
        let t = m as f64 * warm_s.dt;
        let pw = warm.plan(&flow, x, t, &NoClock);
        let pc = cold.plan(&flow, x, t, &NoClock);
        it_warm += pw.iterations;
        it_cold += pc.iterations;
        x = step(&flow, x, pw.first_control(), t, warm_s.dt, 10);
    }
    assert!(
        it_warm < it_cold,
        "warm {it_warm} vs cold {it_cold} SQP iterations"
    );
}

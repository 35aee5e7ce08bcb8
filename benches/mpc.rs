//! One MPC step (N = 40 and N = 100, SQP and RTI) and one whole closed-loop run.
//!
//! A step is measured from the warm starts a real closed-loop run met: the run is replayed
//! once, the controller's warm start recorded before every 8th step, and each benchmark
//! iteration solves from the next recorded (state, time, warm start), cycling through them.
//! Run: `cargo bench --bench mpc`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};

use flowguide_config::Config;
use flowguide_core::dynamics::step;
use flowguide_core::mpc::{Controller, Iterate, Mode, NoClock};
use flowguide_core::sim::simulate;

struct Sample {
    x: [f64; 2],
    t: f64,
    warm: Iterate,
}

fn samples(cfg: &Config) -> Vec<Sample> {
    let mut ctl = Controller::new(&cfg.mpc, cfg.scenario.goal);
    let mut x = cfg.scenario.start;
    let mut out = Vec::new();
    for m in 0..cfg.scenario.steps(cfg.mpc.dt) {
        let t = cfg.scenario.t0 + m as f64 * cfg.mpc.dt;
        if m % 8 == 0 {
            if let Some(w) = ctl.warm_start() {
                out.push(Sample {
                    x,
                    t,
                    warm: w.clone(),
                });
            }
        }
        let u = ctl
            .plan(cfg.flow.model().unwrap(), x, t, &NoClock)
            .first_control();
        x = step(
            cfg.flow.model().unwrap(),
            x,
            u,
            t,
            cfg.mpc.dt,
            cfg.scenario.plant_substeps,
        );
    }
    out
}

fn config(horizon: f64, mode: Mode) -> Config {
    let mut cfg = Config::default();
    cfg.mpc.horizon = horizon;
    cfg.mpc.mode = mode;
    cfg
}

fn mpc_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("mpc_step");
    for (horizon, n) in [(4.0, 40), (10.0, 100)] {
        for (mode, name) in [(Mode::Sqp, "sqp"), (Mode::Rti, "rti")] {
            let cfg = config(horizon, mode);
            let s = samples(&cfg);
            let mut ctl = Controller::new(&cfg.mpc, cfg.scenario.goal);
            let mut i = 0;
            group.bench_function(format!("{name}_n{n}"), |b| {
                b.iter(|| {
                    let smp = &s[i % s.len()];
                    i += 1;
                    ctl.set_warm_start(smp.warm.clone());
                    black_box(
                        ctl.plan(cfg.flow.model().unwrap(), smp.x, smp.t, &NoClock)
                            .first_control(),
                    )
                })
            });
        }
    }
    group.finish();
}

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    let cfg = config(4.0, Mode::Sqp);
    group.bench_function("paper_800_steps_th4", |b| {
        b.iter(|| {
            black_box(
                simulate(
                    cfg.flow.model().unwrap(),
                    &cfg.mpc,
                    &cfg.scenario,
                    &NoClock,
                    false,
                    &mut |_, _| {},
                )
                .summary
                .j_total,
            )
        })
    });
    group.finish();
}

criterion_group!(benches, mpc_step, closed_loop);
criterion_main!(benches);

//! The gridded flow beside the analytic double gyre it was exported from, in one run.
//!
//! - `flow_eval`: one velocity + Jacobian + Hessian evaluation (ns per call), at points spread
//!   over the domain and the exported span;
//! - `mpc_solve`: one MPC step (T_H = 4, R/Q = 2, the seed's case) from the warm starts of the
//!   analytic closed loop, solved in each flow.
//!
//! The gyre is exported at spacing 0.02 and frame step 0.05 (float32, as a model file
//! would be) and read back through the NetCDF reader. Run: `cargo bench --bench gridded`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};

use flowguide_config::{Config, FlowSpec};
use flowguide_core::dynamics::step;
use flowguide_core::flow::{DoubleGyre, Flow, FlowField};
use flowguide_core::frames::ModelFrame;
use flowguide_core::mpc::{Controller, Iterate, NoClock};
use flowguide_netcdf::read::Coords;
use flowguide_netcdf::write::{export, ExportGrid};
use flowguide_netcdf::GriddedSpec;

/// The exported span (model time); the MPC samples stay inside it with their horizon.
const SPAN: f64 = 20.0;

fn gridded_gyre(dir: &std::path::Path) -> Flow {
    use flowguide_core::flow::gridded::Axis;
    let path = dir.join("gyre.nc");
    let mut gyre = DoubleGyre::default();
    let grid = ExportGrid {
        x: Axis {
            start: 0.0,
            step: 0.02,
            len: 101,
        },
        y: Axis {
            start: 0.0,
            step: 0.02,
            len: 51,
        },
        t: Axis {
            start: 0.0,
            step: 0.05,
            len: (SPAN / 0.05) as usize + 1,
        },
        coords: Coords::Projected,
        double: false,
    };
    let frames = ModelFrame::default();
    let epoch = flowguide_core::frames::UtcTime(0.0);
    export(
        &mut gyre,
        &grid,
        &frames,
        epoch,
        "bench",
        &path,
        &mut |_| {},
    )
    .unwrap();
    let mut flow = FlowSpec::Gridded(GriddedSpec::for_file(&path))
        .load(&frames, Some(epoch))
        .unwrap()
        .flow;
    flow.cover(0.0, SPAN).unwrap();
    flow
}

fn points() -> Vec<([f64; 2], f64)> {
    (0..1024)
        .map(|k| {
            let k = k as f64;
            (
                [0.05 + (0.6180339 * k) % 1.9, 0.05 + (0.4142135 * k) % 0.9],
                (0.7320508 * k) % 15.0,
            )
        })
        .collect()
}

struct Sample {
    x: [f64; 2],
    t: f64,
    warm: Iterate,
}

fn samples(cfg: &Config, flow: &Flow) -> Vec<Sample> {
    let mut ctl = Controller::new(&cfg.mpc, cfg.scenario.goal);
    let mut x = cfg.scenario.start;
    let mut out = Vec::new();
    let steps = ((SPAN - cfg.mpc.horizon - 1.0) / cfg.mpc.dt) as usize;
    for m in 0..steps {
        let t = m as f64 * cfg.mpc.dt;
        if m % 4 == 0 {
            if let Some(w) = ctl.warm_start() {
                out.push(Sample {
                    x,
                    t,
                    warm: w.clone(),
                });
            }
        }
        let u = ctl.plan(flow, x, t, &NoClock).first_control();
        x = step(flow, x, u, t, cfg.mpc.dt, cfg.scenario.plant_substeps);
    }
    out
}

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let analytic = Flow::default();
    let gridded = gridded_gyre(dir.path());
    let pts = points();
    let mut g = c.benchmark_group("flow_eval");
    for (name, flow) in [("analytic", &analytic), ("gridded", &gridded)] {
        g.bench_function(name, |b| {
            let mut k = 0;
            b.iter(|| {
                let (p, t) = pts[k % pts.len()];
                k += 1;
                black_box(flow.velocity_jacobian_hessian(black_box(p), black_box(t)))
            })
        });
    }
    g.finish();
    let cfg = Config::default();
    let warm = samples(&cfg, &analytic);
    let mut g = c.benchmark_group("mpc_solve");
    g.sample_size(30);
    for (name, flow) in [("analytic", &analytic), ("gridded", &gridded)] {
        g.bench_function(name, |b| {
            let mut ctl = Controller::new(&cfg.mpc, cfg.scenario.goal);
            let mut k = 0;
            b.iter(|| {
                let s = &warm[k % warm.len()];
                k += 1;
                ctl.set_warm_start(s.warm.clone());
                black_box(ctl.plan(flow, s.x, s.t, &NoClock).first_control())
            })
        });
    }
    g.finish();
}

criterion_group!(gridded, benches);
criterion_main!(gridded);

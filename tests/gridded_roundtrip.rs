//! The double gyre exported to CF NetCDF and read back is the double gyre, to the
//! interpolant's order: Catmull-Rom in space (velocity O(h^3), Jacobian O(h^2)).

mod common;

use common::cli::{flowguide, ok, s};
use flowguide_config::FlowSpec;
use flowguide_core::flow::{DoubleGyre, FlowField};
use flowguide_core::frames::ModelFrame;
use flowguide_netcdf::GriddedSpec;

/// Sample points inside the domain and the exported span (model units).
fn samples() -> Vec<([f64; 2], f64)> {
    (0..40)
        .map(|k| {
            let k = k as f64;
            (
                [0.1 + (0.37 * k) % 1.8, 0.05 + (0.23 * k) % 0.9],
                0.5 + (0.11 * k) % 4.0,
            )
        })
        .collect()
}

/// Largest velocity and Jacobian errors against the analytic gyre of an export at spacing `h`.
fn errors(dir: &std::path::Path, h: f64) -> (f64, f64) {
    let out = dir.join(format!("gyre-{h}.nc"));
    let o = flowguide(&[
        "flow",
        "export",
        "--spacing",
        &h.to_string(),
        "--t-range",
        "0,5",
        "--t-step",
        "0.05",
        "--double",
        "--out",
        s(&out),
    ]);
    ok(&o);
    let frames = ModelFrame::default();
    let mut flow = FlowSpec::Gridded(GriddedSpec::for_file(&out))
        .load(&frames, None)
        .unwrap()
        .flow;
    let gyre = DoubleGyre::default();
    let (mut ev, mut ej) = (0.0f64, 0.0f64);
    for (p, t) in samples() {
        flow.cover(t, t).unwrap();
        let (v, j, _) = flow.velocity_jacobian_hessian(p, t);
        let (v0, j0, _) = gyre.velocity_jacobian_hessian(p, t);
        for a in 0..2 {
            ev = ev.max((v[a] - v0[a]).abs());
            for b in 0..2 {
                ej = ej.max((j[a][b] - j0[a][b]).abs());
            }
        }
    }
    (ev, ej)
}

#[test]
fn exported_gyre_reads_back_with_the_interpolants_order() {
    let dir = tempfile::tempdir().unwrap();
    let (v1, j1) = errors(dir.path(), 0.04);
    let (v2, j2) = errors(dir.path(), 0.02);
    // The gyre's speed is 0.3: at h = 0.02 the velocity is right to 1e-4 of it.
    assert!(v2 < 3e-5, "velocity error {v2}");
    assert!(j2 < 3e-3, "Jacobian error {j2}");
    // Halving h divides the errors by about 8 (velocity) and 4 (Jacobian); ask for more
    // than the next lower order.
    assert!(v1 / v2 > 5.0, "velocity order: {v1} -> {v2}");
    assert!(j1 / j2 > 3.0, "Jacobian order: {j1} -> {j2}");
}

#[test]
fn a_subset_with_negative_ranges_is_exported() {
    // As docs/currents.md shows it: ranges whose first value is negative are values, not flags.
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::cli::synthetic_gulf(dir.path(), 8);
    let subset = dir.path().join("subset.nc");
    ok(&flowguide(&[
        "flow",
        "export",
        "--config",
        s(&cfg),
        "--out",
        s(&subset),
        "--x-range",
        "-20,20",
        "--y-range",
        "-10,10",
        "--spacing",
        "1",
    ]));
    ok(&flowguide(&["flow", "info", "--flow", s(&subset)]));
}

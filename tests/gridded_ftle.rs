//! The FTLE of a gridded current: the double gyre exported to a file and read back gives the
//! analytic gyre's FTLE field, with every drifter that stays in the grid finite, at the
//! default drifter step (0.1, twice the file's frame step: every segment of the batch
//! advection then ends on a frame boundary).

mod common;

use common::cli::{flowguide, ok, read_npy, s};

/// Largest |sigma_gridded - sigma_analytic| allowed at interior nodes (1 / model time);
/// measured 5.1e-4 (mean 1.8e-5) for the export at spacing 0.04, frames 0.05 apart.
const SIGMA_TOL: f64 = 2e-3;
/// Nodes of the FTLE grid.
const NX: usize = 101;
const NY: usize = 51;

#[test]
fn the_exported_gyre_has_the_analytic_ftle_at_the_default_step() {
    let dir = tempfile::tempdir().unwrap();
    let nc = dir.path().join("gyre.nc");
    ok(&flowguide(&[
        "flow",
        "export",
        "--spacing",
        "0.04",
        "--t-range",
        "0,8",
        "--t-step",
        "0.05",
        "--out",
        s(&nc),
    ]));
    let (nx, ny) = (NX.to_string(), NY.to_string());
    let run = |extra: &[&str], out: &std::path::Path| {
        let mut a = vec![
            "ftle",
            "--t0",
            "0",
            "--duration",
            "5",
            "--nx",
            &nx,
            "--ny",
            &ny,
        ];
        a.extend(extra);
        a.extend(["--out", s(out)]);
        ok(&flowguide(&a));
        read_npy(&std::fs::read(out).unwrap()).1
    };
    let analytic = run(&[], &dir.path().join("a.npy"));
    let gridded = run(&["--flow", s(&nc)], &dir.path().join("g.npy"));
    assert_eq!(gridded.len(), NX * NY);
    let (mut worst, mut nan) = (0.0f64, 0usize);
    // Interior nodes: a drifter on the wall may leave the grid in an RK4 stage.
    for j in 2..NY - 2 {
        for i in 2..NX - 2 {
            let (a, g) = (analytic[j * NX + i], gridded[j * NX + i]);
            if g.is_nan() {
                nan += 1;
            } else {
                worst = worst.max((a - g).abs());
            }
        }
    }
    assert_eq!(nan, 0, "interior drifters lost");
    assert!(worst < SIGMA_TOL, "largest FTLE difference {worst}");
}

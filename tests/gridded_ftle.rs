//! The FTLE of a gridded current: the double gyre exported to a file and read back gives the
//! analytic gyre's FTLE field, with every drifter that stays in the grid finite, at the
//! default drifter step (0.1, twice the file's frame step: every segment of the batch
//! advection then ends on a frame boundary).

mod common;

use common::cli::flowguide;

/// Largest |sigma_gridded - sigma_analytic| allowed at interior nodes (1 / model time);
/// measured 5.1e-4 (mean 1.8e-5) for the export at spacing 0.04, frames 0.05 apart.
const SIGMA_TOL: f64 = 2e-3;
/// Nodes of the FTLE grid.
const NX: usize = 101;
const NY: usize = 51;

fn npy(path: &std::path::Path) -> Vec<f64> {
    let bytes = std::fs::read(path).unwrap();
    let header = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    bytes[10 + header..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

#[test]
fn the_exported_gyre_has_the_analytic_ftle_at_the_default_step() {
    let dir = tempfile::tempdir().unwrap();
    let nc = dir.path().join("gyre.nc");
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let ok = |args: &[String]| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = flowguide(&args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    ok(&[
        "flow".into(),
        "export".into(),
        "--spacing".into(),
        "0.04".into(),
        "--t-range".into(),
        "0,8".into(),
        "--t-step".into(),
        "0.05".into(),
        "--out".into(),
        s(&nc),
    ]);
    let grid = [
        "--nx".to_string(),
        NX.to_string(),
        "--ny".into(),
        NY.to_string(),
    ];
    let run = |extra: &[String], out: &std::path::Path| {
        let mut a: Vec<String> = vec!["ftle".into(), "--t0".into(), "0".into()];
        a.extend(["--duration".into(), "5".into()]);
        a.extend(grid.iter().cloned());
        a.extend(extra.iter().cloned());
        a.extend(["--out".into(), s(out)]);
        ok(&a);
        npy(out)
    };
    let analytic = run(&[], &dir.path().join("a.npy"));
    let gridded = run(&["--flow".into(), s(&nc)], &dir.path().join("g.npy"));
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

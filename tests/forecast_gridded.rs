//! A late forecast that is a gridded file: the phase fit reads the file's frames at shifted
//! times beyond the plan's horizon, and finds the lag as it does in the analytic forecast.

mod common;

use common::cli::{flowguide, ok, s, simulate_json};

/// The truth (the analytic gyre) runs this far ahead of the forecast (model time).
const LAG: f64 = 1.0;
/// How close the fitted shift must come to the lag (model time).
const SHIFT_TOL: f64 = 0.1;

fn summary(cfg: &std::path::Path, mode: &str, out: &std::path::Path) -> serde_json::Value {
    let doc = simulate_json(cfg, &["--correction", mode], out);
    assert!(doc.get("end").is_none(), "{:?}", doc.get("end"));
    doc["summary"].clone()
}

#[test]
fn a_late_gridded_forecast_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let nc = dir.path().join("forecast.nc");
    // The gyre on a 0.05 grid, frames every 0.25 over the run and the horizon.
    ok(&flowguide(&[
        "flow",
        "export",
        "--spacing",
        "0.05",
        "--t-range",
        "0,90",
        "--t-step",
        "0.25",
        "--double",
        "--out",
        s(&nc),
    ]));
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        format!(
            "[flow]\nkind = \"gridded\"\nfile = \"{}\"\n\n[mpc]\nr_over_q = 3.0\n\n\
             [plant_flow]\namplitude = 0.1\nepsilon = 0.25\nomega = 0.6283185307179586\n\
             time_shift = {LAG}\n",
            nc.display()
        ),
    )
    .unwrap();
    let on = summary(&cfg, "on", &dir.path().join("on.json"));
    let off = summary(&cfg, "off", &dir.path().join("off.json"));
    let c = &on["correction"];
    assert_eq!(c["selected"], "phase", "{c}");
    let shift = c["shift"].as_f64().unwrap();
    assert!((shift - LAG).abs() < SHIFT_TOL, "fitted shift {shift}");
    let (j_on, j_off) = (
        on["j_total"].as_f64().unwrap(),
        off["j_total"].as_f64().unwrap(),
    );
    assert!(j_on < j_off, "J on {j_on}, off {j_off}");
}

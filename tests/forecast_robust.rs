//! A forecast wrong the way real forecasts are: late or with its features displaced, with the
//! recommended correction (`on`) finding the lag or the displacement and planning nearly as
//! well as with the truth; with no error, `on` plans as the uncorrected MPC does; noisy,
//! sparse fixes are seeded and deterministic.

use flowguide_config::{Config, PlantFlowSpec};
use flowguide_core::estimate::{Candidate, CorrectionMode, CorrectionReport};
use flowguide_core::flow::Perturbation;
use flowguide_core::mpc::NoClock;
use flowguide_core::sensing::SensingSettings;
use flowguide_core::sim::Run;

/// The truth runs this far ahead of the forecast (model time; a tenth and a fifth of the
/// gyre's period: a fifth lost the vehicle without correction).
const LAGS: [f64; 2] = [1.0, 2.0];
/// How close the fitted shift must come to the lag (model time; a small displacement along x
/// trades against it).
const SHIFT_TOL: f64 = 0.1;
/// `on` against the perfect forecast's J at that lag: within this ratio.
const RATIO_TOL: f64 = 1.05;
/// The truth's features sit this far east of the forecast's (model length).
const DISPLACEMENT: f64 = 0.1;
/// How close the fitted displacement must come, per axis (model length).
const DISPLACEMENT_TOL: f64 = 0.01;
/// With no forecast error, `on`'s J against `off`'s: relative difference at most.
const NO_ERROR_TOL: f64 = 1e-3;

/// The seed's case at T_H = 4, R/Q = 3, in a truth `lag` ahead of the forecast (`known`: the
/// planner told it).
fn lagged(mode: CorrectionMode, lag: f64, known: bool) -> Config {
    wrong(
        mode,
        Perturbation {
            time_shift: lag,
            ..Perturbation::default()
        },
        known,
    )
}

/// The seed's case at T_H = 4, R/Q = 3, in the truth `p` makes of the forecast.
fn wrong(mode: CorrectionMode, p: Perturbation, known: bool) -> Config {
    let mut cfg = Config::default();
    cfg.mpc.r_over_q = 3.0;
    cfg.mpc.correction.mode = mode;
    cfg.plant_flow = Some(PlantFlowSpec {
        base: None,
        perturbation: p,
        known,
    });
    cfg
}

/// The config's closed loop (the forecast `[flow]`, the truth `[plant_flow]`).
fn run(cfg: Config) -> Run {
    cfg.validate().unwrap();
    cfg.run_closed_loop(&NoClock, false, &mut |_, _| {})
        .unwrap()
        .run
}

/// `on` planned in the phase fit, within `RATIO_TOL` of the perfect forecast and better than
/// `off`: its report.
fn planned_through(on: &Run, off: &Run, perfect: &Run, case: &str) -> CorrectionReport {
    let report = on.summary.correction.expect("correction is on");
    assert_eq!(
        report.selected,
        Some(Candidate::Phase),
        "{case}: {report:?}"
    );
    let (j_on, j_off, j_perfect) = (
        on.summary.j_total,
        off.summary.j_total,
        perfect.summary.j_total,
    );
    assert!(
        j_on < RATIO_TOL * j_perfect && j_on < j_off,
        "{case}: J on {j_on}, off {j_off}, perfect {j_perfect}"
    );
    report
}

#[test]
fn a_late_forecast_is_found_and_planned_through() {
    for lag in LAGS {
        let on = run(lagged(CorrectionMode::On, lag, false));
        let off = run(lagged(CorrectionMode::Off, lag, false));
        let perfect = run(lagged(CorrectionMode::Off, lag, true));
        let report = planned_through(&on, &off, &perfect, &format!("lag {lag}"));
        let shift = report.shift.unwrap();
        assert!(
            (shift - lag).abs() < SHIFT_TOL,
            "lag {lag}: fitted shift {shift}"
        );
    }
}

#[test]
fn a_displaced_forecast_is_found_and_planned_through() {
    let p = Perturbation {
        displacement: [DISPLACEMENT, 0.0],
        ..Perturbation::default()
    };
    let on = run(wrong(CorrectionMode::On, p, false));
    let off = run(wrong(CorrectionMode::Off, p, false));
    let perfect = run(wrong(CorrectionMode::Off, p, true));
    let report = planned_through(&on, &off, &perfect, "displaced");
    let d = report.displacement.unwrap();
    assert!(
        (d[0] - DISPLACEMENT).abs() < DISPLACEMENT_TOL && d[1].abs() < DISPLACEMENT_TOL,
        "fitted displacement {d:?}"
    );
}

#[test]
fn with_no_error_on_plans_as_off() {
    let on = run(lagged(CorrectionMode::On, 0.0, false)).summary;
    let off = run(lagged(CorrectionMode::Off, 0.0, false)).summary;
    let rel = (on.j_total - off.j_total).abs() / off.j_total;
    assert!(
        rel < NO_ERROR_TOL,
        "J on {}, off {}",
        on.j_total,
        off.j_total
    );
}

/// Noisy fixes every 10 steps: the same seed gives the same run bitwise, another seed another
/// run; the controller planned from dead reckoning between fixes.
#[test]
fn noisy_sparse_fixes_are_seeded() {
    let sparse = |seed: u64| {
        let mut cfg = lagged(CorrectionMode::On, LAGS[0], false);
        cfg.scenario.duration = 10.0;
        cfg.scenario.sensing = SensingSettings {
            noise: 0.01,
            fix_every: 10,
            seed,
        };
        cfg.mpc.correction.fix_noise = 0.01;
        run(cfg)
    };
    let (a, b, c) = (sparse(4), sparse(4), sparse(5));
    assert_eq!(a.records, b.records);
    assert_ne!(a.records, c.records);
    // 100 steps, a fix every 10: the first anchors, nine are learned from.
    assert_eq!(a.summary.correction.unwrap().accepted, 9);
}

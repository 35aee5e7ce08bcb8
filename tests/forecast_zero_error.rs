//! A truth that does not differ from the forecast gives bitwise the perfect-forecast run:
//! through the core (`simulate_in` with a zero perturbation) and through a config with a
//! `[plant_flow]` of zero eddies and no shift.

use flowguide_config::Config;
use flowguide_core::flow::eddies::EddySettings;
use flowguide_core::flow::{Flow, Perturbation, Perturbed};
use flowguide_core::mpc::NoClock;
use flowguide_core::sim::{simulate, simulate_in, Run};

/// The trajectory and every metric of `a` and `b` are bitwise equal (the truth's run also
/// records the forecast's velocity, which equals the truth's).
fn assert_same(perfect: &Run, other: &Run) {
    assert_eq!(perfect.records.len(), other.records.len());
    for (p, o) in perfect.records.iter().zip(&other.records) {
        assert_eq!(
            (p.x, p.y, p.ux, p.uy, p.vx, p.vy),
            (o.x, o.y, o.ux, o.uy, o.vx, o.vy)
        );
        assert_eq!(o.forecast, Some([p.vx, p.vy]));
    }
    assert_eq!(perfect.summary, other.summary);
    assert_eq!(perfect.end, other.end);
}

#[test]
fn a_zero_perturbation_gives_the_perfect_forecast_run_bitwise() {
    let cfg = Config::default();
    let flow = cfg.flow.model().unwrap().clone();
    let perfect = simulate(
        &flow,
        &cfg.mpc,
        &cfg.scenario,
        &NoClock,
        false,
        &mut |_, _| {},
    );
    let zero = Perturbation {
        eddies: Some(EddySettings {
            rms: 0.0,
            seed: 9,
            ..EddySettings::default()
        }),
        ..Perturbation::default()
    };
    let truth = Perturbed::new(flow.clone(), &zero);
    let same = simulate_in(
        &flow,
        Some(&truth),
        &cfg.mpc,
        &cfg.scenario,
        &NoClock,
        false,
        &mut |_, _| {},
    );
    assert_same(&perfect, &same);
}

#[test]
fn a_plant_flow_table_of_zero_error_gives_the_perfect_forecast_run_bitwise() {
    let text = "[scenario]\nduration = 20.0\n";
    let perfect_cfg = Config::from_toml_str(text, "perfect").unwrap();
    let cfg = Config::from_toml_str(
        &format!("{text}[plant_flow]\ntime_shift = 0.0\n[plant_flow.eddies]\nrms = 0.0\n"),
        "zero error",
    )
    .unwrap();
    cfg.validate().unwrap();
    let forecast = cfg.load_flow().unwrap();
    let truth = cfg.load_plant_flow(&forecast).unwrap();
    let flow: Flow = forecast.flow;
    assert!(truth.is_some(), "[plant_flow] gives a truth of its own");
    let run = simulate_in(
        &flow,
        truth.as_ref(),
        &cfg.mpc,
        &cfg.scenario,
        &NoClock,
        false,
        &mut |_, _| {},
    );
    let perfect_forecast = perfect_cfg.load_flow().unwrap();
    assert!(perfect_cfg
        .load_plant_flow(&perfect_forecast)
        .unwrap()
        .is_none());
    let pflow = perfect_forecast.flow;
    let perfect = simulate(
        &pflow,
        &perfect_cfg.mpc,
        &perfect_cfg.scenario,
        &NoClock,
        false,
        &mut |_, _| {},
    );
    assert_same(&perfect, &run);
}

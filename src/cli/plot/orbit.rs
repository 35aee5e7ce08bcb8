//! `flowguide plot orbit` (seed Fig. 5): the settled orbit around the goal, coloured by
//! `|u|^2`, with its period and mean radius; beside it the amplitude spectrum `|FFT(|u|^2)| / n`
//! over the settled window, against frequency in multiples of the gyre's `f_gyre = omega / 2 pi`
//! (up to 8).

use clap::Args;

use super::runs::{config_for, drawable, model, runs};
use super::{Common, RunPoint};
use crate::cli::CliError;
use flowguide_core::analysis::orbit::{amplitude_spectrum, orbit, OrbitSettings};
use flowguide_core::flow::FlowField;
use flowguide_plot::figures::{orbit_png, OrbitFigure};
use flowguide_plot::panels::{energy, Line, LineChart};

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct OrbitArgs {
    #[command(flatten)]
    pub common: Common,
    #[command(flatten)]
    pub run: RunPoint,
}

/// The figure's PNG bytes.
pub fn figure(a: &OrbitArgs) -> Result<Vec<u8>, CliError> {
    let base = a.common.base()?;
    let cfg = config_for(&base, a.run.horizon, a.run.r_over_q, None)?;
    let run = runs(std::slice::from_ref(&cfg), false).remove(0);
    let s = OrbitSettings::default();
    let o = orbit(
        &run.records,
        cfg.scenario.goal,
        model(&cfg).forcing_omega(),
        &s,
    );
    let start = run
        .records
        .iter()
        .position(|r| r.t >= o.window_start)
        .unwrap_or(0);
    let settled = &run.records[start..];
    let e: Vec<f64> = settled.iter().map(energy).collect();
    let amp = amplitude_spectrum(&e);
    let n = e.len();
    let f_g = model(&cfg).forcing_omega().unwrap_or(0.0) / (2.0 * std::f64::consts::PI);
    let spec: Vec<(f64, f64)> = amp
        .iter()
        .enumerate()
        .skip(1)
        .map(|(k, &v)| (k as f64 / (n as f64 * cfg.mpc.dt) / f_g, v))
        .filter(|p| p.0 <= 8.0)
        .collect();
    let period = o
        .period
        .map(|p| {
            format!(
                "period {p:.2} ({})",
                o.locked.as_deref().unwrap_or("not locked")
            )
        })
        .unwrap_or_else(|| "no period".into());
    let spectrum = LineChart {
        caption: format!(
            "|FFT(|u|^2)| / n over t >= {:.0} (dashed: multiples of the gyre frequency)",
            o.window_start
        ),
        x_desc: "f / f_gyre".into(),
        y_desc: "amplitude".into(),
        log_x: false,
        series: vec![Line {
            label: "|u|^2 spectrum".into(),
            rgb: (214, 39, 40),
            points: spec,
        }],
        marks: (1..=8).map(f64::from).collect(),
        points_only: false,
    };
    drawable(&spectrum)?;
    Ok(orbit_png(&OrbitFigure {
        caption: format!(
            "settled orbit, t >= {:.0}: {period}, radius {:.3}",
            o.window_start, o.mean_radius
        ),
        settled,
        goal: cfg.scenario.goal,
        spectrum,
    })?)
}

//! `flowguide plot ridge` (seed Fig. 4): a run at the snapshot time (by default the largest
//! energy spike next to a repelling ridge crossing) over the forward (blue) and backward (red)
//! FTLE fields, with the forecasts of the steps before it; beside it `|u|^2` and the costs
//! along each step's forecast, `Q sum_{k<N} |x_k - g|^2 dt` and `R sum_{k<N} |u_k|^2 dt`
//! ([`horizon_costs`]), within 10 model time units of the snapshot.

use clap::Args;

use super::costs::J_COLOURS;
use super::runs::{config_for, drawable, model, runs};
use super::Common;
use crate::cli::analyze::{lcs_report, run_series, LcsArgs};
use crate::cli::CliError;
use flowguide_core::analysis::lcs::horizon_costs;
use flowguide_core::flow::FlowField;
use flowguide_core::sim::StepRecord;
use flowguide_plot::figures::{ridge_png, RidgeFigure};
use flowguide_plot::panels::{energy, Line, LineChart};

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct RidgeArgs {
    #[command(flatten)]
    pub common: Common,
    #[arg(long, default_value_t = 4.0)]
    pub horizon: f64,
    #[arg(long = "r-over-q", default_value_t = 100.0)]
    pub r_over_q: f64,
    /// Time of the snapshot (default: the largest energy spike next to a repelling crossing).
    #[arg(long)]
    pub at: Option<f64>,
    #[command(flatten)]
    pub ftle: LcsArgs,
}

/// Picks the snapshot time: the largest spike within the alignment window of a repelling
/// crossing, else the largest spike, else the time of the largest energy.
fn spike_time(records: &[StepRecord], spikes: &[f64], repelling: &[f64], window: f64) -> f64 {
    let e_at = |t: f64| {
        records
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .map(energy)
            .unwrap_or(0.0)
    };
    let best = |c: &mut dyn Iterator<Item = f64>| c.max_by(|a, b| e_at(*a).total_cmp(&e_at(*b)));
    best(
        &mut spikes
            .iter()
            .copied()
            .filter(|s| repelling.iter().any(|c| (c - s).abs() <= window)),
    )
    .or_else(|| best(&mut spikes.iter().copied()))
    .unwrap_or_else(|| {
        records
            .iter()
            .max_by(|a, b| energy(a).total_cmp(&energy(b)))
            .map(|r| r.t)
            .unwrap_or(0.0)
    })
}

/// The figure's PNG bytes.
pub fn figure(a: &RidgeArgs) -> Result<Vec<u8>, CliError> {
    let base = a.common.base()?;
    let cfg = config_for(&base, a.horizon, a.r_over_q, None)?;
    let run = runs(std::slice::from_ref(&cfg), true).remove(0);
    let series = run_series(&cfg, &run.records, &a.ftle)?;
    let rep = lcs_report(&run.records, &cfg, &series, &a.ftle);
    let repelling: Vec<f64> = rep
        .crossings
        .iter()
        .filter(|c| c.kind == "repelling")
        .map(|c| c.t)
        .collect();
    let window = flowguide_core::analysis::lcs::AlignSettings::default().window;
    let t_star = a.at.unwrap_or_else(|| {
        spike_time(
            &run.records,
            &rep.repelling_alignment.spikes,
            &repelling,
            window,
        )
    });
    let records = &run.records;
    let m_star = records
        .iter()
        .position(|r| r.t >= t_star - 1e-9)
        .unwrap_or(records.len() - 1);
    let k = series[0].nearest(records[m_star].t);
    let fields = [series[0].fields[k].clone(), series[1].fields[k].clone()];

    let (t0, t1) = (
        (records[m_star].t - 10.0).max(records[0].t),
        (records[m_star].t + 10.0).min(records[records.len() - 1].t),
    );
    let inside = |t: f64| t >= t0 && t <= t1;
    let e: Vec<(f64, f64)> = records
        .iter()
        .filter(|r| inside(r.t))
        .map(|r| (r.t, energy(r)))
        .collect();
    let mut marks: Vec<f64> = repelling.iter().copied().filter(|&t| inside(t)).collect();
    marks.push(records[m_star].t);
    // The cost of each step's forecast: J_e and J_u along its own horizon.
    let (ju_all, je_all) = horizon_costs(records, &cfg.mpc, cfg.scenario.goal).unwrap_or_default();
    let pick = |v: &[f64]| -> Vec<(f64, f64)> {
        records
            .iter()
            .zip(v)
            .filter(|(r, _)| inside(r.t))
            .map(|(r, c)| (r.t, *c))
            .collect()
    };
    let (je, ju) = (pick(&je_all), pick(&ju_all));
    let line = |label: &str, rgb, points| Line {
        label: label.into(),
        rgb,
        points,
    };
    let energy_chart = LineChart {
        caption: "instantaneous energy |u|^2 (dashed: repelling crossings, snapshot)".into(),
        x_desc: "t".into(),
        y_desc: "|u|^2".into(),
        log_x: false,
        series: vec![line("|u|^2", (214, 39, 40), e)],
        marks: marks.clone(),
        points_only: false,
    };
    let forecast_cost = LineChart {
        caption: "cost along each step's forecast".into(),
        x_desc: "t".into(),
        y_desc: "cost".into(),
        log_x: false,
        series: vec![
            line("state cost along the forecast", J_COLOURS[1], je),
            line("control cost along the forecast", J_COLOURS[2], ju),
        ],
        marks,
        points_only: false,
    };
    drawable(&energy_chart)?;
    drawable(&forecast_cost)?;
    Ok(ridge_png(&RidgeFigure {
        title: format!(
            "T_H = {}, R/Q = {}: t = {:.1}, FTLE |T| = {} (blue repelling, red attracting)",
            cfg.mpc.horizon, cfg.mpc.r_over_q, records[m_star].t, a.ftle.ftle_duration
        ),
        domain: model(&cfg).domain(),
        fields: &fields,
        records,
        now: m_star,
        goal: cfg.scenario.goal,
        energy: energy_chart,
        forecast_cost,
    })?)
}

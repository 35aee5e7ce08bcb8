//! `flowguide plot horizon` (seed Fig. 3): trajectories for several horizons at one R/Q,
//! coloured by `|u|^2`, above the cost against T_H, from a sweep's rows at its R/Q nearest
//! the asked one (lines) or the panels' own runs (points).

use std::path::PathBuf;

use clap::Args;

use super::costs::{cost_series, runs_series_of, same_flow};
use super::runs::{bad, drawable, near, panel_runs, trajectory};
use super::Common;
use crate::cli::analyze::read_sweep_rows;
use crate::cli::CliError;
use flowguide_core::analysis::study::{Convention, HORIZON, R_OVER_Q};
use flowguide_plot::figures::panels_and_cost_png;
use flowguide_plot::panels::LineChart;

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct HorizonArgs {
    #[command(flatten)]
    pub common: Common,
    /// R/Q of every run.
    #[arg(long = "r-over-q", default_value_t = 2.0)]
    pub r_over_q: f64,
    /// Horizon of each panel.
    #[arg(long, value_delimiter = ',', default_values_t = [1.0, 2.0, 3.0, 4.0, 6.0, 10.0])]
    pub horizons: Vec<f64>,
    /// Sweep rows for the cost panel (else the panels' own runs are used).
    #[arg(long)]
    pub sweep: Option<PathBuf>,
    /// The costs drawn: `squared` or `authors` (the seed's code's sums of magnitudes).
    #[arg(long, default_value = "squared")]
    pub metric: Convention,
}

/// The figure's PNG bytes.
pub fn figure(a: &HorizonArgs) -> Result<Vec<u8>, CliError> {
    let points: Vec<(f64, f64)> = a.horizons.iter().map(|&h| (h, a.r_over_q)).collect();
    let (cfgs, rs, caps) = panel_runs(&a.common, &points, a.metric, |c| {
        format!("T_H = {}", c.mpc.horizon)
    })?;
    let (series, points_only) = match &a.sweep {
        Some(p) => {
            let rows = read_sweep_rows(p)?;
            // The sweep's R/Q value nearest the asked one.
            let nearest = rows
                .iter()
                .filter_map(|r| r.param(R_OVER_Q))
                .min_by(|x, y| (x - a.r_over_q).abs().total_cmp(&(y - a.r_over_q).abs()))
                .ok_or_else(|| bad(format!("{}: no mpc.r_over_q in the rows", p.display())))?;
            let s = cost_series(&rows, HORIZON, a.metric, |r| {
                r.param(R_OVER_Q).is_some_and(|q| near(q, nearest)) && same_flow(r, &cfgs[0])
            });
            (s, false)
        }
        None => (
            runs_series_of(&cfgs, &rs, a.metric, |c| c.mpc.horizon),
            true,
        ),
    };
    let cost = LineChart {
        caption: format!("R/Q = {}: cost against the horizon", a.r_over_q),
        x_desc: "T_H".into(),
        y_desc: "cost".into(),
        log_x: false,
        series,
        marks: a.horizons.clone(),
        points_only,
    };
    drawable(&cost)?;
    let panels: Vec<_> = cfgs
        .iter()
        .zip(&rs)
        .zip(caps)
        .map(|((c, r), cap)| trajectory(c, r, cap))
        .collect();
    Ok(panels_and_cost_png(&panels, &cost)?)
}

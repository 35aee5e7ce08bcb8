//! `flowguide plot rq` (seed Fig. 2 and appendix): trajectories for several R/Q at one
//! horizon, coloured by `|u|^2`, above the cost against R/Q, from a sweep's rows at that
//! horizon (lines; a log axis unless the R/Q grid is linear) or the panels' own runs (points).

use std::path::PathBuf;

use clap::Args;

use super::costs::{cost_series, log_axis, runs_series_of, same_flow};
use super::runs::{bad, drawable, near, panel_runs, trajectory};
use super::Common;
use crate::cli::analyze::read_sweep_rows;
use crate::cli::CliError;
use flowguide_core::analysis::study::{Convention, HORIZON, R_OVER_Q};
use flowguide_plot::figures::panels_and_cost_png;
use flowguide_plot::panels::LineChart;

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct RqArgs {
    #[command(flatten)]
    pub common: Common,
    /// Horizon T_H of every run.
    #[arg(long, default_value_t = 4.0)]
    pub horizon: f64,
    /// R/Q of each panel.
    #[arg(long = "r-over-q", value_delimiter = ',', default_values_t = [2.0, 3.0, 15.0, 25.0, 26.0, 100.0])]
    pub r_over_q: Vec<f64>,
    /// Sweep rows for the cost panel (else the panels' own runs are used).
    #[arg(long)]
    pub sweep: Option<PathBuf>,
    /// The costs drawn: `squared` or `authors` (the seed's code's sums of magnitudes).
    #[arg(long, default_value = "squared")]
    pub metric: Convention,
}

/// The figure's PNG bytes.
pub fn figure(a: &RqArgs) -> Result<Vec<u8>, CliError> {
    let points: Vec<(f64, f64)> = a.r_over_q.iter().map(|&q| (a.horizon, q)).collect();
    let (cfgs, rs, caps) = panel_runs(&a.common, &points, a.metric, |c| {
        format!("R/Q = {}", c.mpc.r_over_q)
    })?;
    let (series, points_only) = match &a.sweep {
        Some(p) => {
            let rows = read_sweep_rows(p)?;
            let s = cost_series(&rows, R_OVER_Q, a.metric, |r| {
                r.param(HORIZON).is_some_and(|h| near(h, a.horizon)) && same_flow(r, &cfgs[0])
            });
            if s[0].points.is_empty() {
                return Err(bad(format!(
                    "{}: no rows at mpc.horizon = {}",
                    p.display(),
                    a.horizon
                )));
            }
            (s, false)
        }
        None => (
            runs_series_of(&cfgs, &rs, a.metric, |c| c.mpc.r_over_q),
            true,
        ),
    };
    let xs: Vec<f64> = series[0].points.iter().map(|p| p.0).collect();
    let cost = LineChart {
        caption: format!("T_H = {}: cost against R/Q (Q = 1)", a.horizon),
        x_desc: "R/Q".into(),
        y_desc: "cost".into(),
        log_x: log_axis(&xs),
        series,
        marks: a.r_over_q.clone(),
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

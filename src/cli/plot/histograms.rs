//! `flowguide plot histograms` (seed Fig. 8 and appendix): a column per R/Q, each with the
//! vehicle's thrust against the flow as fractions of the steps: `|u|` against `|v|`, the
//! heading of `dx/dt` against the flow's (degrees), `u_x` against `v_x` (with the saturated
//! fraction), `u_y` against `v_y`; below them the run's trajectory.

use clap::Args;

use super::runs::{bad, config_for, runs, trajectory};
use super::Common;
use crate::cli::CliError;
use flowguide_config::Config;
use flowguide_core::analysis::histogram::histograms;
use flowguide_plot::figures::{histograms_png, HistogramColumn};
use flowguide_plot::panels::HistogramPanel;

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct HistogramArgs {
    #[command(flatten)]
    pub common: Common,
    #[arg(long, default_value_t = 4.0)]
    pub horizon: f64,
    /// R/Q of each column (the seed's most aggressive case is R/Q = 1).
    #[arg(long = "r-over-q", value_delimiter = ',', default_values_t = [1.0, 2.0, 15.0, 100.0])]
    pub r_over_q: Vec<f64>,
    #[arg(long, default_value_t = 30)]
    pub bins: usize,
}

/// The figure's PNG bytes.
pub fn figure(a: &HistogramArgs) -> Result<Vec<u8>, CliError> {
    if a.bins == 0 || a.bins > 1000 {
        return Err(bad("invalid `--bins`: must be in 1..=1000"));
    }
    let base = a.common.base()?;
    let cfgs: Vec<Config> = a
        .r_over_q
        .iter()
        .map(|&q| config_for(&base, a.horizon, q, None))
        .collect::<Result<_, _>>()?;
    let rs = runs(&cfgs, false);
    let hs: Vec<_> = cfgs
        .iter()
        .zip(&rs)
        .map(|(c, r)| histograms(&r.records, a.bins, c.mpc.umax))
        .collect();
    let columns: Vec<_> = cfgs
        .iter()
        .zip(&rs)
        .zip(&hs)
        .map(|((c, r), h)| {
            let rq = c.mpc.r_over_q;
            let panel = |caption: String, pair, labels| HistogramPanel {
                caption,
                pair,
                labels,
            };
            HistogramColumn {
                histograms: [
                    panel(
                        format!("R/Q = {rq}: |u| against |v|"),
                        &h.speed,
                        ("|u|", "|v|"),
                    ),
                    panel(
                        "heading of dx/dt against the flow's (deg)".into(),
                        &h.heading,
                        ("dx/dt", "v"),
                    ),
                    panel(
                        format!(
                            "u_x against v_x ({:.0}% saturated)",
                            100.0 * h.thrust.saturated_fraction
                        ),
                        &h.east,
                        ("u_x", "v_x"),
                    ),
                    panel("u_y against v_y".into(), &h.north, ("u_y", "v_y")),
                ],
                trajectory: trajectory(c, r, format!("R/Q = {rq}")),
            }
        })
        .collect();
    Ok(histograms_png(&columns)?)
}

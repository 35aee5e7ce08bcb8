//! `flowguide plot frequency` (seed Fig. 6): a run per gyre period `2 pi / omega` (model
//! time), in grey, its settled orbit coloured by `|u|^2` on one scale, captioned with the
//! orbit's period and whether it locks to the gyre's.

use clap::Args;

use super::runs::{bad, config_for, model, runs};
use super::{Common, RunPoint};
use crate::cli::CliError;
use flowguide_config::Config;
use flowguide_core::analysis::orbit::{orbit, OrbitSettings};
use flowguide_core::flow::FlowField;
use flowguide_plot::figures::{frequency_png, OrbitPanel};

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct FrequencyArgs {
    #[command(flatten)]
    pub common: Common,
    #[command(flatten)]
    pub run: RunPoint,
    /// Gyre periods 2 pi / omega of the panels (model time).
    #[arg(long, value_delimiter = ',', default_values_t = [4.0, 6.0, 8.0, 10.0, 12.0, 14.0])]
    pub periods: Vec<f64>,
}

/// The figure's PNG bytes.
pub fn figure(a: &FrequencyArgs) -> Result<Vec<u8>, CliError> {
    let base = a.common.base()?;
    if a.periods.iter().any(|p| !(p.is_finite() && *p > 0.0)) {
        return Err(bad("invalid `--periods`: every period must be > 0"));
    }
    let cfgs: Vec<Config> = a
        .periods
        .iter()
        .map(|&p| {
            config_for(
                &base,
                a.run.horizon,
                a.run.r_over_q,
                Some(2.0 * std::f64::consts::PI / p),
            )
        })
        .collect::<Result<_, _>>()?;
    let rs = runs(&cfgs, false);
    let s = OrbitSettings::default();
    let panels: Vec<OrbitPanel> = cfgs
        .iter()
        .zip(&rs)
        .map(|(c, r)| {
            let omega = model(c).forcing_omega().unwrap_or(0.0);
            let o = orbit(&r.records, c.scenario.goal, Some(omega), &s);
            let period = 2.0 * std::f64::consts::PI / omega;
            OrbitPanel {
                caption: format!(
                    "gyre period {period:.0}: orbit {}",
                    o.period
                        .map(|p| format!("{p:.2} ({})", o.locked.as_deref().unwrap_or("unlocked")))
                        .unwrap_or_else(|| "none".into())
                ),
                domain: model(c).domain(),
                records: &r.records,
                settled_from: r
                    .records
                    .iter()
                    .position(|q| q.t >= o.window_start)
                    .unwrap_or(0),
                goal: c.scenario.goal,
            }
        })
        .collect();
    Ok(frequency_png(&panels)?)
}

//! The runs a figure draws: configs at `(T_H, R/Q[, omega])` over the base config, simulated
//! in parallel without a clock (so a figure depends only on its inputs), and the trajectory
//! panels and line charts made of them.

use rayon::prelude::*;

use super::Common;
use crate::cli::CliError;
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_core::sim::{simulate, Run};
use flowguide_plot::panels::{LineChart, TrajectoryPanel};

/// The config's analytic flow (`load_model_config` refused any other).
pub fn model(c: &Config) -> &flowguide_core::flow::Flow {
    c.flow
        .model()
        .expect("load_model_config refuses a gridded flow")
}

/// Bad input (exit code 2).
pub fn bad(msg: impl Into<String>) -> CliError {
    CliError::Input(msg.into())
}

/// Whether two values are the same grid value (relative `1e-9`).
pub fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// The config with `T_H`, `R/Q` and (optionally) `omega` set, validated.
pub fn config_for(
    base: &Config,
    horizon: f64,
    r_over_q: f64,
    omega: Option<f64>,
) -> Result<Config, CliError> {
    let mut c = base.clone();
    c.mpc.horizon = horizon;
    c.mpc.r_over_q = r_over_q;
    if let Some(w) = omega {
        let kind = c.flow.kind();
        c.flow
            .model_mut()
            .and_then(|f| f.as_double_gyre_mut())
            .ok_or_else(|| {
                CliError::Input(format!(
                    "a gyre frequency needs a double-gyre flow, not `{kind}`"
                ))
            })?
            .omega = w;
    }
    c.validate()?;
    Ok(c)
}

/// Simulates each config in parallel (deterministic: no timing).
pub fn runs(cfgs: &[Config], predictions: bool) -> Vec<Run> {
    cfgs.par_iter()
        .map(|c| {
            simulate(
                model(c),
                &c.mpc,
                &c.scenario,
                &NoClock,
                predictions,
                &mut |_, _| {},
            )
        })
        .collect()
}

/// The trajectory panel of `run` (of `cfg`): the quiver at the run's end.
pub fn trajectory<'a>(
    cfg: &'a Config,
    run: &'a Run,
    caption: String,
) -> TrajectoryPanel<'a, flowguide_core::flow::Flow> {
    TrajectoryPanel {
        caption,
        flow: model(cfg),
        t_flow: run.records.last().map(|r| r.t + cfg.mpc.dt).unwrap_or(0.0),
        records: &run.records,
        start: cfg.scenario.start,
        goal: cfg.scenario.goal,
    }
}

/// Refuses a chart with no finite point as bad input (before anything is drawn).
pub fn drawable(chart: &LineChart) -> Result<(), CliError> {
    if chart.is_drawable() {
        Ok(())
    } else {
        Err(bad("nothing to plot: no finite points"))
    }
}

/// Panel configs, their runs and their captions.
pub type Panels = (Vec<Config>, Vec<Run>, Vec<String>);

/// The runs at `(T_H, R/Q)` points over the base config, and each panel's caption:
/// `label(config): J = ..., approach class`.
pub fn panel_runs(
    common: &Common,
    points: &[(f64, f64)],
    metric: flowguide_core::analysis::study::Convention,
    label: impl Fn(&Config) -> String,
) -> Result<Panels, CliError> {
    let base = common.base()?;
    let cfgs: Vec<Config> = points
        .iter()
        .map(|&(h, q)| config_for(&base, h, q, None))
        .collect::<Result<_, _>>()?;
    let rs = runs(&cfgs, false);
    let caps = cfgs
        .iter()
        .zip(&rs)
        .map(|(c, r)| {
            let f = flowguide_core::analysis::features(
                &r.records,
                c.scenario.goal,
                model(c),
                c.mpc.umax,
            );
            format!(
                "{}: J = {:.2}, {}",
                label(c),
                metric.costs(&r.summary).j_total,
                f.approach.class
            )
        })
        .collect();
    Ok((cfgs, rs, caps))
}

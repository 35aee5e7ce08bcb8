//! `flowguide plot animation` (seed Fig. 1): an animated GIF of a run, a frame every
//! `--every` control steps: the forward (blue) and backward (red) FTLE fields at the frame's
//! time, the last 200 steps of the track coloured by `|u|^2`, the MPC's forecast over its
//! horizon dashed, the vehicle and the goal.

use clap::Args;

use super::runs::{bad, config_for, model, runs};
use super::{Common, RunPoint};
use crate::cli::analyze::{run_series, LcsArgs};
use crate::cli::CliError;
use flowguide_core::flow::FlowField;
use flowguide_plot::figures::{Animation, AnimationFrame};
use flowguide_plot::panels::{energy, max_energy};

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct AnimationArgs {
    #[command(flatten)]
    pub common: Common,
    #[command(flatten)]
    pub run: RunPoint,
    /// Control steps between frames.
    #[arg(long, default_value_t = 10)]
    pub every: usize,
    /// Frame delay (milliseconds).
    #[arg(long = "delay-ms", default_value_t = 120)]
    pub delay_ms: u32,
    #[command(flatten)]
    pub ftle: LcsArgs,
}

/// The figure's GIF bytes.
pub fn figure(a: &AnimationArgs) -> Result<Vec<u8>, CliError> {
    if a.every == 0 {
        return Err(bad("invalid `--every`: must be >= 1"));
    }
    let base = a.common.base()?;
    let cfg = config_for(&base, a.run.horizon, a.run.r_over_q, None)?;
    let run = runs(std::slice::from_ref(&cfg), true).remove(0);
    let series = run_series(&cfg, &run.records, &a.ftle)?;
    let steps: Vec<usize> = (0..run.records.len()).step_by(a.every).collect();
    let emax = max_energy([run.records.as_slice()]);
    let bar = indicatif::ProgressBar::new(steps.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames  eta {eta}")
            .expect("static template"),
    );
    let mut gif = Animation::new(a.delay_ms, steps.len());
    for &m in &steps {
        let now = &run.records[m];
        let k = series[0].nearest(now.t);
        let fields = [series[0].fields[k].clone(), series[1].fields[k].clone()];
        gif.push(&AnimationFrame {
            title: format!(
                "t = {:5.1}   T_H = {}, R/Q = {}   |u|^2 = {:.4}",
                now.t,
                cfg.mpc.horizon,
                cfg.mpc.r_over_q,
                energy(now)
            ),
            domain: model(&cfg).domain(),
            fields: &fields,
            past: &run.records[m.saturating_sub(200)..=m],
            emax,
            predicted: now.predicted.as_deref(),
            now: [now.x, now.y],
            goal: cfg.scenario.goal,
        })?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(gif.encode()?)
}

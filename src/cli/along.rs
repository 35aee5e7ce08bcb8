//! `flowguide ftle-along RUN.json`: forward and backward FTLE sampled along a simulated run,
//! and its crossings of repelling and attracting ridges.
//!
//! The series: fields every `frame_step` from the run's first to its last time, on an
//! `nx x ny` grid, forward over `|T|` and backward over `-|T|`, with their ridges. Output JSON:
//! `{"params", "samples": [{t, x, y, ftle_forward, ftle_backward}], "crossings": [{t, x, y,
//! kind, sigma}]}`.

use std::path::PathBuf;

use clap::Args;

use super::output::write_atomic;
use super::CliError;
use flowguide_config::FlowSpec;
use flowguide_core::frames::ModelFrame;
use flowguide_core::lcs::along::crossings;
use flowguide_core::lcs::ftle::DEFAULT_STEP;
use flowguide_core::lcs::ridges::RidgeSettings;

/// Arguments of `flowguide ftle-along`.
#[derive(Debug, Clone, Args)]
pub struct AlongArgs {
    /// A run document written by `flowguide simulate --out`.
    pub run: PathBuf,
    /// FTLE integration time |T| (both directions are computed).
    #[arg(long, default_value_t = 15.0)]
    pub duration: f64,
    /// Grid nodes in x.
    #[arg(long, default_value_t = 401)]
    pub nx: usize,
    /// Grid nodes in y.
    #[arg(long, default_value_t = 201)]
    pub ny: usize,
    /// Time between FTLE frames.
    #[arg(long = "frame-step", default_value_t = 0.5)]
    pub frame_step: f64,
    /// RK4 step of the drifters.
    #[arg(long, default_value_t = DEFAULT_STEP)]
    pub step: f64,
    /// Output JSON.
    #[arg(long)]
    pub out: PathBuf,
}

fn bad(msg: String) -> CliError {
    CliError::Input(msg)
}

/// Runs `flowguide ftle-along`.
pub fn run(a: &AlongArgs) -> Result<(), CliError> {
    let text = std::fs::read_to_string(&a.run).map_err(|source| CliError::Io {
        context: format!("cannot read run {}", a.run.display()),
        source,
    })?;
    let doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| bad(format!("{} is not JSON: {e}", a.run.display())))?;
    let spec: FlowSpec = serde_json::from_value(doc["params"]["flow"].clone())
        .map_err(|e| bad(format!("{}: `params.flow`: {e}", a.run.display())))?;
    spec.validate()?;
    let frames: ModelFrame = match doc["params"].get("frames") {
        Some(f) => serde_json::from_value(f.clone())
            .map_err(|e| bad(format!("{}: `params.frames`: {e}", a.run.display())))?,
        None => ModelFrame::default(),
    };
    let flow = spec
        .load(&frames, frames.epoch)
        .map_err(flowguide_config::ConfigError::from)?
        .flow;
    let records = doc["trajectory"]
        .as_array()
        .ok_or_else(|| bad(format!("{}: no `trajectory` list", a.run.display())))?;
    let mut traj = Vec::with_capacity(records.len());
    for (m, r) in records.iter().enumerate() {
        let get = |k: &str| {
            r[k].as_f64().filter(|v| v.is_finite()).ok_or_else(|| {
                bad(format!(
                    "{}: `trajectory[{m}].{k}` is not a finite number",
                    a.run.display()
                ))
            })
        };
        traj.push((get("t")?, get("x")?, get("y")?));
    }
    if traj.len() < 2 {
        return Err(bad(format!(
            "{}: the trajectory needs at least 2 points",
            a.run.display()
        )));
    }
    let lcs = super::analyze::LcsArgs {
        ftle_duration: a.duration,
        nx: a.nx,
        ny: a.ny,
        frame_step: a.frame_step,
        measure: flowguide_core::lcs::ftle::Measure::Exponent,
        ridges: super::analyze::RidgeChoice::Crest,
        ridge_fraction: RidgeSettings::default().sigma_fraction,
        contour_level: flowguide_core::lcs::ridges::SEED_CONTOUR_LEVEL,
    };
    let span = (traj[0].0, traj[traj.len() - 1].0);
    let series = super::analyze::series_over(&flow, span, &lcs, a.step)?;
    let frames = series[0].fields.len();
    let settings = RidgeSettings::default();
    let (fwd, bwd) = (&series[0], &series[1]);
    let samples: Vec<serde_json::Value> = traj
        .iter()
        .map(|&(t, x, y)| {
            serde_json::json!({"t": t, "x": x, "y": y,
                "ftle_forward": fwd.sample(x, y, t), "ftle_backward": bwd.sample(x, y, t)})
        })
        .collect();
    let mut all = crossings(&traj, fwd, "repelling");
    all.extend(crossings(&traj, bwd, "attracting"));
    all.sort_by(|p, q| p.t.total_cmp(&q.t));
    let out = serde_json::json!({
        "params": {"run": a.run.display().to_string(), "duration": a.duration, "nx": a.nx, "ny": a.ny,
                   "frame_step": a.frame_step, "step": a.step, "frames": frames, "ridges": settings},
        "samples": samples,
        "crossings": all,
    });
    let bytes = serde_json::to_vec_pretty(&out).map_err(|e| CliError::Other(e.to_string()))?;
    write_atomic(&a.out, &bytes)?;
    let rep = all.iter().filter(|c| c.kind == "repelling").count();
    println!(
        "{} samples, {} ridge crossings ({} repelling, {} attracting) -> {}",
        traj.len(),
        all.len(),
        rep,
        all.len() - rep,
        a.out.display()
    );
    Ok(())
}

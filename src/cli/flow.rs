//! `flowguide flow`: gridded currents.
//!
//! - `export`: any flow (the double gyre, a gridded file) sampled on a regular grid and time
//!   span, written as a CF NetCDF file (`u` / `v` in m/s over projected metres or lat/lon);
//! - `synth`: the synthetic Gulf-like ocean in HYCOM's layout (not real data);
//! - `info`: what flowguide finds in a file (variables, axes, times, land), as JSON.
//!
//! Grid and times are model units; the file's axes are converted by `[frames]`.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::CliError;
use flowguide_core::flow::gridded::Axis;
use flowguide_core::flow::{FlowField, Vec2};
use flowguide_core::frames::UtcTime;
use flowguide_netcdf::read::Coords;
use flowguide_netcdf::synth::{self, SynthSpec};
use flowguide_netcdf::write::{export, ExportGrid};

/// The `flow` subcommands.
#[derive(Debug, Subcommand)]
pub enum FlowCmd {
    /// Write a flow on a grid and time span to a CF NetCDF file.
    Export(ExportArgs),
    /// Write the synthetic Gulf-like ocean (HYCOM layout; synthetic, not real data).
    Synth(SynthArgs),
    /// Describe a gridded file as flowguide reads it (JSON on stdout).
    Info(InfoArgs),
}

/// Arguments of `flowguide flow export`.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct ExportArgs {
    /// TOML config: its `[flow]` and `[frames]`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub flow: super::FlowArgs,
    /// Grid x range X0,X1 (model length; default the flow's domain).
    #[arg(long = "x-range", value_parser = super::parse_point, allow_hyphen_values = true)]
    pub x_range: Option<Vec2>,
    /// Grid y range Y0,Y1.
    #[arg(long = "y-range", value_parser = super::parse_point, allow_hyphen_values = true)]
    pub y_range: Option<Vec2>,
    /// Node spacing (model length; default: a file's own nodes, else 0.02).
    #[arg(long)]
    pub spacing: Option<f64>,
    /// Time range T0,T1 (model time; default 0,15 for an analytic flow, the file's span).
    #[arg(long = "t-range", value_parser = super::parse_point, allow_hyphen_values = true)]
    pub t_range: Option<Vec2>,
    /// Time between frames (model time; default: a file's own frames, else 0.1).
    #[arg(long = "t-step")]
    pub t_step: Option<f64>,
    /// Axes in degrees of longitude / latitude (through `[frames]`) instead of metres.
    #[arg(long)]
    pub latlon: bool,
    /// float64 values (default float32).
    #[arg(long)]
    pub double: bool,
    /// The NetCDF file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `flowguide flow synth`.
#[derive(Debug, Clone, Args)]
pub struct SynthArgs {
    /// Longitude nodes.
    #[arg(long, default_value_t = 216)]
    pub nx: usize,
    /// Latitude nodes.
    #[arg(long, default_value_t = 157)]
    pub ny: usize,
    /// Time frames.
    #[arg(long, default_value_t = 120)]
    pub frames: usize,
    /// Hours between frames.
    #[arg(long = "hours-per-frame", default_value_t = 1.0)]
    pub hours_per_frame: f64,
    /// Depth levels (m), comma-separated.
    #[arg(long, default_value = "0,10", value_delimiter = ',')]
    pub depths: Vec<f64>,
    /// The first frame's time (UTC).
    #[arg(long, default_value = "2024-01-01T00:00:00Z")]
    pub start: UtcTime,
    /// The NetCDF file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `flowguide flow info`.
#[derive(Debug, Clone, Args)]
pub struct InfoArgs {
    /// TOML config: its `[flow]` and `[frames]`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub flow: super::FlowArgs,
}

/// Runs a `flow` subcommand.
pub fn run(cmd: &FlowCmd) -> Result<(), CliError> {
    match cmd {
        FlowCmd::Export(a) => run_export(a),
        FlowCmd::Synth(a) => run_synth(a),
        FlowCmd::Info(a) => run_info(a),
    }
}

fn bar(n: usize, what: &str) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(n as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what}  eta {{eta}}"
        ))
        .expect("static template"),
    );
    b
}

/// The axis `start..=end` with spacing `step` (the end rounded to whole steps).
fn axis(name: &str, (start, end): (f64, f64), step: f64) -> Result<Axis, CliError> {
    if !(step.is_finite() && step > 0.0 && start.is_finite() && end.is_finite() && end > start) {
        return Err(CliError::Input(format!(
            "invalid `{name}`: needs a positive spacing and an increasing range, got {start}..{end} by {step}"
        )));
    }
    let len = ((end - start) / step).round() as usize + 1;
    if !(4..=100_000).contains(&len) {
        return Err(CliError::Input(format!(
            "invalid `{name}`: {len} nodes (4..=100000)"
        )));
    }
    Ok(Axis { start, step, len })
}

fn run_export(a: &ExportArgs) -> Result<(), CliError> {
    let (cfg, loaded) = a.flow.load(a.config.as_deref())?;
    let epoch = loaded
        .epoch
        .unwrap_or(UtcTime::parse("2000-01-01").expect("static date"));
    let mut flow = loaded.flow;
    let d = flow.domain();
    let own = flow.as_gridded().map(|g| {
        let l = g.layout();
        (l.x, l.y, l.t)
    });
    let xr = a.x_range.map_or((d.x_min, d.x_max), |r| (r[0], r[1]));
    let yr = a.y_range.map_or((d.y_min, d.y_max), |r| (r[0], r[1]));
    // A file's own nodes and frames unless a grid or span is asked for.
    let (x, y) = match own {
        Some((x, y, _)) if a.spacing.is_none() && a.x_range.is_none() && a.y_range.is_none() => {
            (x, y)
        }
        _ => {
            let h = a.spacing.unwrap_or(0.02);
            (axis("--x-range", xr, h)?, axis("--y-range", yr, h)?)
        }
    };
    let t = match own {
        Some((_, _, t)) if a.t_range.is_none() && a.t_step.is_none() => t,
        _ => {
            let span = own.map_or((0.0, 15.0), |(_, _, t)| (t.start, t.end()));
            let step = a.t_step.unwrap_or(own.map_or(0.1, |(_, _, t)| t.step));
            axis("--t-range", a.t_range.map_or(span, |r| (r[0], r[1])), step)?
        }
    };
    let grid = ExportGrid {
        x,
        y,
        t,
        coords: if a.latlon {
            Coords::LatLon
        } else {
            Coords::Projected
        },
        double: a.double,
    };
    let title = match &loaded.file {
        Some(info) => format!("flowguide export of {}", info.path),
        None => format!("flowguide export of the {} flow (analytic)", flow.kind()),
    };
    let b = bar(grid.t.len, "frames");
    let tmp = a.out.with_extension("nc.partial");
    let missing = export(
        &mut flow,
        &grid,
        &cfg.frames,
        epoch,
        &title,
        &tmp,
        &mut |k| b.set_position(k as u64 + 1),
    )
    .map_err(|e| CliError::Other(e.to_string()))?;
    std::fs::rename(&tmp, &a.out).map_err(|source| CliError::Io {
        context: format!("cannot write {}", a.out.display()),
        source,
    })?;
    b.finish_and_clear();
    println!(
        "wrote {} ({} x {} x {} frames, {} node values without data)",
        a.out.display(),
        grid.x.len,
        grid.y.len,
        grid.t.len,
        missing
    );
    Ok(())
}

fn run_synth(a: &SynthArgs) -> Result<(), CliError> {
    if a.nx < 4 || a.ny < 4 || a.frames < 4 || a.nx * a.ny > 50_000_000 {
        return Err(CliError::Input(
            "invalid `--nx` / `--ny` / `--frames`: at least 4 each".into(),
        ));
    }
    if !(a.hours_per_frame.is_finite() && a.hours_per_frame > 0.0) || a.depths.is_empty() {
        return Err(CliError::Input(
            "invalid `--hours-per-frame` / `--depths`".into(),
        ));
    }
    let spec = SynthSpec {
        nx: a.nx,
        ny: a.ny,
        frames: a.frames,
        hours_per_frame: a.hours_per_frame,
        depths: a.depths.clone(),
        start: a.start,
    };
    let b = bar(a.frames, "frames");
    let tmp = a.out.with_extension("nc.partial");
    let bytes = synth::write(&spec, &tmp, &mut |k| b.set_position(k as u64 + 1))
        .map_err(|e| CliError::Other(e.to_string()))?;
    std::fs::rename(&tmp, &a.out).map_err(|source| CliError::Io {
        context: format!("cannot write {}", a.out.display()),
        source,
    })?;
    b.finish_and_clear();
    println!(
        "wrote {} (SYNTHETIC ocean, HYCOM layout: {} x {} x {} frames x {} levels, {:.1} MB)",
        a.out.display(),
        a.nx,
        a.ny,
        a.frames,
        a.depths.len(),
        bytes as f64 / 1e6
    );
    Ok(())
}

fn run_info(a: &InfoArgs) -> Result<(), CliError> {
    let (cfg, loaded) = a.flow.load(a.config.as_deref())?;
    let Some(g) = loaded.flow.as_gridded() else {
        return Err(CliError::Input(format!(
            "`flow.kind` is `{}`, not a gridded file",
            cfg.flow.kind()
        )));
    };
    let l = g.layout();
    let doc = serde_json::json!({
        "file": loaded.file,
        "epoch": loaded.epoch,
        "model": {"x": l.x, "y": l.y, "time": l.t, "domain": loaded.flow.domain()},
        "keep_out": g.keep_out_settings(),
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&doc).map_err(|e| CliError::Other(e.to_string()))?
    );
    Ok(())
}

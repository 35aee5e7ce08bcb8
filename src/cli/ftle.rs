//! `flowguide ftle`: FTLE fields of the double gyre to `.npy` (and a PNG).
//!
//! Output shape (little-endian float64, C order, row `j` = `y_j`): `(ny, nx)`; with `--both`
//! `(2, ny, nx)` = [forward (repelling), backward (attracting)]; with `--frames K` a leading
//! axis `K` (frame `k` starts at `t0 + k * frame_step`).

use std::path::PathBuf;

use clap::Args;

use super::output::write_atomic;
use super::CliError;
use flowguide_core::flow::{FlowField, Vec2};
use flowguide_core::lcs::ftle::{ftle, ftle_aux, validate_times, FtleField, Grid, DEFAULT_STEP};
use flowguide_core::lcs::ridges::{extract, Ridge, RidgeSettings};
use flowguide_plot::draw as plot;

/// Arguments of `flowguide ftle`.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct FtleArgs {
    /// TOML config; only its `[flow]` section is used.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start time t0 (model time).
    #[arg(long)]
    pub t0: f64,
    /// Integration time T (negative: backward FTLE).
    #[arg(long)]
    pub duration: f64,
    /// Compute both directions: forward over |T| and backward over -|T|.
    #[arg(long)]
    pub both: bool,
    /// Nodes in x.
    #[arg(long, default_value_t = 1001)]
    pub nx: usize,
    /// Nodes in y.
    #[arg(long, default_value_t = 501)]
    pub ny: usize,
    /// Grid x range X0,X1 (default: the domain).
    #[arg(long = "x-range", value_parser = super::parse_point, allow_hyphen_values = true)]
    pub x_range: Option<Vec2>,
    /// Grid y range Y0,Y1 (default: the domain).
    #[arg(long = "y-range", value_parser = super::parse_point, allow_hyphen_values = true)]
    pub y_range: Option<Vec2>,
    /// Flow-map gradient from an auxiliary stencil of this half-width around each node
    /// (four extra drifters per node; for coarse grids) instead of grid differences.
    #[arg(long = "aux-delta")]
    pub aux_delta: Option<f64>,
    /// RK4 step of the drifters (model time).
    #[arg(long, default_value_t = DEFAULT_STEP)]
    pub step: f64,
    #[command(flatten)]
    pub flow: super::FlowArgs,
    /// Number of frames (start times t0, t0 + frame_step, ...).
    #[arg(long)]
    pub frames: Option<usize>,
    /// Time between frames.
    #[arg(long = "frame-step", default_value_t = 0.1)]
    pub frame_step: f64,
    /// Build the frames by flow-map composition: `slide` (the default when the flag is given
    /// bare) or `doubling` (needs |T| a whole number of frame steps). Both need the whole
    /// domain; docs/ftle.md gives their speed and errors against direct fields.
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "slide")]
    pub compose: Option<ComposeScheme>,
    /// `--compose slide`: integrate every this many frames directly (the rest are slid from
    /// the nearest such frame; fewer slides, smaller error, more time). Default 50.
    #[arg(long = "anchor-every")]
    pub anchor_every: Option<usize>,
    /// `--compose slide` error control: integrate a node directly, not slid, where the
    /// interpolation error estimate exceeds this (model length), or `off` (faster, errors of
    /// several percent on the ridges). Default 1e-4.
    #[arg(long = "slide-tol", value_parser = parse_tol)]
    pub slide_tol: Option<Tol>,
    /// Write the first frame's ridges (repelling from the forward field, attracting from the
    /// backward one) to this JSON file.
    #[arg(long)]
    pub ridges: Option<PathBuf>,
    /// Draw the (first frame's) field to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// The `.npy` output.
    #[arg(long)]
    pub out: PathBuf,
}

/// A `--slide-tol` value: a tolerance, or `off` (`None`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tol(pub Option<f64>);

fn parse_tol(s: &str) -> Result<Tol, String> {
    if s == "off" {
        return Ok(Tol(None));
    }
    s.parse::<f64>()
        .map(|v| Tol(Some(v)))
        .map_err(|e| format!("expected a tolerance or `off`, got `{s}`: {e}"))
}

/// The composition schemes of `--compose`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ComposeScheme {
    Slide,
    Doubling,
}

/// Runs `flowguide ftle`.
pub fn run(a: &FtleArgs) -> Result<(), CliError> {
    let (_, loaded) = a.flow.load(a.config.as_deref())?;
    let flow = loaded.flow;
    let domain = flow.domain();
    let mut grid = Grid::over(domain, a.nx, a.ny);
    if let Some([x0, x1]) = a.x_range {
        grid.x_min = x0;
        grid.x_max = x1;
    }
    if let Some([y0, y1]) = a.y_range {
        grid.y_min = y0;
        grid.y_max = y1;
    }
    grid.validate(&domain)?;
    validate_times(a.t0, a.duration, a.step)?;
    if let Some((start, end)) = flow.data_span() {
        let last = a.t0 + a.frames.unwrap_or(1).saturating_sub(1) as f64 * a.frame_step;
        let reach = if a.both { a.duration.abs() } else { a.duration };
        let ends = [
            a.t0,
            last,
            a.t0 + reach,
            last + reach,
            a.t0 - reach.abs() * a.both as u8 as f64,
        ];
        let lo = ends.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ends.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if lo < start || hi > end {
            return Err(CliError::Input(format!(
                "invalid `ftle.t0`: the drifters need model times {lo}..{hi}, outside the data of {} ({start}..{end})",
                flow.as_gridded().map_or("the flow", |g| g.layout().name.as_str())
            )));
        }
        if a.compose.is_some() {
            return Err(CliError::Input(
                "invalid `--compose`: not for a gridded current (its drifters leave the grid)"
                    .into(),
            ));
        }
    }
    if let Some(delta) = a.aux_delta {
        flowguide_core::validate::check_min("ftle.aux_delta", delta, 0.0, true)?;
        if delta > 0.5 * grid.dx().min(grid.dy()) {
            return Err(CliError::Input(format!(
                "invalid `ftle.aux_delta`: must be at most half the grid spacing, got {delta}"
            )));
        }
    }
    let frames = a.frames.unwrap_or(1);
    if frames == 0 || frames > 100_000 {
        return Err(CliError::Input(
            "invalid `--frames`: must be in 1..=100000".into(),
        ));
    }
    if a.frames.is_some() {
        flowguide_core::validate::check_min(
            "ftle.frame_step",
            a.frame_step,
            f64::NEG_INFINITY,
            false,
        )?;
    }
    let durations: Vec<f64> = if a.both {
        vec![a.duration.abs(), -a.duration.abs()]
    } else {
        vec![a.duration]
    };
    tracing::info!(
        nx = grid.nx,
        ny = grid.ny,
        t0 = a.t0,
        duration = a.duration,
        frames,
        "ftle"
    );
    let bar = indicatif::ProgressBar::new((frames * durations.len()) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} fields  {per_sec}  eta {eta}",
        )
        .expect("static template"),
    );
    if frames == 1 && durations.len() == 1 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let mut data = Vec::with_capacity(frames * durations.len() * grid.nx * grid.ny);
    let mut first: Vec<FtleField> = Vec::new();
    if a.compose != Some(ComposeScheme::Slide)
        && (a.anchor_every.is_some() || a.slide_tol.is_some())
    {
        return Err(CliError::Input(
            "invalid `--anchor-every` / `--slide-tol`: only with `--compose slide`".into(),
        ));
    }
    if let Some(which) = a.compose {
        let scheme = match which {
            ComposeScheme::Slide => flowguide_core::lcs::compose::Scheme::Slide(
                flowguide_core::lcs::compose::SlideSettings {
                    anchor_every: a
                        .anchor_every
                        .unwrap_or(flowguide_core::lcs::compose::DEFAULT_ANCHOR_EVERY),
                    tol: a
                        .slide_tol
                        .map_or(Some(flowguide_core::lcs::compose::DEFAULT_SLIDE_TOL), |t| {
                            t.0
                        }),
                },
            ),
            ComposeScheme::Doubling => flowguide_core::lcs::compose::Scheme::Doubling,
        };
        if a.aux_delta.is_some() {
            return Err(CliError::Input(
                "invalid `--compose`: not with --aux-delta".into(),
            ));
        }
        for &d in &durations {
            flowguide_core::lcs::compose::validate_scheme(&flow, &grid, d, a.frame_step, scheme)?;
        }
        // Progress in units of work (short maps, doublings, windows), per duration.
        bar.set_length(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} composition steps (maps or frames)  eta {eta}",
            )
            .expect("static template"),
        );
        // Frames arrive in any order; each lands at its place in the output array.
        let cells = grid.nx * grid.ny;
        let nd = durations.len();
        data.resize(frames * nd * cells, f64::NAN);
        for (di, &d) in durations.iter().enumerate() {
            let offset = bar.length().unwrap_or(0);
            let mut seen_total = false;
            let spec = flowguide_core::lcs::compose::SeriesSpec {
                t0: a.t0,
                frames,
                frame_step: a.frame_step,
                duration: d,
                step: a.step,
            };
            let mut frame0 = None;
            let redone = flowguide_core::lcs::compose::composed(
                &flow,
                &grid,
                &spec,
                scheme,
                &mut |done, total| {
                    if !seen_total {
                        bar.inc_length(total as u64);
                        seen_total = true;
                    }
                    bar.set_position(offset + done as u64);
                },
                &mut |k, f| {
                    let at = (k * nd + di) * cells;
                    data[at..at + cells].copy_from_slice(&f.sigma);
                    if k == 0 {
                        frame0 = Some(f);
                    }
                },
            );
            tracing::info!(duration = d, redone, "composed series");
            first.push(frame0.expect("frame 0 is emitted"));
        }
    } else {
        for k in 0..frames {
            let t0 = a.t0 + k as f64 * a.frame_step;
            for &d in &durations {
                let f = match a.aux_delta {
                    Some(delta) => ftle_aux(&flow, &grid, t0, d, a.step, delta),
                    None => ftle(&flow, &grid, t0, d, a.step),
                };
                data.extend_from_slice(&f.sigma);
                if k == 0 {
                    first.push(f);
                }
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    let mut shape = Vec::new();
    if a.frames.is_some() {
        shape.push(frames);
    }
    if a.both {
        shape.push(2);
    }
    shape.extend([grid.ny, grid.nx]);
    write_atomic(&a.out, &flowguide_io::npy::npy_bytes(&shape, &data))?;
    let settings = RidgeSettings::default();
    let ridges: Vec<Vec<Ridge>> = if a.ridges.is_some() {
        first.iter().map(|f| extract(f, &settings)).collect()
    } else {
        Vec::new()
    };
    if let Some(path) = &a.ridges {
        let mut doc = serde_json::Map::new();
        doc.insert("t0".into(), serde_json::json!(a.t0));
        doc.insert(
            "settings".into(),
            serde_json::to_value(settings).expect("plain struct"),
        );
        for (f, r) in first.iter().zip(&ridges) {
            let key = if f.duration > 0.0 {
                "repelling"
            } else {
                "attracting"
            };
            doc.insert(
                key.into(),
                serde_json::json!({ "duration": f.duration, "ridges": r }),
            );
        }
        let bytes = serde_json::to_vec_pretty(&doc).map_err(|e| CliError::Other(e.to_string()))?;
        write_atomic(path, &bytes)?;
    }
    if let Some(path) = &a.plot {
        let png = plot::ftle_png(&first, &ridges, a.t0)?;
        write_atomic(path, &png)?;
    }
    let maxes: Vec<String> = first.iter().map(|f| format!("{:.4}", f.max())).collect();
    println!(
        "wrote {} (shape {:?}); max sigma at t0 = {}: {}",
        a.out.display(),
        shape,
        a.t0,
        maxes.join(" / ")
    );
    Ok(())
}

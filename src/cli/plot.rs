//! `flowguide plot FIGURE`: the seed paper's figures as PNG (and one animated GIF), each
//! from one command. Runs are simulated here (with `NoClock`, so a figure depends only on
//! its inputs); sweep panels read a `flowguide sweep` file.
//!
//! | figure | seed | what it shows |
//! |---|---|---|
//! | `rq` | Fig. 3, appendix | trajectories for several R/Q at one horizon, coloured by `|u|^2`; cost against R/Q (linear axis on a linear grid) |
//! | `horizon` | Fig. 4 | trajectories for several horizons at one R/Q; cost against T_H |
//! | `ridge` | Fig. 5 | the energy spike at a repelling-ridge crossing, with the prediction bundle |
//! | `orbit` | Fig. 6 | the settled orbit and the amplitude spectrum of `|u|^2` |
//! | `frequency` | Fig. 7 | settled orbits at several gyre frequencies |
//! | `pareto` | Fig. 8 | energy against state error per horizon (a panel per other swept value), fronts, break points, ringed runs |
//! | `histograms` | Fig. 9, appendix | `|u|` vs `|v|`, headings, `u_x` vs `v_x`, `u_y` vs `v_y` |
//! | `animation` | Fig. 1 | GIF: the run over the moving FTLE field with the predicted horizon |
//!
//! Axes are model units (x east, y north); trajectories are coloured by `|u|^2`; costs and
//! fronts are in the `--metric` convention (`squared`, or the seed's code's `authors` sums).

use std::path::PathBuf;

use clap::{Args, Subcommand};
use plotters::prelude::*;
use rayon::prelude::*;

use super::analyze::{lcs_report, read_sweep_rows, run_series, LcsArgs};
use super::output::write_atomic;
use super::CliError;
use flowguide_config::Config;
use flowguide_core::analysis::histogram::{histograms, Pair};
use flowguide_core::analysis::orbit::{amplitude_spectrum, orbit, OrbitSettings};
use flowguide_core::analysis::pareto::{front, knee, KneeAxes};
use flowguide_core::analysis::row::{ParamValue, Row};
use flowguide_core::analysis::study::{points_of, Convention};
use flowguide_core::analysis::study::{HORIZON, R_OVER_Q};
use flowguide_core::flow::FlowField;
use flowguide_core::mpc::NoClock;
use flowguide_core::sim::{simulate, Run, StepRecord};
use flowguide_plot::draw::{
    colour_bar, draw_err, encode_png, energy_path, ftle_background, quiver, viridis, ModelChart,
};

/// `flowguide plot`.
#[derive(Debug, Clone, Args)]
pub struct PlotCmd {
    #[command(subcommand)]
    pub figure: Figure,
}

/// The figures.
#[derive(Debug, Clone, Subcommand)]
pub enum Figure {
    /// Trajectories for several R/Q at one horizon, and cost against R/Q (seed Fig. 3).
    Rq(RqArgs),
    /// Trajectories for several horizons at one R/Q, and cost against T_H (seed Fig. 4).
    Horizon(HorizonArgs),
    /// The energy spike at a repelling FTLE ridge, with the prediction bundle (seed Fig. 5).
    Ridge(RidgeArgs),
    /// The settled orbit and the spectrum of the instantaneous energy (seed Fig. 6).
    Orbit(OrbitArgs),
    /// Settled orbits at several gyre frequencies (seed Fig. 7).
    Frequency(FrequencyArgs),
    /// Energy against state error from a sweep, fronts and break points (seed Fig. 8).
    Pareto(ParetoArgs),
    /// Thrust against flow: magnitudes, headings, components (seed Fig. 9 and appendix).
    Histograms(HistogramArgs),
    /// An animated GIF of a run over the moving FTLE field (seed Fig. 1).
    Animation(AnimationArgs),
}

/// The base config and the output file.
#[derive(Debug, Clone, Args)]
pub struct Common {
    /// TOML config (defaults: the paper's).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start every MPC solve cold (no warm start from the last plan).
    #[arg(long = "no-warm-start")]
    pub no_warm_start: bool,
    /// Output image.
    #[arg(long)]
    pub out: PathBuf,
}

impl Common {
    /// The base config of the figure's runs.
    fn base(&self) -> Result<Config, CliError> {
        let mut c = super::load_model_config(self.config.as_deref())?;
        if self.no_warm_start {
            c.mpc.warm_start = false;
        }
        Ok(c)
    }
}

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

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct OrbitArgs {
    #[command(flatten)]
    pub common: Common,
    #[arg(long, default_value_t = 4.0)]
    pub horizon: f64,
    #[arg(long = "r-over-q", default_value_t = 2.0)]
    pub r_over_q: f64,
}

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct FrequencyArgs {
    #[command(flatten)]
    pub common: Common,
    #[arg(long, default_value_t = 4.0)]
    pub horizon: f64,
    #[arg(long = "r-over-q", default_value_t = 2.0)]
    pub r_over_q: f64,
    /// Gyre periods 2 pi / omega of the panels (model time).
    #[arg(long, value_delimiter = ',', default_values_t = [4.0, 6.0, 8.0, 10.0, 12.0, 14.0])]
    pub periods: Vec<f64>,
}

#[derive(Debug, Clone, Args)]
pub struct ParetoArgs {
    /// Sweep rows (JSON lines).
    pub sweep: PathBuf,
    /// Only these horizons (default: every horizon of the sweep).
    #[arg(long, value_delimiter = ',')]
    pub horizons: Vec<f64>,
    /// Runs to ring, as T_H:R/Q (the row of that horizon with the nearest R/Q), e.g.
    /// `2:1.905,2:14.45,2:75.86` (the seed's Fig. 8).
    #[arg(long, value_delimiter = ',', value_parser = parse_pair)]
    pub highlight: Vec<(f64, f64)>,
    /// The sums on the axes: `squared` (log energy) or `authors` (linear, as the seed's Fig. 8).
    #[arg(long, default_value = "squared")]
    pub metric: Convention,
    /// Output image.
    #[arg(long)]
    pub out: PathBuf,
}

/// `A:B` as two finite numbers.
fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    let (x, y) = s
        .split_once(':')
        .ok_or_else(|| format!("expected T_H:R/Q, got `{s}`"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|f| f.is_finite())
            .ok_or_else(|| format!("`{v}` is not a finite number"))
    };
    Ok((num(x)?, num(y)?))
}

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

#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct AnimationArgs {
    #[command(flatten)]
    pub common: Common,
    #[arg(long, default_value_t = 4.0)]
    pub horizon: f64,
    #[arg(long = "r-over-q", default_value_t = 2.0)]
    pub r_over_q: f64,
    /// Control steps between frames.
    #[arg(long, default_value_t = 10)]
    pub every: usize,
    /// Frame delay (milliseconds).
    #[arg(long = "delay-ms", default_value_t = 120)]
    pub delay_ms: u32,
    #[command(flatten)]
    pub ftle: LcsArgs,
}

/// The config's analytic flow (`load_model_config` refused any other).
fn model(c: &Config) -> &flowguide_core::flow::Flow {
    c.flow
        .model()
        .expect("load_model_config refuses a gridded flow")
}

fn bad(msg: impl Into<String>) -> CliError {
    CliError::Input(msg.into())
}

/// The config with `T_H`, `R/Q` and (optionally) `omega` set, validated.
fn config_for(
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
fn runs(cfgs: &[Config], predictions: bool) -> Vec<Run> {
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

fn energy(r: &StepRecord) -> f64 {
    r.ux * r.ux + r.uy * r.uy
}

fn max_energy(runs: &[Run]) -> f64 {
    runs.iter()
        .flat_map(|r| r.records.iter().map(energy))
        .fold(0.0f64, f64::max)
        .max(1e-12)
}

/// A chart over the model domain with axes.
fn domain_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<ModelChart<'a, 'a, DB>, CliError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 15))
        .margin(6)
        .x_label_area_size(25)
        .y_label_area_size(35)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 11))
        .x_labels(5)
        .y_labels(3)
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

/// A trajectory panel: quiver at the final time, path coloured by energy, start and goal.
fn trajectory_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    cfg: &Config,
    run: &Run,
    emax: f64,
    caption: &str,
) -> Result<(), CliError> {
    let d = model(cfg).domain();
    let mut chart = domain_chart(area, caption, (d.x_min, d.x_max), (d.y_min, d.y_max))?;
    let t_end = run.records.last().map(|r| r.t + cfg.mpc.dt).unwrap_or(0.0);
    quiver(&mut chart, model(cfg), t_end, 24)?;
    energy_path(&mut chart, &run.records, emax, 2)?;
    let (s, g) = (cfg.scenario.start, cfg.scenario.goal);
    chart
        .draw_series([Circle::new((s[0], s[1]), 4, BLACK.filled())])
        .map_err(draw_err)?;
    chart
        .draw_series([Cross::new((g[0], g[1]), 6, RED.stroke_width(2))])
        .map_err(draw_err)?;
    Ok(())
}

/// A line series: label, colour, points.
type Series = (String, RGBColor, Vec<(f64, f64)>);

/// A line chart; with `log_x` the x values are plotted as log10 and labelled as values.
#[allow(clippy::too_many_arguments)]
fn line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    log_x: bool,
    series: &[Series],
    marks: &[f64],
    points_only: bool,
) -> Result<(), CliError> {
    let tx = |x: f64| if log_x { x.max(1e-300).log10() } else { x };
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.2.iter().map(|&(x, y)| (tx(x), y)))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    if pts.is_empty() {
        return Err(bad("nothing to plot: no finite points"));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let padx = ((x1 - x0) * 0.03).max(1e-6);
    let pady = ((y1 - y0) * 0.05).max(1e-6);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d((x0 - padx)..(x1 + padx), (y0 - pady).min(0.0)..(y1 + pady))
        .map_err(draw_err)?;
    let fmt = move |v: &f64| {
        if log_x {
            let x = 10f64.powf(*v);
            if x >= 1.0 {
                format!("{x:.0}")
            } else {
                format!("{x:.2}")
            }
        } else {
            format!("{v:.1}")
        }
    };
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 12))
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&fmt)
        .draw()
        .map_err(draw_err)?;
    for &m in marks {
        let x = tx(m);
        chart
            .draw_series(DashedLineSeries::new(
                [(x, (y0 - pady).min(0.0)), (x, y1 + pady)],
                4,
                4,
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(draw_err)?;
    }
    for (label, colour, p) in series {
        let c = *colour;
        let p: Vec<(f64, f64)> = p.iter().map(|&(x, y)| (tx(x), y)).collect();
        if points_only {
            chart
                .draw_series(p.iter().map(|&q| Circle::new(q, 3, c.filled())))
                .map_err(draw_err)?
                .label(label.as_str())
                .legend(move |(x, y)| Circle::new((x + 8, y), 3, c.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(p.clone(), c.stroke_width(2)))
                .map_err(draw_err)?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// Renders `draw` into a `w x h` RGB buffer and encodes it as PNG.
fn png(
    w: u32,
    h: u32,
    draw: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<(), CliError>,
) -> Result<Vec<u8>, CliError> {
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        flowguide_plot::register_fonts();
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    Ok(encode_png(&buf, w, h)?)
}

const J_COLOURS: [RGBColor; 3] = [
    RGBColor(20, 20, 20),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
];

/// `J`, `J_e`, `J_u` in `c` against `x(row)` for rows passing `keep`, sorted by x.
fn cost_series(rows: &[Row], x: &str, c: Convention, keep: impl Fn(&Row) -> bool) -> Vec<Series> {
    let mut pts: Vec<(f64, [f64; 3])> = rows
        .iter()
        .filter(|r| keep(r))
        .filter_map(|r| {
            let k = c.costs(r.summary.as_ref()?);
            Some((r.param(x)?, [k.j_total, k.j_state, k.j_control]))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (state, energy) = c.axis_labels();
    [
        "total cost".to_string(),
        format!("Q x {state}"),
        format!("R x {energy}"),
    ]
    .iter()
    .enumerate()
    .map(|(k, name)| {
        (
            name.to_string(),
            J_COLOURS[k],
            pts.iter().map(|p| (p.0, p.1[k])).collect(),
        )
    })
    .collect()
}

/// Whether values (of one axis) are better drawn on a log axis: all positive and not evenly
/// spaced (the seed's Fig. 3 grid R/Q = 0, 1, ..., 99 is linear, its Fig. 8 grid logarithmic).
fn log_axis(values: &[f64]) -> bool {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|x, y| near(*x, *y));
    if v.iter().any(|&x| x <= 0.0) {
        return false;
    }
    if v.len() < 3 {
        return true;
    }
    let d: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    d.iter().any(|x| (x - mean).abs() > 1e-6 * mean)
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Rows of a sweep at the config's frequency (if the sweep varies it).
fn same_flow(r: &Row, cfg: &Config) -> bool {
    r.param("flow.omega")
        .is_none_or(|w| model(cfg).forcing_omega().is_some_and(|o| near(w, o)))
}

fn runs_series_of(
    cfgs: &[Config],
    runs: &[Run],
    c: Convention,
    x: impl Fn(&Config) -> f64,
) -> Vec<Series> {
    let rows: Vec<Row> = cfgs
        .iter()
        .zip(runs)
        .enumerate()
        .map(|(i, (c, r))| Row {
            index: i,
            params: [("x".to_string(), ParamValue::Float(x(c)))].into(),
            summary: Some(r.summary.clone()),
            features: None,
            error: None,
        })
        .collect();
    cost_series(&rows, "x", c, |_| true)
}

/// Panels of trajectories (3 a row) above one cost panel.
fn panels_and_cost(
    cfgs: &[Config],
    runs: &[Run],
    captions: &[String],
    cost: (&str, &str, bool, Vec<Series>, Vec<f64>, bool),
) -> Result<Vec<u8>, CliError> {
    let cols = 3usize;
    let rows = cfgs.len().div_ceil(cols);
    let (pw, ph) = (520u32, 290u32);
    let (w, h) = (pw * cols as u32 + 90, ph * rows as u32 + 330);
    let emax = max_energy(runs);
    png(w, h, |root| {
        let (top, bottom) = root.split_vertically(ph * rows as u32);
        let (grid, bar) = top.split_horizontally(w - 90);
        let cells = grid.split_evenly((rows, cols));
        for ((cell, (c, r)), cap) in cells.iter().zip(cfgs.iter().zip(runs)).zip(captions) {
            trajectory_panel(cell, c, r, emax, cap)?;
        }
        colour_bar(&bar, "|u|^2", emax, 60, |v| format!("{v:.3}"), viridis)?;
        let (title, xd, log_x, series, marks, points) = cost;
        line_panel(&bottom, title, xd, "cost", log_x, &series, &marks, points)
    })
}

/// Panel configs, their runs and their captions.
type Panels = (Vec<Config>, Vec<Run>, Vec<String>);

/// The runs at `(T_H, R/Q)` points over the base config, and each panel's caption:
/// `label(config): J = ..., approach class`.
fn panel_runs(
    common: &Common,
    points: &[(f64, f64)],
    metric: Convention,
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

fn fig_rq(a: &RqArgs) -> Result<Vec<u8>, CliError> {
    let points: Vec<(f64, f64)> = a.r_over_q.iter().map(|&q| (a.horizon, q)).collect();
    let (cfgs, rs, caps) = panel_runs(&a.common, &points, a.metric, |c| {
        format!("R/Q = {}", c.mpc.r_over_q)
    })?;
    let (series, points) = match &a.sweep {
        Some(p) => {
            let rows = read_sweep_rows(p)?;
            let s = cost_series(&rows, R_OVER_Q, a.metric, |r| {
                r.param(HORIZON).is_some_and(|h| near(h, a.horizon)) && same_flow(r, &cfgs[0])
            });
            if s[0].2.is_empty() {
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
    let xs: Vec<f64> = series[0].2.iter().map(|p| p.0).collect();
    let title = format!("T_H = {}: cost against R/Q (Q = 1)", a.horizon);
    panels_and_cost(
        &cfgs,
        &rs,
        &caps,
        (
            &title,
            "R/Q",
            log_axis(&xs),
            series,
            a.r_over_q.clone(),
            points,
        ),
    )
}

fn fig_horizon(a: &HorizonArgs) -> Result<Vec<u8>, CliError> {
    let points: Vec<(f64, f64)> = a.horizons.iter().map(|&h| (h, a.r_over_q)).collect();
    let (cfgs, rs, caps) = panel_runs(&a.common, &points, a.metric, |c| {
        format!("T_H = {}", c.mpc.horizon)
    })?;
    let (series, points) = match &a.sweep {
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
    let title = format!("R/Q = {}: cost against the horizon", a.r_over_q);
    panels_and_cost(
        &cfgs,
        &rs,
        &caps,
        (&title, "T_H", false, series, a.horizons.clone(), points),
    )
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

fn fig_ridge(a: &RidgeArgs) -> Result<Vec<u8>, CliError> {
    let base = a.common.base()?;
    let cfg = config_for(&base, a.horizon, a.r_over_q, None)?;
    let run = runs(std::slice::from_ref(&cfg), true).remove(0);
    let series = run_series(&cfg, &run.records, &a.ftle)?;
    let rep = lcs_report(&run.records, &series, &a.ftle);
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
    let m_star = run
        .records
        .iter()
        .position(|r| r.t >= t_star - 1e-9)
        .unwrap_or(run.records.len() - 1);
    let k = series[0].nearest(run.records[m_star].t);
    let fields = [series[0].fields[k].clone(), series[1].fields[k].clone()];
    let maxes = [fields[0].max().max(1e-12), fields[1].max().max(1e-12)];
    let (w, h) = (1500u32, 640u32);
    let q = cfg.mpc.q;
    let r_w = cfg.mpc.r();
    let dt = cfg.mpc.dt;
    png(w, h, |root| {
        let (left, right) = root.split_horizontally(900);
        let d = model(&cfg).domain();
        let mut chart = domain_chart(
            &left,
            &format!(
                "T_H = {}, R/Q = {}: t = {:.1}, FTLE |T| = {} (blue repelling, red attracting)",
                cfg.mpc.horizon, cfg.mpc.r_over_q, run.records[m_star].t, a.ftle.ftle_duration
            ),
            (d.x_min, d.x_max),
            (d.y_min, d.y_max),
        )?;
        ftle_background(&chart, &fields, &maxes, None)?;
        // The bundle: forecasts of the steps before the snapshot, light to dark.
        let first = m_star.saturating_sub(20);
        for m in (first..=m_star).step_by(4) {
            if let Some(p) = &run.records[m].predicted {
                let shade = 200 - (150 * (m - first) / (m_star - first).max(1)) as u8;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        p.iter().map(|q| (q[0], q[1])).collect::<Vec<_>>(),
                        RGBColor(255, shade, 0).stroke_width(1),
                    )))
                    .map_err(draw_err)?;
            }
        }
        if let Some(p) = &run.records[m_star].predicted {
            chart
                .draw_series(DashedLineSeries::new(
                    p.iter().map(|q| (q[0], q[1])).collect::<Vec<_>>(),
                    6,
                    4,
                    BLACK.stroke_width(2),
                ))
                .map_err(draw_err)?;
        }
        let past: Vec<(f64, f64)> = run.records[..=m_star].iter().map(|r| (r.x, r.y)).collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                past,
                BLACK.stroke_width(2),
            )))
            .map_err(draw_err)?;
        let now = &run.records[m_star];
        chart
            .draw_series([Circle::new((now.x, now.y), 6, BLACK.filled())])
            .map_err(draw_err)?;
        let g = cfg.scenario.goal;
        chart
            .draw_series([Cross::new((g[0], g[1]), 7, RED.stroke_width(2))])
            .map_err(draw_err)?;

        let (rt, rb) = right.split_vertically(h / 2);
        let (t0, t1) = (
            (run.records[m_star].t - 10.0).max(run.records[0].t),
            (run.records[m_star].t + 10.0).min(run.records[run.records.len() - 1].t),
        );
        let inside = |t: f64| t >= t0 && t <= t1;
        let e: Vec<(f64, f64)> = run
            .records
            .iter()
            .filter(|r| inside(r.t))
            .map(|r| (r.t, energy(r)))
            .collect();
        let mut marks: Vec<f64> = repelling.iter().copied().filter(|&t| inside(t)).collect();
        marks.push(run.records[m_star].t);
        line_panel(
            &rt,
            "instantaneous energy |u|^2 (dashed: repelling crossings, snapshot)",
            "t",
            "|u|^2",
            false,
            &[("|u|^2".into(), RGBColor(214, 39, 40), e)],
            &marks,
            false,
        )?;
        // The cost of each step's forecast: J_e and J_u along its own horizon.
        let (mut je, mut ju) = (Vec::new(), Vec::new());
        for r in run.records.iter().filter(|r| inside(r.t)) {
            if let (Some(x), Some(u)) = (&r.predicted, &r.predicted_controls) {
                let e: f64 = x[1..]
                    .iter()
                    .map(|p| q * ((p[0] - g[0]).powi(2) + (p[1] - g[1]).powi(2)) * dt)
                    .sum();
                let c: f64 = u
                    .iter()
                    .map(|v| r_w * (v[0] * v[0] + v[1] * v[1]) * dt)
                    .sum();
                je.push((r.t, e));
                ju.push((r.t, c));
            }
        }
        line_panel(
            &rb,
            "cost along each step's forecast",
            "t",
            "cost",
            false,
            &[
                ("state cost along the forecast".into(), J_COLOURS[1], je),
                ("control cost along the forecast".into(), J_COLOURS[2], ju),
            ],
            &marks,
            false,
        )
    })
}

fn fig_orbit(a: &OrbitArgs) -> Result<Vec<u8>, CliError> {
    let base = a.common.base()?;
    let cfg = config_for(&base, a.horizon, a.r_over_q, None)?;
    let run = runs(std::slice::from_ref(&cfg), false).remove(0);
    let s = OrbitSettings::default();
    let o = orbit(
        &run.records,
        cfg.scenario.goal,
        model(&cfg).forcing_omega(),
        &s,
    );
    let start = run
        .records
        .iter()
        .position(|r| r.t >= o.window_start)
        .unwrap_or(0);
    let settled = &run.records[start..];
    let e: Vec<f64> = settled.iter().map(energy).collect();
    let amp = amplitude_spectrum(&e);
    let n = e.len();
    let f_g = model(&cfg).forcing_omega().unwrap_or(0.0) / (2.0 * std::f64::consts::PI);
    let spec: Vec<(f64, f64)> = amp
        .iter()
        .enumerate()
        .skip(1)
        .map(|(k, &v)| (k as f64 / (n as f64 * cfg.mpc.dt) / f_g, v))
        .filter(|p| p.0 <= 8.0)
        .collect();
    let emax = settled.iter().map(energy).fold(0.0f64, f64::max).max(1e-12);
    png(1400, 560, |root| {
        let (left, right) = root.split_horizontally(700);
        let (l, bar) = left.split_horizontally(610);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for r in settled {
            x0 = x0.min(r.x);
            x1 = x1.max(r.x);
            y0 = y0.min(r.y);
            y1 = y1.max(r.y);
        }
        let g = cfg.scenario.goal;
        x0 = x0.min(g[0]);
        x1 = x1.max(g[0]);
        y0 = y0.min(g[1]);
        y1 = y1.max(g[1]);
        // Equal scales: a square window around the orbit.
        let half = 0.55 * (x1 - x0).max(y1 - y0).max(1e-3);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let period = o
            .period
            .map(|p| {
                format!(
                    "period {p:.2} ({})",
                    o.locked.as_deref().unwrap_or("not locked")
                )
            })
            .unwrap_or_else(|| "no period".into());
        let mut chart = domain_chart(
            &l,
            &format!(
                "settled orbit, t >= {:.0}: {period}, radius {:.3}",
                o.window_start, o.mean_radius
            ),
            (cx - half, cx + half),
            (cy - half, cy + half),
        )?;
        energy_path(&mut chart, settled, emax, 2)?;
        chart
            .draw_series([Cross::new((g[0], g[1]), 7, RED.stroke_width(2))])
            .map_err(draw_err)?;
        colour_bar(&bar, "|u|^2", emax, 55, |v| format!("{v:.3}"), viridis)?;
        let marks: Vec<f64> = (1..=8).map(f64::from).collect();
        line_panel(
            &right,
            &format!(
                "|FFT(|u|^2)| / n over t >= {:.0} (dashed: multiples of the gyre frequency)",
                o.window_start
            ),
            "f / f_gyre",
            "amplitude",
            false,
            &[("|u|^2 spectrum".into(), RGBColor(214, 39, 40), spec)],
            &marks,
            false,
        )
    })
}

fn fig_frequency(a: &FrequencyArgs) -> Result<Vec<u8>, CliError> {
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
                a.horizon,
                a.r_over_q,
                Some(2.0 * std::f64::consts::PI / p),
            )
        })
        .collect::<Result<_, _>>()?;
    let rs = runs(&cfgs, false);
    let s = OrbitSettings::default();
    let cols = 3usize;
    let rows = cfgs.len().div_ceil(cols);
    let emax = max_energy(&rs);
    let (pw, ph) = (500u32, 290u32);
    png(pw * cols as u32 + 90, ph * rows as u32, |root| {
        let (grid, bar) = root.split_horizontally(pw * cols as u32);
        for ((cell, c), r) in grid.split_evenly((rows, cols)).iter().zip(&cfgs).zip(&rs) {
            let omega = model(c).forcing_omega().unwrap_or(0.0);
            let o = orbit(&r.records, c.scenario.goal, Some(omega), &s);
            let period = 2.0 * std::f64::consts::PI / omega;
            let cap = format!(
                "gyre period {period:.0}: orbit {}",
                o.period
                    .map(|p| format!("{p:.2} ({})", o.locked.as_deref().unwrap_or("unlocked")))
                    .unwrap_or_else(|| "none".into())
            );
            let d = model(c).domain();
            let mut chart = domain_chart(cell, &cap, (d.x_min, d.x_max), (d.y_min, d.y_max))?;
            let all: Vec<(f64, f64)> = r.records.iter().map(|q| (q.x, q.y)).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    all,
                    RGBColor(200, 200, 200).stroke_width(1),
                )))
                .map_err(draw_err)?;
            let start = r
                .records
                .iter()
                .position(|q| q.t >= o.window_start)
                .unwrap_or(0);
            energy_path(&mut chart, &r.records[start..], emax, 2)?;
            let g = c.scenario.goal;
            chart
                .draw_series([Cross::new((g[0], g[1]), 6, RED.stroke_width(2))])
                .map_err(draw_err)?;
        }
        Ok(colour_bar(
            &bar,
            "|u|^2",
            emax,
            60,
            |v| format!("{v:.3}"),
            viridis,
        )?)
    })
}

/// A row's swept values other than T_H and R/Q, as a panel caption (`flow.omega` as the
/// gyre period).
fn panel_caption(r: &Row) -> String {
    let parts: Vec<String> = r
        .params
        .iter()
        .filter(|(k, _)| k.as_str() != HORIZON && k.as_str() != R_OVER_Q)
        .map(|(k, v)| match (k.as_str(), v.as_f64()) {
            ("flow.omega", Some(w)) => format!("gyre period {:.1}", 2.0 * std::f64::consts::PI / w),
            _ => format!("{k} = {v}"),
        })
        .collect();
    parts.join(", ")
}

fn fig_pareto(a: &ParetoArgs) -> Result<Vec<u8>, CliError> {
    let rows = read_sweep_rows(&a.sweep)?;
    let keep_h = |h: Option<f64>| {
        a.horizons.is_empty() || h.is_some_and(|h| a.horizons.iter().any(|&k| near(h, k)))
    };
    let ok: Vec<&Row> = rows
        .iter()
        .filter(|r| r.summary.is_some() && keep_h(r.param(HORIZON)))
        .collect();
    if ok.is_empty() {
        return Err(bad(format!(
            "{}: no successful rows (at the asked horizons)",
            a.sweep.display()
        )));
    }
    let c = a.metric;
    let log_y = c.knee_axes() == KneeAxes::LogEnergy;
    let y_of = |e: f64| if log_y { e.max(1e-12).log10() } else { e };
    // One panel per combination of the other swept values (one panel if there are none).
    let mut panels: Vec<(String, Vec<&Row>)> = Vec::new();
    for r in &ok {
        let cap = panel_caption(r);
        match panels.iter_mut().find(|(k, _)| *k == cap) {
            Some((_, v)) => v.push(r),
            None => panels.push((cap, vec![r])),
        }
    }
    let mut horizons: Vec<f64> = ok.iter().filter_map(|r| r.param(HORIZON)).collect();
    horizons.sort_by(f64::total_cmp);
    horizons.dedup_by(|x, y| near(*x, *y));
    let (hmin, hmax) = (
        horizons.first().copied().unwrap_or(0.0),
        horizons.last().copied().unwrap_or(1.0),
    );
    let colour = |h: f64| {
        viridis(if hmax > hmin {
            (h - hmin) / (hmax - hmin)
        } else {
            0.5
        })
    };
    let (x_desc, y_desc) = c.axis_labels();
    let cols = panels.len().min(3);
    let nrows = panels.len().div_ceil(cols);
    let (pw, ph) = (620u32, 480u32);
    png(pw * cols as u32 + 90, ph * nrows as u32, |root| {
        let (grid, bar) = root.split_horizontally(pw * cols as u32);
        for (cell, (cap, members)) in grid.split_evenly((nrows, cols)).iter().zip(&panels) {
            let pts: Vec<(f64, f64, f64)> = members
                .iter()
                .map(|r| {
                    let k = c.costs(r.summary.as_ref().expect("filtered"));
                    (
                        k.state_error,
                        y_of(k.energy),
                        r.param(HORIZON).unwrap_or(hmin),
                    )
                })
                .collect();
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for &(x, y, _) in &pts {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
            let pad = if log_y {
                0.1
            } else {
                0.03 * (y1 - y0).max(1e-9)
            };
            let (x0, y0) = if log_y {
                (x0 * 0.95, y0 - pad)
            } else {
                (0.0, 0.0)
            };
            let cap = if cap.is_empty() {
                "energy against state error (colour: T_H)".to_string()
            } else {
                format!("{cap}: energy against state error")
            };
            let mut chart = ChartBuilder::on(cell)
                .caption(cap, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(35)
                .y_label_area_size(55)
                .build_cartesian_2d(x0..(x1 * 1.03), y0..(y1 + pad))
                .map_err(draw_err)?;
            let fmt = |v: &f64| {
                if !log_y {
                    return format!("{v:.2}");
                }
                let e = 10f64.powf(*v);
                if e >= 0.01 {
                    format!("{e:.2}")
                } else {
                    format!("{e:.0e}")
                }
            };
            chart
                .configure_mesh()
                .light_line_style(RGBColor(235, 235, 235))
                .label_style(("sans-serif", 12))
                .x_desc(x_desc)
                .y_desc(y_desc)
                .y_label_formatter(&fmt)
                .draw()
                .map_err(draw_err)?;
            chart
                .draw_series(
                    pts.iter()
                        .map(|&(x, y, h)| Circle::new((x, y), 2, colour(h).mix(0.5).filled())),
                )
                .map_err(draw_err)?;
            for &h in &horizons {
                let group: Vec<&Row> = members
                    .iter()
                    .copied()
                    .filter(|r| r.param(HORIZON).is_some_and(|v| near(v, h)))
                    .collect();
                let f = front(&points_of(&group, c));
                let line: Vec<(f64, f64)> =
                    f.iter().map(|p| (p.state_error, y_of(p.energy))).collect();
                chart
                    .draw_series(LineSeries::new(line, colour(h).stroke_width(2)))
                    .map_err(draw_err)?;
                if let Some((k, _)) = knee(&f, c.knee_axes()) {
                    chart
                        .draw_series([Circle::new(
                            (f[k].state_error, y_of(f[k].energy)),
                            5,
                            BLACK.stroke_width(2),
                        )])
                        .map_err(draw_err)?;
                }
            }
            // The asked runs, ringed: the row of that horizon with the nearest R/Q.
            for &(h, q) in &a.highlight {
                let hit = members
                    .iter()
                    .filter(|r| r.param(HORIZON).is_some_and(|v| near(v, h)))
                    .min_by(|x, y| {
                        let d = |r: &Row| (r.param(R_OVER_Q).unwrap_or(f64::NAN) - q).abs();
                        d(x).total_cmp(&d(y))
                    });
                if let Some(r) = hit {
                    let k = c.costs(r.summary.as_ref().expect("filtered"));
                    chart
                        .draw_series([
                            Circle::new((k.state_error, y_of(k.energy)), 9, BLACK.stroke_width(2)),
                            Circle::new((k.state_error, y_of(k.energy)), 4, colour(h).filled()),
                        ])
                        .map_err(draw_err)?;
                }
            }
        }
        Ok(colour_bar(
            &bar,
            "T_H",
            hmax,
            55,
            |v| format!("{v:.1}"),
            |s| {
                viridis(if hmax > hmin {
                    (s * hmax - hmin) / (hmax - hmin)
                } else {
                    0.5
                })
            },
        )?)
    })
}

/// Two overlaid histograms as fractions: vehicle in red, flow in grey.
fn hist_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    pair: &Pair,
    labels: (&str, &str),
) -> Result<(), CliError> {
    let e = &pair.vehicle.edges;
    let frac = |c: &[u64]| {
        let t = c.iter().sum::<u64>().max(1) as f64;
        c.iter().map(|&v| v as f64 / t).collect::<Vec<f64>>()
    };
    let (fv, ff) = (frac(&pair.vehicle.counts), frac(&pair.flow.counts));
    let top = fv
        .iter()
        .chain(&ff)
        .cloned()
        .fold(0.0f64, f64::max)
        .max(1e-6)
        * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 13))
        .margin(5)
        .x_label_area_size(22)
        .y_label_area_size(38)
        .build_cartesian_2d(e[0]..e[e.len() - 1], 0.0..top)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 10))
        .x_labels(5)
        .y_labels(4)
        .draw()
        .map_err(draw_err)?;
    let grey = RGBColor(120, 120, 120);
    let red = RGBColor(214, 39, 40);
    for (vals, c, name) in [(&ff, grey, labels.1), (&fv, red, labels.0)] {
        chart
            .draw_series(
                vals.iter().enumerate().map(|(k, &v)| {
                    Rectangle::new([(e[k], 0.0), (e[k + 1], v)], c.mix(0.45).filled())
                }),
            )
            .map_err(draw_err)?
            .label(name)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 4), (x + 10, y + 4)], c.mix(0.45).filled())
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .label_font(("sans-serif", 10))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

fn fig_histograms(a: &HistogramArgs) -> Result<Vec<u8>, CliError> {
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
    let cols = cfgs.len();
    let emax = max_energy(&rs);
    let (pw, ph) = (400u32, 200u32);
    png(pw * cols as u32, ph * 5, |root| {
        let cells = root.split_evenly((5, cols));
        for (k, (c, r)) in cfgs.iter().zip(&rs).enumerate() {
            let h = histograms(&r.records, a.bins, c.mpc.umax);
            let rq = c.mpc.r_over_q;
            hist_panel(
                &cells[k],
                &format!("R/Q = {rq}: |u| against |v|"),
                &h.speed,
                ("|u|", "|v|"),
            )?;
            hist_panel(
                &cells[cols + k],
                "heading of dx/dt against the flow's (deg)",
                &h.heading,
                ("dx/dt", "v"),
            )?;
            hist_panel(
                &cells[2 * cols + k],
                &format!(
                    "u_x against v_x ({:.0}% saturated)",
                    100.0 * h.thrust.saturated_fraction
                ),
                &h.east,
                ("u_x", "v_x"),
            )?;
            hist_panel(
                &cells[3 * cols + k],
                "u_y against v_y",
                &h.north,
                ("u_y", "v_y"),
            )?;
            trajectory_panel(&cells[4 * cols + k], c, r, emax, &format!("R/Q = {rq}"))?;
        }
        Ok(())
    })
}

fn fig_animation(a: &AnimationArgs) -> Result<Vec<u8>, CliError> {
    if a.every == 0 {
        return Err(bad("invalid `--every`: must be >= 1"));
    }
    let base = a.common.base()?;
    let cfg = config_for(&base, a.horizon, a.r_over_q, None)?;
    let run = runs(std::slice::from_ref(&cfg), true).remove(0);
    let series = run_series(&cfg, &run.records, &a.ftle)?;
    let (w, h) = (640u32, 350u32);
    let steps: Vec<usize> = (0..run.records.len()).step_by(a.every).collect();
    let emax = max_energy(std::slice::from_ref(&run));
    let bar = indicatif::ProgressBar::new(steps.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames  eta {eta}")
            .expect("static template"),
    );
    let mut frames = Vec::with_capacity(steps.len());
    for &m in &steps {
        let now = &run.records[m];
        let k = series[0].nearest(now.t);
        let fields = [series[0].fields[k].clone(), series[1].fields[k].clone()];
        let maxes = [fields[0].max().max(1e-12), fields[1].max().max(1e-12)];
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            flowguide_plot::register_fonts();
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_err)?;
            let d = model(&cfg).domain();
            let mut chart = domain_chart(
                &root,
                &format!(
                    "t = {:5.1}   T_H = {}, R/Q = {}   |u|^2 = {:.4}",
                    now.t,
                    cfg.mpc.horizon,
                    cfg.mpc.r_over_q,
                    energy(now)
                ),
                (d.x_min, d.x_max),
                (d.y_min, d.y_max),
            )?;
            ftle_background(&chart, &fields, &maxes, Some(8))?;
            let past = &run.records[m.saturating_sub(200)..=m];
            energy_path(&mut chart, past, emax, 3)?;
            if let Some(p) = &now.predicted {
                chart
                    .draw_series(DashedLineSeries::new(
                        p.iter().map(|q| (q[0], q[1])).collect::<Vec<_>>(),
                        6,
                        4,
                        BLACK.stroke_width(2),
                    ))
                    .map_err(draw_err)?;
            }
            chart
                .draw_series([Circle::new((now.x, now.y), 6, BLACK.filled())])
                .map_err(draw_err)?;
            let g = cfg.scenario.goal;
            chart
                .draw_series([Cross::new((g[0], g[1]), 7, RED.stroke_width(2))])
                .map_err(draw_err)?;
            root.present().map_err(draw_err)?;
        }
        let rgba: Vec<u8> = buf
            .chunks(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let img = image::RgbaImage::from_raw(w, h, rgba)
            .ok_or_else(|| CliError::Other("frame buffer size".into()))?;
        frames.push(image::Frame::from_parts(
            img,
            0,
            0,
            image::Delay::from_numer_denom_ms(a.delay_ms, 1),
        ));
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mut out = Vec::new();
    {
        let mut enc = image::codecs::gif::GifEncoder::new_with_speed(&mut out, 10);
        enc.set_repeat(image::codecs::gif::Repeat::Infinite)
            .map_err(draw_err)?;
        enc.encode_frames(frames).map_err(draw_err)?;
    }
    Ok(out)
}

/// Runs `flowguide plot FIGURE`.
pub fn run(cmd: &PlotCmd) -> Result<(), CliError> {
    let (bytes, out) = match &cmd.figure {
        Figure::Rq(a) => (fig_rq(a)?, &a.common.out),
        Figure::Horizon(a) => (fig_horizon(a)?, &a.common.out),
        Figure::Ridge(a) => (fig_ridge(a)?, &a.common.out),
        Figure::Orbit(a) => (fig_orbit(a)?, &a.common.out),
        Figure::Frequency(a) => (fig_frequency(a)?, &a.common.out),
        Figure::Pareto(a) => (fig_pareto(a)?, &a.out),
        Figure::Histograms(a) => (fig_histograms(a)?, &a.common.out),
        Figure::Animation(a) => (fig_animation(a)?, &a.common.out),
    };
    write_atomic(out, &bytes)?;
    println!("-> {}", out.display());
    Ok(())
}

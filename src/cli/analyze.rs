//! `flowguide analyze INPUT --out ANALYSIS.json`: the numbers behind the seed's figures.
//!
//! INPUT is either a run document (`flowguide simulate --out`, JSON) or a sweep's rows
//! (`flowguide sweep --out`, JSON lines, by the `.jsonl` extension).
//!
//! For a run: the approach ([`flowguide_core::analysis::trajectory`]), the settled orbit and energy
//! spectrum ([`flowguide_core::analysis::orbit`]), the histograms and thrust use
//! ([`flowguide_core::analysis::histogram`]) and, with `--lcs`, forward / backward FTLE along
//! the run, its ridge crossings, the alignment of energy spikes with repelling crossings
//! ([`flowguide_core::analysis::lcs`]), the settled orbit against the ridges' intersections
//! ([`flowguide_core::analysis::station`]) and, with `--against OTHER.json`, what lies between
//! the two runs where they part ([`flowguide_core::analysis::split`]).
//! For a sweep: the study ([`flowguide_core::analysis::study`]).

use std::path::{Path, PathBuf};

use clap::Args;
use serde::Serialize;

use super::output::write_atomic;
use super::CliError;
use flowguide_config::{check_min, Config};
use flowguide_core::analysis::histogram::{histograms, Histograms};
use flowguide_core::analysis::lcs::{alignment, horizon_costs, AlignSettings, Alignment};
use flowguide_core::analysis::orbit::{orbit, Orbit, OrbitSettings};
use flowguide_core::analysis::split::{split, Split, SplitSettings};
use flowguide_core::analysis::station::{station, Station, StationSettings};
use flowguide_core::analysis::study::{study, Convention, Study};
use flowguide_core::analysis::trajectory::{approach, Approach, ApproachSettings};
use flowguide_core::flow::FlowField;
use flowguide_core::lcs::along::{self, crossings, Crossing};
use flowguide_core::lcs::ftle::{validate_times, Grid, Measure, DEFAULT_STEP};
use flowguide_core::lcs::ridges::{RidgeKind, RidgeSettings, SEED_CONTOUR_LEVEL};
use flowguide_core::sim::{StepRecord, Summary};

/// The FTLE series computed along a run (for `--lcs` and the figures).
#[derive(Debug, Clone, Args)]
pub struct LcsArgs {
    /// FTLE integration time |T| (both directions). Default 15, the seed's code's
    /// (`ftle_calc.py`); |T| = 5, half a gyre period, gives fewer, cleaner ridges.
    #[arg(long = "ftle-duration", default_value_t = 15.0)]
    pub ftle_duration: f64,
    /// The field whose ridges count: `stretch` (the seed's code: lambda_max / |T| min-max
    /// normalised, so the half-maximum ridge threshold keeps only the strongest ridges) or
    /// `exponent` (the seed's equation, sigma = ln sqrt(lambda_max) / |T|).
    #[arg(long = "ftle-measure", default_value = "stretch")]
    pub measure: Measure,
    /// FTLE grid nodes in x.
    #[arg(long = "ftle-nx", default_value_t = 201)]
    pub nx: usize,
    /// FTLE grid nodes in y.
    #[arg(long = "ftle-ny", default_value_t = 101)]
    pub ny: usize,
    /// Time between FTLE frames (model time).
    #[arg(long = "frame-step", default_value_t = 0.5)]
    pub frame_step: f64,
    /// What counts as a structure: `crest` (second-derivative ridges above
    /// `--ridge-fraction` of the frame's maximum) or `contour` (the seed's drawing: the
    /// contour of the min-max normalised field at `--contour-level`).
    #[arg(long = "ridges", default_value = "crest")]
    pub ridges: RidgeChoice,
    /// Crests keep points above this fraction of the frame's maximum (0: every crest).
    #[arg(long = "ridge-fraction", default_value_t = RidgeSettings::default().sigma_fraction)]
    pub ridge_fraction: f64,
    /// The contour's level of the normalised field (0.15: the lowest of the levels matplotlib
    /// draws by default for a field spanning [0, 1], as `sim_ftle.py` does).
    #[arg(long = "contour-level", default_value_t = SEED_CONTOUR_LEVEL)]
    pub contour_level: f64,
}

/// `--ridges`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RidgeChoice {
    Crest,
    Contour,
}

impl LcsArgs {
    /// The ridge settings the flags ask for; the error names the bad flag.
    pub fn ridge_settings(&self) -> Result<RidgeSettings, CliError> {
        if !(0.0..=1.0).contains(&self.ridge_fraction) {
            return Err(bad(format!(
                "invalid `--ridge-fraction`: must be in [0, 1], got {}",
                self.ridge_fraction
            )));
        }
        if !(self.contour_level > 0.0 && self.contour_level < 1.0) {
            return Err(bad(format!(
                "invalid `--contour-level`: must be in (0, 1), got {}",
                self.contour_level
            )));
        }
        Ok(RidgeSettings {
            kind: match self.ridges {
                RidgeChoice::Crest => RidgeKind::Crest,
                RidgeChoice::Contour => RidgeKind::Contour {
                    level: self.contour_level,
                },
            },
            sigma_fraction: self.ridge_fraction,
            ..RidgeSettings::default()
        })
    }
}

/// Arguments of `flowguide analyze`.
#[derive(Debug, Clone, Args)]
pub struct AnalyzeArgs {
    /// A run document (`.json`) or sweep rows (`.jsonl`).
    pub input: PathBuf,
    /// Also compute FTLE along the run and the energy-spike / ridge alignment.
    #[arg(long)]
    pub lcs: bool,
    #[command(flatten)]
    pub ftle: LcsArgs,
    /// With `--lcs`: a second run document (same steps) to compare with: where the two part,
    /// which ridges lie between them.
    #[arg(long, requires = "lcs")]
    pub against: Option<PathBuf>,
    /// The sums a sweep's study reads: `squared` (sum |x - g|^2 dt, sum |u|^2 dt, j_total)
    /// or `authors` (the seed's code: sum |x - g| dt, sum |u| dt and their weighted total).
    #[arg(long, default_value = "squared")]
    pub metric: Convention,
    /// Histogram bins.
    #[arg(long, default_value_t = 30)]
    pub bins: usize,
    /// Output JSON.
    #[arg(long)]
    pub out: PathBuf,
}

/// A run document read back: its config and trajectory.
pub struct RunDoc {
    pub config: Config,
    pub summary: Summary,
    pub records: Vec<StepRecord>,
}

fn bad(msg: String) -> CliError {
    CliError::Input(msg)
}

/// Reads a `flowguide simulate` document.
pub fn read_run(path: &Path) -> Result<RunDoc, CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Io {
        context: format!("cannot read run {}", path.display()),
        source,
    })?;
    let doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| bad(format!("{} is not JSON: {e}", path.display())))?;
    let mut params = doc["params"].clone();
    if let Some(m) = params.as_object_mut() {
        for k in ["r", "intervals", "steps"] {
            m.remove(k);
        }
    }
    let config: Config = serde_json::from_value(params)
        .map_err(|e| bad(format!("{}: `params`: {e}", path.display())))?;
    config.validate()?;
    let summary: Summary = serde_json::from_value(doc["summary"].clone())
        .map_err(|e| bad(format!("{}: `summary`: {e}", path.display())))?;
    let records: Vec<StepRecord> = serde_json::from_value(doc["trajectory"].clone())
        .map_err(|e| bad(format!("{}: `trajectory`: {e}", path.display())))?;
    for (m, r) in records.iter().enumerate() {
        let v = [r.t, r.x, r.y, r.ux, r.uy, r.vx, r.vy];
        if v.iter().any(|x| !x.is_finite()) {
            return Err(bad(format!(
                "{}: `trajectory[{m}]` has a non-finite number",
                path.display()
            )));
        }
    }
    if records.len() < 2 {
        return Err(bad(format!(
            "{}: the trajectory needs at least 2 points",
            path.display()
        )));
    }
    Ok(RunDoc {
        config,
        summary,
        records,
    })
}

/// Forward and backward FTLE series over a run's span, with a progress bar.
pub fn run_series(
    cfg: &Config,
    records: &[StepRecord],
    a: &LcsArgs,
) -> Result<[along::FieldSeries; 2], CliError> {
    let span = (records[0].t, records[records.len() - 1].t);
    let flow = super::load_flow(&mut cfg.clone())?.flow;
    series_over(&flow, span, a, DEFAULT_STEP)
}

/// Forward and backward FTLE series (|T| = `a.ftle_duration`, drifter RK4 step `step`) with
/// their ridges, a frame every `a.frame_step` over `span` = (first, last time), with a
/// progress bar. The error names the bad argument.
pub fn series_over<F: FlowField + ?Sized>(
    flow: &F,
    span: (f64, f64),
    a: &LcsArgs,
    step: f64,
) -> Result<[along::FieldSeries; 2], CliError> {
    let grid = Grid::over(flow.domain(), a.nx, a.ny);
    grid.validate(&flow.domain())?;
    let (t_first, t_last) = span;
    validate_times(t_first, a.ftle_duration, step)?;
    check_min("ftle.frame_step", a.frame_step, 0.0, true)?;
    let frames = ((t_last - t_first) / a.frame_step).ceil() as usize + 1;
    if frames > 20_000 {
        return Err(bad("invalid `--frame-step`: more than 20000 frames".into()));
    }
    let bar = indicatif::ProgressBar::new(2 * frames as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} FTLE fields  {per_sec}  eta {eta}",
        )
        .expect("static template"),
    );
    let rs = a.ridge_settings()?;
    let d = a.ftle_duration.abs();
    let mk = |dur: f64| {
        along::series(
            flow,
            &grid,
            t_first,
            a.frame_step,
            frames,
            dur,
            step,
            a.measure,
            &rs,
            &mut || bar.inc(1),
        )
    };
    let out = [mk(d), mk(-d)];
    bar.finish_and_clear();
    Ok(out)
}

/// FTLE along a run.
#[derive(Debug, Serialize)]
pub struct LcsReport {
    pub ftle_duration: f64,
    /// What counted as a structure.
    pub ridges: RidgeSettings,
    pub frame_step: f64,
    pub grid: [usize; 2],
    /// Forward / backward FTLE at each step's position and time.
    pub ftle_forward: Vec<f64>,
    pub ftle_backward: Vec<f64>,
    pub measure: Measure,
    pub crossings: Vec<Crossing>,
    /// Energy spikes against repelling-ridge crossings.
    pub repelling_alignment: Alignment,
    /// Spikes of the costs along each step's predicted horizon against the same crossings
    /// (runs made with `simulate --predictions`; the seed's Fig. 4, second panel).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub horizon_alignment: Option<HorizonAlignment>,
}

/// The horizon's costs against repelling crossings: `J_u`, and `J = J_u + J_e`.
#[derive(Debug, Serialize)]
pub struct HorizonAlignment {
    pub control: Alignment,
    pub total: Alignment,
}

/// A run's analysis.
#[derive(Debug, Serialize)]
pub struct RunAnalysis {
    pub summary: Summary,
    pub approach: Approach,
    pub orbit: Orbit,
    pub histograms: Histograms,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lcs: Option<LcsReport>,
    /// With `--lcs`: the settled orbit against the intersections of repelling and attracting
    /// ridges.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub station: Option<Station>,
    /// With `--lcs --against`: where the two runs part and which ridges lie between them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub split: Option<Split>,
}

fn track(records: &[StepRecord]) -> Vec<(f64, f64, f64)> {
    records.iter().map(|r| (r.t, r.x, r.y)).collect()
}

/// The LCS report of a run.
pub fn lcs_report(
    records: &[StepRecord],
    cfg: &Config,
    series: &[along::FieldSeries; 2],
    a: &LcsArgs,
) -> LcsReport {
    let traj = track(records);
    let mut all = crossings(&traj, &series[0], "repelling");
    let rep: Vec<f64> = all.iter().map(|c| c.t).collect();
    all.extend(crossings(&traj, &series[1], "attracting"));
    all.sort_by(|p, q| p.t.total_cmp(&q.t));
    let t: Vec<f64> = records.iter().map(|r| r.t).collect();
    let e: Vec<f64> = records.iter().map(|r| r.ux * r.ux + r.uy * r.uy).collect();
    LcsReport {
        ftle_duration: a.ftle_duration,
        ridges: a.ridge_settings().unwrap_or_default(),
        frame_step: a.frame_step,
        grid: [a.nx, a.ny],
        ftle_forward: traj
            .iter()
            .map(|&(t, x, y)| series[0].sample(x, y, t))
            .collect(),
        ftle_backward: traj
            .iter()
            .map(|&(t, x, y)| series[1].sample(x, y, t))
            .collect(),
        measure: a.measure,
        crossings: all,
        repelling_alignment: alignment(&t, &e, &rep, &AlignSettings::default()),
        horizon_alignment: horizon_costs(records, &cfg.mpc, cfg.scenario.goal).map(|(ju, je)| {
            let total: Vec<f64> = ju.iter().zip(&je).map(|(a, b)| a + b).collect();
            HorizonAlignment {
                control: alignment(&t, &ju, &rep, &AlignSettings::default()),
                total: alignment(&t, &total, &rep, &AlignSettings::default()),
            }
        }),
    }
}

/// The whole analysis of a run document (with `other`, the split of the two under `--lcs`).
pub fn analyze_run(
    doc: &RunDoc,
    other: Option<&RunDoc>,
    lcs: Option<&LcsArgs>,
    bins: usize,
) -> Result<RunAnalysis, CliError> {
    let cfg = &doc.config;
    let flow = super::load_flow(&mut cfg.clone())?.flow;
    let orbit = orbit(
        &doc.records,
        cfg.scenario.goal,
        flow.forcing_omega(),
        &OrbitSettings::default(),
    );
    let (mut report, mut near, mut parted) = (None, None, None);
    if let Some(a) = lcs {
        let mut span = (doc.records[0].t, doc.records[doc.records.len() - 1].t);
        if let Some(o) = other {
            span.0 = span.0.min(o.records[0].t);
            span.1 = span.1.max(o.records[o.records.len() - 1].t);
        }
        let s = series_over(&flow, span, a, DEFAULT_STEP)?;
        let traj = track(&doc.records);
        near = Some(station(
            &traj,
            orbit.window_start,
            cfg.scenario.goal,
            &s[0],
            &s[1],
            &StationSettings::default(),
        ));
        parted = other.map(|o| {
            split(
                &traj,
                &track(&o.records),
                &s[0],
                &s[1],
                &SplitSettings::default(),
            )
        });
        report = Some(lcs_report(&doc.records, cfg, &s, a));
    }
    Ok(RunAnalysis {
        summary: doc.summary.clone(),
        approach: approach(
            &doc.records,
            cfg.scenario.goal,
            &ApproachSettings {
                centre: flow.eddy_centre(),
                ..Default::default()
            },
        ),
        orbit,
        histograms: histograms(&doc.records, bins, cfg.mpc.umax),
        lcs: report,
        station: near,
        split: parted,
    })
}

/// Reads sweep rows (a JSON-lines file).
pub fn read_sweep_rows(path: &Path) -> Result<Vec<flowguide_core::analysis::row::Row>, CliError> {
    if !path.exists() {
        return Err(bad(format!("no such sweep file: {}", path.display())));
    }
    Ok(super::sweep::read_rows(path)?.0)
}

/// Runs `flowguide analyze`.
pub fn run(a: &AnalyzeArgs) -> Result<(), CliError> {
    if a.bins == 0 || a.bins > 10_000 {
        return Err(bad("invalid `--bins`: must be in 1..=10000".into()));
    }
    let bytes = if a.input.extension().is_some_and(|e| e == "jsonl") {
        let rows = read_sweep_rows(&a.input)?;
        let s: Study = study(&rows, a.metric);
        println!(
            "{} rows ({} failed): {} fronts, {} knees, {} bifurcations along R/Q, {} along T_H",
            s.rows,
            s.failed,
            s.fronts.len(),
            s.fronts.iter().filter(|f| f.knee.is_some()).count(),
            s.along_r_over_q
                .iter()
                .map(|g| g.bifurcations.len())
                .sum::<usize>(),
            s.along_horizon
                .iter()
                .map(|g| g.bifurcations.len())
                .sum::<usize>(),
        );
        serde_json::to_vec_pretty(&s)
    } else {
        let doc = read_run(&a.input)?;
        let other = a.against.as_deref().map(read_run).transpose()?;
        let r = analyze_run(&doc, other.as_ref(), a.lcs.then_some(&a.ftle), a.bins)?;
        println!(
            "approach {} (turns {:.2}), orbit period {} ({}), radius {:.3}{}",
            r.approach.class,
            r.approach.right_gyre_turns,
            r.orbit
                .period
                .map(|p| format!("{p:.2}"))
                .unwrap_or_else(|| "none".into()),
            r.orbit.locked.as_deref().unwrap_or("not locked"),
            r.orbit.mean_radius,
            r.lcs
                .as_ref()
                .map(|l| format!(
                    ", {} spikes, {:.0}% at repelling crossings (baseline {:.0}%, p = {:.3})",
                    l.repelling_alignment.spikes.len(),
                    100.0 * l.repelling_alignment.aligned_fraction,
                    100.0 * l.repelling_alignment.baseline_fraction,
                    l.repelling_alignment.p_value
                ))
                .unwrap_or_default()
        );
        if let Some(st) = &r.station {
            println!(
                "settled orbit: median {:.3} from a ridge intersection ({:.0}% within {}), the goal {:.3}, shifted baseline {:.3} (p = {:.3})",
                st.median_distance,
                100.0 * st.within_fraction,
                StationSettings::default().radius,
                st.goal_median_distance,
                st.baseline_median_distance,
                st.p_value
            );
        }
        if let Some(sp) = &r.split {
            println!(
                "split at t = {}: a repelling ridge between the runs {:.0}% of the next {} (chance {:.0}%), an attracting one {:.0}% (chance {:.0}%)",
                sp.t_split.map(|t| format!("{t:.1}")).unwrap_or_else(|| "never".into()),
                100.0 * sp.repelling.fraction,
                SplitSettings::default().follow,
                100.0 * sp.repelling.chance,
                100.0 * sp.attracting.fraction,
                100.0 * sp.attracting.chance
            );
        }
        serde_json::to_vec_pretty(&r)
    }
    .map_err(|e| CliError::Other(format!("cannot encode JSON: {e}")))?;
    let mut bytes = bytes;
    bytes.push(b'\n');
    write_atomic(&a.out, &bytes)
}

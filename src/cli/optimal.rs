//! `flowguide optimal`: the whole-mission optimum of a scenario ([`flowguide_core::optimum`]),
//! from several starts, written as one JSON document.
//!
//! Starts: no thrust, the closed loops of the MPC at `[optimal] start_horizons` (their
//! `j_total` is reported beside the optimum, so one run gives the gap `J_MPC / J_opt` of each
//! horizon), the same with the terminal cost-to-go under `--terminal value`, and thrust
//! sequences from files (`--init`, a `simulate` or `optimal` document:
//! its trajectory's `ux`, `uy`). The flow is the one the vehicle drifts in: `[plant_flow]` when
//! it is set (the optimum in hindsight), else `[flow]`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use clap::Args;
use rayon::prelude::*;
use serde::Serialize;

use super::output::write_atomic;
use super::simulate::{self, SimulateArgs};
use super::CliError;
use flowguide_config::Config;
use flowguide_core::flow::{FlowField, Vec2};
use flowguide_core::metrics::Metrics;
use flowguide_core::mpc::{MpcSettings, SqpStatus, TerminalKind, Thrust, ValueTable};
use flowguide_core::optimum::{self, LocalOptimum, Start, StartKind};
use flowguide_core::sim::Summary;

/// Arguments of `flowguide optimal`. Every flag overrides the config file's value.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct OptimalArgs {
    /// TOML config (`[flow]`, `[mpc]`, `[scenario]`, `[optimal]`); defaults are the paper's.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Control step dt (model time).
    #[arg(long)]
    pub dt: Option<f64>,
    /// R / Q.
    #[arg(long = "r-over-q")]
    pub r_over_q: Option<f64>,
    /// State weight Q.
    #[arg(long)]
    pub q: Option<f64>,
    /// Thrust limit umax (model length / time).
    #[arg(long)]
    pub umax: Option<f64>,
    /// Thrust limit shape: box (|u_x|,|u_y| <= umax) or round (|u| <= umax).
    #[arg(long)]
    pub thrust: Option<Thrust>,
    #[command(flatten)]
    pub flow: super::FlowArgs,
    /// Mission length (model time).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Start position X,Y.
    #[arg(long, value_parser = super::parse_point, allow_hyphen_values = true)]
    pub start: Option<Vec2>,
    /// Goal position X,Y.
    #[arg(long, value_parser = super::parse_point, allow_hyphen_values = true)]
    pub goal: Option<Vec2>,
    /// RK4 substeps per step in the plant (and so in the whole-mission model).
    #[arg(long = "plant-substeps")]
    pub plant_substeps: Option<usize>,
    /// Horizons of the MPC closed loops to start from, comma-separated (model time).
    #[arg(long = "start-horizons", value_delimiter = ',')]
    pub start_horizons: Option<Vec<f64>>,
    /// Horizons of the closed loops with the terminal cost-to-go to start from too (with
    /// `--terminal value`), comma-separated.
    #[arg(long = "value-horizons", value_delimiter = ',')]
    pub value_horizons: Option<Vec<f64>>,
    /// SQP iteration cap of each start.
    #[arg(long = "max-iterations")]
    pub max_iterations: Option<u32>,
    /// KKT tolerance of a converged whole-mission solve.
    #[arg(long = "kkt-tol")]
    pub kkt_tol: Option<f64>,
    /// `value`: start also from the closed loops at `--value-horizons` with the terminal
    /// cost-to-go (the flow's value table, built or read from the cache, as `simulate
    /// --terminal value`).
    #[arg(long)]
    pub terminal: Option<flowguide_core::mpc::TerminalKind>,
    /// Where value tables are cached (as `simulate --terminal-cache`).
    #[arg(long = "terminal-cache", value_name = "DIR")]
    pub terminal_cache: Option<PathBuf>,
    /// Also start from this document's thrusts (`simulate --out` or `optimal --out`); repeatable.
    #[arg(long = "init", value_name = "FILE.json")]
    pub init: Vec<PathBuf>,
    /// Report solve times as 0, so that the same input gives byte-identical output.
    #[arg(long = "no-timing")]
    pub no_timing: bool,
    /// The optimum's document (JSON).
    #[arg(long)]
    pub out: PathBuf,
}

/// The config file (or the defaults) with the flags applied, validated.
pub fn resolve(args: &OptimalArgs) -> Result<Config, CliError> {
    let sim = SimulateArgs {
        config: args.config.clone(),
        horizon: None,
        dt: args.dt,
        r_over_q: args.r_over_q,
        q: args.q,
        q_terminal: None,
        umax: args.umax,
        thrust: args.thrust,
        flow: args.flow.clone(),
        plant_flow: None,
        correction: None,
        correction_tau: None,
        fix_noise: None,
        fix_every: None,
        duration: args.duration,
        start: args.start,
        goal: args.goal,
        plant_substeps: args.plant_substeps,
        feedback: None,
        mode: None,
        hessian: None,
        no_qp_shortcut: false,
        no_warm_start: false,
        predictions: false,
        no_timing: args.no_timing,
        plot: None,
        csv: None,
        terminal: args.terminal,
        terminal_cache: args.terminal_cache.clone(),
        out: args.out.clone(),
    };
    let mut cfg = simulate::resolve(&sim)?;
    let o = &mut cfg.optimal;
    if let Some(h) = &args.start_horizons {
        o.start_horizons = h.clone();
    }
    if let Some(h) = &args.value_horizons {
        o.value_horizons = h.clone();
    }
    if let Some(v) = args.max_iterations {
        o.max_iterations = v;
    }
    if let Some(v) = args.kkt_tol {
        o.kkt_tol = v;
    }
    cfg.validate()?;
    optimum::check_length(&cfg.mpc, &cfg.scenario)?;
    Ok(cfg)
}

/// One start and where it led.
#[derive(Debug, Serialize)]
struct StartReport<'a> {
    start: &'a StartKind,
    /// The start's own thrusts through the plant: for an MPC start, that closed loop's
    /// metrics (`j_total` ..., `authors`: the seed's code's sums).
    start_score: &'a Metrics,
    /// How the SQP ended: `converged`, `iteration_limit`, `qp_failed: ...`, `non_finite`.
    status: String,
    iterations: u32,
    kkt_residual: f64,
    /// Whether the optimised trajectory stays in water on the grid.
    in_water: bool,
    /// The local optimum's metrics (its thrusts through the plant).
    score: &'a Metrics,
    /// Wall-clock seconds of this start's whole-mission solve (0 with `--no-timing`).
    solve_s: f64,
}

/// One step of the optimal trajectory.
#[derive(Debug, Serialize)]
struct Point {
    t: f64,
    x: f64,
    y: f64,
    ux: f64,
    uy: f64,
}

#[derive(Debug, Serialize)]
struct Params<'a> {
    config: &'a Config,
    r: f64,
    steps: usize,
    /// The whole-mission problem as the SQP solves it.
    whole: &'a MpcSettings,
}

#[derive(Debug, Serialize)]
struct Document<'a> {
    params: Params<'a>,
    /// The best local optimum's metrics, as `simulate`'s summary has them.
    summary: &'a Summary,
    /// The index in `starts` of the local optimum reported.
    best: usize,
    starts: Vec<StartReport<'a>>,
    trajectory: Vec<Point>,
}

fn status_name(s: &SqpStatus) -> String {
    match s {
        SqpStatus::Converged => "converged".into(),
        SqpStatus::IterationLimit => "iteration_limit".into(),
        SqpStatus::RealTime => "real_time".into(),
        SqpStatus::QpFailed(e) => format!("qp_failed: {e}"),
        SqpStatus::NonFinite => "non_finite".into(),
    }
}

/// The thrusts `ux`, `uy` of a `simulate` or `optimal` document's trajectory.
fn read_init(path: &std::path::Path) -> Result<Vec<Vec2>, CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Io {
        context: format!("cannot read {}", path.display()),
        source,
    })?;
    let bad = |why: String| CliError::Input(format!("--init {}: {why}", path.display()));
    let doc: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let Some(steps) = doc.get("trajectory").and_then(|t| t.as_array()) else {
        return Err(bad("no `trajectory` array".into()));
    };
    steps
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let c = |k: &str| {
                p.get(k)
                    .and_then(|v| v.as_f64())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(format!("trajectory[{i}].{k} is missing or not finite")))
            };
            Ok([c("ux")?, c("uy")?])
        })
        .collect()
}

/// The starts' closed loops (in parallel) and the given thrusts, in the order: drift, the
/// MPC horizons, the files.
fn starts<F: FlowField + Clone + Sync>(
    flow: &F,
    cfg: &Config,
    value: Option<Arc<ValueTable>>,
    init: &[PathBuf],
) -> Result<Vec<Start>, CliError> {
    let (s, sc) = (&cfg.mpc, &cfg.scenario);
    let steps = sc.steps(s.dt);
    // The given thrusts first: a bad file is refused before the long work.
    let mut given = Vec::with_capacity(init.len());
    for path in init {
        let u = read_init(path)?;
        if u.len() != steps {
            return Err(CliError::Input(format!(
                "--init {}: {} thrusts, the scenario has {steps} steps",
                path.display(),
                u.len()
            )));
        }
        given.push(Start {
            kind: StartKind::Given {
                name: path.display().to_string(),
            },
            u,
        });
    }
    // The start horizons plain, and the value horizons with the table when there is one.
    let o = &cfg.optimal;
    let mut loops_of: Vec<(f64, Option<Arc<ValueTable>>)> =
        o.start_horizons.iter().map(|&h| (h, None)).collect();
    if let Some(v) = &value {
        loops_of.extend(o.value_horizons.iter().map(|&h| (h, Some(v.clone()))));
    }
    let bar = indicatif::ProgressBar::new((steps * loops_of.len()) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} MPC steps (starts)  eta {eta}",
        )
        .expect("static template"),
    );
    let done = AtomicU64::new(0);
    let loops: Vec<Option<Start>> = loops_of
        .par_iter()
        .map(|(h, v)| {
            let mut tick = |m: usize, _: usize| {
                if m.is_multiple_of(20) {
                    let d = done.fetch_add(20, Ordering::Relaxed) + 20;
                    bar.set_position(d);
                }
            };
            optimum::mpc_start(flow, s, sc, *h, v.clone(), &mut tick).map(|(st, _)| st)
        })
        .collect();
    bar.finish_and_clear();
    let mut out = vec![Start {
        kind: StartKind::Drift,
        u: vec![[0.0, 0.0]; steps],
    }];
    for ((h, _), st) in loops_of.iter().zip(loops) {
        match st {
            Some(st) => out.push(st),
            None => tracing::warn!(horizon = h, "the MPC start stopped early: left out"),
        }
    }
    out.extend(given);
    Ok(out)
}

/// The whole-mission solves in `flow`, written to `args.out`.
fn run_in<F: FlowField + Clone + Sync>(
    mut flow: F,
    cfg: &Config,
    value: Option<Arc<ValueTable>>,
    args: &OptimalArgs,
) -> Result<(), CliError> {
    let (s, sc) = (&cfg.mpc, &cfg.scenario);
    let steps = sc.steps(s.dt);
    let t_end = sc.t0 + steps as f64 * s.dt;
    flow.cover(sc.t0, t_end).map_err(|e| {
        CliError::Input(format!(
            "the flow does not cover the mission ({} .. {t_end}): {e}",
            sc.t0
        ))
    })?;
    let starts = starts(&flow, cfg, value, &args.init)?;
    let bar = indicatif::ProgressBar::new(starts.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} whole-mission solves")
            .expect("static template"),
    );
    let solved: Vec<(LocalOptimum, f64)> = starts
        .par_iter()
        .map(|st| {
            let t = Instant::now();
            let o = optimum::solve_one(&flow, s, sc, &cfg.optimal, st)
                .map_err(|e| CliError::Input(e.to_string()));
            bar.inc(1);
            let secs = if args.no_timing {
                0.0
            } else {
                t.elapsed().as_secs_f64()
            };
            o.map(|o| (o, secs))
        })
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();
    let (optima, secs): (Vec<LocalOptimum>, Vec<f64>) = solved.into_iter().unzip();
    let Some(best) = optimum::best(&optima) else {
        return Err(CliError::Other(
            "no start led to a finite trajectory in water".into(),
        ));
    };
    let b = &optima[best];
    let summary = Summary::of_metrics(&b.metrics, steps, b.x[steps]);
    let whole = optimum::whole_settings(s, sc, &cfg.optimal);
    let doc = Document {
        params: Params {
            config: cfg,
            r: s.r(),
            steps,
            whole: &whole,
        },
        summary: &summary,
        best,
        starts: optima
            .iter()
            .zip(&secs)
            .map(|(o, secs)| StartReport {
                start: &o.kind,
                start_score: &o.start,
                status: status_name(&o.status),
                iterations: o.iterations,
                kkt_residual: o.kkt_residual,
                in_water: o.in_water,
                score: &o.metrics,
                solve_s: *secs,
            })
            .collect(),
        trajectory: (0..steps)
            .map(|m| Point {
                t: sc.t0 + m as f64 * s.dt,
                x: b.x[m][0],
                y: b.x[m][1],
                ux: b.u[m][0],
                uy: b.u[m][1],
            })
            .collect(),
    };
    let mut json = serde_json::to_vec_pretty(&doc)
        .map_err(|e| CliError::Other(format!("cannot encode JSON: {e}")))?;
    json.push(b'\n');
    write_atomic(&args.out, &json)?;
    for (o, secs) in optima.iter().zip(&secs) {
        let name = match &o.kind {
            StartKind::Drift => "drift".to_string(),
            StartKind::Mpc { horizon, value } => {
                format!("MPC T_H {horizon}{}", if *value { " + value" } else { "" })
            }
            StartKind::Given { name } => name.clone(),
        };
        println!(
            "{name:<24} start J {:>10.4}  ->  J {:>10.4}  {} ({} iterations, {:.1} s)",
            o.start.j_total,
            o.metrics.j_total,
            status_name(&o.status),
            o.iterations,
            secs
        );
    }
    println!(
        "J_opt {:.6}  energy {:.6}  final error {:.4}",
        b.metrics.j_total, b.metrics.energy, b.metrics.final_error
    );
    Ok(())
}

/// Runs `flowguide optimal`.
pub fn run(args: &OptimalArgs) -> Result<(), CliError> {
    let mut cfg = resolve(args)?;
    let forecast = super::load_flow(&mut cfg)?;
    match cfg.load_plant_flow(&forecast)? {
        Some(_) if cfg.mpc.terminal.kind != TerminalKind::None => Err(CliError::Input(
            "invalid `mpc.terminal.kind` (--terminal): the value table is of `[flow]`, and the \
             optimum is solved in `[plant_flow]`; leave one of them out"
                .into(),
        )),
        Some(truth) => run_in(truth, &cfg, None, args),
        None => {
            let cache = args
                .terminal_cache
                .clone()
                .unwrap_or_else(super::terminal::default_cache_dir);
            let value = super::terminal::table_for(&cfg, &forecast.flow, &cache, true)?;
            run_in(forecast.flow, &cfg, value, args)
        }
    }
}

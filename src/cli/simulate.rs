//! `flowguide simulate`: load and override the config, run the closed loop, write the results.

use flowguide_io::clock::WallClock;
use std::path::PathBuf;

use clap::Args;

use super::output::{run_json, trajectory_csv, write_atomic};
use super::CliError;
use flowguide_config::closed_loop::ClosedLoop;
use flowguide_config::Config;
use flowguide_config::FlowSpec;
use flowguide_core::estimate::CorrectionMode;
use flowguide_core::flow::Vec2;
use flowguide_core::mpc::{Clock, Hessian, Mode, NoClock, Thrust};
use flowguide_core::sim::Feedback;
use flowguide_netcdf::GriddedSpec;
use flowguide_plot::draw as plot;

/// Arguments of `flowguide simulate`. Every flag overrides the config file's value.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// TOML config (sections `[flow]`, `[mpc]`, `[scenario]`); defaults are the paper's.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Prediction horizon T_H (model time).
    #[arg(long)]
    pub horizon: Option<f64>,
    /// Control step dt (model time).
    #[arg(long)]
    pub dt: Option<f64>,
    /// R / Q.
    #[arg(long = "r-over-q")]
    pub r_over_q: Option<f64>,
    /// State weight Q.
    #[arg(long)]
    pub q: Option<f64>,
    /// Terminal weight Q_f.
    #[arg(long = "q-terminal")]
    pub q_terminal: Option<f64>,
    /// Thrust limit umax (model length / time).
    #[arg(long)]
    pub umax: Option<f64>,
    /// Thrust limit shape: box (|u_x|,|u_y| <= umax) or round (|u| <= umax).
    #[arg(long)]
    pub thrust: Option<Thrust>,
    #[command(flatten)]
    pub flow: super::FlowArgs,
    /// The truth the vehicle drifts in, a gridded current (CF NetCDF), while the MPC plans in
    /// `--flow` / `[flow]` (the forecast); overrides `[plant_flow]`'s flow, keeps its
    /// `time_shift` and `eddies`.
    #[arg(long = "plant-flow", value_name = "FILE.nc")]
    pub plant_flow: Option<PathBuf>,
    /// On-line correction of the forecast from the vehicle's fixes: off, on (the estimators
    /// with their guard), bias, kalman, phase or field.
    #[arg(long)]
    pub correction: Option<CorrectionMode>,
    /// Time constant of the correction's filter (model time).
    #[arg(long = "correction-tau")]
    pub correction_tau: Option<f64>,
    /// Standard deviation of a position fix per axis (model length; 0: exact).
    #[arg(long = "fix-noise")]
    pub fix_noise: Option<f64>,
    /// A position fix every N control steps (dead reckoning between; 1: every step).
    #[arg(long = "fix-every")]
    pub fix_every: Option<usize>,
    /// Run length (model time).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Start position X,Y (a negative X as `--start -1,0`).
    #[arg(long, value_parser = super::parse_point, allow_hyphen_values = true)]
    pub start: Option<Vec2>,
    /// Goal position X,Y.
    #[arg(long, value_parser = super::parse_point, allow_hyphen_values = true)]
    pub goal: Option<Vec2>,
    /// RK4 substeps per step in the simulated plant.
    #[arg(long = "plant-substeps")]
    pub plant_substeps: Option<usize>,
    /// What the MPC plans from: plant (the vehicle's state) or prediction (its own previous
    /// plan's next state, as the seed's sweep scripts do).
    #[arg(long)]
    pub feedback: Option<Feedback>,
    /// sqp (converged every step) or rti (one QP per step).
    #[arg(long)]
    pub mode: Option<Mode>,
    /// QP Hessian: exact (Lagrangian, convexified) or gauss-newton (cost only).
    #[arg(long)]
    pub hessian: Option<Hessian>,
    /// Solve every QP with Clarabel (skip the active-set shortcut and the Riccati interior point).
    #[arg(long = "no-qp-shortcut")]
    pub no_qp_shortcut: bool,
    /// Start every solve cold from the drift trajectory (no warm start from the last plan).
    #[arg(long = "no-warm-start")]
    pub no_warm_start: bool,
    /// Terminal cost-to-go of the MPC: none, or value (the relative value function of the
    /// flow, built for the run's flow and weights or read from the cache).
    #[arg(long)]
    pub terminal: Option<flowguide_core::mpc::TerminalKind>,
    /// Where value tables are cached (default `$XDG_CACHE_HOME/flowguide/terminal` or
    /// `~/.cache/flowguide/terminal`).
    #[arg(long = "terminal-cache", value_name = "DIR")]
    pub terminal_cache: Option<PathBuf>,
    /// Keep each step's predicted horizon in the JSON.
    #[arg(long)]
    pub predictions: bool,
    /// Report solve times as 0, so that the same input gives byte-identical output.
    #[arg(long = "no-timing")]
    pub no_timing: bool,
    /// Draw the trajectory over the flow to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Also write the trajectory as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// The run document (JSON).
    #[arg(long)]
    pub out: PathBuf,
}

/// The config file (or the defaults) with the flags applied, validated.
pub fn resolve(args: &SimulateArgs) -> Result<Config, CliError> {
    let mut cfg = super::load_config(args.config.as_deref())?;
    let m = &mut cfg.mpc;
    macro_rules! set {
        ($dst:expr, $src:expr) => {
            if let Some(v) = $src {
                $dst = v;
            }
        };
    }
    set!(m.horizon, args.horizon);
    set!(m.dt, args.dt);
    set!(m.r_over_q, args.r_over_q);
    set!(m.q, args.q);
    set!(m.q_terminal, args.q_terminal);
    set!(m.umax, args.umax);
    set!(m.thrust, args.thrust);
    set!(m.mode, args.mode);
    set!(m.hessian, args.hessian);
    if args.no_qp_shortcut {
        m.qp_shortcut = false;
    }
    if args.no_warm_start {
        m.warm_start = false;
    }
    set!(m.terminal.kind, args.terminal);
    set!(m.correction.mode, args.correction);
    set!(m.correction.time_constant, args.correction_tau);
    args.flow.apply(&mut cfg)?;
    if let Some(path) = &args.plant_flow {
        let plant = cfg.plant_flow.get_or_insert_with(Default::default);
        plant.base = Some(FlowSpec::Gridded(GriddedSpec::for_file(path)));
    }
    set!(cfg.scenario.duration, args.duration);
    set!(cfg.scenario.sensing.noise, args.fix_noise);
    set!(cfg.scenario.sensing.fix_every, args.fix_every);
    set!(cfg.scenario.start, args.start);
    set!(cfg.scenario.goal, args.goal);
    set!(cfg.scenario.plant_substeps, args.plant_substeps);
    set!(cfg.scenario.feedback, args.feedback);
    cfg.validate()?;
    Ok(cfg)
}

/// Runs `flowguide simulate`.
pub fn run(args: &SimulateArgs) -> Result<(), CliError> {
    let mut cfg = resolve(args)?;
    let total = cfg.scenario.steps(cfg.mpc.dt);
    tracing::info!(
        horizon = cfg.mpc.horizon,
        dt = cfg.mpc.dt,
        r_over_q = cfg.mpc.r_over_q,
        steps = total,
        "simulate"
    );
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  eta {eta}")
            .expect("static template"),
    );
    let wall = WallClock::new();
    let clock: &dyn Clock = if args.no_timing { &NoClock } else { &wall };
    let mut progress = |done: usize, _total: usize| {
        if done.is_multiple_of(20) || done == total {
            bar.set_position(done as u64);
        }
    };
    let forecast = super::load_flow(&mut cfg)?;
    let cache = args
        .terminal_cache
        .clone()
        .unwrap_or_else(super::terminal::default_cache_dir);
    let terminal = super::terminal::table_for(&cfg, &forecast.flow, &cache, true)?;
    let ClosedLoop { run, flow } =
        cfg.run_closed_loop_with(forecast, terminal, clock, args.predictions, &mut progress)?;
    bar.finish_and_clear();

    let s = &run.summary;
    tracing::info!(
        j_total = s.j_total,
        energy = s.energy,
        final_error = s.final_error,
        fallbacks = s.fallbacks,
        solve_ms_median = s.solve_ms.median,
        "done"
    );
    let json = run_json(&cfg, &run)?;
    write_atomic(&args.out, &json)?;
    if let Some(path) = &args.csv {
        write_atomic(path, &trajectory_csv(&run.records))?;
    }
    if let Some(path) = &args.plot {
        let png = plot::trajectory_png(&flow, &cfg.mpc, &cfg.scenario, &run.records)?;
        write_atomic(path, &png)?;
    }
    if !run.end.is_completed() {
        eprintln!(
            "the run stopped after {} of {total} steps: {:?}",
            run.records.len(),
            run.end
        );
    }
    println!(
        "j_total {:.6}  j_state {:.6}  j_control {:.6}  energy {:.6}  final error {:.4}  fallbacks {}  solve ms median {:.3}",
        s.j_total, s.j_state, s.j_control, s.energy, s.final_error, s.fallbacks, s.solve_ms.median
    );
    // The value table's predictions of what was left to pay, against what was spent.
    for c in s.to_go.iter().flatten() {
        println!("{c}");
    }
    Ok(())
}

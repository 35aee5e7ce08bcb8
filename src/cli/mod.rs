//! The command-line edge: argument parsing, files, the wall clock, progress bars.
//!
//! Exit codes: 0 success, 2 bad input (a usage error, an invalid or unknown config field, a
//! malformed number; the message names the field), 1 anything else (I/O).
//! Outputs are written atomically (a temporary file renamed into place), so a failed run
//! leaves no half-written file behind.

pub mod along;
pub mod analyze;
pub mod flow;
pub mod ftle;
pub mod guide;
pub mod optimal;
pub mod output;
pub mod plot;
pub mod simulate;
pub mod sweep;
pub mod terminal;

use clap::{Parser, Subcommand};

use flowguide_config::{Config, ConfigError, FlowSpec, InvalidField, LoadedFlow};
use flowguide_core::frames::UtcTime;
use flowguide_netcdf::GriddedSpec;
use flowguide_plot::PlotError;

/// The `flowguide` command line.
#[derive(Debug, Parser)]
#[command(
    name = "flowguide",
    version,
    about = "Energy-optimal MPC guidance in unsteady currents"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the closed loop (MPC + simulated vehicle) and write its trajectory and metrics.
    Simulate(simulate::SimulateArgs),
    /// The whole-mission optimum: the open-loop optimal control of the scenario, from several
    /// starts (no thrust, MPC closed loops), the yardstick of every horizon's cost.
    Optimal(optimal::OptimalArgs),
    /// Compute FTLE fields of the double gyre (forward: repelling, backward: attracting).
    Ftle(ftle::FtleArgs),
    /// Sample forward / backward FTLE along a simulated run and find its ridge crossings.
    FtleAlong(along::AlongArgs),
    /// Run a parameter sweep (one closed-loop run per point, in parallel), or merge shards.
    Sweep(sweep::SweepCmd),
    /// Analyse a run (orbit, spectrum, histograms, FTLE crossings) or a sweep (fronts, bifurcations).
    Analyze(analyze::AnalyzeArgs),
    /// Draw one of the seed paper's figures (PNG; `animation` writes a GIF).
    Plot(plot::PlotCmd),
    /// Run the MAVLink guidance (companion computer) against a vehicle, e.g. flowguide-sitl.
    Guide(guide::GuideArgs),
    /// Gridded currents: export a flow to CF NetCDF, write the synthetic ocean, describe a file.
    #[command(subcommand)]
    Flow(flow::FlowCmd),
}

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: exit code 2.
    #[error("{0}")]
    Input(String),
    /// Anything else: exit code 1.
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Other(String),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            _ => 1,
        }
    }
}

impl From<InvalidField> for CliError {
    fn from(e: InvalidField) -> Self {
        let flag = flag_for(&e.field)
            .map(|f| format!(" (--{f})"))
            .unwrap_or_default();
        CliError::Input(format!("invalid `{}`{flag}: {}", e.field, e.reason))
    }
}

impl From<PlotError> for CliError {
    fn from(e: PlotError) -> Self {
        CliError::Other(e.to_string())
    }
}

impl From<ConfigError> for CliError {
    fn from(e: ConfigError) -> Self {
        match e {
            ConfigError::Invalid(f) => f.into(),
            ConfigError::Parse { .. } => CliError::Input(e.to_string()),
            ConfigError::Read { path, source } => CliError::Io {
                context: format!("cannot read config {path}"),
                source,
            },
            ConfigError::Flow(e) if e.is_bad_input() => CliError::Input(e.to_string()),
            ConfigError::Flow(e) => CliError::Other(e.to_string()),
        }
    }
}

/// The command-line flag that sets a config field, where there is one.
fn flag_for(field: &str) -> Option<&'static str> {
    Some(match field {
        "mpc.horizon" => "horizon",
        "mpc.dt" => "dt",
        "mpc.r_over_q" => "r-over-q",
        "mpc.q" => "q",
        "mpc.q_terminal" => "q-terminal",
        "mpc.umax" => "umax",
        "flow.amplitude" => "amplitude",
        "flow.epsilon" => "epsilon",
        "flow.omega" => "omega",
        "scenario.duration" => "duration",
        "scenario.start" => "start",
        "scenario.goal" => "goal",
        "scenario.plant_substeps" => "plant-substeps",
        "scenario.t0" => "start-time",
        "flow.file" => "flow",
        "vehicle.speedup" => "speedup",
        _ => return None,
    })
}

/// The flow flags shared by the subcommands; each overrides the config's `[flow]`.
#[derive(Debug, Clone, clap::Args)]
pub struct FlowArgs {
    /// Double-gyre amplitude A.
    #[arg(long)]
    pub amplitude: Option<f64>,
    /// Double-gyre epsilon.
    #[arg(long)]
    pub epsilon: Option<f64>,
    /// Double-gyre angular frequency omega (rad / model time).
    #[arg(long)]
    pub omega: Option<f64>,
    /// A gridded current (CF NetCDF: HYCOM, CMEMS, ... ) instead of the config's `[flow]`;
    /// the config's other gridded fields (variable names, depth) are kept if it has them.
    #[arg(long = "flow", value_name = "FILE.nc")]
    pub file: Option<std::path::PathBuf>,
    /// The run's start, a UTC date-time inside the file's span (e.g. 2024-01-02T06:00:00Z):
    /// model time 0 (`frames.epoch`), with `scenario.t0 = 0`.
    #[arg(long = "start-time", value_name = "UTC")]
    pub start_time: Option<UtcTime>,
}

impl FlowArgs {
    /// Applies the given flags to `cfg` (the gyre's are refused for another kind).
    pub fn apply(&self, cfg: &mut Config) -> Result<(), CliError> {
        if let Some(path) = &self.file {
            cfg.flow = match std::mem::take(&mut cfg.flow) {
                FlowSpec::Gridded(g) => FlowSpec::Gridded(GriddedSpec {
                    file: path.clone(),
                    ..g
                }),
                FlowSpec::Model(_) => FlowSpec::Gridded(GriddedSpec::for_file(path)),
            };
        }
        if let Some(t) = self.start_time {
            cfg.frames.epoch = Some(t);
            cfg.frames.t0 = 0.0;
            cfg.scenario.t0 = 0.0;
        }
        if self.amplitude.is_none() && self.epsilon.is_none() && self.omega.is_none() {
            return Ok(());
        }
        let kind = cfg.flow.kind();
        let Some(g) = cfg.flow.model_mut().and_then(|f| f.as_double_gyre_mut()) else {
            return Err(CliError::Input(format!(
                "--amplitude / --epsilon / --omega set the double gyre, but `flow.kind` is `{kind}`"
            )));
        };
        if let Some(v) = self.amplitude {
            g.amplitude = v;
        }
        if let Some(v) = self.epsilon {
            g.epsilon = v;
        }
        if let Some(v) = self.omega {
            g.omega = v;
        }
        Ok(())
    }

    /// The config at `path` (or the defaults) with these flags applied, its flow and frames
    /// validated (its other sections are not checked), and its flow loaded about
    /// `frames.epoch`: for the commands that only read the flow.
    pub fn load(&self, path: Option<&std::path::Path>) -> Result<(Config, LoadedFlow), CliError> {
        let mut cfg = load_config(path)?;
        self.apply(&mut cfg)?;
        cfg.flow.validate()?;
        cfg.frames.validate()?;
        let loaded = cfg
            .flow
            .load(&cfg.frames, cfg.frames.epoch)
            .map_err(ConfigError::from)?;
        Ok((cfg, loaded))
    }
}

/// The validated config's flow, loaded (a gridded file opened); errors name the file. The
/// epoch it was read about is written into `cfg.frames`, so that the outputs (which carry the
/// config) say what model time 0 is.
pub fn load_flow(cfg: &mut Config) -> Result<LoadedFlow, CliError> {
    let loaded = cfg.load_flow()?;
    cfg.frames = cfg.frames_of(&loaded);
    if let Some(info) = &loaded.file {
        tracing::info!(
            file = %info.path,
            u = %info.u,
            v = %info.v,
            nx = info.nx,
            ny = info.ny,
            frames = info.frames,
            first = %info.first_time,
            last = %info.last_time,
            "gridded current"
        );
    }
    Ok(loaded)
}

/// The config at `path` for a command that draws the seed's figures of an analytic flow
/// (a gridded `[flow]` is refused).
pub fn load_model_config(path: Option<&std::path::Path>) -> Result<Config, CliError> {
    let cfg = load_config(path)?;
    if cfg.flow.model().is_none() {
        return Err(CliError::Input(format!(
            "`flowguide plot` draws the seed's figures of an analytic flow; `flow.kind` is `{}` (use `simulate --plot` or `ftle --plot` for a gridded current)",
            cfg.flow.kind()
        )));
    }
    Ok(cfg)
}

/// The config file at `path`, or the defaults; unknown keys are errors (not yet validated).
pub fn load_config(path: Option<&std::path::Path>) -> Result<flowguide_config::Config, CliError> {
    Ok(flowguide_config::load_config(path)?)
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Optimal(args) => optimal::run(&args),
        Command::Ftle(args) => ftle::run(&args),
        Command::FtleAlong(args) => along::run(&args),
        Command::Guide(args) => guide::run(&args),
        Command::Sweep(cmd) => sweep::run(&cmd),
        Command::Analyze(args) => analyze::run(&args),
        Command::Plot(cmd) => plot::run(&cmd),
        Command::Flow(cmd) => flow::run(&cmd),
    }
}

/// `X,Y` as two finite numbers. Every argument parsed by it takes `allow_hyphen_values = true`:
/// clap reads `-1,0` as a flag otherwise (its negative-number rule does not cover the comma).
pub(crate) fn parse_point(s: &str) -> Result<flowguide_core::flow::Vec2, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 2 {
        return Err(format!("expected X,Y, got `{s}`"));
    }
    let mut p = [0.0; 2];
    for (i, part) in parts.iter().enumerate() {
        p[i] = part
            .trim()
            .parse::<f64>()
            .map_err(|e| format!("`{part}`: {e}"))?;
    }
    Ok(p)
}

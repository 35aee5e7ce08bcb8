//! `flowguide plot FIGURE`: the seed paper's figures as PNG (and one animated GIF), each
//! from one command. Runs are simulated here (with `NoClock`, so a figure depends only on
//! its inputs); sweep panels read a `flowguide sweep` file. Each figure's module gathers its
//! data (runs, series, fronts, FTLE fields); `flowguide-plot` draws it.
//!
//! | figure | module | seed | what it shows |
//! |---|---|---|---|
//! | `rq` | [`rq`] | Fig. 2, appendix | trajectories for several R/Q at one horizon, coloured by `|u|^2`; cost against R/Q (linear axis on a linear grid) |
//! | `horizon` | [`horizon`] | Fig. 3 | trajectories for several horizons at one R/Q; cost against T_H |
//! | `ridge` | [`ridge`] | Fig. 4 | the energy spike at a repelling-ridge crossing, with the prediction bundle |
//! | `orbit` | [`orbit`] | Fig. 5 | the settled orbit and the amplitude spectrum of `|u|^2` |
//! | `frequency` | [`frequency`] | Fig. 6 | settled orbits at several gyre frequencies |
//! | `pareto` | [`pareto`] | Fig. 7 | energy against state error per horizon (a panel per other swept value), fronts, break points, ringed runs |
//! | `histograms` | [`histograms`] | Fig. 8, appendix | `|u|` vs `|v|`, headings, `u_x` vs `v_x`, `u_y` vs `v_y` |
//! | `animation` | [`animation`] | Fig. 1 | GIF: the run over the moving FTLE field with the predicted horizon |
//!
//! Axes are model units (x east, y north); trajectories are coloured by `|u|^2`; costs and
//! fronts are in the `--metric` convention (`squared`, or the seed's code's `authors` sums).
//! The runs and panels the figures share are in [`runs`], the cost series in [`costs`].

pub mod animation;
pub mod costs;
pub mod frequency;
pub mod histograms;
pub mod horizon;
pub mod orbit;
pub mod pareto;
pub mod ridge;
pub mod rq;
pub mod runs;

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::output::write_atomic;
use super::CliError;
use flowguide_config::Config;

/// `flowguide plot`.
#[derive(Debug, Clone, Args)]
pub struct PlotCmd {
    #[command(subcommand)]
    pub figure: Figure,
}

/// The figures.
#[derive(Debug, Clone, Subcommand)]
pub enum Figure {
    /// Trajectories for several R/Q at one horizon, and cost against R/Q (seed Fig. 2).
    Rq(rq::RqArgs),
    /// Trajectories for several horizons at one R/Q, and cost against T_H (seed Fig. 3).
    Horizon(horizon::HorizonArgs),
    /// The energy spike at a repelling FTLE ridge, with the prediction bundle (seed Fig. 4).
    Ridge(ridge::RidgeArgs),
    /// The settled orbit and the spectrum of the instantaneous energy (seed Fig. 5).
    Orbit(orbit::OrbitArgs),
    /// Settled orbits at several gyre frequencies (seed Fig. 6).
    Frequency(frequency::FrequencyArgs),
    /// Energy against state error from a sweep, fronts and break points (seed Fig. 7).
    Pareto(pareto::ParetoArgs),
    /// Thrust against flow: magnitudes, headings, components (seed Fig. 8 and appendix).
    Histograms(histograms::HistogramArgs),
    /// An animated GIF of a run over the moving FTLE field (seed Fig. 1).
    Animation(animation::AnimationArgs),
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

/// The one run a single-run figure draws: its horizon and R/Q.
#[derive(Debug, Clone, Args)]
pub struct RunPoint {
    #[arg(long, default_value_t = 4.0)]
    pub horizon: f64,
    #[arg(long = "r-over-q", default_value_t = 2.0)]
    pub r_over_q: f64,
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

/// Runs `flowguide plot FIGURE`.
pub fn run(cmd: &PlotCmd) -> Result<(), CliError> {
    let (bytes, out) = match &cmd.figure {
        Figure::Rq(a) => (rq::figure(a)?, &a.common.out),
        Figure::Horizon(a) => (horizon::figure(a)?, &a.common.out),
        Figure::Ridge(a) => (ridge::figure(a)?, &a.common.out),
        Figure::Orbit(a) => (orbit::figure(a)?, &a.common.out),
        Figure::Frequency(a) => (frequency::figure(a)?, &a.common.out),
        Figure::Pareto(a) => (pareto::figure(a)?, &a.out),
        Figure::Histograms(a) => (histograms::figure(a)?, &a.common.out),
        Figure::Animation(a) => (animation::figure(a)?, &a.common.out),
    };
    write_atomic(out, &bytes)?;
    println!("-> {}", out.display());
    Ok(())
}

//! What the two binaries parse alike: the run config with a speedup and sensing overrides, GCS
//! links and link faults.

use std::path::Path;

use flowguide_config::{load_config, Config, ConfigError};
use flowguide_core::validate::InvalidField;
use flowguide_mavlink::signing::Key;
use flowguide_mavlink::udp::Endpoint;
use flowguide_vehicle::faults::FaultSettings;
use flowguide_vehicle::signing::SigningOptions;

/// Where the vehicle serves a ground station when no `--gcs` is given (as ArduPilot SITL).
pub const DEFAULT_GCS: &str = "udpout:127.0.0.1:14550";

/// The validated config at `path` (or the defaults) with `speedup` and `sensing` applied.
pub fn config(
    path: Option<&Path>,
    speedup: Option<f64>,
    sensing: &SensingArgs,
) -> Result<Config, ConfigError> {
    let mut cfg = load_config(path)?;
    if let Some(s) = speedup {
        cfg.vehicle.speedup = s;
    }
    sensing.apply(&mut cfg);
    cfg.validate()?;
    Ok(cfg)
}

/// The vehicle's position fixes (overrides of `[vehicle.sensing]`, see
/// [`flowguide_vehicle::sensing`]); times are vehicle seconds.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SensingArgs {
    /// Standard deviation of a position fix per horizontal axis (m; `vehicle.sensing.noise_m`).
    #[arg(long = "fix-noise-m")]
    pub noise_m: Option<f64>,
    /// Vehicle seconds between position fixes, 0 = every report (`vehicle.sensing.fix_interval_s`).
    #[arg(long = "fix-interval-s")]
    pub fix_interval_s: Option<f64>,
    /// Seed of the fixes' noise (`vehicle.sensing.seed`).
    #[arg(long = "fix-seed")]
    pub seed: Option<u64>,
}

impl SensingArgs {
    /// Writes the overrides given into `cfg` (validated with the rest of it).
    pub fn apply(&self, cfg: &mut Config) {
        let s = &mut cfg.vehicle.sensing;
        if let Some(v) = self.noise_m {
            s.noise_m = v;
        }
        if let Some(v) = self.fix_interval_s {
            s.fix_interval_s = v;
        }
        if let Some(v) = self.seed {
            s.seed = v;
        }
    }
}

/// `[vehicle.signing]` as the vehicle takes it, its key read from `key_file`; the error names
/// the field and the file, never the key.
pub fn vehicle_signing(cfg: &Config) -> Result<SigningOptions, String> {
    let Some(s) = &cfg.vehicle.signing else {
        return Ok(SigningOptions::default());
    };
    let key = match &s.key_file {
        None => None,
        Some(f) => Some(
            Key::load(Path::new(f))
                .map_err(|e| format!("invalid `vehicle.signing.key_file`: {e}"))?,
        ),
    };
    Ok(SigningOptions {
        key,
        allow_setup: s.allow_setup,
    })
}

/// The `--gcs` endpoints, or [`DEFAULT_GCS`] if none.
pub fn gcs_endpoints(urls: &[String]) -> Result<Vec<Endpoint>, String> {
    let default = [DEFAULT_GCS.to_string()];
    let urls = if urls.is_empty() { &default[..] } else { urls };
    urls.iter()
        .map(|u| u.parse().map_err(|e| format!("--gcs: {e}")))
        .collect()
}

/// Faults injected on the companion link (see [`flowguide_vehicle::faults`]); times are
/// vehicle seconds.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct FaultArgs {
    /// Fraction of datagrams from the guidance dropped.
    #[arg(long = "loss-in", default_value_t = 0.0)]
    pub loss_in: f64,
    /// Fraction of datagrams to the guidance dropped.
    #[arg(long = "loss-out", default_value_t = 0.0)]
    pub loss_out: f64,
    /// Delay of every datagram each way (vehicle s).
    #[arg(long = "latency-s", default_value_t = 0.0)]
    pub latency_s: f64,
    /// Extra uniform delay in [0, J) (vehicle s).
    #[arg(long = "jitter-s", default_value_t = 0.0)]
    pub jitter_s: f64,
    /// A silent window START,LENGTH (vehicle s): nothing crosses the link (repeat for several).
    #[arg(long = "silence", value_parser = parse_window)]
    pub silence: Vec<(f64, f64)>,
    /// Seed of the loss and jitter draws.
    #[arg(long = "fault-seed", default_value_t = 1)]
    pub seed: u64,
}

fn parse_window(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("expected START,LENGTH, got `{s}`"))?;
    let p = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("`{v}`: {e}"));
    Ok((p(a)?, p(b)?))
}

impl FaultArgs {
    /// The validated fault settings.
    pub fn settings(&self) -> Result<FaultSettings, InvalidField> {
        let s = FaultSettings {
            loss_in: self.loss_in,
            loss_out: self.loss_out,
            latency_s: self.latency_s,
            jitter_s: self.jitter_s,
            silences: self.silence.clone(),
            seed: self.seed,
        };
        s.validate()?;
        Ok(s)
    }
}

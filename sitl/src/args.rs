//! What the two binaries parse alike: the run config with a speedup override, and GCS links.

use std::path::Path;

use flowguide::cli::{load_config, CliError};
use flowguide::config::Config;
use flowguide::link::udp::Endpoint;

/// Where the vehicle serves a ground station when no `--gcs` is given (as ArduPilot SITL).
pub const DEFAULT_GCS: &str = "udpout:127.0.0.1:14550";

/// The validated config at `path` (or the defaults) with `speedup` applied.
pub fn config(path: Option<&Path>, speedup: Option<f64>) -> Result<Config, CliError> {
    let mut cfg = load_config(path)?;
    if let Some(s) = speedup {
        cfg.vehicle.speedup = s;
    }
    cfg.validate()?;
    Ok(cfg)
}

/// The `--gcs` endpoints, or [`DEFAULT_GCS`] if none.
pub fn gcs_endpoints(urls: &[String]) -> Result<Vec<Endpoint>, CliError> {
    let default = [DEFAULT_GCS.to_string()];
    let urls = if urls.is_empty() { &default[..] } else { urls };
    urls.iter()
        .map(|u| {
            u.parse()
                .map_err(|e| CliError::Input(format!("--gcs: {e}")))
        })
        .collect()
}

//! # flowguide-config
//!
//! flowguide's TOML files: the run configuration, composed of each layer's own settings (the
//! flow, the MPC, the scenario and the frames from the core, `[vehicle]` from the vehicle,
//! `[guidance]` from the guidance), and sweep specifications over it.
//!
//! Every table rejects unknown keys, every field has the seed paper's value as its default and
//! a documented unit (model units: lengths in domain units, times in model time units), and
//! [`Config::validate`] names the first offending field. `config/paper.toml` spells out the
//! defaults.
//!
//! | module | what it does |
//! |---|---|
//! | (this) | [`Config`]: the file, loading, validation, and each layer's view of it |
//! | [`flow`] | the `[flow]` table: a core model or a gridded file (`kind = "gridded"`), and loading it; `[plant_flow]`, the truth beside it |
//! | [`closed_loop`] | one closed-loop run of a config: the forecast, the truth, who plans in which |
//! | [`sweep`] | sweep files: axes over a base config, points, and one closed-loop run per point |

pub mod closed_loop;
pub mod flow;
pub mod sweep;

pub use flow::{FlowSpec, LoadedFlow, PlantFlowSpec};

use std::path::Path;

use serde::{Deserialize, Serialize};

use flowguide_core::flow::{Domain, Flow, FlowField, Perturbed};
use flowguide_core::frames::ModelFrame;
use flowguide_core::mpc::MpcSettings;
use flowguide_core::optimum::OptimumSettings;
use flowguide_core::sim::Scenario;
pub use flowguide_core::validate::{check_min, invalid, InvalidField};
use flowguide_guidance_settings::{GuidanceConfig, GuidanceSettings};
use flowguide_vehicle_settings::{VehicleConfig, VehicleSettings};

/// Why a configuration could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config {path}: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot parse config {path}: {message}")]
    Parse { path: String, message: String },
    #[error(transparent)]
    Invalid(#[from] InvalidField),
    /// The flow's file cannot be used.
    #[error(transparent)]
    Flow(#[from] flowguide_netcdf::NetcdfError),
}

/// Everything `flowguide simulate` needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The background current (`kind` picks the model or a gridded file; default the double
    /// gyre). [`Config::load_flow`] makes it a flow.
    pub flow: FlowSpec,
    /// The truth the vehicle drifts in, when it is not the forecast `[flow]` (the SITL
    /// vehicle's current and `simulate`'s plant; the planner keeps `[flow]`). Default none:
    /// the vehicle drifts in the flow the planner plans in.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plant_flow: Option<PlantFlowSpec>,
    /// The controller.
    pub mpc: MpcSettings,
    /// The closed-loop run.
    pub scenario: Scenario,
    /// Scales and origin tying the model frame to the vehicle's (MAVLink edge only).
    pub frames: ModelFrame,
    /// The bundled SITL vehicle.
    pub vehicle: VehicleSettings,
    /// The MAVLink guidance process.
    pub guidance: GuidanceSettings,
    /// `flowguide optimal`'s whole-mission solve (serialised only when not the defaults).
    #[serde(skip_serializing_if = "OptimumSettings::is_default")]
    pub optimal: OptimumSettings,
}

impl ConfigError {
    /// The process exit code for this error: 2 for a file that does not parse or validate
    /// (bad input), 1 for one that cannot be read.
    pub fn exit_code(&self) -> i32 {
        match self {
            ConfigError::Read { .. } => 1,
            ConfigError::Flow(e) if !e.is_bad_input() => 1,
            _ => 2,
        }
    }
}

/// The config file at `path`, or the defaults; unknown keys are errors (not yet validated).
pub fn load_config(path: Option<&Path>) -> Result<Config, ConfigError> {
    match path {
        Some(p) => Config::load(p),
        None => Ok(Config::default()),
    }
}

impl Config {
    /// Parses a TOML text (unknown keys are errors).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        Ok(cfg)
    }

    /// Reads and parses the config file at `path` (not yet validated).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Checks every field; the error names the first bad one. A gridded flow's domain, land
    /// and time span are checked when it is loaded ([`Config::load_flow`]).
    pub fn validate(&self) -> Result<(), InvalidField> {
        self.flow.validate()?;
        if let Some(p) = &self.plant_flow {
            p.validate()?;
        }
        self.mpc.validate()?;
        let everywhere = Domain {
            x_min: f64::NEG_INFINITY,
            x_max: f64::INFINITY,
            y_min: f64::NEG_INFINITY,
            y_max: f64::INFINITY,
        };
        let domain = self.flow.model().map_or(everywhere, |f| f.domain());
        self.scenario.validate(&domain, self.mpc.dt)?;
        self.frames.validate()?;
        self.vehicle.validate()?;
        self.guidance.validate()?;
        self.optimal.validate(self.mpc.dt)?;
        Ok(())
    }

    /// The validated config's forecast `[flow]`, ready to run, with the epoch its times are
    /// about: `[frames] epoch`, or a gridded file's first time when that is not set (the
    /// config is not changed; [`LoadedFlow::epoch`] says which). The scenario's start and goal
    /// are checked to be in its water and its start time inside its data.
    pub fn load_flow(&self) -> Result<LoadedFlow, ConfigError> {
        let loaded = self.flow.load(&self.frames, self.frames.epoch)?;
        if let Some((start, end)) = loaded.flow.data_span() {
            flow::check_water(&loaded.flow, "scenario.start", self.scenario.start)?;
            flow::check_water(&loaded.flow, "scenario.goal", self.scenario.goal)?;
            let t0 = self.scenario.t0;
            if !(t0 >= start && t0 <= end) {
                let epoch = loaded.epoch.expect("a gridded flow has an epoch");
                let utc = |t: f64| self.frames.model_time_to_utc(epoch, t);
                return Err(invalid(
                    "scenario.t0",
                    format!(
                        "the run starts at {} (model time {t0}), outside the data ({} to {})",
                        utc(t0),
                        utc(start),
                        utc(end)
                    ),
                )
                .into());
            }
        }
        Ok(loaded)
    }

    /// The truth the plant drifts in beside the loaded `forecast`, if `[plant_flow]` is set (a
    /// file is opened in the forecast's frame and read about the forecast's epoch, so both
    /// share one model time; the start is checked to be in its water).
    pub fn load_plant_flow(
        &self,
        forecast: &LoadedFlow,
    ) -> Result<Option<Perturbed<Flow>>, ConfigError> {
        let Some(spec) = &self.plant_flow else {
            return Ok(None);
        };
        let truth = spec.load(forecast, &self.frames)?;
        if truth.data_span().is_some() {
            flow::check_water(truth.base(), "plant_flow", self.scenario.start)?;
        }
        Ok(Some(truth))
    }

    /// The current a vehicle drifts in: [`Config::load_plant_flow`]'s truth, or the `forecast`
    /// itself (bitwise: unperturbed) when `[plant_flow]` is not set.
    pub fn load_vehicle_flow(&self, forecast: &LoadedFlow) -> Result<Perturbed<Flow>, ConfigError> {
        Ok(self
            .load_plant_flow(forecast)?
            .unwrap_or_else(|| Perturbed::new(forecast.flow.clone(), &Default::default())))
    }

    /// `[frames]` with the epoch `loaded` was read about (what the run's UTC times are about).
    pub fn frames_of(&self, loaded: &LoadedFlow) -> ModelFrame {
        ModelFrame {
            epoch: loaded.epoch.or(self.frames.epoch),
            ..self.frames.clone()
        }
    }

    /// What the guidance runs on.
    pub fn guidance_config(&self) -> GuidanceConfig {
        GuidanceConfig {
            mpc: self.mpc.clone(),
            frames: self.frames.clone(),
            guidance: self.guidance.clone(),
            goal: self.scenario.goal,
        }
    }

    /// What the vehicle runs on: its settings, the frames, the MPC's thrust limit, the start.
    pub fn vehicle_config(&self) -> VehicleConfig {
        VehicleConfig {
            vehicle: self.vehicle.clone(),
            frames: self.frames.clone(),
            umax: self.mpc.umax,
            start: self.scenario.start,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_the_papers() {
        let c = Config::default();
        c.validate().unwrap();
        assert_eq!(c.scenario.start, [2.0, 1.0]);
        assert_eq!(c.scenario.goal, [0.5, 0.5]);
        assert_eq!(
            c.flow.model().unwrap().as_double_gyre().unwrap().amplitude,
            0.1
        );
        assert_eq!(c.mpc.dt, 0.1);
        assert_eq!(c.mpc.umax, 0.1);
    }

    #[test]
    fn unknown_keys_are_refused() {
        let e = Config::from_toml_str("[mpc]\nhorizn = 3.0\n", "t").unwrap_err();
        assert!(e.to_string().contains("horizn"), "{e}");
    }

    #[test]
    fn errors_name_the_field() {
        let mut c = Config::default();
        c.mpc.dt = -1.0;
        assert_eq!(c.validate().unwrap_err().field, "mpc.dt");
        let mut c = Config::default();
        c.scenario.start = [2.5, 0.5];
        assert_eq!(c.validate().unwrap_err().field, "scenario.start");
        let mut c = Config::default();
        c.flow
            .model_mut()
            .unwrap()
            .as_double_gyre_mut()
            .unwrap()
            .omega = f64::NAN;
        assert_eq!(c.validate().unwrap_err().field, "flow.omega");
    }
}

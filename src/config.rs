//! Run configuration: the flow, the MPC and the closed-loop scenario, as one TOML file.
//!
//! Every struct rejects unknown keys, every field has the seed paper's value as its default and
//! a documented unit (model units: lengths in domain units, times in model time units), and
//! [`Config::validate`] names the first offending field. `config/paper.toml` spells out the
//! defaults.

use serde::{Deserialize, Serialize};

use crate::flow::{DoubleGyre, FlowField, Vec2};
use crate::frames::ModelFrame;
use crate::mpc::MpcSettings;

/// A configuration value that is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid `{field}`: {reason}")]
pub struct InvalidField {
    /// Dotted path of the field, e.g. `mpc.dt`.
    pub field: String,
    /// What is wrong with it.
    pub reason: String,
}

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
}

pub fn invalid(field: &str, reason: impl Into<String>) -> InvalidField {
    InvalidField {
        field: field.to_string(),
        reason: reason.into(),
    }
}

/// Checks that `value` is finite and above `min` (strictly if `strict`).
pub fn check_min(field: &str, value: f64, min: f64, strict: bool) -> Result<(), InvalidField> {
    if !value.is_finite() {
        return Err(invalid(
            field,
            format!("must be a finite number, got {value}"),
        ));
    }
    if (strict && value <= min) || (!strict && value < min) {
        let op = if strict { ">" } else { ">=" };
        return Err(invalid(field, format!("must be {op} {min}, got {value}")));
    }
    Ok(())
}

/// The closed-loop scenario: where the vehicle starts, where it goes, for how long.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Start position `[x, y]` (model units). Default the seed's `[2, 1]`.
    pub start: Vec2,
    /// Goal position `[x, y]` (model units). Default the seed's `[0.5, 0.5]`.
    pub goal: Vec2,
    /// Model time at the start (model time units). Default 0.
    pub t0: f64,
    /// Length of the run (model time units). Default 80 (800 steps of 0.1, the seed's code).
    pub duration: f64,
    /// RK4 substeps per control step in the simulated plant. Default 10 (1 = the seed's scheme).
    pub plant_substeps: usize,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            start: [2.0, 1.0],
            goal: [0.5, 0.5],
            t0: 0.0,
            duration: 80.0,
            plant_substeps: 10,
        }
    }
}

/// Everything `flowguide simulate` needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The background current.
    pub flow: DoubleGyre,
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
}

/// The bundled SITL vehicle (`flowguide-sitl`). Times are vehicle seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSettings {
    /// Fixed physics step (vehicle s). Default 0.02 (50 Hz).
    pub physics_step_s: f64,
    /// Setpoints older than this stop the thrust (vehicle s). Default 3, as ArduPilot's GUID_TIMEOUT.
    pub setpoint_timeout_s: f64,
    /// Vehicle time per wall-clock time. Default 100.
    pub speedup: f64,
    /// LOCAL_POSITION_NED and GLOBAL_POSITION_INT rate (Hz, vehicle time). Default 5.
    pub position_rate_hz: f64,
    /// NAMED_VALUE_FLOAT ENERGY / FLOW_N / FLOW_E rate (Hz, vehicle time). Default 5.
    pub named_value_rate_hz: f64,
}

impl Default for VehicleSettings {
    fn default() -> Self {
        Self {
            physics_step_s: 0.02,
            setpoint_timeout_s: 3.0,
            speedup: 100.0,
            position_rate_hz: 5.0,
            named_value_rate_hz: 5.0,
        }
    }
}

impl VehicleSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_min("vehicle.physics_step_s", self.physics_step_s, 1e-4, false)?;
        if self.physics_step_s > 1.0 {
            return Err(invalid("vehicle.physics_step_s", "must be <= 1 s"));
        }
        check_min(
            "vehicle.setpoint_timeout_s",
            self.setpoint_timeout_s,
            0.0,
            true,
        )?;
        check_min("vehicle.speedup", self.speedup, 0.0, true)?;
        if self.speedup > 10_000.0 {
            return Err(invalid("vehicle.speedup", "must be <= 10000"));
        }
        check_min("vehicle.position_rate_hz", self.position_rate_hz, 0.0, true)?;
        check_min(
            "vehicle.named_value_rate_hz",
            self.named_value_rate_hz,
            0.0,
            true,
        )?;
        Ok(())
    }
}

/// The MAVLink guidance (`flowguide guide`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuidanceSettings {
    /// Waypoint acceptance radius when a mission item gives none (m). Default 5.
    pub waypoint_radius_m: f64,
    /// Where the mission and the parameters are persisted. Default `flowguide-state`.
    pub state_dir: String,
    /// System ids of the ground stations whose writes (commands, mission uploads and edits,
    /// parameter sets) the guidance obeys; others are refused and counted, reads are answered
    /// to anyone. Default `[255]` (pymavlink, MAVProxy and QGroundControl's default, and
    /// ArduPilot's SYSID_MYGCS).
    pub trusted_gcs: Vec<u8>,
    /// MAVLink 2 signing on the guidance's link. Default: off (no table).
    pub signing: Option<SigningSettings>,
}

/// `[guidance.signing]`: MAVLink 2 message signing on the guidance's link. With it, frames
/// with a wrong signature or a replayed timestamp are dropped and counted, unsigned writes
/// (commands, mission uploads and edits, parameter sets) are refused and counted, and every
/// frame the guidance sends is signed. The signing timestamps persist in the state directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SigningSettings {
    /// File holding the shared 32-byte key as 64 hexadecimal digits (the key itself is never
    /// in a config, on a command line or in a log). Relative paths are from the working
    /// directory.
    pub key_file: String,
    /// Link id put in the signatures this side sends (0-255). Default 0.
    #[serde(default)]
    pub link_id: u8,
}

impl Default for GuidanceSettings {
    fn default() -> Self {
        Self {
            waypoint_radius_m: 5.0,
            state_dir: "flowguide-state".into(),
            trusted_gcs: vec![255],
            signing: None,
        }
    }
}

impl GuidanceSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_min(
            "guidance.waypoint_radius_m",
            self.waypoint_radius_m,
            0.0,
            true,
        )?;
        if self.state_dir.is_empty() {
            return Err(invalid("guidance.state_dir", "must not be empty"));
        }
        if let Some(sg) = &self.signing {
            if sg.key_file.trim().is_empty() {
                return Err(invalid("guidance.signing.key_file", "must name a key file"));
            }
        }
        Ok(())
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

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        validate_flow(&self.flow)?;
        self.mpc.validate()?;
        let s = &self.scenario;
        let domain = self.flow.domain();
        for (name, p) in [("scenario.start", s.start), ("scenario.goal", s.goal)] {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(invalid(name, format!("must be finite, got {p:?}")));
            }
            if !domain.contains(p) {
                return Err(invalid(
                    name,
                    format!(
                        "{p:?} is outside the flow domain [{}, {}] x [{}, {}]",
                        domain.x_min, domain.x_max, domain.y_min, domain.y_max
                    ),
                ));
            }
        }
        check_min("scenario.t0", s.t0, f64::NEG_INFINITY, false)?;
        check_min("scenario.duration", s.duration, 0.0, true)?;
        if s.duration < self.mpc.dt {
            return Err(invalid(
                "scenario.duration",
                format!(
                    "must be at least one step (mpc.dt = {}), got {}",
                    self.mpc.dt, s.duration
                ),
            ));
        }
        if s.plant_substeps == 0 || s.plant_substeps > 10_000 {
            return Err(invalid("scenario.plant_substeps", "must be in 1..=10000"));
        }
        self.frames.validate()?;
        self.vehicle.validate()?;
        self.guidance.validate()?;
        Ok(())
    }
}

/// Checks the double gyre's parameters.
pub fn validate_flow(flow: &DoubleGyre) -> Result<(), InvalidField> {
    check_min("flow.amplitude", flow.amplitude, 0.0, false)?;
    check_min("flow.epsilon", flow.epsilon, 0.0, false)?;
    if flow.epsilon > 0.5 {
        // Past 1/2 the separatrix f(x) = 1 leaves the domain and the two gyres lose their shape.
        return Err(invalid(
            "flow.epsilon",
            format!("must be <= 0.5, got {}", flow.epsilon),
        ));
    }
    check_min("flow.omega", flow.omega, 0.0, false)?;
    Ok(())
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
        assert_eq!(c.flow.amplitude, 0.1);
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
        c.flow.omega = f64::NAN;
        assert_eq!(c.validate().unwrap_err().field, "flow.omega");
    }
}

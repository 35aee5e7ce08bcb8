//! # flowguide-guidance-settings
//!
//! The guidance's settings (`[guidance]`, `[guidance.signing]`), and everything it runs on,
//! apart from the guidance itself: plain data with its defaults and validation, no I/O (no
//! tokio, no MAVLink), so the config file's crate (`flowguide-config`) composes them without
//! compiling the guidance. The guidance (`flowguide-guidance`) re-exports them as its
//! `config` module.
//!
//! The guidance plans with the MPC settings and converts between the vehicle's frames and the
//! model's with the frames; [`GuidanceConfig`] gathers those with its own settings.

use serde::{Deserialize, Serialize};

use flowguide_core::flow::Vec2;
use flowguide_core::frames::ModelFrame;
use flowguide_core::mpc::MpcSettings;
use flowguide_core::validate::{check_min, invalid, InvalidField};

/// Everything the guidance runs on.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GuidanceConfig {
    /// The MPC (its parameters are settable over MAVLink).
    pub mpc: MpcSettings,
    /// The model frame's scales and origin.
    pub frames: ModelFrame,
    /// The guidance's own settings.
    pub guidance: GuidanceSettings,
    /// The goal the controller is built with before a mission or station gives one (model).
    pub goal: Vec2,
}

impl GuidanceConfig {
    /// Checks every part; the error names the first bad field.
    pub fn validate(&self) -> Result<(), InvalidField> {
        self.mpc.validate()?;
        self.frames.validate()?;
        self.guidance.validate()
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
    /// parameter sets) the guidance obeys without signing; others are refused and counted,
    /// reads are answered to anyone. Default [`DEFAULT_TRUSTED_GCS`]: 255 (QGroundControl,
    /// MAVProxy, Mission Planner, pymavlink and DroneKit's default, and ArduPilot's
    /// SYSID_MYGCS) and 245 (MAVSDK's). A system id proves nothing (anyone can claim 255): a
    /// narrower list only keeps out honest strangers. With `[guidance.signing]` the key
    /// decides: a signed write is obeyed from any system id, an unsigned one from none.
    pub trusted_gcs: Vec<u8>,
    /// LOCAL_POSITION_NED rate the guidance asks the vehicle for on its own link (Hz, vehicle
    /// time; also POSITION_TARGET_GLOBAL_INT's). Default 5.
    pub report_rate_hz: f64,
    /// How long (vehicle s) past the last position report the guidance keeps planning from
    /// predicted states when reports come slowly (the guidance's `pace`); after that it stops the
    /// thrust until a report comes. 0 turns predictions off. Default 60 (7.5 MPC steps at the
    /// default frames).
    pub predict_max_s: f64,
    /// MAVLink 2 signing on the guidance's link. Default: off (no table).
    pub signing: Option<SigningSettings>,
}

/// `[guidance.signing]`: MAVLink 2 message signing on the guidance's link. With it, frames
/// with a wrong signature or a replayed timestamp are dropped and counted, unsigned writes
/// (commands, mission uploads and edits, parameter sets) and unsigned reports as the vehicle
/// are refused and counted, and every frame the guidance sends is signed. The signing timestamps persist in the state directory.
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
    /// Follow the vehicle's reports and replies unsigned too, for an autopilot that cannot
    /// sign. Default false: the vehicle signs on the same key (`[vehicle.signing]`, or
    /// ArduPilot with its key set), and an unsigned report as the vehicle is refused and
    /// counted (`unsigned_vehicle_refused`).
    #[serde(default)]
    pub accept_unsigned_vehicle: bool,
}

/// The ground stations obeyed by default without signing: 255 (QGroundControl, MAVProxy,
/// Mission Planner, pymavlink, DroneKit) and 245 (MAVSDK).
pub const DEFAULT_TRUSTED_GCS: [u8; 2] = [255, 245];

impl Default for GuidanceSettings {
    fn default() -> Self {
        Self {
            waypoint_radius_m: 5.0,
            state_dir: "flowguide-state".into(),
            trusted_gcs: DEFAULT_TRUSTED_GCS.to_vec(),
            report_rate_hz: 5.0,
            predict_max_s: 60.0,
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
        if !(self.report_rate_hz > 0.0 && self.report_rate_hz <= 50.0) {
            return Err(invalid("guidance.report_rate_hz", "must be in (0, 50] Hz"));
        }
        check_min("guidance.predict_max_s", self.predict_max_s, 0.0, false)?;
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

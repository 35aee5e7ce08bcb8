//! # flowguide-vehicle-settings
//!
//! The SITL vehicle's settings (`[vehicle]`, `[vehicle.sensing]`, `[vehicle.signing]`), and
//! everything it runs on, apart from the vehicle itself: plain data with its defaults and
//! validation, no I/O (no tokio, no MAVLink), so the config file's crate (`flowguide-config`)
//! composes them without compiling the vehicle. The vehicle (`flowguide-vehicle`) re-exports
//! them as its `config` module ([`SensingSettings`] also from its `sensing`).
//!
//! [`VehicleConfig`] gathers them with what the vehicle takes from the rest of the config: the
//! model frame (its LOCAL_NED and global positions), the thrust limit (model velocity per axis,
//! the MPC's `umax`) and where it boots.

use serde::{Deserialize, Serialize};

use flowguide_core::flow::Vec2;
use flowguide_core::frames::ModelFrame;
use flowguide_core::validate::{check_min, invalid, InvalidField};

/// Everything the vehicle runs on.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleConfig {
    /// The vehicle's own settings.
    pub vehicle: VehicleSettings,
    /// The model frame's scales and origin.
    pub frames: ModelFrame,
    /// Thrust limit per axis (model velocity units).
    pub umax: f64,
    /// Where the vehicle boots (model units).
    pub start: Vec2,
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
    /// Every other telemetry group's rate (SRn_EXT_STAT, EXTRA1, EXTRA2, EXTRA3; Hz, vehicle
    /// time). Default 1, as ArduPilot Rover.
    pub stream_rate_hz: f64,
    /// AUTO's and GUIDED's speed through the water, WP_SPEED (m/s). Default: the thrust limit
    /// (`umax L / T_s`, 0.125 m/s in the SITL's frames); a larger value is cut to it.
    pub wp_speed_ms: Option<f64>,
    /// Acceptance radius of waypoints, WP_RADIUS (m). Default 2, as ArduPilot.
    pub wp_radius_m: f64,
    /// Station-keeping dead band, LOIT_RADIUS (m). Default 2, as ArduPilot.
    pub loit_radius_m: f64,
    /// What AUTO does after the last item, MIS_DONE_BEHAVE: `hold` (no thrust: a boat drifts;
    /// ArduPilot's default) or `loiter` (keep station where it is).
    pub mission_done: MissionDone,
    /// Height of the GPS antenna above the water (m): the vehicle reports
    /// `frames.origin_alt_m + antenna_height_m` above mean sea level. Default 1. A report of
    /// exactly 0 leaves DroneKit's `location.global_frame` empty.
    pub antenna_height_m: f64,
    /// Where `flowguide-sitl` keeps the mission across restarts (a `sysN` directory per
    /// vehicle when it runs several). Default `flowguide-sitl-state`.
    pub state_dir: String,
    /// The position fixes its reports carry (`[vehicle.sensing]`, the vehicle's `sensing`).
    /// Default: exact, in every report.
    pub sensing: SensingSettings,
    /// `[vehicle.signing]`: MAVLink 2 signing on every link. Default: off (no table), as
    /// ArduPilot ships.
    pub signing: Option<SigningSettings>,
}

/// `[vehicle.signing]`: MAVLink 2 signing on the vehicle's links (the vehicle's `signing`). With a
/// key, every frame sent is signed and unsigned, wrongly signed or replayed frames are refused
/// (RADIO_STATUS excepted) and counted per link.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SigningSettings {
    /// File holding the 32-byte key as 64 hexadecimal digits, as `[guidance.signing]
    /// key_file` (relative paths are from the working directory). Default none: no key
    /// until a SETUP_SIGNING sets one (with `allow_setup`). A key set by SETUP_SIGNING and
    /// stored in the state directory overrides it.
    #[serde(default)]
    pub key_file: Option<String>,
    /// Obey SETUP_SIGNING (MAVProxy's `signing setup`, QGroundControl's signing page): over a
    /// link that does not sign yet, or signed with the current key. Default false: refused
    /// and counted.
    #[serde(default)]
    pub allow_setup: bool,
}

/// AUTO's behaviour after the last mission item (ArduPilot's MIS_DONE_BEHAVE 0 and 1).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionDone {
    #[default]
    Hold,
    Loiter,
}

impl Default for VehicleSettings {
    fn default() -> Self {
        Self {
            physics_step_s: 0.02,
            setpoint_timeout_s: 3.0,
            speedup: 100.0,
            position_rate_hz: 5.0,
            named_value_rate_hz: 5.0,
            stream_rate_hz: 1.0,
            wp_speed_ms: None,
            wp_radius_m: 2.0,
            loit_radius_m: 2.0,
            mission_done: MissionDone::Hold,
            antenna_height_m: 1.0,
            state_dir: "flowguide-sitl-state".into(),
            sensing: SensingSettings::default(),
            signing: None,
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
        check_min("vehicle.stream_rate_hz", self.stream_rate_hz, 0.0, false)?;
        if let Some(v) = self.wp_speed_ms {
            check_min("vehicle.wp_speed_ms", v, 0.0, true)?;
        }
        check_min("vehicle.wp_radius_m", self.wp_radius_m, 0.0, true)?;
        check_min("vehicle.loit_radius_m", self.loit_radius_m, 0.0, false)?;
        check_min(
            "vehicle.antenna_height_m",
            self.antenna_height_m,
            0.0,
            false,
        )?;
        if self.state_dir.is_empty() {
            return Err(invalid("vehicle.state_dir", "must not be empty"));
        }
        self.sensing.validate()?;
        if let Some(f) = self.signing.as_ref().and_then(|s| s.key_file.as_ref()) {
            if f.trim().is_empty() {
                return Err(invalid("vehicle.signing.key_file", "must name a key file"));
            }
        }
        Ok(())
    }
}

/// `[vehicle.sensing]`: the vehicle's position fixes. Default: exact, in every report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingSettings {
    /// Standard deviation of a fix's error per horizontal axis (m). Default 0 (exact).
    pub noise_m: f64,
    /// Vehicle seconds between fixes; 0 = a fix at every report. Default 0.
    pub fix_interval_s: f64,
    /// Seed of the noise draws. Default 1.
    pub seed: u64,
}

impl Default for SensingSettings {
    fn default() -> Self {
        Self {
            noise_m: 0.0,
            fix_interval_s: 0.0,
            seed: 1,
        }
    }
}

impl SensingSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_min("vehicle.sensing.noise_m", self.noise_m, 0.0, false)?;
        check_min(
            "vehicle.sensing.fix_interval_s",
            self.fix_interval_s,
            0.0,
            false,
        )?;
        Ok(())
    }

    /// Whether every report is the exact state (the defaults).
    pub fn exact(&self) -> bool {
        self.noise_m == 0.0 && self.fix_interval_s == 0.0
    }
}

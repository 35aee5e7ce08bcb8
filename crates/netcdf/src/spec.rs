//! The `[flow]` table of a gridded current.
//!
//! ```toml
//! [flow]
//! kind = "gridded"
//! file = "gulf.nc"            # relative to the working directory
//! # u = "water_u"             # else found by standard_name, then HYCOM / CMEMS / ROMS names
//! # v = "water_v"
//! # depth_m = 0.0             # the level nearest this depth (default: the first level)
//! # land_margin_m = 20000.0   # the planner's land cost starts this far from the coast
//! # land_weight = 100.0       # ... and reaches this at the coast (1 / model time)
//! ```
//!
//! The file's time axis is read about `[frames] epoch` (default: the file's first time; a
//! `[plant_flow]` file about the `[flow]`'s epoch), its
//! lat/lon or metres through `[frames]`'s origin and scales; see `docs/currents.md`.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use flowguide_core::validate::{check_min, invalid, InvalidField};

/// A gridded current's config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GriddedSpec {
    /// The NetCDF file (CF conventions; NetCDF-3 or -4).
    pub file: PathBuf,
    /// The eastward velocity's variable name. Default: found by `standard_name`, then by the
    /// usual names (`water_u`, `uo`, `u`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u: Option<String>,
    /// The northward velocity's variable name (likewise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<String>,
    /// Depth (m, positive down) whose nearest level is read. Default: the first level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_m: Option<f64>,
    /// Distance from land (or the grid's edge) where the planner's land cost starts (m).
    /// Default: three grid spacings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub land_margin_m: Option<f64>,
    /// The land cost at the coast (1 / model time, the unit of `Q |x - g|^2`). Default 100.
    #[serde(default = "default_land_weight")]
    pub land_weight: f64,
}

fn default_land_weight() -> f64 {
    100.0
}

impl GriddedSpec {
    /// A spec for `file` with every other field at its default.
    pub fn for_file(file: impl Into<PathBuf>) -> Self {
        Self {
            file: file.into(),
            u: None,
            v: None,
            depth_m: None,
            land_margin_m: None,
            land_weight: default_land_weight(),
        }
    }

    /// Checks the fields that need no file.
    pub fn validate(&self) -> Result<(), InvalidField> {
        if self.file.as_os_str().is_empty() {
            return Err(invalid("flow.file", "must name a NetCDF file"));
        }
        if let Some(d) = self.depth_m {
            check_min("flow.depth_m", d, f64::NEG_INFINITY, false)?;
        }
        if let Some(m) = self.land_margin_m {
            check_min("flow.land_margin_m", m, 0.0, true)?;
        }
        check_min("flow.land_weight", self.land_weight, 0.0, false)?;
        Ok(())
    }
}

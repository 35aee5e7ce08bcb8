//! The parts of the CF conventions (<https://cfconventions.org>) that currents use.
//!
//! - Velocities by `standard_name` `eastward_sea_water_velocity` /
//!   `northward_sea_water_velocity` (also the `surface_` and `baroclinic_` variants), else by
//!   name: HYCOM `water_u` / `water_v`, CMEMS `uo` / `vo`, ROMS and others `u` / `v`.
//! - Axes by name or `standard_name`: `lon` / `longitude`, `lat` / `latitude` (degrees),
//!   `x` / `y` (projected metres, `projection_x_coordinate`), `time`, `depth` / `lev`.
//! - Time: `units = "<unit> since <date-time>"` (`seconds`, `minutes`, `hours`, `days`),
//!   calendars `standard`, `gregorian`, `proleptic_gregorian` (others are refused).
//! - Packing: `value = raw * scale_factor + add_offset`; a raw value equal to `_FillValue`
//!   or `missing_value`, outside `valid_min` / `valid_max`, NaN, or beyond 1e30 (netCDF's
//!   default fills) is missing.

use flowguide_core::frames::UtcTime;

/// Standard names of the eastward velocity, best first.
pub const EAST_STANDARD_NAMES: [&str; 3] = [
    "eastward_sea_water_velocity",
    "surface_eastward_sea_water_velocity",
    "baroclinic_eastward_sea_water_velocity",
];
/// Standard names of the northward velocity, best first.
pub const NORTH_STANDARD_NAMES: [&str; 3] = [
    "northward_sea_water_velocity",
    "surface_northward_sea_water_velocity",
    "baroclinic_northward_sea_water_velocity",
];
/// Usual variable names of the eastward velocity (HYCOM, CMEMS, ROMS).
pub const EAST_NAMES: [&str; 3] = ["water_u", "uo", "u"];
/// Usual variable names of the northward velocity.
pub const NORTH_NAMES: [&str; 3] = ["water_v", "vo", "v"];
/// Names of a longitude axis.
pub const LON_NAMES: [&str; 3] = ["lon", "longitude", "nav_lon"];
/// Names of a latitude axis.
pub const LAT_NAMES: [&str; 3] = ["lat", "latitude", "nav_lat"];
/// Names of a projected east axis.
pub const X_NAMES: [&str; 2] = ["x", "projection_x_coordinate"];
/// Names of a projected north axis.
pub const Y_NAMES: [&str; 2] = ["y", "projection_y_coordinate"];
/// Names of a time axis.
pub const TIME_NAMES: [&str; 3] = ["time", "t", "ocean_time"];
/// Names of a depth axis.
pub const DEPTH_NAMES: [&str; 4] = ["depth", "lev", "z", "deptht"];

/// A CF time axis: `value * unit_s` seconds after `since`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeUnits {
    pub unit_s: f64,
    pub since: UtcTime,
}

impl TimeUnits {
    /// Parses `"hours since 2000-01-01 00:00:00"` and the like.
    pub fn parse(units: &str) -> Result<Self, String> {
        let trimmed = units.trim();
        let lower = trimmed.to_ascii_lowercase();
        let Some(at) = lower.find(" since ") else {
            return Err(format!(
                "time units `{units}` are not `<unit> since <date-time>`"
            ));
        };
        let (unit, since) = (&lower[..at], &trimmed[at + 7..]);
        let unit_s = match unit.trim() {
            "seconds" | "second" | "secs" | "sec" | "s" => 1.0,
            "minutes" | "minute" | "mins" | "min" => 60.0,
            "hours" | "hour" | "hrs" | "hr" | "h" => 3600.0,
            "days" | "day" | "d" => 86_400.0,
            other => {
                return Err(format!(
                    "time unit `{other}` is not seconds, minutes, hours or days"
                ))
            }
        };
        // A trailing time zone "+00:00" or " 0:00" is UTC; others are refused.
        let mut s = since.trim().to_string();
        for utc in [
            "+00:00", " +0000", " 0:00", " 00:00", " UTC", " utc", "Z", "z",
        ] {
            if let Some(x) = s.strip_suffix(utc) {
                s = x.trim().to_string();
            }
        }
        let since = UtcTime::parse(&s).map_err(|e| format!("time units `{units}`: {e}"))?;
        Ok(Self { unit_s, since })
    }

    /// The UTC instant of a time value.
    pub fn utc(&self, value: f64) -> UtcTime {
        UtcTime(self.since.0 + value * self.unit_s)
    }

    /// The time value of a UTC instant.
    pub fn value(&self, t: UtcTime) -> f64 {
        (t.0 - self.since.0) / self.unit_s
    }
}

/// Whether a CF calendar counts days as the Gregorian calendar does.
pub fn calendar_is_gregorian(calendar: &str) -> bool {
    matches!(
        calendar.trim().to_ascii_lowercase().as_str(),
        "standard" | "gregorian" | "proleptic_gregorian"
    )
}

/// How a variable's raw values become physical ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Packing {
    pub scale: f64,
    pub offset: f64,
    pub fills: [Option<f64>; 2],
    pub valid: (f64, f64),
}

impl Default for Packing {
    fn default() -> Self {
        Self {
            scale: 1.0,
            offset: 0.0,
            fills: [None, None],
            valid: (f64::NEG_INFINITY, f64::INFINITY),
        }
    }
}

/// Raw values beyond this are netCDF's default fills (9.97e36 for floats).
pub const DEFAULT_FILL_LIMIT: f64 = 1e30;

impl Packing {
    /// The physical value of a raw one, or NaN if it is missing.
    #[inline]
    pub fn unpack(&self, raw: f64) -> f64 {
        if !raw.is_finite()
            || raw.abs() >= DEFAULT_FILL_LIMIT
            || self.fills.iter().flatten().any(|&f| raw == f)
            || raw < self.valid.0
            || raw > self.valid.1
        {
            return f64::NAN;
        }
        raw * self.scale + self.offset
    }
}

/// A regular axis read from coordinate values: first value and step, or why not.
pub fn regular(values: &[f64], what: &str) -> Result<(f64, f64), String> {
    if values.len() < 2 {
        return Err(format!(
            "the {what} axis has {} value(s); at least 4 are needed",
            values.len()
        ));
    }
    if values.iter().any(|v| !v.is_finite()) {
        return Err(format!("the {what} axis has a missing or non-finite value"));
    }
    let n = values.len();
    let step = (values[n - 1] - values[0]) / (n - 1) as f64;
    if step == 0.0 {
        return Err(format!("the {what} axis does not advance"));
    }
    for (i, w) in values.windows(2).enumerate() {
        let d = w[1] - w[0];
        if (d - step).abs() > 1e-3 * step.abs() {
            return Err(format!(
                "the {what} axis is not evenly spaced (step {d} at index {i}, mean {step}); only regular grids are read"
            ));
        }
    }
    Ok((values[0], step))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_units_of_hycom_cmems_and_others() {
        let h = TimeUnits::parse("hours since 2000-01-01 00:00:00").unwrap();
        assert_eq!(h.unit_s, 3600.0);
        assert_eq!(h.utc(24.0).iso(), "2000-01-02T00:00:00Z");
        let s = TimeUnits::parse("seconds since 1970-01-01T00:00:00Z").unwrap();
        assert_eq!(s.since.0, 0.0);
        let d = TimeUnits::parse("days since 1950-01-01 00:00:00 +00:00").unwrap();
        assert_eq!(d.utc(0.5).iso(), "1950-01-01T12:00:00Z");
        for bad in [
            "hours",
            "fortnights since 2000-01-01",
            "hours since the flood",
            "m/s",
        ] {
            assert!(TimeUnits::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn packing_and_fills() {
        let p = Packing {
            scale: 0.001,
            offset: 0.0,
            fills: [Some(-30000.0), None],
            ..Packing::default()
        };
        assert!((p.unpack(1234.0) - 1.234).abs() < 1e-12);
        assert!(p.unpack(-30000.0).is_nan());
        assert!(Packing::default().unpack(9.96921e36).is_nan());
        assert!(Packing::default().unpack(f64::NAN).is_nan());
    }

    #[test]
    fn regular_axes() {
        assert_eq!(regular(&[0.0, 0.5, 1.0, 1.5], "x").unwrap(), (0.0, 0.5));
        assert_eq!(regular(&[3.0, 2.0, 1.0, 0.0], "y").unwrap(), (3.0, -1.0));
        assert!(regular(&[0.0, 1.0, 3.0, 4.0], "x")
            .unwrap_err()
            .contains("evenly"));
        assert!(regular(&[0.0, f64::NAN, 1.0], "x").is_err());
    }
}

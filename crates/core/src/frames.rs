//! Frames and scales: the one place where the flow model's frame meets the vehicle's.
//!
//! | quantity | model frame | vehicle (MAVLink) frame |
//! |---|---|---|
//! | position | `x` east, `y` north, model length units | LOCAL_NED metres: `north = y L`, `east = x L`, `down = 0` |
//! | global | - | `lat = lat0 + north / R_E`, `lon = lon0 + east / (R_E cos lat0)` (radians; local tangent plane) |
//! | time | `t` model time units | vehicle time `tau` seconds since boot: `t = t0 + tau / T_s` |
//! | velocity | model units per model time | m/s: `v_north = v_y L / T_s`, `v_east = v_x L / T_s` |
//! | calendar | `t` model time units | UTC: `utc = epoch + t T_s` (seconds since 1970-01-01T00:00:00Z) |
//!
//! Model `(0, 0)` is the vehicle's GPS_GLOBAL_ORIGIN (`origin_lat`, `origin_lon`). `L`
//! (`len_scale_m`, metres per model length unit) and `T_s` (`time_scale_s`, seconds per model
//! time unit) are configuration values. The defaults (`L = 100 m`, `T_s = 80 s`) stand for a
//! small uncrewed surface vessel in a 200 m x 100 m pair of tidal eddies: the current reaches
//! `0.314 L / T_s = 0.39 m/s`, the thrust limit is `0.1 L / T_s = 0.125 m/s` per axis, a gyre
//! period (10 model units) is 800 s, and an 80-unit mission is 6400 s of vehicle time, about a
//! minute of wall time at speedup 100.
//!
//! A gridded current's file (see `docs/currents.md`) gives its nodes in degrees or projected
//! metres and its times in CF units (`hours since 2000-01-01 00:00:00`); they enter the model
//! frame here only: [`ModelFrame::global_to_model`] for a lat/lon grid (the same local tangent
//! plane, so a regular lat/lon grid is a regular model grid), [`ModelFrame::projected_to_model`]
//! for metres, [`ModelFrame::utc_to_model_time`] for the time axis, and
//! [`ModelFrame::geo_velocity_to_model`] for the file's eastward / northward m/s. The last one
//! divides the eastward component by `cos(lat) / cos(lat0)`: one model length east is a fixed
//! step in longitude, which is longer in metres nearer the equator, so a drifter moves through
//! longitude at the true rate at every latitude.
//!
//! Pure: no I/O, no clock. See `docs/frames.md`.

use serde::{Deserialize, Serialize};

use crate::flow::Vec2;
use crate::validate::{check_min, invalid, InvalidField};

/// Mean Earth radius (m) of the local tangent-plane conversion.
pub const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// Scales and origin that tie the model frame to the vehicle's frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelFrame {
    /// Metres per model length unit (`L`). Default 100.
    pub len_scale_m: f64,
    /// Seconds of vehicle time per model time unit (`T_s`). Default 80.
    pub time_scale_s: f64,
    /// Latitude of model `(0, 0)` (degrees). Default -35.363261 (ArduPilot SITL's home).
    pub origin_lat: f64,
    /// Longitude of model `(0, 0)` (degrees). Default 149.165230.
    pub origin_lon: f64,
    /// Altitude of the origin (metres above mean sea level). Default 0.
    pub origin_alt_m: f64,
    /// Model time at vehicle boot, `t0` (model time units). Default 0.
    pub t0: f64,
    /// The UTC date-time of model time 0 (ISO 8601, e.g. `"2024-03-01T06:00:00Z"`): where a
    /// gridded current's time axis is read from; the run starts there unless `scenario.t0`
    /// says otherwise. Default: none for analytic flows, the file's first time for a file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub epoch: Option<UtcTime>,
}

impl Default for ModelFrame {
    fn default() -> Self {
        Self {
            len_scale_m: 100.0,
            time_scale_s: 80.0,
            origin_lat: -35.363261,
            origin_lon: 149.165230,
            origin_alt_m: 0.0,
            t0: 0.0,
            epoch: None,
        }
    }
}

/// A LOCAL_NED position or velocity (metres or m/s; down is always 0 here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ned {
    pub north: f64,
    pub east: f64,
}

impl ModelFrame {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_min("frames.len_scale_m", self.len_scale_m, 0.0, true)?;
        check_min("frames.time_scale_s", self.time_scale_s, 0.0, true)?;
        check_min("frames.origin_lat", self.origin_lat, -89.0, false)?;
        if self.origin_lat > 89.0 {
            return Err(invalid("frames.origin_lat", "must be in [-89, 89] degrees"));
        }
        check_min("frames.origin_lon", self.origin_lon, -180.0, false)?;
        if self.origin_lon > 180.0 {
            return Err(invalid(
                "frames.origin_lon",
                "must be in [-180, 180] degrees",
            ));
        }
        check_min(
            "frames.origin_alt_m",
            self.origin_alt_m,
            f64::NEG_INFINITY,
            false,
        )?;
        check_min("frames.t0", self.t0, f64::NEG_INFINITY, false)?;
        Ok(())
    }

    /// Model position -> LOCAL_NED metres.
    pub fn model_to_ned(&self, p: Vec2) -> Ned {
        Ned {
            north: p[1] * self.len_scale_m,
            east: p[0] * self.len_scale_m,
        }
    }

    /// LOCAL_NED metres -> model position.
    pub fn ned_to_model(&self, n: Ned) -> Vec2 {
        [n.east / self.len_scale_m, n.north / self.len_scale_m]
    }

    /// Model velocity -> NED m/s.
    pub fn model_velocity_to_ned(&self, v: Vec2) -> Ned {
        let s = self.speed_scale();
        Ned {
            north: v[1] * s,
            east: v[0] * s,
        }
    }

    /// NED m/s -> model velocity.
    pub fn ned_velocity_to_model(&self, v: Ned) -> Vec2 {
        let s = self.speed_scale();
        [v.east / s, v.north / s]
    }

    /// m/s per model velocity unit, `L / T_s`.
    pub fn speed_scale(&self) -> f64 {
        self.len_scale_m / self.time_scale_s
    }

    /// Vehicle time since boot (s) -> model time.
    pub fn model_time(&self, vehicle_s: f64) -> f64 {
        self.t0 + vehicle_s / self.time_scale_s
    }

    /// Model time -> vehicle time since boot (s).
    pub fn vehicle_time(&self, model_t: f64) -> f64 {
        (model_t - self.t0) * self.time_scale_s
    }

    /// LOCAL_NED metres -> (lat, lon) degrees.
    pub fn ned_to_global(&self, n: Ned) -> (f64, f64) {
        let lat0 = self.origin_lat.to_radians();
        let lat = lat0 + n.north / EARTH_RADIUS_M;
        let lon = self.origin_lon.to_radians() + n.east / (EARTH_RADIUS_M * lat0.cos());
        (lat.to_degrees(), lon.to_degrees())
    }

    /// (lat, lon) degrees -> LOCAL_NED metres.
    pub fn global_to_ned(&self, lat: f64, lon: f64) -> Ned {
        let lat0 = self.origin_lat.to_radians();
        Ned {
            north: (lat.to_radians() - lat0) * EARTH_RADIUS_M,
            east: (lon.to_radians() - self.origin_lon.to_radians()) * EARTH_RADIUS_M * lat0.cos(),
        }
    }

    /// Model position -> (lat, lon) degrees.
    pub fn model_to_global(&self, p: Vec2) -> (f64, f64) {
        self.ned_to_global(self.model_to_ned(p))
    }

    /// (lat, lon) degrees -> model position.
    pub fn global_to_model(&self, lat: f64, lon: f64) -> Vec2 {
        self.ned_to_model(self.global_to_ned(lat, lon))
    }

    /// Projected metres east and north of the projection's origin (a file's `x` / `y` axes)
    /// -> model position: the projection's origin is model `(0, 0)`.
    pub fn projected_to_model(&self, x_m: f64, y_m: f64) -> Vec2 {
        self.ned_to_model(Ned {
            north: y_m,
            east: x_m,
        })
    }

    /// Model position -> projected metres `(x, y)` (the inverse of [`Self::projected_to_model`]).
    pub fn model_to_projected(&self, p: Vec2) -> (f64, f64) {
        let n = self.model_to_ned(p);
        (n.east, n.north)
    }

    /// A geographic velocity (m/s east and north) at latitude `lat` (degrees) -> model
    /// velocity. East is divided by `cos(lat) / cos(lat0)` (see the module header); at the
    /// origin's latitude this is [`Self::ned_velocity_to_model`].
    pub fn geo_velocity_to_model(&self, lat: f64, east: f64, north: f64) -> Vec2 {
        let v = self.ned_velocity_to_model(Ned { north, east });
        [v[0] * self.longitude_stretch(lat), v[1]]
    }

    /// Model velocity at latitude `lat` -> geographic m/s `(east, north)` (the inverse of
    /// [`Self::geo_velocity_to_model`]).
    pub fn model_velocity_to_geo(&self, lat: f64, v: Vec2) -> (f64, f64) {
        let n = self.model_velocity_to_ned([v[0] / self.longitude_stretch(lat), v[1]]);
        (n.east, n.north)
    }

    /// `cos(lat0) / cos(lat)`: model lengths east per metre east at `lat`, relative to the origin.
    fn longitude_stretch(&self, lat: f64) -> f64 {
        self.origin_lat.to_radians().cos() / lat.to_radians().cos()
    }

    /// The epoch, or `fallback` (a file's first time) when none is configured.
    pub fn epoch_or(&self, fallback: UtcTime) -> UtcTime {
        self.epoch.unwrap_or(fallback)
    }

    /// UTC -> model time, about `epoch` (the configured one or a file's first time).
    pub fn utc_to_model_time(&self, epoch: UtcTime, utc: UtcTime) -> f64 {
        (utc.0 - epoch.0) / self.time_scale_s
    }

    /// Model time -> UTC, about `epoch`.
    pub fn model_time_to_utc(&self, epoch: UtcTime, t: f64) -> UtcTime {
        UtcTime(epoch.0 + t * self.time_scale_s)
    }
}

/// A UTC instant: seconds since 1970-01-01T00:00:00Z (proleptic Gregorian calendar, no leap
/// seconds, as CF's `standard` calendar counts them). Written and read as ISO 8601
/// (`2024-03-01T06:00:00Z`; a date alone, a space for the `T`, fractional seconds and a
/// missing `Z` are accepted; other offsets are not).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct UtcTime(pub f64);

/// Days from 1970-01-01 to the civil date `(y, m, d)` (H. Hinnant's algorithm).
pub fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m as i64 + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The civil date of day `z` since 1970-01-01.
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (
        if m <= 2 {
            yoe + era * 400 + 1
        } else {
            yoe + era * 400
        },
        m,
        d,
    )
}

impl UtcTime {
    /// Parses ISO 8601 (`YYYY-MM-DD[(T| )hh:mm[:ss[.fff]]][Z]`).
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not a UTC date-time (YYYY-MM-DDThh:mm:ssZ)");
        let t = s.trim();
        let t = t.strip_suffix('Z').unwrap_or(t);
        let t = t.strip_suffix(" UTC").unwrap_or(t);
        let (date, time) = match t.find(['T', ' ']) {
            Some(i) => (&t[..i], t[i + 1..].trim()),
            None => (t, ""),
        };
        let dp: Vec<&str> = date.split('-').collect();
        // A leading minus would make an empty first part; years are 1..9999 here.
        if dp.len() != 3 {
            return Err(bad());
        }
        let y: i64 = dp[0].parse().map_err(|_| bad())?;
        let m: u32 = dp[1].parse().map_err(|_| bad())?;
        let d: u32 = dp[2].parse().map_err(|_| bad())?;
        if !(1..=12).contains(&m) || !(1..=31).contains(&d) {
            return Err(bad());
        }
        let mut secs = 0.0;
        if !time.is_empty() {
            let tp: Vec<&str> = time.split(':').collect();
            if tp.len() < 2 || tp.len() > 3 {
                return Err(bad());
            }
            let h: u32 = tp[0].parse().map_err(|_| bad())?;
            let mi: u32 = tp[1].parse().map_err(|_| bad())?;
            let sec: f64 = match tp.get(2) {
                Some(x) => x.parse().map_err(|_| bad())?,
                None => 0.0,
            };
            if h > 24 || mi > 59 || !(0.0..61.0).contains(&sec) {
                return Err(bad());
            }
            secs = h as f64 * 3600.0 + mi as f64 * 60.0 + sec;
        }
        Ok(UtcTime(days_from_civil(y, m, d) as f64 * 86_400.0 + secs))
    }

    /// ISO 8601 with whole seconds (fractions shown when there are any).
    pub fn iso(&self) -> String {
        let days = (self.0 / 86_400.0).floor();
        let rem = self.0 - days * 86_400.0;
        let (y, m, d) = civil_from_days(days as i64);
        let h = (rem / 3600.0).floor();
        let mi = ((rem - h * 3600.0) / 60.0).floor();
        let s = rem - h * 3600.0 - mi * 60.0;
        if (s - s.round()).abs() < 1e-6 {
            format!(
                "{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}:{:02}Z",
                s.round() as u32
            )
        } else {
            format!("{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}:{s:09.6}Z")
        }
    }
}

impl std::fmt::Display for UtcTime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.iso())
    }
}

impl std::str::FromStr for UtcTime {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        UtcTime::parse(s)
    }
}

impl Serialize for UtcTime {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.iso())
    }
}

impl<'de> Deserialize<'de> for UtcTime {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        UtcTime::parse(&s).map_err(serde::de::Error::custom)
    }
}

/// Degrees -> MAVLink's degrees x 1e7 integers (rounded).
pub fn deg_e7(deg: f64) -> i32 {
    (deg * 1e7).round() as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Round trips through the integer and float conversions agree to this (model units).
    const ROUND_TRIP_TOL: f64 = 1e-9;

    #[test]
    fn axes_and_scales() {
        let f = ModelFrame::default();
        let n = f.model_to_ned([2.0, 1.0]);
        assert_eq!((n.north, n.east), (100.0, 200.0));
        let v = f.model_velocity_to_ned([0.1, -0.1]);
        assert_eq!((v.north, v.east), (-0.125, 0.125));
        assert_eq!(f.model_time(800.0), 10.0);
        assert_eq!(f.vehicle_time(10.0), 800.0);
    }

    #[test]
    fn round_trips() {
        let f = ModelFrame {
            t0: 3.0,
            ..ModelFrame::default()
        };
        for p in [[0.0, 0.0], [2.0, 1.0], [0.37, 0.91]] {
            let q = f.ned_to_model(f.model_to_ned(p));
            let (lat, lon) = f.model_to_global(p);
            let r = f.global_to_model(lat, lon);
            for k in 0..2 {
                assert!((q[k] - p[k]).abs() < ROUND_TRIP_TOL);
                assert!((r[k] - p[k]).abs() < ROUND_TRIP_TOL);
            }
            let v = f.ned_velocity_to_model(f.model_velocity_to_ned(p));
            assert!((v[0] - p[0]).abs() < ROUND_TRIP_TOL && (v[1] - p[1]).abs() < ROUND_TRIP_TOL);
        }
        assert!((f.vehicle_time(f.model_time(123.4)) - 123.4).abs() < 1e-9);
    }

    #[test]
    fn north_is_latitude() {
        let f = ModelFrame::default();
        let (lat, lon) = f.model_to_global([0.0, 1.0]);
        assert!(lat > f.origin_lat && (lon - f.origin_lon).abs() < 1e-12);
        // 100 m north is 100 / R_E radians.
        let want = f.origin_lat + (100.0 / EARTH_RADIUS_M).to_degrees();
        assert!((lat - want).abs() < 1e-12);
        let (lat, lon) = f.model_to_global([1.0, 0.0]);
        assert!(lon > f.origin_lon && (lat - f.origin_lat).abs() < 1e-12);
    }

    #[test]
    fn utc_parses_and_prints() {
        let t = UtcTime::parse("2000-01-01T00:00:00Z").unwrap();
        assert_eq!(t.0, 946_684_800.0);
        assert_eq!(UtcTime::parse("1970-01-01").unwrap().0, 0.0);
        assert_eq!(
            UtcTime::parse("2024-02-29 12:30").unwrap().iso(),
            "2024-02-29T12:30:00Z"
        );
        assert_eq!(UtcTime(-86_400.0).iso(), "1969-12-31T00:00:00Z");
        for bad in ["2024-13-01", "yesterday", "2024-01-01T25:00", "2024-01"] {
            assert!(UtcTime::parse(bad).is_err(), "{bad}");
        }
        for z in [-800_000i64, -1, 0, 59, 11_016, 20_000, 2_932_896] {
            let (y, m, d) = civil_from_days(z);
            assert_eq!(days_from_civil(y, m, d), z);
        }
    }

    #[test]
    fn file_axes_enter_the_model_frame() {
        let f = ModelFrame {
            len_scale_m: 10_000.0,
            time_scale_s: 3600.0,
            origin_lat: 24.0,
            origin_lon: -90.0,
            ..ModelFrame::default()
        };
        let e = UtcTime::parse("2024-01-01").unwrap();
        let later = UtcTime::parse("2024-01-02T06:00:00Z").unwrap();
        assert_eq!(f.utc_to_model_time(e, later), 30.0);
        assert_eq!(f.model_time_to_utc(e, 30.0), later);
        assert_eq!(f.projected_to_model(20_000.0, -5_000.0), [2.0, -0.5]);
        // At the origin's latitude the geographic velocity is the NED one; north of it an
        // eastward metre per second is more longitude, so more model length.
        let v = f.geo_velocity_to_model(24.0, 1.0, 0.5);
        assert!((v[0] - 0.36).abs() < 1e-12 && (v[1] - 0.18).abs() < 1e-12);
        let v = f.geo_velocity_to_model(30.0, 1.0, 0.0);
        let want = 0.36 * 24f64.to_radians().cos() / 30f64.to_radians().cos();
        assert!((v[0] - want).abs() < 1e-12);
        let (e2, n2) = f.model_velocity_to_geo(30.0, v);
        assert!((e2 - 1.0).abs() < 1e-12 && n2.abs() < 1e-15);
    }

    #[test]
    fn bad_scales_are_named() {
        let f = ModelFrame {
            time_scale_s: 0.0,
            ..ModelFrame::default()
        };
        assert_eq!(f.validate().unwrap_err().field, "frames.time_scale_s");
        let f = ModelFrame {
            origin_lat: f64::NAN,
            ..ModelFrame::default()
        };
        assert_eq!(f.validate().unwrap_err().field, "frames.origin_lat");
    }
}

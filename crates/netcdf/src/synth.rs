//! A synthetic regional ocean in HYCOM's layout: `flowguide flow synth`.
//!
//! **Synthetic, not real data**: a Gulf-of-Mexico-shaped basin (98 W - 80 W, 18 N - 31 N)
//! with a made-up coastline, a meandering jet entering from the south-east (a Loop-Current-like
//! current) and three eddies drifting west. It exists for tests, benchmarks and the demo,
//! because no real data set can be downloaded here. The velocity comes from a stream function
//! `psi` in metres of the local tangent plane about the basin's centre,
//! `u = -dpsi/dy`, `v = dpsi/dx`, so it is divergence-free there:
//!
//! ```text
//! jet:    psi_j = -U W tanh(eta),  eta = (y - A sin(k x - w t)) / W
//!         u = U sech^2(eta),  v = U sech^2(eta) A k cos(k x - w t)
//! eddies: psi_e = G exp(-r^2 / R^2), centres drifting west at c
//! ```
//!
//! Layout as HYCOM's GOMu files: `water_u` / `water_v` as `short` with `scale_factor` 0.001,
//! `add_offset` 0, `_FillValue` and `missing_value` -30000 on land, units `m/s`, dimensions
//! `(time, depth, lat, lon)`, `time` in `hours since 2000-01-01 00:00:00`, `depth` in m
//! (positive down; deeper levels carry the surface field scaled by `exp(-depth / 200)`).

use std::f64::consts::PI;
use std::path::Path;

use flowguide_core::frames::{UtcTime, EARTH_RADIUS_M};

use crate::NetcdfError;

/// HYCOM's packing of velocities.
pub const SCALE: f64 = 0.001;
/// HYCOM's fill value.
pub const FILL: i16 = -30000;

/// The synthetic ocean's size and span.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthSpec {
    pub nx: usize,
    pub ny: usize,
    pub frames: usize,
    /// Hours between frames.
    pub hours_per_frame: f64,
    /// Depth levels (m).
    pub depths: Vec<f64>,
    /// The first frame's time.
    pub start: UtcTime,
}

/// The basin's bounds (degrees).
pub const LON: (f64, f64) = (-98.0, -80.0);
pub const LAT: (f64, f64) = (18.0, 31.0);

/// Whether `(lon, lat)` is land in the synthetic basin.
pub fn is_land(lon: f64, lat: f64) -> bool {
    let a = (lon - LON.0) / (LON.1 - LON.0);
    let b = (lat - LAT.0) / (LAT.1 - LAT.0);
    let north_coast = b > 0.86 - 0.06 * (3.0 * PI * a).sin();
    let west_coast = a < 0.07 + 0.05 * (2.0 * PI * b).sin().abs();
    let yucatan = a > 0.42 && a < 0.66 && b < 0.36 - 0.25 * ((a - 0.54) / 0.12).powi(2);
    let florida = a > 0.8 && a < 0.9 && b > 0.42;
    let cuba = a > 0.68 && b > 0.14 && b < 0.24 && a < 0.98;
    let south = b < 0.05 && a < 0.6;
    north_coast || west_coast || yucatan || florida || cuba || south
}

/// The synthetic surface current (m/s east, north) at `(lon, lat)`, `hours` after the start.
pub fn velocity(lon: f64, lat: f64, hours: f64) -> (f64, f64) {
    let lat_c = 0.5 * (LAT.0 + LAT.1);
    let lon_c = 0.5 * (LON.0 + LON.1);
    let x = (lon - lon_c).to_radians() * EARTH_RADIUS_M * lat_c.to_radians().cos();
    let y = (lat - lat_c).to_radians() * EARTH_RADIUS_M;
    let t = hours * 3600.0;
    // The jet: enters near (85 W, 21 N) heading north-west, loops and leaves east.
    let (u_j, w_j, a_j) = (1.1, 60e3, 180e3);
    let (k, om) = (2.0 * PI / 900e3, 2.0 * PI / (12.0 * 86_400.0));
    let (c, s) = (0.6f64.cos(), 0.6f64.sin()); // the jet's axis, rotated 34 degrees
    let (xr, yr) = (c * x + s * (y + 150e3), -s * x + c * (y + 150e3));
    let phase = k * xr - om * t;
    let eta = (yr - a_j * phase.sin()) / w_j;
    let sech2 = 1.0 / eta.cosh().powi(2);
    let (ur, vr) = (u_j * sech2, u_j * sech2 * a_j * k * phase.cos());
    let (mut u, mut v) = (c * ur - s * vr, s * ur + c * vr);
    // Eddies drifting west at 5 km/day.
    let drift = 5e3 / 86_400.0 * t;
    for (x0, y0, r, peak, sign) in [
        (200e3, 50e3, 90e3, 0.7, 1.0),
        (-250e3, 120e3, 80e3, 0.5, -1.0),
        (-500e3, -150e3, 70e3, 0.4, 1.0),
    ] {
        let (dx, dy) = (x - (x0 - drift), y - y0);
        let g = sign * peak * r / (2.0f64 / std::f64::consts::E).sqrt();
        let e = (-(dx * dx + dy * dy) / (r * r)).exp();
        // psi = g e: u = -dpsi/dy = 2 g dy / r^2 e, v = dpsi/dx = -2 g dx / r^2 e.
        u += 2.0 * g * dy / (r * r) * e;
        v += -2.0 * g * dx / (r * r) * e;
    }
    (u, v)
}

fn werr(path: &Path, e: impl std::fmt::Debug) -> NetcdfError {
    NetcdfError::Write {
        path: path.display().to_string(),
        message: format!("{e:?}"),
    }
}

/// Hours since HYCOM's epoch (2000-01-01T00:00:00Z).
fn hycom_hours(t: UtcTime) -> f64 {
    (t.0 - UtcTime::parse("2000-01-01").expect("static date").0) / 3600.0
}

/// Writes the synthetic ocean to `path` (NetCDF-3, 64-bit offset: one record of the
/// unlimited `time` per frame); `progress(k)` after each frame. Returns the file's size in
/// bytes.
pub fn write(
    spec: &SynthSpec,
    path: &Path,
    progress: &mut dyn FnMut(usize),
) -> Result<u64, NetcdfError> {
    let (nx, ny, nt, nd) = (spec.nx, spec.ny, spec.frames, spec.depths.len());
    let e = |e: netcdf3::InvalidDataSet| werr(path, e);
    let lons: Vec<f64> = (0..nx)
        .map(|i| LON.0 + (LON.1 - LON.0) * i as f64 / (nx - 1) as f64)
        .collect();
    let lats: Vec<f64> = (0..ny)
        .map(|j| LAT.0 + (LAT.1 - LAT.0) * j as f64 / (ny - 1) as f64)
        .collect();
    let mut ds = netcdf3::DataSet::new();
    ds.add_global_attr_string("Conventions", "CF-1.6")
        .map_err(e)?;
    ds.add_global_attr_string(
        "title",
        "SYNTHETIC Gulf-like ocean in HYCOM layout (flowguide flow synth); not real data",
    )
    .map_err(e)?;
    ds.add_global_attr_string(
        "source",
        "flowguide flow synth: a stream-function jet and eddies",
    )
    .map_err(e)?;
    ds.set_unlimited_dim("time", nt).map_err(e)?;
    ds.add_fixed_dim("depth", nd).map_err(e)?;
    ds.add_fixed_dim("lat", ny).map_err(e)?;
    ds.add_fixed_dim("lon", nx).map_err(e)?;
    ds.add_var_f64("time", &["time"]).map_err(e)?;
    for (attr, value) in [
        ("long_name", "Valid Time"),
        ("units", "hours since 2000-01-01 00:00:00"),
        ("time_origin", "2000-01-01 00:00:00"),
        ("calendar", "gregorian"),
        ("axis", "T"),
    ] {
        ds.add_var_attr_string("time", attr, value).map_err(e)?;
    }
    let axes = [
        ("depth", "m", "Depth", "Z", spec.depths.clone()),
        ("lat", "degrees_north", "Latitude", "Y", lats.clone()),
        ("lon", "degrees_east", "Longitude", "X", lons.clone()),
    ];
    for (name, units, long, axis, _) in &axes {
        ds.add_var_f64(name, &[name]).map_err(e)?;
        ds.add_var_attr_string(name, "long_name", long).map_err(e)?;
        ds.add_var_attr_string(name, "units", units).map_err(e)?;
        ds.add_var_attr_string(name, "axis", axis).map_err(e)?;
        if *name == "depth" {
            ds.add_var_attr_string(name, "positive", "down")
                .map_err(e)?;
        }
    }
    for (name, sn, long) in [
        (
            "water_u",
            "eastward_sea_water_velocity",
            "Eastward Water Velocity",
        ),
        (
            "water_v",
            "northward_sea_water_velocity",
            "Northward Water Velocity",
        ),
    ] {
        ds.add_var_i16(name, &["time", "depth", "lat", "lon"])
            .map_err(e)?;
        ds.add_var_attr_i16(name, "_FillValue", vec![FILL])
            .map_err(e)?;
        ds.add_var_attr_string(name, "long_name", long).map_err(e)?;
        ds.add_var_attr_string(name, "standard_name", sn)
            .map_err(e)?;
        ds.add_var_attr_string(name, "units", "m/s").map_err(e)?;
        ds.add_var_attr_f32(name, "scale_factor", vec![SCALE as f32])
            .map_err(e)?;
        ds.add_var_attr_f32(name, "add_offset", vec![0.0])
            .map_err(e)?;
        ds.add_var_attr_i16(name, "missing_value", vec![FILL])
            .map_err(e)?;
    }
    let mut f = netcdf3::FileWriter::open(path).map_err(|e| werr(path, e))?;
    f.set_def(&ds, netcdf3::Version::Offset64Bit, 0)
        .map_err(|e| werr(path, e))?;
    let h0 = hycom_hours(spec.start);
    let hours: Vec<f64> = (0..nt)
        .map(|k| h0 + k as f64 * spec.hours_per_frame)
        .collect();
    f.write_var_f64("time", &hours).map_err(|e| werr(path, e))?;
    for (name, _, _, _, vals) in &axes {
        f.write_var_f64(name, vals).map_err(|e| werr(path, e))?;
    }
    let land: Vec<bool> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| is_land(lons[i], lats[j]))
        .collect();
    let pack = |x: f64| (x / SCALE).round().clamp(-29999.0, 32767.0) as i16;
    let n = nx * ny;
    // One record: every depth level of one frame.
    let (mut us, mut vs) = (vec![FILL; nd * n], vec![FILL; nd * n]);
    for k in 0..nt {
        let hours = k as f64 * spec.hours_per_frame;
        for (d, &depth) in spec.depths.iter().enumerate() {
            let decay = (-depth / 200.0).exp();
            for (j, &lat) in lats.iter().enumerate().take(ny) {
                for (i, &lon) in lons.iter().enumerate().take(nx) {
                    let m = j * nx + i;
                    if land[m] {
                        continue;
                    }
                    let (u, v) = velocity(lon, lat, hours);
                    us[d * n + m] = pack(u * decay);
                    vs[d * n + m] = pack(v * decay);
                }
            }
        }
        for (name, vals) in [("water_u", &us), ("water_v", &vs)] {
            f.write_record_i16(name, k, vals)
                .map_err(|e| werr(path, e))?;
        }
        progress(k);
    }
    f.close().map_err(|e| werr(path, e))?;
    std::fs::metadata(path)
        .map(|m| m.len())
        .map_err(|e| werr(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_function_field_is_divergence_free() {
        // Central differences in the tangent plane's metres (the field's own frame).
        let lat_c = 0.5 * (LAT.0 + LAT.1);
        let (h_lon, h_lat) = (1e-4f64, 1e-4f64);
        let mx = h_lon.to_radians() * EARTH_RADIUS_M * lat_c.to_radians().cos();
        let my = h_lat.to_radians() * EARTH_RADIUS_M;
        for &(lon, lat, t) in &[
            (-88.0, 24.0, 0.0),
            (-85.5, 22.0, 30.0),
            (-92.0, 26.5, 100.0),
        ] {
            let du =
                (velocity(lon + h_lon, lat, t).0 - velocity(lon - h_lon, lat, t).0) / (2.0 * mx);
            let dv =
                (velocity(lon, lat + h_lat, t).1 - velocity(lon, lat - h_lat, t).1) / (2.0 * my);
            let scale = du.abs().max(dv.abs()).max(1e-9);
            assert!(
                (du + dv).abs() < 1e-6 * scale.max(1e-6),
                "div at {lon},{lat}: {du} + {dv}"
            );
        }
    }

    #[test]
    fn the_basin_has_water_and_land_and_speeds_of_an_ocean() {
        let (mut wet, mut dry, mut vmax) = (0, 0, 0.0f64);
        for i in 0..90 {
            for j in 0..65 {
                let (lon, lat) = (LON.0 + 0.2 * i as f64, LAT.0 + 0.2 * j as f64);
                if is_land(lon, lat) {
                    dry += 1;
                } else {
                    wet += 1;
                    let (u, v) = velocity(lon, lat, 0.0);
                    vmax = vmax.max(u.hypot(v));
                }
            }
        }
        assert!(wet > dry && dry > 200, "{wet} wet, {dry} dry");
        assert!(vmax > 0.8 && vmax < 2.5, "{vmax}");
    }
}

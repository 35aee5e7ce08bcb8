//! Writing a flow as a CF file: `flowguide flow export`.
//!
//! The flow is sampled at the nodes of a regular model grid at evenly spaced model times and
//! written as `u` / `v` (`eastward_sea_water_velocity` / `northward_sea_water_velocity`, m/s)
//! over `(time, y, x)` in projected metres, or over `(time, lat, lon)` in degrees, with the
//! time axis in `seconds since <epoch>`; every conversion goes through
//! `flowguide_core::frames`. Values are float32 or float64; where the flow has no value
//! (land, outside its data) the fill value is written.
//!
//! The file is NetCDF-3 in the 64-bit offset format (CDF-2), written by the pure-Rust `netcdf3`
//! crate one frame (one record of the unlimited `time` dimension) at a time; xarray, the
//! netCDF4 library and every NetCDF reader open it.

use std::path::Path;

use flowguide_core::flow::gridded::Axis;
use flowguide_core::flow::FlowField;
use flowguide_core::frames::{ModelFrame, UtcTime};

use crate::read::Coords;
use crate::NetcdfError;

/// The fill value of exported velocities.
pub const FILL: f64 = -32767.0;

/// Where and when to sample.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportGrid {
    /// East nodes (model length).
    pub x: Axis,
    /// North nodes (model length).
    pub y: Axis,
    /// Times (model time).
    pub t: Axis,
    pub coords: Coords,
    /// float64 values (else float32).
    pub double: bool,
}

fn werr(path: &Path, e: impl std::fmt::Debug) -> NetcdfError {
    NetcdfError::Write {
        path: path.display().to_string(),
        message: format!("{e:?}"),
    }
}

/// Writes `flow` on `grid` to `path` (NetCDF-3, 64-bit offset), its times about `epoch`;
/// `progress(k)` after each frame. Returns the number of node values that had no data.
pub fn export<F: FlowField>(
    flow: &mut F,
    grid: &ExportGrid,
    frames: &ModelFrame,
    epoch: UtcTime,
    title: &str,
    path: &Path,
    progress: &mut dyn FnMut(usize),
) -> Result<usize, NetcdfError> {
    let (nx, ny, nt) = (grid.x.len, grid.y.len, grid.t.len);
    let e = |e: netcdf3::InvalidDataSet| werr(path, e);
    let (xd, yd) = match grid.coords {
        Coords::LatLon => ("lon", "lat"),
        Coords::Projected => ("x", "y"),
    };
    let lats: Vec<f64> = (0..ny)
        .map(|j| frames.model_to_global([0.0, grid.y.at(j)]).0)
        .collect();
    let (xs, ys): (Vec<f64>, Vec<f64>) = match grid.coords {
        Coords::LatLon => (
            (0..nx)
                .map(|i| frames.model_to_global([grid.x.at(i), 0.0]).1)
                .collect(),
            lats.clone(),
        ),
        Coords::Projected => (
            (0..nx)
                .map(|i| frames.model_to_projected([grid.x.at(i), 0.0]).0)
                .collect(),
            (0..ny)
                .map(|j| frames.model_to_projected([0.0, grid.y.at(j)]).1)
                .collect(),
        ),
    };
    let secs: Vec<f64> = (0..nt)
        .map(|k| frames.model_time_to_utc(epoch, grid.t.at(k)).0 - epoch.0)
        .collect();
    let mut ds = netcdf3::DataSet::new();
    ds.add_global_attr_string("Conventions", "CF-1.8")
        .map_err(e)?;
    ds.add_global_attr_string("title", title).map_err(e)?;
    ds.add_global_attr_string("source", "flowguide flow export")
        .map_err(e)?;
    ds.set_unlimited_dim("time", nt).map_err(e)?;
    ds.add_fixed_dim(yd, ny).map_err(e)?;
    ds.add_fixed_dim(xd, nx).map_err(e)?;
    ds.add_var_f64("time", &["time"]).map_err(e)?;
    for (attr, value) in [
        ("standard_name", "time".to_string()),
        (
            "units",
            format!(
                "seconds since {}",
                epoch.iso().replace('T', " ").trim_end_matches('Z')
            ),
        ),
        ("calendar", "standard".to_string()),
        ("axis", "T".to_string()),
    ] {
        ds.add_var_attr_string("time", attr, value).map_err(e)?;
    }
    let axes: [(&str, &str, &str, &str); 2] = match grid.coords {
        Coords::LatLon => [
            (xd, "longitude", "degrees_east", "X"),
            (yd, "latitude", "degrees_north", "Y"),
        ],
        Coords::Projected => [
            (xd, "projection_x_coordinate", "m", "X"),
            (yd, "projection_y_coordinate", "m", "Y"),
        ],
    };
    for (name, sn, units, axis) in axes {
        ds.add_var_f64(name, &[name]).map_err(e)?;
        ds.add_var_attr_string(name, "standard_name", sn)
            .map_err(e)?;
        ds.add_var_attr_string(name, "units", units).map_err(e)?;
        ds.add_var_attr_string(name, "axis", axis).map_err(e)?;
    }
    for (name, sn, long) in [
        ("u", "eastward_sea_water_velocity", "eastward velocity"),
        ("v", "northward_sea_water_velocity", "northward velocity"),
    ] {
        if grid.double {
            ds.add_var_f64(name, &["time", yd, xd]).map_err(e)?;
            ds.add_var_attr_f64(name, "_FillValue", vec![FILL])
                .map_err(e)?;
        } else {
            ds.add_var_f32(name, &["time", yd, xd]).map_err(e)?;
            ds.add_var_attr_f32(name, "_FillValue", vec![FILL as f32])
                .map_err(e)?;
        }
        ds.add_var_attr_string(name, "standard_name", sn)
            .map_err(e)?;
        ds.add_var_attr_string(name, "long_name", long).map_err(e)?;
        ds.add_var_attr_string(name, "units", "m s-1").map_err(e)?;
    }
    let mut f = netcdf3::FileWriter::open(path).map_err(|e| werr(path, e))?;
    f.set_def(&ds, netcdf3::Version::Offset64Bit, 0)
        .map_err(|e| werr(path, e))?;
    f.write_var_f64("time", &secs).map_err(|e| werr(path, e))?;
    f.write_var_f64(xd, &xs).map_err(|e| werr(path, e))?;
    f.write_var_f64(yd, &ys).map_err(|e| werr(path, e))?;
    let mut missing = 0;
    let (mut us, mut vs) = (vec![0.0f64; nx * ny], vec![0.0f64; nx * ny]);
    for k in 0..nt {
        let t = grid.t.at(k);
        let covered = flow.cover(t, t).is_ok();
        for (j, &lat) in lats.iter().enumerate().take(ny) {
            for i in 0..nx {
                let n = j * nx + i;
                let w = if covered {
                    flow.velocity([grid.x.at(i), grid.y.at(j)], t)
                } else {
                    [f64::NAN; 2]
                };
                let on_land =
                    flow.place([grid.x.at(i), grid.y.at(j)]) != flowguide_core::flow::Place::Water;
                if !(w[0].is_finite() && w[1].is_finite()) || on_land {
                    us[n] = FILL;
                    vs[n] = FILL;
                    missing += 1;
                    continue;
                }
                let (e, no) = match grid.coords {
                    Coords::LatLon => frames.model_velocity_to_geo(lat, w),
                    Coords::Projected => {
                        let m = frames.model_velocity_to_ned(w);
                        (m.east, m.north)
                    }
                };
                us[n] = e;
                vs[n] = no;
            }
        }
        for (name, vals) in [("u", &us), ("v", &vs)] {
            if grid.double {
                f.write_record_f64(name, k, vals)
                    .map_err(|e| werr(path, e))?;
            } else {
                let v32: Vec<f32> = vals.iter().map(|&v| v as f32).collect();
                f.write_record_f32(name, k, &v32)
                    .map_err(|e| werr(path, e))?;
            }
        }
        progress(k);
    }
    f.close().map_err(|e| werr(path, e))?;
    Ok(missing)
}

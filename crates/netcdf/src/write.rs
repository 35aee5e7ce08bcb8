//! Writing a flow as a CF file: `flowguide flow export`.
//!
//! The flow is sampled at the nodes of a regular model grid at evenly spaced model times and
//! written as `u` / `v` (`eastward_sea_water_velocity` / `northward_sea_water_velocity`, m/s)
//! over `(time, y, x)` in projected metres, or over `(time, lat, lon)` in degrees, with the
//! time axis in `seconds since <epoch>`; every conversion goes through
//! `flowguide_core::frames`. Values are float32 or float64; where the flow has no value
//! (land, outside its data) the fill value is written.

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

fn werr(path: &Path, e: impl std::fmt::Display) -> NetcdfError {
    NetcdfError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Writes `flow` on `grid` to `path` (NetCDF-4), its times about `epoch`; `progress(k)` after
/// each frame. Returns the number of node values that had no data.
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
    let mut f = netcdf::create(path).map_err(|e| werr(path, e))?;
    let (xd, yd) = match grid.coords {
        Coords::LatLon => ("lon", "lat"),
        Coords::Projected => ("x", "y"),
    };
    f.add_attribute("Conventions", "CF-1.8")
        .map_err(|e| werr(path, e))?;
    f.add_attribute("title", title).map_err(|e| werr(path, e))?;
    f.add_attribute("source", "flowguide flow export")
        .map_err(|e| werr(path, e))?;
    f.add_unlimited_dimension("time")
        .map_err(|e| werr(path, e))?;
    f.add_dimension(yd, ny).map_err(|e| werr(path, e))?;
    f.add_dimension(xd, nx).map_err(|e| werr(path, e))?;
    let lats: Vec<f64> = (0..ny)
        .map(|j| frames.model_to_global([0.0, grid.y.at(j)]).0)
        .collect();
    {
        let mut t = f
            .add_variable::<f64>("time", &["time"])
            .map_err(|e| werr(path, e))?;
        t.put_attribute("standard_name", "time")
            .map_err(|e| werr(path, e))?;
        t.put_attribute(
            "units",
            format!(
                "seconds since {}",
                epoch.iso().replace('T', " ").trim_end_matches('Z')
            ),
        )
        .map_err(|e| werr(path, e))?;
        t.put_attribute("calendar", "standard")
            .map_err(|e| werr(path, e))?;
        t.put_attribute("axis", "T").map_err(|e| werr(path, e))?;
        let secs: Vec<f64> = (0..nt)
            .map(|k| frames.model_time_to_utc(epoch, grid.t.at(k)).0 - epoch.0)
            .collect();
        t.put_values(&secs, 0..nt).map_err(|e| werr(path, e))?;
    }
    {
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
        let attrs: [(&str, &str, &str, &str, Vec<f64>); 2] = match grid.coords {
            Coords::LatLon => [
                (xd, "longitude", "degrees_east", "X", xs),
                (yd, "latitude", "degrees_north", "Y", ys),
            ],
            Coords::Projected => [
                (xd, "projection_x_coordinate", "m", "X", xs),
                (yd, "projection_y_coordinate", "m", "Y", ys),
            ],
        };
        for (name, sn, units, axis, vals) in attrs {
            let mut v = f
                .add_variable::<f64>(name, &[name])
                .map_err(|e| werr(path, e))?;
            v.put_attribute("standard_name", sn)
                .map_err(|e| werr(path, e))?;
            v.put_attribute("units", units).map_err(|e| werr(path, e))?;
            v.put_attribute("axis", axis).map_err(|e| werr(path, e))?;
            v.put_values(&vals, ..).map_err(|e| werr(path, e))?;
        }
    }
    for (name, sn, long) in [
        ("u", "eastward_sea_water_velocity", "eastward velocity"),
        ("v", "northward_sea_water_velocity", "northward velocity"),
    ] {
        let mut v = if grid.double {
            let mut v = f
                .add_variable::<f64>(name, &["time", yd, xd])
                .map_err(|e| werr(path, e))?;
            v.set_fill_value(FILL).map_err(|e| werr(path, e))?;
            v
        } else {
            let mut v = f
                .add_variable::<f32>(name, &["time", yd, xd])
                .map_err(|e| werr(path, e))?;
            v.set_fill_value(FILL as f32).map_err(|e| werr(path, e))?;
            v
        };
        v.set_chunking(&[1, ny, nx]).map_err(|e| werr(path, e))?;
        v.put_attribute("standard_name", sn)
            .map_err(|e| werr(path, e))?;
        v.put_attribute("long_name", long)
            .map_err(|e| werr(path, e))?;
        v.put_attribute("units", "m s-1")
            .map_err(|e| werr(path, e))?;
    }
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
            let mut var = f.variable_mut(name).expect("defined above");
            let ext = [k..k + 1, 0..ny, 0..nx];
            if grid.double {
                var.put_values(vals, ext).map_err(|e| werr(path, e))?;
            } else {
                let v32: Vec<f32> = vals.iter().map(|&v| v as f32).collect();
                var.put_values(&v32, ext).map_err(|e| werr(path, e))?;
            }
        }
        progress(k);
    }
    f.close().map_err(|e| werr(path, e))?;
    Ok(missing)
}

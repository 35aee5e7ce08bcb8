//! Opening a CF file as a gridded current.
//!
//! The velocity variables are `(time, [depth,] y, x)`: `y` a latitude (degrees north, either
//! direction) or projected north (m), `x` a longitude (degrees east, 0..360 or -180..180,
//! taken within 180 degrees of `[frames] origin_lon`) or projected east (m). Each axis must be
//! regular. Nodes and times enter the model frame through `flowguide_core::frames`; velocity
//! (m/s, or cm/s) through `ModelFrame::geo_velocity_to_model` (lat/lon) or
//! `ned_velocity_to_model` (projected). The land mask is where the first frame has no value.
//!
//! Only the axes and the first frame are read here; the other frames are read when the flow
//! covers their time ([`FileSource`]).

use std::path::Path;
use std::sync::Arc;

use netcdf_reader::{NcAttrValue, NcFile, NcSliceInfo, NcSliceInfoElem, NcType, NcVariable};

use flowguide_core::flow::gridded::{Axis, FrameError, FrameSource, GriddedFlow, KeepOut, Layout};
use flowguide_core::frames::{ModelFrame, Ned, UtcTime};

use crate::cf::{self, Packing, TimeUnits};
use crate::{GriddedSpec, NetcdfError};

/// How the file's horizontal axes are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Coords {
    /// Degrees of longitude and latitude.
    LatLon,
    /// Metres east and north of the projection's origin.
    Projected,
}

/// What was found in a file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FileInfo {
    pub path: String,
    pub u: String,
    pub v: String,
    pub coords: Coords,
    /// The depth level read (m), if the file has a depth axis.
    pub depth_m: Option<f64>,
    pub first_time: UtcTime,
    pub last_time: UtcTime,
    /// Seconds between frames.
    pub time_step_s: f64,
    pub nx: usize,
    pub ny: usize,
    pub frames: usize,
    /// Bytes one resident frame takes (f32 pairs with a ghost ring).
    pub frame_bytes: usize,
    pub land_nodes: usize,
}

/// An opened file: the flow (no frame resident yet), the epoch its times were read about, and
/// what was found.
#[derive(Debug, Clone)]
pub struct Opened {
    pub flow: GriddedFlow,
    pub epoch: UtcTime,
    pub info: FileInfo,
    /// The file's frames, read on demand (the flow holds the same source).
    pub source: Arc<dyn FrameSource>,
}

/// Reads frames from the file on demand.
pub struct FileSource {
    path: String,
    file: NcFile,
    u: String,
    v: String,
    depth_index: Option<usize>,
    nx: usize,
    ny: usize,
    flip_y: bool,
    pack: [Packing; 2],
    unit: f64,
    /// Latitude of each model row (lat/lon files), for the eastward stretch.
    row_lat: Option<Vec<f64>>,
    frames: ModelFrame,
}

impl std::fmt::Debug for FileSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FileSource({}: {} / {})", self.path, self.u, self.v)
    }
}

fn content(path: &str, message: impl Into<String>) -> NetcdfError {
    NetcdfError::Content {
        path: path.to_string(),
        message: message.into(),
    }
}

fn text_attr(var: &NcVariable, name: &str) -> Option<String> {
    match &var.attribute(name)?.value {
        NcAttrValue::Chars(s) => Some(s.trim_end_matches('\0').to_string()),
        NcAttrValue::Strings(v) => v.first().cloned(),
        _ => None,
    }
}

fn num_attr(var: &NcVariable, name: &str) -> Option<f64> {
    var.attribute(name)?.value.as_f64()
}

fn two_attr(var: &NcVariable, name: &str) -> Option<(f64, f64)> {
    let xs = var.attribute(name)?.value.as_f64_vec()?;
    (xs.len() == 2).then(|| (xs[0], xs[1]))
}

/// The variable `name`, if the file has it.
fn variable<'f>(file: &'f NcFile, name: &str) -> Option<&'f NcVariable> {
    file.variable(name).ok()
}

/// The file's variables (none if its header cannot list them).
fn variables(file: &NcFile) -> &[NcVariable] {
    file.variables().unwrap_or(&[])
}

/// A whole one-dimensional variable as f64.
fn values(file: &NcFile, name: &str) -> Result<Vec<f64>, netcdf_reader::Error> {
    Ok(file.read_variable_as_f64(name)?.into_iter().collect())
}

fn packing(var: &NcVariable) -> Packing {
    let mut p = Packing {
        scale: num_attr(var, "scale_factor").unwrap_or(1.0),
        offset: num_attr(var, "add_offset").unwrap_or(0.0),
        fills: [num_attr(var, "_FillValue"), num_attr(var, "missing_value")],
        ..Packing::default()
    };
    if let Some(r) = two_attr(var, "valid_range") {
        p.valid = r;
    }
    if let Some(lo) = num_attr(var, "valid_min") {
        p.valid.0 = lo;
    }
    if let Some(hi) = num_attr(var, "valid_max") {
        p.valid.1 = hi;
    }
    p
}

/// The velocity variable: named in the config, else by standard name, else by usual names.
fn find_velocity(
    file: &NcFile,
    path: &str,
    named: &Option<String>,
    standard: &[&str],
    usual: &[&str],
    what: &str,
    key: &str,
) -> Result<String, NetcdfError> {
    if let Some(n) = named {
        return match variable(file, n) {
            Some(_) => Ok(n.clone()),
            None => Err(content(
                path,
                format!("no variable `{n}` (named by `flow.{key}`)"),
            )),
        };
    }
    for sn in standard {
        if let Some(v) = variables(file)
            .iter()
            .find(|v| text_attr(v, "standard_name").as_deref() == Some(sn))
        {
            return Ok(v.name().to_string());
        }
    }
    for n in usual {
        if variable(file, n).is_some_and(|v| v.dimensions().len() >= 2) {
            return Ok(n.to_string());
        }
    }
    Err(content(
        path,
        format!(
            "no {what} velocity: no variable with standard_name `{}` or named {}; name it with `flow.{key}`",
            standard[0],
            usual.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(" / ")
        ),
    ))
}

/// A coordinate variable's values with its `units` and `calendar` attributes, if any.
type Coordinate = (Vec<f64>, Option<String>, Option<String>);

/// A coordinate variable's values, read as f64.
fn coordinate(file: &NcFile, path: &str, dim: &str) -> Result<Coordinate, NetcdfError> {
    let var = variable(file, dim).ok_or_else(|| {
        content(
            path,
            format!("the dimension `{dim}` has no coordinate variable"),
        )
    })?;
    let values: Vec<f64> =
        values(file, dim).map_err(|e| content(path, format!("cannot read `{dim}`: {e}")))?;
    Ok((
        values,
        text_attr(var, "units"),
        text_attr(var, "standard_name"),
    ))
}

/// m/s per unit of a velocity's `units`.
fn velocity_unit(units: Option<&str>, name: &str, path: &str) -> Result<f64, NetcdfError> {
    let Some(u) = units else {
        return Err(content(
            path,
            format!("`{name}` has no units (m/s expected)"),
        ));
    };
    let norm: String = u
        .trim()
        .to_ascii_lowercase()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    match norm.as_str() {
        "m/s" | "m s-1" | "m s**-1" | "m.s-1" | "m s^-1" | "meter second-1" | "meters second-1"
        | "metre second-1" | "metres/second" | "meters/second" | "m sec-1" => Ok(1.0),
        "cm/s" | "cm s-1" | "cm.s-1" | "centimeter second-1" => Ok(0.01),
        _ => Err(content(
            path,
            format!("`{name}` has units `{u}`, not a velocity (m/s or cm/s)"),
        )),
    }
}

/// Which of our axis kinds a dimension is, from its name, standard name and units.
fn axis_kind(name: &str, units: Option<&str>, standard: Option<&str>) -> Option<&'static str> {
    let n = name.to_ascii_lowercase();
    let u = units.unwrap_or("").to_ascii_lowercase();
    let s = standard.unwrap_or("");
    if cf::LON_NAMES.contains(&n.as_str())
        || s == "longitude"
        || u.starts_with("degrees_e")
        || u == "degree_east"
    {
        Some("lon")
    } else if cf::LAT_NAMES.contains(&n.as_str())
        || s == "latitude"
        || u.starts_with("degrees_n")
        || u == "degree_north"
    {
        Some("lat")
    } else if cf::X_NAMES.contains(&n.as_str()) || s == "projection_x_coordinate" {
        Some("x")
    } else if cf::Y_NAMES.contains(&n.as_str()) || s == "projection_y_coordinate" {
        Some("y")
    } else {
        None
    }
}

/// Metres per unit of a projected axis.
fn length_unit(units: Option<&str>, dim: &str, path: &str) -> Result<f64, NetcdfError> {
    match units.map(|u| u.trim().to_ascii_lowercase()).as_deref() {
        Some("m" | "meter" | "meters" | "metre" | "metres") => Ok(1.0),
        Some("km" | "kilometer" | "kilometers" | "kilometre" | "kilometres") => Ok(1000.0),
        other => Err(content(
            path,
            format!("the axis `{dim}` has units {other:?}, not m or km"),
        )),
    }
}

/// Opens `spec.file` as a gridded current in the model frame `frames`, its times read about
/// `epoch` (model time 0), or about the file's own first time if `None`. The stages, in the
/// order their errors are reported: the file, its velocity variables and their dimensions,
/// the time axis, the depth level, the horizontal axes, the velocity units, the land mask
/// (the first frame read), the flow.
pub fn open(
    spec: &GriddedSpec,
    frames: &ModelFrame,
    epoch: Option<UtcTime>,
) -> Result<Opened, NetcdfError> {
    let path = spec.file.display().to_string();
    let p: &str = &path;
    let file = open_file(spec, p)?;
    let vel = velocity_variables(&file, p, spec)?;
    let dims = &vel.dims;
    let (tdim, tlen) = dims[0].clone();
    let (ydim, ny) = dims[dims.len() - 2].clone();
    let (xdim, nx) = dims[dims.len() - 1].clone();
    let time = time_axis(&file, p, (&tdim, tlen), frames, epoch)?;
    let (depth_index, depth_m) = depth_level(&file, p, &vel, spec)?;
    let h = horizontal_axes(&file, p, (&xdim, nx), (&ydim, ny), frames, &vel.u)?;
    let (uvar, vvar) = (
        variable(&file, &vel.u).expect("found above"),
        variable(&file, &vel.v).expect("found above"),
    );
    let unit = velocity_units(uvar, vvar, &vel, p)?;
    let pack = [packing(uvar), packing(vvar)];
    let source = FileSource {
        path: path.clone(),
        file,
        u: vel.u.clone(),
        v: vel.v.clone(),
        depth_index,
        nx,
        ny,
        flip_y: h.flip_y,
        pack,
        unit,
        row_lat: h.row_lat,
        frames: frames.clone(),
    };
    let land = land_mask(&source, p)?;
    let land_nodes = land.iter().filter(|&&l| l).count();
    let layout = Layout {
        name: path.clone(),
        x: h.x,
        y: h.y,
        t: time.axis,
        land,
    };
    let keep_out = keep_out(spec, &layout, frames);
    let info = FileInfo {
        path: path.clone(),
        u: vel.u,
        v: vel.v,
        coords: h.coords,
        depth_m,
        first_time: time.first,
        last_time: time.last,
        time_step_s: time.step_s,
        nx,
        ny,
        frames: tlen,
        frame_bytes: (nx + 2) * (ny + 2) * 8,
        land_nodes,
    };
    let source: Arc<dyn FrameSource> = Arc::new(source);
    let flow = GriddedFlow::new(layout, source.clone(), keep_out)
        .map_err(|e| content(p, format!("`{}`: {}", e.field, e.reason)))?;
    Ok(Opened {
        flow,
        epoch: time.epoch,
        info,
        source,
    })
}

/// The file, if it exists and reads as NetCDF.
fn open_file(spec: &GriddedSpec, p: &str) -> Result<NcFile, NetcdfError> {
    if !Path::new(&spec.file).exists() {
        return Err(NetcdfError::Open {
            path: p.to_string(),
            message: "no such file".into(),
        });
    }
    NcFile::open(&spec.file).map_err(|e| NetcdfError::Open {
        path: p.to_string(),
        message: format!("not a readable NetCDF file (truncated or another format?): {e}"),
    })
}

/// The velocity variables and their dimensions (name, size), the same for both:
/// `(time, [depth,] y, x)`.
struct Velocities {
    u: String,
    v: String,
    dims: Vec<(String, usize)>,
}

/// Finds the eastward and northward velocities ([`find_velocity`]) and checks their
/// dimensions.
fn velocity_variables(
    file: &NcFile,
    p: &str,
    spec: &GriddedSpec,
) -> Result<Velocities, NetcdfError> {
    let u_name = find_velocity(
        file,
        p,
        &spec.u,
        &cf::EAST_STANDARD_NAMES,
        &cf::EAST_NAMES,
        "eastward",
        "u",
    )?;
    let v_name = find_velocity(
        file,
        p,
        &spec.v,
        &cf::NORTH_STANDARD_NAMES,
        &cf::NORTH_NAMES,
        "northward",
        "v",
    )?;
    let dims_of = |name: &str| -> Vec<(String, usize)> {
        variable(file, name)
            .expect("found above")
            .dimensions()
            .iter()
            .map(|d| (d.name.clone(), d.size as usize))
            .collect()
    };
    let (dims, vdims) = (dims_of(&u_name), dims_of(&v_name));
    if dims != vdims {
        return Err(content(
            p,
            format!("`{u_name}` and `{v_name}` have different dimensions ({dims:?} and {vdims:?})"),
        ));
    }
    if dims.len() < 3 || dims.len() > 4 {
        let names: Vec<&str> = dims.iter().map(|d| d.0.as_str()).collect();
        return Err(content(
            p,
            format!("`{u_name}` has dimensions {names:?}; (time, [depth,] lat/y, lon/x) are needed (no time axis?)"),
        ));
    }
    Ok(Velocities {
        u: u_name,
        v: v_name,
        dims,
    })
}

/// The time axis in model time, and the file's times.
struct TimeAxis {
    axis: Axis,
    first: UtcTime,
    last: UtcTime,
    /// Model time 0: the asked epoch, else the file's first time.
    epoch: UtcTime,
    /// Seconds between frames.
    step_s: f64,
}

/// Reads the CF time axis `tdim` (`tlen` frames, regular, forward, a Gregorian calendar,
/// at least 4 frames) into model time about `epoch`.
fn time_axis(
    file: &NcFile,
    p: &str,
    (tdim, tlen): (&str, usize),
    frames: &ModelFrame,
    epoch: Option<UtcTime>,
) -> Result<TimeAxis, NetcdfError> {
    let tvar = variable(file, tdim).ok_or_else(|| {
        content(
            p,
            format!("no time axis: the dimension `{tdim}` has no coordinate variable"),
        )
    })?;
    let tunits = text_attr(tvar, "units")
        .ok_or_else(|| content(p, format!("no time axis: `{tdim}` has no units")))?;
    let tu = TimeUnits::parse(&tunits)
        .map_err(|e| content(p, format!("no time axis: `{tdim}`: {e}")))?;
    if let Some(cal) = text_attr(tvar, "calendar") {
        if !cf::calendar_is_gregorian(&cal) {
            return Err(content(p, format!("`{tdim}` uses the `{cal}` calendar; only standard / gregorian / proleptic_gregorian are read")));
        }
    }
    let tvals: Vec<f64> =
        values(file, tdim).map_err(|e| content(p, format!("cannot read `{tdim}`: {e}")))?;
    if tlen < 4 {
        return Err(content(
            p,
            format!("the time axis `{tdim}` has {tlen} frame(s); at least 4 are needed"),
        ));
    }
    let (tv0, tstep) = cf::regular(&tvals, "time").map_err(|e| content(p, e))?;
    if tstep <= 0.0 {
        return Err(content(p, "the time axis goes backward"));
    }
    let first = tu.utc(tv0);
    let last = tu.utc(tvals[tlen - 1]);
    let epoch = epoch.unwrap_or(first);
    Ok(TimeAxis {
        axis: Axis {
            start: frames.utc_to_model_time(epoch, first),
            step: tstep * tu.unit_s / frames.time_scale_s,
            len: tlen,
        },
        first,
        last,
        epoch,
        step_s: tstep * tu.unit_s,
    })
}

/// The depth level read: its index and depth (m), the level nearest `flow.depth_m` or the
/// first; none without a depth axis (then `flow.depth_m` must be unset).
fn depth_level(
    file: &NcFile,
    p: &str,
    vel: &Velocities,
    spec: &GriddedSpec,
) -> Result<(Option<usize>, Option<f64>), NetcdfError> {
    if vel.dims.len() != 4 {
        if spec.depth_m.is_some() {
            return Err(content(
                p,
                format!("`flow.depth_m` is set but `{}` has no depth axis", vel.u),
            ));
        }
        return Ok((None, None));
    }
    let (ddim, dlen) = vel.dims[1].clone();
    let levels = variable(file, &ddim).and_then(|_| values(file, &ddim).ok());
    match (levels, spec.depth_m) {
        (Some(l), Some(want)) => {
            let (i, d) = l
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - want).abs().total_cmp(&(b.1 - want).abs()))
                .map(|(i, d)| (i, *d))
                .ok_or_else(|| content(p, format!("the depth axis `{ddim}` is empty")))?;
            Ok((Some(i), Some(d)))
        }
        (Some(l), None) => Ok((Some(0), l.first().copied())),
        (None, None) if dlen >= 1 => Ok((Some(0), None)),
        _ => Err(content(
            p,
            format!("`flow.depth_m` is set but `{ddim}` has no depth values"),
        )),
    }
}

/// The horizontal axes in the model frame (south to north), whether the file's rows run
/// north to south, and each row's latitude (lat/lon files).
struct Horizontal {
    coords: Coords,
    x: Axis,
    y: Axis,
    flip_y: bool,
    row_lat: Option<Vec<f64>>,
}

/// Reads the horizontal axes `xdim` (`nx` nodes) and `ydim` (`ny`): longitude / latitude
/// (longitudes taken within 180 degrees of the origin's) or projected x / y (m or km), each
/// regular and, for x, increasing.
fn horizontal_axes(
    file: &NcFile,
    p: &str,
    (xdim, nx): (&str, usize),
    (ydim, ny): (&str, usize),
    frames: &ModelFrame,
    u_name: &str,
) -> Result<Horizontal, NetcdfError> {
    let (xv, xu, xs) = coordinate(file, p, xdim)?;
    let (yv, yu, ys) = coordinate(file, p, ydim)?;
    let xk = axis_kind(xdim, xu.as_deref(), xs.as_deref());
    let yk = axis_kind(ydim, yu.as_deref(), ys.as_deref());
    let (coords, xm, ym, row_lat) = match (xk, yk) {
        (Some("lon"), Some("lat")) => {
            let lon0 = frames.origin_lon;
            let lons: Vec<f64> = xv.iter().map(|&l| lon0 + (l - lon0 + 540.0).rem_euclid(360.0) - 180.0).collect();
            let (l0, dl) = cf::regular(&lons, "longitude")
                .map_err(|e| content(p, format!("{e} (a grid across the antimeridian of the origin is not read)")))?;
            if dl <= 0.0 {
                return Err(content(p, "the longitude axis decreases"));
            }
            let (la0, dla) = cf::regular(&yv, "latitude").map_err(|e| content(p, e))?;
            let x0 = frames.global_to_model(frames.origin_lat, l0)[0];
            let x1 = frames.global_to_model(frames.origin_lat, l0 + dl * (nx - 1) as f64)[0];
            let (lat_s, lat_e) = if dla > 0.0 { (la0, yv[ny - 1]) } else { (yv[ny - 1], la0) };
            let y0 = frames.global_to_model(lat_s, frames.origin_lon)[1];
            let y1 = frames.global_to_model(lat_e, frames.origin_lon)[1];
            let lats: Vec<f64> = (0..ny).map(|j| lat_s + (lat_e - lat_s) * j as f64 / (ny - 1) as f64).collect();
            (Coords::LatLon, (x0, (x1 - x0) / (nx - 1) as f64), ((y0, (y1 - y0) / (ny - 1) as f64), dla < 0.0), Some(lats))
        }
        (Some("x"), Some("y")) => {
            let ux = length_unit(xu.as_deref(), xdim, p)?;
            let uy = length_unit(yu.as_deref(), ydim, p)?;
            let (x0, dx) = cf::regular(&xv, "x").map_err(|e| content(p, e))?;
            let (y0, dy) = cf::regular(&yv, "y").map_err(|e| content(p, e))?;
            if dx <= 0.0 {
                return Err(content(p, "the x axis decreases"));
            }
            let a = frames.projected_to_model(x0 * ux, 0.0)[0];
            let b = frames.projected_to_model((x0 + dx * (nx - 1) as f64) * ux, 0.0)[0];
            let (ys0, ys1) = if dy > 0.0 { (y0, yv[ny - 1]) } else { (yv[ny - 1], y0) };
            let c = frames.projected_to_model(0.0, ys0 * uy)[1];
            let d = frames.projected_to_model(0.0, ys1 * uy)[1];
            (Coords::Projected, (a, (b - a) / (nx - 1) as f64), ((c, (d - c) / (ny - 1) as f64), dy < 0.0), None)
        }
        _ => {
            return Err(content(
                p,
                format!("the last two dimensions of `{u_name}` (`{ydim}`, `{xdim}`) are not latitude / longitude or projected y / x"),
            ))
        }
    };
    let ((y0, dy), flip_y) = ym;
    Ok(Horizontal {
        coords,
        x: Axis {
            start: xm.0,
            step: xm.1,
            len: nx,
        },
        y: Axis {
            start: y0,
            step: dy,
            len: ny,
        },
        flip_y,
        row_lat,
    })
}

/// m/s per unit of both velocities ([`velocity_unit`]), which must agree.
fn velocity_units(
    uvar: &NcVariable,
    vvar: &NcVariable,
    vel: &Velocities,
    p: &str,
) -> Result<f64, NetcdfError> {
    let uunits = text_attr(uvar, "units");
    let vunits = text_attr(vvar, "units");
    let unit = velocity_unit(uunits.as_deref(), &vel.u, p)?;
    if velocity_unit(vunits.as_deref(), &vel.v, p)? != unit {
        return Err(content(
            p,
            format!("`{}` and `{}` have different units", vel.u, vel.v),
        ));
    }
    Ok(unit)
}

/// The land mask: where the first frame has no value (NaN or fill) in either component;
/// refused if that is every node.
fn land_mask(source: &FileSource, p: &str) -> Result<Vec<bool>, NetcdfError> {
    let n = source.nx * source.ny;
    let (mut u0, mut v0) = (vec![0.0f32; n], vec![0.0f32; n]);
    source
        .read(0, &mut u0, &mut v0)
        .map_err(|e| content(p, e.0))?;
    let land: Vec<bool> = u0
        .iter()
        .zip(&v0)
        .map(|(a, b)| !(a.is_finite() && b.is_finite()))
        .collect();
    if land.iter().all(|&l| l) {
        return Err(content(
            p,
            format!(
                "every value of `{}` / `{}` in the first frame is missing (NaN or fill)",
                source.u, source.v
            ),
        ));
    }
    Ok(land)
}

/// The planner's land cost: `flow.land_margin_m` (model length; default three grid steps)
/// and `flow.land_weight`.
fn keep_out(spec: &GriddedSpec, layout: &Layout, frames: &ModelFrame) -> KeepOut {
    let spacing = layout.x.step.max(layout.y.step);
    KeepOut {
        margin: spec
            .land_margin_m
            .map(|m| m / frames.len_scale_m)
            .unwrap_or(3.0 * spacing),
        weight: spec.land_weight,
    }
}

impl FileSource {
    /// One component of frame `k` unpacked to m/s, in the file's row order.
    fn component(&self, name: &str, k: usize, pack: &Packing) -> Result<Vec<f64>, FrameError> {
        let all = |n: usize| NcSliceInfoElem::Slice {
            start: 0,
            end: n as u64,
            step: 1,
        };
        let mut selections = vec![NcSliceInfoElem::Index(k as u64)];
        if let Some(d) = self.depth_index {
            selections.push(NcSliceInfoElem::Index(d as u64));
        }
        selections.push(all(self.ny));
        selections.push(all(self.nx));
        let sel = NcSliceInfo { selections };
        let failed = |e: netcdf_reader::Error| {
            FrameError(format!(
                "{}: cannot read frame {k} of `{name}` (truncated?): {e}",
                self.path
            ))
        };
        let unpack = |r: f64| pack.unpack(r) * self.unit;
        // Read in the stored type and unpack from the slice's own row-major buffer: no f64
        // copy of the frame, and no n-dimensional iterator (both far slower).
        fn unpacked<T: Copy>(a: &ndarray::ArrayD<T>, f: impl Fn(T) -> f64) -> Vec<f64> {
            match a.as_slice() {
                Some(row_major) => row_major.iter().map(|&r| f(r)).collect(),
                None => a.iter().map(|&r| f(r)).collect(),
            }
        }
        let out = match variable(&self.file, name).map(|v| v.dtype()) {
            Some(NcType::Short) => unpacked(
                &self
                    .file
                    .read_variable_slice::<i16>(name, &sel)
                    .map_err(failed)?,
                |r| unpack(r as f64),
            ),
            Some(NcType::Float) => unpacked(
                &self
                    .file
                    .read_variable_slice::<f32>(name, &sel)
                    .map_err(failed)?,
                |r| unpack(r as f64),
            ),
            _ => unpacked(
                &self
                    .file
                    .read_variable_slice_as_f64(name, &sel)
                    .map_err(failed)?,
                unpack,
            ),
        };
        if out.len() != self.nx * self.ny {
            return Err(FrameError(format!(
                "{}: frame {k} of `{name}` has {} values, not {} x {}",
                self.path,
                out.len(),
                self.nx,
                self.ny
            )));
        }
        Ok(out)
    }
}

impl FrameSource for FileSource {
    fn read(&self, k: usize, u: &mut [f32], v: &mut [f32]) -> Result<(), FrameError> {
        let east = self.component(&self.u, k, &self.pack[0])?;
        let north = self.component(&self.v, k, &self.pack[1])?;
        for j in 0..self.ny {
            let src = if self.flip_y { self.ny - 1 - j } else { j };
            for i in 0..self.nx {
                let (e, n) = (east[src * self.nx + i], north[src * self.nx + i]);
                let m = match &self.row_lat {
                    Some(lat) => self.frames.geo_velocity_to_model(lat[j], e, n),
                    None => self.frames.ned_velocity_to_model(Ned { north: n, east: e }),
                };
                u[j * self.nx + i] = m[0] as f32;
                v[j * self.nx + i] = m[1] as f32;
            }
        }
        Ok(())
    }
}

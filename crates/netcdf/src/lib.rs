//! # flowguide-netcdf
//!
//! Gridded ocean currents in CF NetCDF files (HYCOM, Copernicus Marine, ROMS, RTOFS output),
//! at the edge: the reader behind `[flow] kind = "gridded"`, the exporter of any flow to a
//! CF file, and a synthetic regional ocean in HYCOM's layout. Pure Rust, no system library:
//! `netcdf-reader` reads NetCDF-3 (classic, 64-bit offset) and NetCDF-4 (HDF5: chunked,
//! deflate, shuffle), `netcdf3` writes NetCDF-3 in the 64-bit offset format.
//!
//! | module | what it does |
//! |---|---|
//! | [`spec`] | `GriddedSpec`: the `[flow]` table of a gridded current (file, variables, depth, land cost) |
//! | [`cf`] | the CF conventions read here: variable and axis names, time units, packing, fills |
//! | [`read`] | opens a file: the model-frame layout, the land mask, a frame source for the core's `GriddedFlow` |
//! | [`write`](mod@write) | writes a flow sampled on a grid and time span as a CF file (`flowguide flow export`) |
//! | [`synth`] | the synthetic Gulf-like ocean in HYCOM's layout (`flowguide flow synth`) |
//!
//! Frames: every coordinate and velocity enters the model frame through
//! `flowguide_core::frames` (see `docs/currents.md`).

pub mod cf;
pub mod read;
pub mod spec;
pub mod synth;
pub mod write;

pub use read::{open, Opened};
pub use spec::GriddedSpec;

/// Why a NetCDF file could not be used. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum NetcdfError {
    /// The file is missing, unreadable, truncated or not NetCDF.
    #[error("cannot open {path}: {message}")]
    Open { path: String, message: String },
    /// The file reads but does not hold what a current needs (bad input).
    #[error("{path}: {message}")]
    Content { path: String, message: String },
    /// Writing failed.
    #[error("cannot write {path}: {message}")]
    Write { path: String, message: String },
}

impl NetcdfError {
    /// Bad input (a file that is not a usable current) rather than an I/O failure.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, NetcdfError::Write { .. })
    }
}

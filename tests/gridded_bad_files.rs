//! A file that is not a usable current is refused with exit code 2 and a message naming the
//! file and the problem; so is a start on land.

mod common;

use std::path::{Path, PathBuf};

use common::cli::{flowguide, s};

/// A small lat/lon file: `u` / `v` as given, dims (time, lat, lon).
fn write(
    dir: &Path,
    name: &str,
    units: &str,
    with_time: bool,
    fill_all: bool,
    names: (&str, &str),
) -> PathBuf {
    let path = dir.join(name);
    let (nt, ny, nx) = (5, 6, 7);
    let mut ds = netcdf3::DataSet::new();
    ds.add_fixed_dim("time", nt).unwrap();
    ds.add_fixed_dim("lat", ny).unwrap();
    ds.add_fixed_dim("lon", nx).unwrap();
    ds.add_var_f64("time", &["time"]).unwrap();
    ds.add_var_attr_string("time", "units", "hours since 2000-01-01 00:00:00")
        .unwrap();
    ds.add_var_f64("lat", &["lat"]).unwrap();
    ds.add_var_attr_string("lat", "units", "degrees_north")
        .unwrap();
    ds.add_var_f64("lon", &["lon"]).unwrap();
    ds.add_var_attr_string("lon", "units", "degrees_east")
        .unwrap();
    let dims: &[&str] = if with_time {
        &["time", "lat", "lon"]
    } else {
        &["lat", "lon"]
    };
    let n: usize = if with_time { nt * ny * nx } else { ny * nx };
    let value = if fill_all { f32::NAN } else { 0.1 };
    for name in [names.0, names.1] {
        ds.add_var_f32(name, dims).unwrap();
        ds.add_var_attr_string(name, "units", units).unwrap();
    }
    let mut f = netcdf3::FileWriter::open(&path).unwrap();
    f.set_def(&ds, netcdf3::Version::Offset64Bit, 0).unwrap();
    f.write_var_f64("time", &[0.0, 1.0, 2.0, 3.0, 4.0]).unwrap();
    f.write_var_f64(
        "lat",
        &(0..ny).map(|j| -35.4 + 0.01 * j as f64).collect::<Vec<_>>(),
    )
    .unwrap();
    f.write_var_f64(
        "lon",
        &(0..nx).map(|i| 149.1 + 0.01 * i as f64).collect::<Vec<_>>(),
    )
    .unwrap();
    for name in [names.0, names.1] {
        f.write_var_f32(name, &vec![value; n]).unwrap();
    }
    f.close().unwrap();
    path
}

/// `flowguide flow info --flow FILE`: its exit code and stderr (also printed, for
/// `cargo test --test gridded_bad_files -- --nocapture`, which docs/currents.md quotes).
fn info(file: &Path) -> (Option<i32>, String) {
    let o = flowguide(&["flow", "info", "--flow", s(file)]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    eprintln!(
        "{} -> exit {:?}: {}",
        file.display(),
        o.status.code(),
        err.trim()
    );
    (o.status.code(), err)
}

#[test]
fn bad_files_are_refused_naming_the_file_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = write(d, "good.nc", "m/s", true, false, ("uo", "vo"));
    let (code, err) = info(&good);
    assert_eq!(code, Some(0), "{err}");
    let cases = [
        (
            write(d, "novars.nc", "m/s", true, false, ("temp", "salt")),
            "no eastward velocity",
        ),
        (
            write(d, "notime.nc", "m/s", false, false, ("uo", "vo")),
            "no time axis",
        ),
        (
            write(d, "units.nc", "degC", true, false, ("uo", "vo")),
            "not a velocity",
        ),
        (
            write(d, "nan.nc", "m/s", true, true, ("uo", "vo")),
            "missing",
        ),
    ];
    for (file, want) in &cases {
        let (code, err) = info(file);
        assert_eq!(code, Some(2), "{}: {err}", file.display());
        assert!(
            err.contains(s(file)) && err.contains(want),
            "{}: {err}",
            file.display()
        );
    }
    // Truncated: half of a good file.
    let bytes = std::fs::read(&good).unwrap();
    let cut = d.join("truncated.nc");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let (code, err) = info(&cut);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains(s(&cut)), "{err}");
    // Missing.
    let (code, err) = info(&d.join("absent.nc"));
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("absent.nc") && err.contains("no such file"),
        "{err}"
    );
}

#[test]
fn a_start_on_land_or_outside_the_grid_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::cli::synthetic_gulf(dir.path(), 8);
    let out = dir.path().join("run.json");
    // 97.5 W, 30.8 N: the synthetic basin's north-west coast (land).
    for (start, want) in [("-86.4,69.5", "on land"), ("500,0", "outside")] {
        let o = flowguide(&[
            "simulate",
            "--config",
            s(&cfg),
            "--start",
            start,
            "--duration",
            "1",
            "--out",
            s(&out),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        eprintln!(
            "--start {start} -> exit {:?}: {}",
            o.status.code(),
            err.trim()
        );
        assert_eq!(o.status.code(), Some(2), "{start}: {err}");
        assert!(
            err.contains("scenario.start") && err.contains(want),
            "{start}: {err}"
        );
    }
    assert!(!out.exists());
}

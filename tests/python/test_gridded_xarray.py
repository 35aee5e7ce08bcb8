"""flowguide reads xarray's HYCOM-style and CMEMS-style files as it reads its own.

flowguide writes the synthetic ocean (HYCOM layout); xarray re-writes its surface level in
HYCOM's and in CMEMS' layout (cf_writers.py: longitudes 0..360, latitude reversed, another
epoch, other names and packing). flowguide exports each of the three on the same model grid,
and the exports must agree with each other and with xarray's own decoding of the source.
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import xarray as xr

import cf_writers

ROOT = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / os.environ.get(
    "FLOWGUIDE_BIN_PROFILE", "release"
)
FLOWGUIDE = TARGET / "flowguide"

# HYCOM's int16 packing rounds to 0.001 m/s; the CMEMS copy is float32 of the same values.
PACKING_TOL = 6e-4
# flowguide keeps velocities as float32 in model units.
F32_TOL = 1e-5

CONFIG = """
[frames]
len_scale_m = 10000.0
time_scale_s = 3600.0
origin_lat = 24.5
origin_lon = -89.0
epoch = "2024-01-01T00:00:00Z"
"""


def run(*args):
    p = subprocess.run([str(FLOWGUIDE), *map(str, args)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p


def export(tmp, src, name):
    out = tmp / f"{name}-export.nc"
    cfg = tmp / "frames.toml"
    cfg.write_text(CONFIG)
    # The synthetic file's own model grid (lon step 18/59 deg, lat step 13/43 deg) at 10 km.
    run("flow", "export", "--config", cfg, "--flow", src, "--latlon", "--out", out)
    return xr.open_dataset(out)


def test_xarray_files_read_the_same_as_flowguides_own(tmp_path):
    assert FLOWGUIDE.exists(), "build first: cargo build --release --workspace"
    own = tmp_path / "own.nc"
    run("flow", "synth", "--nx", "60", "--ny", "44", "--frames", "6", "--out", own)
    hycom = tmp_path / "hycom-xr.nc"
    cmems = tmp_path / "cmems-xr.nc"
    cf_writers.write_hycom(own, hycom)
    cf_writers.write_cmems(own, cmems)
    a = export(tmp_path, own, "own")
    b = export(tmp_path, hycom, "hycom")
    c = export(tmp_path, cmems, "cmems")
    for other, tol in ((b, F32_TOL), (c, PACKING_TOL)):
        for var in ("u", "v"):
            x, y = a[var].values, other[var].values
            assert x.shape == y.shape
            assert np.array_equal(np.isnan(x), np.isnan(y)), "the land masks differ"
            wet = ~np.isnan(x)
            assert wet.sum() > 0.5 * x.size
            assert np.nanmax(np.abs(x - y)) < tol, (var, np.nanmax(np.abs(x - y)))
        assert np.allclose(a["lon"].values, other["lon"].values, atol=1e-6)
        assert np.allclose(a["lat"].values, other["lat"].values, atol=1e-6)
        assert np.array_equal(a["time"].values, other["time"].values)
    # flowguide's export at the source's own nodes is xarray's decoding of the source.
    ds, u, v = cf_writers.surface(own)
    assert a["u"].shape[1:] == u.shape[1:]
    assert np.nanmax(np.abs(a["u"].values - u.values[: a["u"].shape[0]])) < F32_TOL
    assert np.nanmax(np.abs(a["v"].values - v.values[: a["v"].shape[0]])) < F32_TOL


def test_bad_file_exits_2_naming_it(tmp_path):
    bad = tmp_path / "bad.nc"
    xr.Dataset({"temp": (("lat", "lon"), np.zeros((4, 5)))}).to_netcdf(bad)
    p = subprocess.run([str(FLOWGUIDE), "flow", "info", "--flow", str(bad)], capture_output=True, text=True)
    assert p.returncode == 2
    assert str(bad) in p.stderr and "no eastward velocity" in p.stderr

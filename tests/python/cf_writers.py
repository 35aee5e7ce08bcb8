"""Independent CF writers (xarray + netCDF4): the same currents in HYCOM's and in CMEMS'
layout, from any file flowguide can read.

HYCOM: `water_u` / `water_v` as int16 with scale_factor 0.001 and fill -30000, dims
(time, depth, lat, lon), longitudes 0..360, time in hours since 2000-01-01.
CMEMS: `uo` / `vo` as float32 with NaN fill, dims (time, depth, latitude, longitude),
latitude north to south, time in seconds since 1970-01-01, the CF standard names.

Used by test_gridded_xarray.py; runnable by hand:
`python tests/python/cf_writers.py SOURCE.nc HYCOM.nc CMEMS.nc`.
"""

import sys

import numpy as np
import xarray as xr


def surface(path):
    """The first depth level of a flowguide synthetic (HYCOM-layout) file, decoded by xarray."""
    ds = xr.open_dataset(path)
    u = ds["water_u"].isel(depth=0).astype("float64")
    v = ds["water_v"].isel(depth=0).astype("float64")
    return ds, u, v


def write_hycom(src, dst):
    ds, u, v = surface(src)
    lon360 = (ds["lon"].values + 360.0) % 360.0
    out = xr.Dataset(
        {
            "water_u": (("time", "depth", "lat", "lon"), u.values[:, None, :, :]),
            "water_v": (("time", "depth", "lat", "lon"), v.values[:, None, :, :]),
        },
        coords={
            "time": ds["time"].values,
            "depth": np.array([0.0]),
            "lat": ds["lat"].values,
            "lon": lon360,
        },
    )
    enc = {
        name: {"dtype": "int16", "scale_factor": 0.001, "add_offset": 0.0, "_FillValue": -30000}
        for name in ("water_u", "water_v")
    }
    enc["time"] = {"units": "hours since 2000-01-01 00:00:00", "calendar": "gregorian", "dtype": "float64"}
    for name, sn in (("water_u", "eastward_sea_water_velocity"), ("water_v", "northward_sea_water_velocity")):
        out[name].attrs = {"units": "m/s", "standard_name": sn}
    out["lat"].attrs = {"units": "degrees_north"}
    out["lon"].attrs = {"units": "degrees_east"}
    out["depth"].attrs = {"units": "m", "positive": "down"}
    out.to_netcdf(dst, format="NETCDF4", encoding=enc)


def write_cmems(src, dst):
    ds, u, v = surface(src)
    flip = slice(None, None, -1)
    out = xr.Dataset(
        {
            "uo": (("time", "depth", "latitude", "longitude"), u.values[:, None, flip, :].astype("float32")),
            "vo": (("time", "depth", "latitude", "longitude"), v.values[:, None, flip, :].astype("float32")),
        },
        coords={
            "time": ds["time"].values,
            "depth": np.array([0.494], dtype="float32"),
            "latitude": ds["lat"].values[flip].astype("float32"),
            "longitude": ds["lon"].values.astype("float32"),
        },
    )
    enc = {name: {"dtype": "float32", "_FillValue": np.float32(np.nan)} for name in ("uo", "vo")}
    enc["time"] = {"units": "seconds since 1970-01-01 00:00:00", "calendar": "standard", "dtype": "float64"}
    out["uo"].attrs = {"units": "m s-1", "standard_name": "eastward_sea_water_velocity"}
    out["vo"].attrs = {"units": "m s-1", "standard_name": "northward_sea_water_velocity"}
    out["latitude"].attrs = {"units": "degrees_north", "standard_name": "latitude"}
    out["longitude"].attrs = {"units": "degrees_east", "standard_name": "longitude"}
    out["depth"].attrs = {"units": "m", "positive": "down"}
    out.to_netcdf(dst, format="NETCDF4", encoding=enc)


if __name__ == "__main__":
    write_hycom(sys.argv[1], sys.argv[2])
    write_cmems(sys.argv[1], sys.argv[3])

#!/usr/bin/python3
"""Write a small synthetic ERA5-style storm forcing file (CF-netCDF, netCDF-4) for QuSI-DEM.

Run with Debian's interpreter (python3-netcdf4 and python3-numpy):

    /usr/bin/python3 scripts/make-storm-forcing.py --out storm.nc
    /usr/bin/python3 scripts/make-storm-forcing.py --ocean --out storm-ocean.nc

The file is written with netCDF4-python (libnetcdf underneath), so it has what real downloads
have: dimension scales, fixed-length text attributes, a "Conventions" global attribute.

Wind file (default), laid out as ERA5 single-level data from the Copernicus Climate Data Store:
  - u10, v10 (time, latitude, longitude), int16 packed with scale_factor/add_offset (unpacked =
    packed * scale_factor + add_offset), _FillValue = missing_value = -32767, units "m s**-1";
  - latitude descending (north first), longitude 0..360 degrees east;
  - time int32 "hours since 1900-01-01 00:00:00.0", calendar "gregorian".

Ocean file (--ocean), laid out as Copernicus Marine (CMEMS) hourly currents:
  - uo, vo (time, depth, latitude, longitude), float32, units "m s-1", _FillValue 1e20 on a few
    "land" nodes (the south-east corner of the box, lon >= 196.5 E and lat <= 64 N);
  - latitude ascending, longitude -180..180 (the same box, e.g. -174 ... -163);
  - depth 0.494, 1.541, 2.646 m (the first CMEMS levels);
  - time float64 "hours since 1950-01-01", calendar "standard".

Storm model (both files; x east, y north, distances on a local tangent plane at the box centre):
  - Ramp: r(t) = sin^2(pi t / T) over the whole period T (0 at both ends, 1 at mid-period).
  - A low whose centre moves northward along longitude lon_max + 3 deg (east of the strait),
    from lat_min - 2 deg at the start to lat_max + 2 deg at the end. Its wind is a cyclonic
    (counter-clockwise) vortex with the velocity of a Gaussian streamfunction: speed
    s(rho) = (rho / rc) exp((1 - rho^2 / rc^2) / 2), rc = 300 km, maximal (1) at rho = rc.
  - Wind = r(t) * peak * (0.5 * (0, -1) + 0.5 * vortex): half a uniform northerly, half the low,
    so the speed never exceeds --peak-speed and the strait sees a northerly storm that builds,
    peaks and dies as the low passes east of it.
  - Ocean (at depth z): (0, 0.3 m/s) northward Bering Strait inflow plus 2 % of the wind (a
    wind drift, not turned), times exp(-z / 20 m).
"""

import argparse
import datetime as dt
import math
import os
import sys

import numpy as np

try:
    import netCDF4
except ImportError:  # pragma: no cover - a clear message instead of a traceback
    sys.exit("make-storm-forcing.py needs python3-netcdf4 (run it with /usr/bin/python3)")

EARTH_RADIUS_M = 6.371e6
CORE_RADIUS_M = 3.0e5
FILL_INT16 = -32767
FILL_FLOAT32 = np.float32(1.0e20)


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, help="netCDF-4 file to write (replaced if it exists)")
    p.add_argument("--lon-min", type=float, default=186.0, help="degrees east (default 186)")
    p.add_argument("--lon-max", type=float, default=197.0, help="degrees east (default 197)")
    p.add_argument("--lat-min", type=float, default=63.5, help="degrees north (default 63.5)")
    p.add_argument("--lat-max", type=float, default=69.0, help="degrees north (default 69)")
    p.add_argument("--spacing-deg", type=float, default=0.25, help="grid spacing (default 0.25)")
    p.add_argument("--start", default="2026-03-01",
                   help="first record, ISO date (default 2026-03-01)")
    p.add_argument("--hours", type=float, default=96.0, help="period in hours (default 96)")
    p.add_argument("--step-hours", type=float, default=1.0, help="record interval (default 1)")
    p.add_argument("--peak-speed", type=float, default=25.0,
                   help="peak wind speed, m/s (default 25)")
    p.add_argument("--ocean", action="store_true",
                   help="write uo/vo (CMEMS layout) instead of u10/v10")
    a = p.parse_args(argv)
    if not (a.lon_max > a.lon_min and a.lat_max > a.lat_min):
        p.error("need lon-max > lon-min and lat-max > lat-min")
    if not (a.spacing_deg > 0 and a.step_hours > 0 and a.hours >= 0 and a.peak_speed >= 0):
        p.error("spacing, step and peak speed must be positive, hours >= 0")
    if a.lat_min < -90 or a.lat_max > 90 or a.lon_max - a.lon_min > 360:
        p.error("the box must lie within the sphere's latitudes and span at most 360 degrees")
    return a


def axis(lo, hi, step):
    n = int(round((hi - lo) / step)) + 1
    return lo + step * np.arange(n)


def wind(lon_deg, lat_deg, hours, a):
    """Wind (u, v) in m/s on lon/lat arrays at `hours` after the start (the storm model above)."""
    period = max(a.hours, 1e-9)
    ramp = math.sin(math.pi * hours / period) ** 2
    frac = hours / period
    lon_c = a.lon_max + 3.0
    lat_c = (a.lat_min - 2.0) + frac * ((a.lat_max + 2.0) - (a.lat_min - 2.0))
    lat0 = math.radians(0.5 * (a.lat_min + a.lat_max))
    x = EARTH_RADIUS_M * math.cos(lat0) * np.radians(lon_deg - lon_c)
    y = EARTH_RADIUS_M * np.radians(lat_deg - lat_c)
    rho = np.hypot(x, y)
    q = rho / CORE_RADIUS_M
    speed = q * np.exp(0.5 * (1.0 - q * q))
    with np.errstate(invalid="ignore", divide="ignore"):
        ex = np.where(rho > 0, -y / rho, 0.0)  # counter-clockwise tangent
        ey = np.where(rho > 0, x / rho, 0.0)
    u = ramp * a.peak_speed * (0.5 * speed * ex)
    v = ramp * a.peak_speed * (-0.5 + 0.5 * speed * ey)
    return u, v


def pack_int16(values):
    """ERA5-style packing: scale and offset from the data range, round to nearest."""
    lo, hi = float(np.min(values)), float(np.max(values))
    offset = 0.5 * (lo + hi)
    scale = (hi - lo) / (2**16 - 4) if hi > lo else 1.0
    packed = np.round((values - offset) / scale)
    assert packed.min() > FILL_INT16 and packed.max() <= 32767
    return packed.astype(np.int16), scale, offset


def write_wind(a, lon, lat, hours, start):
    lat_desc = lat[::-1]
    lon2, lat2 = np.meshgrid(lon, lat_desc)
    uu = np.empty((hours.size,) + lon2.shape)
    vv = np.empty_like(uu)
    for k, h in enumerate(hours):
        uu[k], vv[k] = wind(lon2, lat2, h, a)
    epoch = dt.datetime(1900, 1, 1)
    first = int(round((start - epoch).total_seconds() / 3600.0))
    with netCDF4.Dataset(a.out, "w", format="NETCDF4") as nc:
        nc.Conventions = "CF-1.6"
        nc.history = "scripts/make-storm-forcing.py (synthetic ERA5-style storm, QuSI-DEM)"
        nc.createDimension("longitude", lon.size)
        nc.createDimension("latitude", lat.size)
        nc.createDimension("time", hours.size)
        vlon = nc.createVariable("longitude", "f4", ("longitude",))
        vlon.units = "degrees_east"
        vlon.long_name = "longitude"
        vlon[:] = lon
        vlat = nc.createVariable("latitude", "f4", ("latitude",))
        vlat.units = "degrees_north"
        vlat.long_name = "latitude"
        vlat[:] = lat_desc
        vt = nc.createVariable("time", "i4", ("time",))
        vt.units = "hours since 1900-01-01 00:00:00.0"
        vt.long_name = "time"
        vt.calendar = "gregorian"
        vt[:] = first + np.round(hours).astype(np.int32)
        for name, data, long_name in (("u10", uu, "10 metre U wind component"),
                                      ("v10", vv, "10 metre V wind component")):
            packed, scale, offset = pack_int16(data)
            var = nc.createVariable(name, "i2", ("time", "latitude", "longitude"),
                                    fill_value=np.int16(FILL_INT16))
            var.scale_factor = scale
            var.add_offset = offset
            var.missing_value = np.int16(FILL_INT16)
            var.units = "m s**-1"
            var.long_name = long_name
            var.set_auto_maskandscale(False)  # write the packed integers as computed
            var[:] = packed


def write_ocean(a, lon, lat, hours, start):
    depth = np.array([0.494025, 1.541375, 2.645669])
    lon_pm = np.where(lon > 180.0, lon - 360.0, lon)
    lon2, lat2 = np.meshgrid(lon, lat)
    land = (lon2 >= 196.5) & (lat2 <= 64.0)
    shape = (hours.size, depth.size) + lon2.shape
    uo = np.empty(shape, dtype=np.float32)
    vo = np.empty(shape, dtype=np.float32)
    for k, h in enumerate(hours):
        u, v = wind(lon2, lat2, h, a)
        for d, z in enumerate(depth):
            decay = math.exp(-z / 20.0)
            uo[k, d] = np.where(land, FILL_FLOAT32, decay * 0.02 * u)
            vo[k, d] = np.where(land, FILL_FLOAT32, decay * (0.3 + 0.02 * v))
    epoch = dt.datetime(1950, 1, 1)
    first = (start - epoch).total_seconds() / 3600.0
    with netCDF4.Dataset(a.out, "w", format="NETCDF4") as nc:
        nc.Conventions = "CF-1.6"
        nc.history = "scripts/make-storm-forcing.py --ocean (synthetic CMEMS-style currents)"
        nc.createDimension("time", hours.size)
        nc.createDimension("depth", depth.size)
        nc.createDimension("latitude", lat.size)
        nc.createDimension("longitude", lon.size)
        vt = nc.createVariable("time", "f8", ("time",))
        vt.units = "hours since 1950-01-01"
        vt.standard_name = "time"
        vt.calendar = "standard"
        vt.axis = "T"
        vt[:] = first + hours
        vd = nc.createVariable("depth", "f4", ("depth",))
        vd.units = "m"
        vd.positive = "down"
        vd.standard_name = "depth"
        vd.axis = "Z"
        vd[:] = depth
        vlat = nc.createVariable("latitude", "f4", ("latitude",))
        vlat.units = "degrees_north"
        vlat.standard_name = "latitude"
        vlat.axis = "Y"
        vlat[:] = lat
        vlon = nc.createVariable("longitude", "f4", ("longitude",))
        vlon.units = "degrees_east"
        vlon.standard_name = "longitude"
        vlon.axis = "X"
        vlon[:] = lon_pm
        for name, data, std in (("uo", uo, "eastward_sea_water_velocity"),
                                ("vo", vo, "northward_sea_water_velocity")):
            var = nc.createVariable(name, "f4", ("time", "depth", "latitude", "longitude"),
                                    fill_value=FILL_FLOAT32)
            var.units = "m s-1"
            var.standard_name = std
            var.set_auto_maskandscale(False)
            var[:] = data


def main(argv=None):
    a = parse_args(argv)
    try:
        start = dt.datetime.fromisoformat(a.start)
    except ValueError:
        sys.exit(f"--start {a.start!r} is not an ISO date (YYYY-MM-DD[THH:MM:SS])")
    if start.tzinfo is not None:
        start = start.astimezone(dt.timezone.utc).replace(tzinfo=None)
    lon = axis(a.lon_min, a.lon_max, a.spacing_deg)
    lat = axis(a.lat_min, a.lat_max, a.spacing_deg)
    hours = axis(0.0, a.hours, a.step_hours)
    if not a.ocean and (a.step_hours != round(a.step_hours) or start.minute or start.second):
        sys.exit("the wind file stores whole hours (int32, as ERA5): --step-hours and --start "
                 "must be whole hours")
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    (write_ocean if a.ocean else write_wind)(a, lon, lat, hours, start)
    print(f"wrote {a.out}: {hours.size} records, {lat.size} x {lon.size} nodes"
          f" ({'uo/vo' if a.ocean else 'u10/v10'})")


if __name__ == "__main__":
    main()

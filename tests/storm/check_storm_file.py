#!/usr/bin/python3
"""Check a file of scripts/make-storm-forcing.py with an independent reader, and write the
samples the C++ reader must reproduce (tests/storm/storm_forcing_check.cpp).

    check_storm_file.py NCDUMP WIND_FILE OCEAN_FILE EXPECTED_OUT

1. `ncdump -h` of both files (netCDF-C reads them): the ERA5 / CMEMS layout the C++ reader is
   written for (packed int16 u10/v10 on (time, latitude, longitude), CF time units and calendar,
   a 4-D float32 uo/vo with a fill value).
2. netCDF4-python (which unpacks and masks itself) gives u, v at a few nodes and between two
   records; they are written to EXPECTED_OUT, one sample per line:
   "FILE_KIND LON_DEG LAT_DEG T_S U V" with T_S in seconds since 2026-03-01 (the case's
   time.reference_date), U/V "masked" where every node around is masked.
"""

import subprocess
import sys

import netCDF4
import numpy as np

REFERENCE = "2026-03-01"


def require(cond, what):
    if not cond:
        sys.exit("check_storm_file.py: " + what)


def header(ncdump, path):
    out = subprocess.run([ncdump, "-h", path], check=True, capture_output=True, text=True).stdout
    return out


def model_seconds(nc_time):
    dates = netCDF4.num2date(nc_time[:], nc_time.units, nc_time.calendar,
                             only_use_cftime_datetimes=False, only_use_python_datetimes=True)
    ref = netCDF4.num2date(0, "seconds since " + REFERENCE, "proleptic_gregorian",
                           only_use_cftime_datetimes=False, only_use_python_datetimes=True)
    return np.array([(d - ref).total_seconds() for d in dates])


def main(ncdump, wind_path, ocean_path, expected_path):
    h = header(ncdump, wind_path)
    for part in ("short u10(time, latitude, longitude) ;", "short v10(time, latitude, longitude) ;",
                 "u10:scale_factor = ", "u10:add_offset = ", "u10:_FillValue = -32767s ;",
                 'u10:units = "m s**-1" ;', 'time:units = "hours since 1900-01-01 00:00:00.0" ;',
                 'time:calendar = "gregorian" ;', ':Conventions = "CF-1.6" ;',
                 'latitude:units = "degrees_north" ;', 'longitude:units = "degrees_east" ;'):
        require(part in h, f"ncdump -h {wind_path} lacks {part!r}:\n{h}")
    o = header(ncdump, ocean_path)
    for part in ("float uo(time, depth, latitude, longitude) ;", "uo:_FillValue = 1.e+20f ;",
                 'uo:units = "m s-1" ;', 'time:units = "hours since 1950-01-01" ;'):
        require(part in o, f"ncdump -h {ocean_path} lacks {part!r}:\n{o}")

    lines = []
    with netCDF4.Dataset(wind_path) as nc:
        lat = nc["latitude"][:]
        lon = nc["longitude"][:]
        require(lat[0] > lat[-1], "latitudes must descend (ERA5)")
        require(lon.min() >= 0 and lon.max() > 180, "longitudes must be 0..360")
        t = model_seconds(nc["time"])
        require(t[0] == 0.0, f"the first record must be at {REFERENCE}")
        u = nc["u10"][:]  # unpacked by netCDF4: packed * scale_factor + add_offset
        v = nc["v10"][:]
        require(nc["u10"].dtype == np.int16, "u10 must be int16-packed")
        for k, j, i in ((0, 0, 0), (48, 11, 16), (48, 3, 40), (95, 22, 44)):
            lines.append(f"wind {lon[i]!r} {lat[j]!r} {t[k]!r} {u[k, j, i]!r} {v[k, j, i]!r}")
        # Half-way between records 30 and 31, at the node 190 E (written as -170 by the test).
        j, i = 10, int(np.argmin(abs(lon - 190.0)))
        mid = 0.5 * (t[30] + t[31])
        lines.append(f"wind -170.0 {lat[j]!r} {mid!r} {0.5 * (u[30, j, i] + u[31, j, i])!r} "
                     f"{0.5 * (v[30, j, i] + v[31, j, i])!r}")
    with netCDF4.Dataset(ocean_path) as nc:
        lat = nc["latitude"][:]
        lon = nc["longitude"][:]
        require(lon.max() < 0, "ocean longitudes must be -180..180 here")
        t = model_seconds(nc["time"])
        uo = nc["uo"][:, 0]
        vo = nc["vo"][:, 0]
        require(np.ma.count_masked(uo) > 0, "the ocean file must have masked nodes")
        for k, j, i in ((0, 5, 5), (40, 20, 30)):
            lines.append(f"ocean {lon[i]!r} {lat[j]!r} {t[k]!r} {float(uo[k, j, i])!r} "
                         f"{float(vo[k, j, i])!r}")
        # A masked node in the land corner, deep inside it: no valid node around.
        j, i = 0, lon.size - 1
        require(np.ma.is_masked(uo[0, j, i]), "the south-east corner must be land")
        lines.append(f"ocean {lon[i]!r} {lat[j]!r} 0.0 masked masked")
    with open(expected_path, "w") as out:
        out.write("\n".join(lines) + "\n")
    print(f"ok: {len(lines)} samples written to {expected_path}")


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    main(*sys.argv[1:])

#!/usr/bin/python3
"""Write a gridded forcing file (docs/forcing-format.md) from analytic expressions.

Run with Debian's interpreter, which has h5py and numpy:

    /usr/bin/python3 scripts/make_forcing_file.py wind.h5 \
        --lon 170 200 31 --lat 60 70 21 --time 0 86400 2 \
        --u "10 * cos(radians(lat))" --v "2 * t / 86400"

--lon/--lat/--time take START STOP COUNT (evenly spaced, both ends included). The expressions
for --u (east) and --v (north) are numpy expressions in lon and lat (degrees) and t (seconds),
broadcast over the [time, lat, lon] grid; numpy's functions (sin, cos, radians, exp, sqrt, where,
...) and pi are available by name, and numpy itself as np. For a global, periodic grid leave out
the repeated column, e.g. --lon 0 357.5 144. The file is refused if it exists, unless
--overwrite is given.
"""

import argparse
import os
import sys

import h5py
import numpy as np

UNITS = {"velocity": "m s-1", "slope": "1"}


def axis(values, name, min_count):
    start, stop, count = float(values[0]), float(values[1]), int(values[2])
    if count < min_count:
        raise SystemExit(f"--{name}: COUNT must be at least {min_count}, got {count}")
    if count > 1 and not stop > start:
        raise SystemExit(f"--{name}: STOP must exceed START, got {start} .. {stop}")
    return np.linspace(start, stop, count) if count > 1 else np.array([start])


def evaluate(expression, name, lon, lat, t):
    namespace = {k: getattr(np, k) for k in dir(np) if not k.startswith("_")}
    namespace.update(np=np, lon=lon, lat=lat, t=t)
    try:
        value = eval(expression, {"__builtins__": {}}, namespace)  # user-supplied formula
    except Exception as exc:  # report which expression failed and why
        raise SystemExit(f"--{name} {expression!r}: {exc}")
    value = np.broadcast_to(np.asarray(value, dtype=np.float64), lon.shape).copy()
    if not np.all(np.isfinite(value)):
        raise SystemExit(f"--{name} {expression!r}: gives non-finite values on the grid")
    return value


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="output HDF5 file")
    parser.add_argument("--lon", nargs=3, required=True, metavar=("START", "STOP", "COUNT"),
                        help="longitudes, degrees east")
    parser.add_argument("--lat", nargs=3, required=True, metavar=("START", "STOP", "COUNT"),
                        help="latitudes, degrees north")
    parser.add_argument("--time", nargs=3, default=["0", "0", "1"],
                        metavar=("START", "STOP", "COUNT"),
                        help="record times, seconds of model time (default: one record at 0)")
    parser.add_argument("--u", required=True, help="east component expression")
    parser.add_argument("--v", required=True, help="north component expression")
    parser.add_argument("--quantity", choices=sorted(UNITS), default="velocity",
                        help="velocity (units 'm s-1') or slope (units '1'); default velocity")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing file")
    args = parser.parse_args(argv)

    if os.path.exists(args.out) and not args.overwrite:
        raise SystemExit(f"{args.out}: exists; pass --overwrite to replace it")
    lon = axis(args.lon, "lon", 2)
    lat = axis(args.lat, "lat", 2)
    time = axis(args.time, "time", 1)
    t3, lat3, lon3 = np.meshgrid(time, lat, lon, indexing="ij")
    u = evaluate(args.u, "u", lon3, lat3, t3)
    v = evaluate(args.v, "v", lon3, lat3, t3)

    # Every string attribute is fixed-length (numpy "S"): the reader refuses variable-length
    # strings, which live in the file's global heap, where a corrupt reference crashes libhdf5
    # (docs/forcing-format.md).
    def text(value):
        return np.bytes_(value.encode("utf-8"))

    with h5py.File(args.out, "w") as f:
        f.create_dataset("lon_deg", data=lon).attrs["units"] = text("degrees_east")
        f.create_dataset("lat_deg", data=lat).attrs["units"] = text("degrees_north")
        f.create_dataset("time_s", data=time).attrs["units"] = text("s")
        for name, values, expression in (("u", u, args.u), ("v", v, args.v)):
            ds = f.create_dataset(name, data=values)
            ds.attrs["units"] = text(UNITS[args.quantity])
            ds.attrs["expression"] = text(expression)
        f.attrs["generator"] = text("scripts/make_forcing_file.py")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

#!/usr/bin/python3
"""Rewrite netCDF files through xarray with the h5netcdf engine (variable-length string
attributes, xarray's own encoding of the packing and the times), so that the C++ reader is
also checked on files written without libnetcdf.

    rewrite_h5netcdf.py IN OUT [IN OUT ...]
"""

import sys

import h5py
import xarray as xr


def main(args):
    if len(args) < 2 or len(args) % 2:
        sys.exit(__doc__)
    for src, dst in zip(args[::2], args[1::2]):
        with xr.open_dataset(src) as ds:
            ds.load().to_netcdf(dst, engine="h5netcdf")
        with h5py.File(dst, "r") as f:
            units = f["time"].attrs["units"]
            # h5py returns a str for a variable-length string, bytes for a fixed-length one.
            if not isinstance(units, str):
                sys.exit(f"{dst}: time units are not a variable-length string ({type(units)})")
        print(f"rewrote {src} -> {dst} (h5netcdf)")


if __name__ == "__main__":
    main(sys.argv[1:])

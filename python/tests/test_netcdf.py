"""Run output opens as netCDF-4 with no options (docs/output-format.md "netCDF-4 and CF").

xarray with the h5netcdf engine and with the netCDF4 engine (netCDF-C), and ncdump, open every
group of a `qusi run` output; the values xarray reads are h5py's bit for bit; the dimensions are
named and the time coordinate is decoded to dates when the case has a reference date. The C++
side (every dataset's dimensions and attributes) is tests/unit/test_netcdf_output.cpp.
"""

import os
import pathlib
import shutil
import subprocess
import warnings

import h5py
import numpy as np
import pytest
import xarray as xr

REPO = pathlib.Path(__file__).resolve().parents[2]
GROUPS = ["elements", "frames", "contacts", "energy", "events", "restart"]
ENGINES = ["h5netcdf", "netcdf4"]


def qusi_binary():
    path = pathlib.Path(os.environ.get("QUSI_BINARY", REPO / "build" / "ci" / "app" / "qusi"))
    assert path.is_file(), f"the qusi program {path} is missing: build it, or set QUSI_BINARY"
    return path


def run_case(tmp, extra_time_lines=""):
    """The two-hexagon case for 4 s, with extra lines in its [time] table."""
    text = (REPO / "cases" / "two-hexagons-oscillation.toml").read_text()
    assert "[time]\n" in text
    text = text.replace("[time]\n", "[time]\n" + extra_time_lines, 1)
    case = tmp / "two.toml"
    case.write_text(text)
    out = tmp / "two.h5"
    subprocess.run([str(qusi_binary()), "run", str(case), "--quiet", "--t-end", "4", "--out",
                    str(out)], check=True)
    return out


def open_quietly(path, **kw):
    # Debian 12's netCDF4 module, built against an older numpy, warns on import that the
    # ndarray size changed; that is about the module, not the file, and is the only warning let
    # through: anything xarray says about the file fails the test.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message="numpy.ndarray size changed")
        ds = xr.open_dataset(path, **kw)
        ds.load()
    return ds


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    return run_case(tmp_path_factory.mktemp("netcdf"))


@pytest.mark.parametrize("engine", ENGINES)
def test_every_group_opens_with_no_options_and_holds_h5py_values(run_file, engine):
    root = open_quietly(run_file, engine=engine)
    assert root.attrs["Conventions"] == "CF-1.8"
    assert int(root.attrs["format_version"]) == 5
    with h5py.File(run_file, "r") as f:
        for group in GROUPS:
            ds = open_quietly(run_file, engine=engine, group=group)
            names = set(ds.variables)
            # Every dataset of the group is a variable, except the dimensions without one.
            datasets = {k for k, v in f[group].items()
                        if not v.attrs.get("NAME", b"").startswith(b"This is a netCDF dimension")}
            assert names == datasets, (group, names ^ datasets)
            for name in names:
                got = ds[name].values
                want = f[group][name][()]
                assert got.dtype == want.dtype, (group, name)
                assert np.array_equal(got, want), (group, name)
                assert not any(d.startswith("phony_dim") for d in ds[name].dims), (group, name)


@pytest.mark.parametrize("engine", ENGINES)
def test_dimensions_and_units_are_the_documented_ones(run_file, engine):
    frames = open_quietly(run_file, engine=engine, group="frames")
    assert frames["q_xyzw"].dims == ("time", "element", "xyzw")
    assert frames["lonlat_deg"].attrs["units"] == "degree"
    assert frames["velocity_en_m_s"].attrs["units"] == "m s-1"
    assert "time" in frames.coords and frames["time"].attrs["units"] == "s"
    np.testing.assert_array_equal(frames["time"].values, frames["t_s"].values)
    contacts = open_quietly(run_file, engine=engine, group="contacts")
    assert contacts["sigma_n_Pa"].dims == ("contact",)
    # CF contiguous ragged array: the counts sum to the rows of the sample dimension.
    assert contacts["contact_count"].attrs["sample_dimension"] == "contact"
    assert int(contacts["contact_count"].sum()) == contacts.sizes["contact"]
    elements = open_quietly(run_file, engine=engine, group="elements")
    assert list(elements["kind"].attrs["flag_meanings"].split()) == ["ice", "coast", "control"]
    assert int(elements["vertex_count"].sum()) == elements.sizes["vertex"]


@pytest.mark.parametrize("engine", ENGINES)
def test_reference_date_decodes_the_time_coordinate_to_dates(tmp_path, engine):
    out = run_case(tmp_path, 'reference_date = "2021-02-15T12:00:00Z"\n')
    energy = open_quietly(out, engine=engine, group="energy")
    t = energy["time"].values
    assert t.dtype.kind == "M"  # datetime64
    start = np.datetime64("2021-02-15T12:00:00")
    seconds = (t - start) / np.timedelta64(1, "s")
    np.testing.assert_array_equal(seconds, energy["t_s"].values)


def test_ncdump_header_names_the_dimensions(run_file):
    ncdump = shutil.which("ncdump")
    assert ncdump, "ncdump (Debian's netcdf-bin) is a declared dependency"
    header = subprocess.run([ncdump, "-h", str(run_file)], check=True, capture_output=True,
                            text=True).stdout
    assert "phony_dim" not in header
    assert "double q_xyzw(time, element, xyzw)" in header
    assert ':Conventions = "CF-1.8"' in header

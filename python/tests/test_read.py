"""qusi.open: the Datasets against the HDF5 file, live files, outlines against the model."""

import shutil
import subprocess
import time

import h5py
import numpy as np
import pytest

import qusi
from qusi import geometry

RADIUS_M = 6.371e6


def test_energy_channels_are_the_file_columns_exactly(sheet_file):
    with qusi.open(sheet_file) as run, h5py.File(sheet_file, "r") as f:
        ch = f["energy/channels_J"]
        columns = ch.attrs["columns"].decode().split(",")
        assert list(run.energy["channel"].values) == columns
        for k, name in enumerate(columns):
            assert np.array_equal(run.energy[name].values, ch[:, k]), name
        assert np.array_equal(run.energy["channels"].values, ch[:])
        assert np.array_equal(run.energy["total"].values, f["energy/total_J"][:])
        assert np.array_equal(run.energy["time"].values, f["energy/t_s"][:])
        assert run.energy["wind_work"].attrs["units"] == "J"
        # The wind does work on this case: a channel read as zeros would not.
        assert run.energy["wind_work"].values[-1] > 0.0


def test_frames_are_the_file_series(sheet_file):
    with qusi.open(sheet_file) as run, h5py.File(sheet_file, "r") as f:
        assert run.n_frames == f["frames/complete"].shape[0] == 3
        assert np.array_equal(run.frames["time"].values, f["frames/t_s"][:])
        ll = f["frames/lonlat_deg"][:]
        assert np.array_equal(run.frames["lon"].values, ll[..., 0])
        assert np.array_equal(run.frames["lat"].values, ll[..., 1])
        v = f["frames/velocity_en_m_s"][:]
        assert np.array_equal(run.frames["speed"].values, np.hypot(v[..., 0], v[..., 1]))
        q = f["frames/q_xyzw"][:]
        assert np.array_equal(run.frames["q"].isel(time=1).values, q[1])
        # Lazy indexing with a reversed slice and a vector of elements.
        assert np.array_equal(run.frames["q"].isel(time=slice(None, None, -1)).values, q[::-1])
        assert np.array_equal(run.frames["omega"].isel(element=[5, 2]).values,
                              f["frames/omega_rad_s"][:][:, [5, 2]])
        assert run.frames["speed"].attrs["units"] == "m s-1"
        assert np.array_equal(run.elements["area"].values, f["elements/area_m2"][:])
        assert run.elements["mass"].attrs["units"] == "kg"  # the file's own attribute


def test_contacts_per_frame(sheet_file):
    with qusi.open(sheet_file) as run, h5py.File(sheet_file, "r") as f:
        starts = f["contacts/frame_start"][:]
        m = f["contacts/bond"].shape[0]
        ends = np.append(starts[1:], m)
        frame = run.contacts["frame"].values
        assert np.array_equal(np.bincount(frame, minlength=run.n_frames), ends - starts)
        for k in range(run.n_frames):
            c = run.contacts_at(k)
            assert c.sizes["contact"] == ends[k] - starts[k]
            assert np.array_equal(c["sigma_n"].values, f["contacts/sigma_n_Pa"][starts[k]:ends[k]])
            assert np.array_equal(c["pair"].values, f["contacts/pair"][starts[k]:ends[k]])
            assert (c["frame"].values == k).all()


def _extend(ds, rows):
    """Append rows of garbage to an extensible dataset: the part of a next frame a live file may
    already hold."""
    n = ds.shape[0]
    ds.resize(n + rows, axis=0)
    ds[n:] = np.full((rows,) + ds.shape[1:], 7, dtype=ds.dtype)


def test_a_partial_frame_is_cut_to_the_commit_record(sheet_file, tmp_path):
    with qusi.open(sheet_file) as run:
        frames, m = run.n_frames, run.contacts.sizes["contact"]
        energy_rows = run.energy.sizes["time"]
        t = run.frames["time"].values.copy()
    path = tmp_path / "partial.h5"
    shutil.copy(sheet_file, path)
    with h5py.File(path, "a") as f:
        # The writer's order (core/model/run_output.cpp write_frame_data): every series of the
        # next frame, its contacts and frame_start, everything but frames/complete.
        for name in ("t_s", "step", "q_xyzw", "omega_rad_s", "lonlat_deg", "velocity_en_m_s", "y",
                     "damage_loss_J", "kind"):
            _extend(f["frames/" + name], 1)
        f["contacts/frame_start"].resize(frames + 1, axis=0)
        f["contacts/frame_start"][frames] = m
        for name in ("pair", "bond", "durability", "sigma_n_Pa"):  # a frame half-written
            _extend(f["contacts/" + name], 40)
        _extend(f["energy/step"], 1)  # an energy row begun but not finished
        _extend(f["energy/t_s"], 1)
    with qusi.open(path) as run:
        assert run.n_frames == frames
        assert run.frames.sizes["time"] == frames
        assert run.frames["speed"].shape == (frames, run.n_elements)
        assert np.array_equal(run.frames["time"].values, t)
        assert run.contacts.sizes["contact"] == m
        assert run.contacts_at(-1)["frame"].values.max() == frames - 1
        assert run.energy.sizes["time"] == energy_rows


def test_a_running_and_a_killed_run_open(qusi_bin, tmp_path):
    """Open the file while its run is going (the writer in SWMR mode), then kill the writer with
    SIGKILL: the file keeps HDF5's open-for-write flags, a plain open fails and qusi.open falls
    back to a SWMR reader; both times it sees exactly /frames/complete's frames."""
    out = tmp_path / "live.h5"
    case = str(tmp_path / "live.toml")
    import conftest

    shutil.copy(conftest.sheet_variant(tmp_path, "live-src", interval_s="1.0"), case)
    proc = subprocess.Popen([qusi_bin, "run", case, "--out", str(out), "--t-end", "100000",
                             "--quiet", "--threads", "1"])
    try:
        deadline = time.monotonic() + 120
        seen = 0
        while seen < 3:
            assert proc.poll() is None, "the run ended before the test could read it live"
            assert time.monotonic() < deadline, "no frames within 120 s"
            if out.exists():
                with qusi.open(out) as run:
                    seen = run.n_frames
                    assert run.frames.sizes["time"] == seen
                    assert run.contacts["frame"].values.max(initial=-1) <= seen - 1
            time.sleep(0.05)
    finally:
        proc.kill()
        proc.wait()
    with pytest.raises(OSError):
        h5py.File(out, "r")
    with qusi.open(out) as run, h5py.File(out, "r", swmr=True) as f:
        assert run.n_frames == f["frames/complete"].shape[0] >= 3
        assert np.array_equal(run.frames["time"].values, f["frames/t_s"][:run.n_frames])


def test_not_a_run_file(tmp_path):
    text = tmp_path / "case.toml"
    text.write_text("[case]\n")
    with pytest.raises(qusi.NotARunFile, match="case.toml"):
        qusi.open(text)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["format"] = "something-else"
    with pytest.raises(qusi.NotARunFile, match="other.h5.*qusi-run"):
        qusi.open(other)
    with pytest.raises(FileNotFoundError, match="missing.h5"):
        qusi.open(tmp_path / "missing.h5")


# -- outlines ---------------------------------------------------------------------------------

def _gnomonic_about(lon_deg, lat_deg, points_lonlat_deg):
    """Gnomonic plane coordinates (m) of points about (lon, lat), from lon/lat alone (the map
    textbook formula, independent of the run's quaternions)."""
    lon0, lat0 = np.radians(lon_deg), np.radians(lat_deg)
    lon, lat = np.radians(points_lonlat_deg[..., 0]), np.radians(points_lonlat_deg[..., 1])
    cos_c = np.sin(lat0) * np.sin(lat) + np.cos(lat0) * np.cos(lat) * np.cos(lon - lon0)
    x = RADIUS_M * np.cos(lat) * np.sin(lon - lon0) / cos_c
    y = RADIUS_M * (np.cos(lat0) * np.sin(lat) - np.sin(lat0) * np.cos(lat) * np.cos(lon - lon0))
    return np.stack([x, y / cos_c], axis=-1)


def _area_centroid(xy, counts):
    """Areas and area centroids of padded polygons [N, V, 2] (the padding repeats the last
    vertex, whose zero-length sides add nothing)."""
    x, y = xy[..., 0], xy[..., 1]
    xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    cross = x * yn - xn * y
    area = cross.sum(axis=1) / 2
    cx = ((x + xn) * cross).sum(axis=1) / (6 * area)
    cy = ((y + yn) * cross).sum(axis=1) / (6 * area)
    return area, np.stack([cx, cy], axis=-1)


@pytest.mark.parametrize("which", ["sheet_file", "antimeridian_file"])
def test_outline_origin_is_the_written_centroid(which, request):
    """The outline's gnomonic origin is the centroid the C++ wrote (/frames/lonlat_deg).

    Two checks. (1) The tangent point p * z of each attitude, in degrees, equals the written
    centroid to 1e-12 deg: both sides evaluate the same expression, the C++ with Eigen and
    possibly fused multiply-adds, so they differ by rounding only, a few ulp of 180 deg (2.8e-14);
    1e-12 deg (0.1 um) leaves room for that and nothing else. (2) Projecting the rebuilt lon/lat
    outline gnomonically about the *written* centroid, with the map formula, puts the polygon's
    area centroid at the origin (the element file's vertices have their centroid there, docs/
    output-format.md) to 1e-10 of the element size, and gives back /elements/area_m2 to 1e-11:
    lon/lat carry ~1e-14 deg of rounding, 1e-9 m, against 1 km elements. A wrong quaternion
    convention (the conjugate) or a wrong order of the coefficients misses by kilometres."""
    path = request.getfixturevalue(which)
    with qusi.open(path) as run, h5py.File(path, "r") as f:
        area_m2 = f["elements/area_m2"][:]
        size_m = np.sqrt(area_m2)
        for k in (0, run.n_frames - 1):
            written = f["frames/lonlat_deg"][k]
            lon, lat = geometry.lonlat_from_unit(run.centroid_units(k))
            dlon = (lon - written[:, 0] + 180.0) % 360.0 - 180.0
            assert np.abs(dlon).max() <= 1e-12
            assert np.abs(lat - written[:, 1]).max() <= 1e-12
            outline = run.outlines(k, "lonlat")
            xy = _gnomonic_about(written[:, 0:1], written[:, 1:2], outline)
            area, centre = _area_centroid(xy, run.vertex_counts)
            assert (np.hypot(centre[:, 0], centre[:, 1]) / size_m).max() <= 1e-10
            assert np.abs(area / area_m2 - 1.0).max() <= 1e-11


def test_bonded_neighbours_share_their_vertices(sheet_file):
    """At the first frame every bonded pair has a side in common: two vertices of i coincide with
    two of j, to the bond detection tolerance (1e-6 of the side length, bond.detection_rel_tol).
    This pins the rotation about the radial axis, which the centroid test cannot see."""
    with qusi.open(sheet_file) as run:
        tol_m = float(run.params["bond.detection_rel_tol"]) * 1000.0  # 1 km sides
        u = run.vertex_units(0) * RADIUS_M
        c = run.contacts_at(0)
        pairs = c["pair"].values[c["bond"].values == 1]
        assert len(pairs) > 2000
        off = run.vertex_offset
        for i, j in pairs:
            a, b = u[off[i]:off[i + 1]], u[off[j]:off[j + 1]]
            d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)
            assert (d.min(axis=1) <= tol_m).sum() == 2, (i, j)


@pytest.mark.parametrize("which", ["sheet_file", "antimeridian_file"])
def test_local_projection_areas(which, request):
    """Element areas in the plotting projection (equal-area, km) against /elements/area_m2.

    The model's area is the element's own gnomonic area, which exceeds the spherical (equal-area)
    one by the projection's area scale 1/cos^3(r/R) (eq 47-48) averaged over the element:
    1 + 1.5 <(r/R)^2> <= 1 + 1.5 (rho/R)^2, rho the element's largest vertex distance. The
    observed difference must lie in [0, that bound] (about 2e-8 for these 1 km hexagons)."""
    path = request.getfixturevalue(which)
    with qusi.open(path) as run:
        local = run.elements["vertices_local"].values
        rho_m = np.nanmax(np.hypot(local[..., 0], local[..., 1]), axis=1)
        bound = 1.5 * (rho_m / RADIUS_M) ** 2
        for k in (0, run.n_frames - 1):
            area = geometry.polygon_area(run.outlines(k, "local") * 1e3, run.vertex_counts)
            excess = run.elements["area"].values / area - 1.0
            assert excess.min() >= 0.0
            assert (excess / bound).max() <= 1.0
            assert (excess / bound).max() >= 0.3  # the bound is not loose by orders


def test_outlines_at_the_antimeridian_do_not_wrap(antimeridian_file):
    with qusi.open(antimeridian_file) as run:
        lon = run.frames["lon"].values[0]
        assert (lon > 179.9).any() and (lon < -179.9).any()  # the sheet straddles +-180
        ll = run.outlines(0, "lonlat")
        span = ll[..., 0].max(axis=1) - ll[..., 0].min(axis=1)
        # A 1 km hexagon at 72 N spans 2 km / (R cos 72 deg) = 0.058 deg of longitude.
        assert span.max() < 0.1
        # Each polygon's longitudes lie within 180 deg of its centroid's.
        assert (np.abs(ll[..., 0] - lon[:, None]) < 0.1).all()
        xy = run.outlines(0, "local")
        assert np.abs(xy).max() < 15.0  # km, about the mean centroid: an 8 x 8 km sheet
        assert abs(abs(run.projection.lon_deg) - 180.0) < 0.1


def test_dimension_scales_and_cf_attributes_of_later_formats(sheet_file, tmp_path):
    """What format_version 5 adds (netCDF-4 dimension scales, units/long_name as variable-length
    strings, names as string arrays) is read or ignored, never an error."""
    path = tmp_path / "v5.h5"
    shutil.copy(sheet_file, path)
    with h5py.File(path, "a") as f:
        columns = f["energy/channels_J"].attrs["columns"].decode().split(",")
        f.attrs["format_version"] = 5
        if "frames/time" not in f:  # a format 4 binary: add format 5's time scale
            scale = f.create_dataset("frames/time", data=f["frames/t_s"][:])
            scale.make_scale("time")
            f["frames/t_s"].dims[0].attach_scale(scale)
        f["elements/area_m2"].attrs["units"] = "m2 (own gnomonic plane)"
        f["elements/area_m2"].attrs["long_name"] = "element area"
        f["energy/channels_J"].attrs["columns"] = np.array(columns, dtype=h5py.string_dtype())
    with qusi.open(path) as run:
        assert run.format_version == 5
        assert run.elements["area"].attrs["units"] == "m2 (own gnomonic plane)"
        assert run.elements["area"].attrs["long_name"] == "element area"
        assert list(run.energy["channel"].values) == columns
        assert "time" not in run.frames.data_vars and run.frames.sizes["time"] == 3

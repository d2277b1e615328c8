"""Read a qusi run file (docs/output-format.md) into xarray Datasets, with h5py.

The file is read with h5py, not through an xarray engine, so the same code reads the
format_version 4 files and the netCDF-4 flavoured later ones (datasets this reader does not know,
dimension scales among them, are ignored; ``units``/``long_name`` attributes are used when a
dataset has them, the table below otherwise).

Live files: a file whose writer is running (or was killed) carries HDF5's open-for-write flags
and is opened as a SWMR reader. ``/frames/complete`` (the commit record, appended last) gives the
number of frames; every per-frame series, the contacts and the events are cut to it, so a
half-written frame is never seen.

Per-frame data is lazy: ``run.frames.q.isel(time=-1).values`` reads one frame from the file.
The Run keeps the file open until ``close()`` (or the end of a ``with`` block).
"""

import os

import h5py
import numpy as np
import xarray as xr
from xarray.backends import BackendArray
from xarray.core import indexing

from . import geometry

FORMAT = "qusi-run"
KNOWN_VERSIONS = range(1, 6)

KIND_NAMES = ("ice", "coast", "control")
MOTION_NAMES = ("free", "fixed", "prescribed")
FRAME_KIND_NAMES = ("scheduled", "stop")
EVENT_MODE_NAMES = ("none", "tension", "compression", "shear", "compressive-shear")

# file dataset -> (variable name, units, long_name); units and long_name are the fallbacks when the
# dataset carries no attributes of its own.
ELEMENT_VARS = {
    "kind": ("kind", "1", "element kind: 0 ice, 1 coast, 2 control"),
    "motion": ("motion", "1", "element motion: 0 free, 1 fixed, 2 prescribed"),
    "group": ("group", "1", "group label"),
    "free_index": ("free_index", "1", "position in the ODE state (-1 if not free)"),
    "thickness_m": ("thickness", "m", "ice thickness"),
    "density_kg_m3": ("density", "kg m-3", "ice density"),
    "youngs_modulus_Pa": ("youngs_modulus", "Pa", "Young's modulus"),
    "shear_modulus_Pa": ("shear_modulus", "Pa", "shear modulus"),
    "area_m2": ("area", "m2", "element area in its own gnomonic plane"),
    "mass_kg": ("mass", "kg", "element mass rho h A"),
    "spin_inertia_kg_m2": ("spin_inertia", "kg m2", "polar moment of inertia about the centroid"),
}
ENERGY_VARS = {
    "step": ("step", "1", "step of the energy row"),
    "kinetic_J": ("kinetic", "J", "kinetic energy"),
    "bond_J": ("bond", "J", "bond elastic energy"),
    "collision_J": ("collision", "J", "collision potential energy"),
    "total_J": ("total", "J", "kinetic + bond + collision (synchronised state)"),
    "total_raw_J": ("total_raw", "J", "kinetic + bond + collision of the state as stepped"),
    "inputs_J": ("inputs", "J", "accumulated work of the input channels"),
    "losses_J": ("losses", "J", "accumulated loss channels plus damage"),
    "damage_loss_J": ("damage_loss", "J", "energy released by damage"),
    "residual_J": ("residual", "J", "energy budget residual (E - E0) - inputs + losses"),
}
CONTACT_VARS = {
    "bond": ("bond", "1", "1 bond, 0 collision contact"),
    "durability": ("durability", "1", "D_b (bond) or D_c (collision)"),
    "overlap_offset_m2": ("overlap_offset", "m2", "overlap offset A_o"),
    "overlap_area_m2": ("overlap_area", "m2", "overlap area A_i"),
    "sigma_n_Pa": ("sigma_n", "Pa", "normal stress (compressive positive)"),
    "sigma_s_Pa": ("sigma_s", "Pa", "shear stress"),
    "normal_force_N": ("normal_force", "N", "normal force"),
    "energy_J": ("energy", "J", "stored elastic energy"),
}


class NotARunFile(ValueError):
    """The path is not a qusi run file (or not HDF5 at all)."""


def _text(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.ndarray) and v.dtype.kind == "S":
        return v.astype(str).tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


def _attrs(ds, units, long_name):
    """units and long_name: the dataset's own when present, the fallbacks otherwise; plus the
    descriptive attributes of format 4 (meaning, names, columns). Dimension-scale bookkeeping
    (CLASS, DIMENSION_LIST, REFERENCE_LIST, _Netcdf4*) is left out."""
    out = {"units": units, "long_name": long_name}
    for k in ("units", "long_name", "standard_name", "meaning", "names", "columns"):
        if k in ds.attrs:
            v = _text(ds.attrs[k])
            if isinstance(v, str):
                out[k] = v
    return out


class _Lazy(BackendArray):
    """A lazily read array: read(key) gets a tuple of non-negative, increasing slices and ints,
    bounded by shape (which may be shorter than the dataset, for a live file)."""

    def __init__(self, shape, dtype, read):
        self.shape = tuple(int(s) for s in shape)
        self.dtype = np.dtype(dtype)
        self._read = read

    def __getitem__(self, key):
        return indexing.explicit_indexing_adapter(key, self.shape, indexing.IndexingSupport.BASIC,
                                                  self._raw)

    def _raw(self, key):
        key = tuple(key) + (slice(None),) * (len(self.shape) - len(key))
        fixed, flip = [], []
        for k, n in zip(key, self.shape):
            if isinstance(k, slice):
                start, stop, step = k.indices(n)
                if step < 0:  # h5py reads increasing slices only
                    count = len(range(start, stop, step))
                    last = start + step * (count - 1) if count else start
                    k = slice(last, start + 1, -step) if count else slice(0, 0)
                    flip.append(len(fixed) - sum(isinstance(f, (int, np.integer)) for f in fixed))
                else:
                    k = slice(start, stop, step)
            elif k < 0:
                k += n
            fixed.append(k)
        out = np.asarray(self._read(tuple(fixed)))
        for axis in flip:
            out = np.flip(out, axis=axis)
        return out


def _lazy_var(dims, shape, dtype, read, attrs):
    return xr.Variable(dims, indexing.LazilyIndexedArray(_Lazy(shape, dtype, read)), attrs)


def _series(ds, rows, dims, attrs, last=None, fn=None, dtype=None):
    """A lazy variable of the first rows of an h5py dataset; last picks one column of the last
    axis (e.g. lon of lonlat), fn maps what was read (e.g. a norm over the last axis)."""
    shape = (rows,) + tuple(ds.shape[1:])
    if last is not None:
        shape = shape[:-1]
    elif fn is not None:
        shape = shape[:-1]

    def read(key):
        if last is not None:
            return ds[key + (last,)]
        if fn is not None:
            return fn(ds[key + (slice(None),)])
        return ds[key]

    return _lazy_var(dims, shape, dtype or ds.dtype, read, attrs)


def _open_h5(path):
    """(h5py File, live) of a run: opened plainly, or, for a file still open for writing (a
    running or killed writer: live is True), as a SWMR reader (docs/output-format.md "Live
    reading")."""
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    try:
        return h5py.File(path, "r"), False
    except OSError as plain:
        try:
            return h5py.File(path, "r", swmr=True), True
        except OSError:
            raise NotARunFile(f"{path}: not an HDF5 file that opens ({plain})") from None


class Run:
    """One qusi run file. Attributes:

    attrs     root attributes (dict; strings decoded)
    params    every parameter in force, "section.key" -> value string, as in a case file
    elements  xarray Dataset, dim element (and vertex for the padded local outlines)
    frames    xarray Dataset, dims time (coordinate: frame time, s) and element (lazy)
    energy    xarray Dataset, dim time (energy rows' time, s) and channel
    events    xarray Dataset, dim event (bond failures)
    contacts  xarray Dataset, dim contact (every frame's contacts; variable frame: the frame of
              each row) and time (frame_start, count); contacts_at(k) gives frame k's rows
    n_frames  number of complete frames
    live      whether the file is still open for writing (its run is going, or was killed):
              it was opened as a SWMR reader and may grow; open it again to see new frames
    projection  the local plotting projection (geometry.AzimuthalEqualArea, km)
    """

    def __init__(self, path):
        self.path = str(path)
        self._f, self.live = _open_h5(self.path)
        try:
            self._read_all()
        except NotARunFile:
            self._f.close()
            raise
        except Exception as e:  # a truncated or foreign file: say which and why
            self._f.close()
            raise NotARunFile(f"{self.path}: not a readable qusi run file ({e})") from e

    # -- reading --------------------------------------------------------------------------------
    def _read_all(self):
        f = self._f
        fmt = _text(f.attrs.get("format", b""))
        if fmt != FORMAT:
            raise NotARunFile(f"{self.path}: not a qusi run file (root attribute format is "
                              f"{fmt!r}, expected {FORMAT!r})")
        self.attrs = {k: _text(v) for k, v in f.attrs.items()
                      if k not in ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME")
                      and not k.startswith("_")}
        self.format_version = int(self.attrs.get("format_version", 0))
        self.radius_m = float(self.attrs["radius_m"])
        self.case = str(self.attrs.get("case", os.path.basename(self.path)))
        self.params = {k: _text(v) for k, v in f["params"].attrs.items()} if "params" in f else {}
        self.n_frames = self._frame_count()
        self._read_elements()
        self._read_frames()
        self._read_energy()
        self._read_contacts()
        self._read_events()
        self.projection = self._make_projection()

    def _frame_count(self):
        f = self._f
        if "frames/complete" in f:
            n = f["frames/complete"].shape[0]
        else:  # format 1 had no commit record: every row of t_s is a frame
            n = f["frames/t_s"].shape[0]
        return int(n)

    def _read_elements(self):
        g = self._f["elements"]
        offset = g["vertex_offset"][:]
        n = offset.shape[0] - 1
        self.n_elements = n
        self.vertex_offset = offset
        self.vertices_local_m = g["vertices_local_m"][:]
        counts = np.diff(offset)
        self.vertex_counts = counts
        self.element_of_vertex = np.repeat(np.arange(n), counts)
        vmax = int(counts.max()) if n else 0
        self.max_vertices = vmax
        # Padded index: vertex k of element e is row offset[e] + min(k, counts[e] - 1): the last
        # vertex repeated, which draws and fills like the unpadded polygon.
        k = np.arange(vmax)[None, :]
        self._pad_index = offset[:-1, None] + np.minimum(k, counts[:, None] - 1)
        data = {}
        for name, (var, units, long_name) in ELEMENT_VARS.items():
            if name in g:
                data[var] = xr.Variable(("element",), g[name][:], _attrs(g[name], units,
                                                                           long_name))
        if "kind" in data:
            data["kind"].attrs.update(flag_values=np.arange(3, dtype=np.uint8),
                                      flag_meanings=" ".join(KIND_NAMES))
        if "motion" in data:
            data["motion"].attrs.update(flag_values=np.arange(3, dtype=np.uint8),
                                        flag_meanings=" ".join(MOTION_NAMES))
        if "attitude0_xyzw" in g:
            data["attitude0"] = xr.Variable(("element", "quaternion"), g["attitude0_xyzw"][:],
                                            {"units": "1", "long_name": "initial attitude "
                                             "(local -> global, Eigen order x, y, z, w)"})
        local = self.vertices_local_m[self._pad_index] if n else np.zeros((0, 0, 2))
        local = np.where((np.arange(vmax)[None, :] < counts[:, None])[..., None], local, np.nan)
        data["vertices_local"] = xr.Variable(
            ("element", "vertex", "xy"), local,
            {"units": "m", "long_name": "vertices in the element's own tangent plane (gnomonic, "
             "centroid at the origin), NaN past n_vertices"})
        data["n_vertices"] = xr.Variable(("element",), counts, {"units": "1"})
        self.elements = xr.Dataset(data, coords={"element": np.arange(n),
                                                 "quaternion": ["x", "y", "z", "w"],
                                                 "xy": ["x", "y"]})

    def _read_frames(self):
        g = self._f["frames"]
        F = self.n_frames
        t = g["t_s"][:F]
        if t.shape[0] < F:
            raise NotARunFile(f"{self.path}: frames/t_s has {t.shape[0]} rows, fewer than the "
                              f"{F} of frames/complete")
        data = {}
        el = ("time", "element")
        if "step" in g:
            data["step"] = xr.Variable(("time",), g["step"][:F], {"units": "1"})
        if "kind" in g:
            data["frame_kind"] = xr.Variable(("time",), g["kind"][:F], {
                "units": "1", "flag_values": np.arange(2, dtype=np.uint8),
                "flag_meanings": " ".join(FRAME_KIND_NAMES)})
        q = g["q_xyzw"]
        data["q"] = _series(q, F, el + ("quaternion",), _attrs(
            q, "1", "attitude p (local -> global), Eigen order x, y, z, w"))
        om = g["omega_rad_s"]
        data["omega"] = _series(om, F, el + ("axis",), _attrs(
            om, "rad s-1", "body-frame angular velocity (local x, y, z)"))
        data["spin"] = _series(om, F, el, {"units": "rad s-1", "long_name":
                                          "spin about the radial axis (Omega_z)"}, last=2)
        ll = g["lonlat_deg"]
        data["lon"] = _series(ll, F, el, {"units": "degrees_east", "long_name":
                                         "centroid longitude", "standard_name": "longitude"},
                              last=0)
        data["lat"] = _series(ll, F, el, {"units": "degrees_north", "long_name":
                                         "centroid latitude", "standard_name": "latitude"},
                              last=1)
        v = g["velocity_en_m_s"]
        data["velocity"] = _series(v, F, el + ("en",), _attrs(
            v, "m s-1", "centroid velocity (east, north)"))
        data["speed"] = _series(v, F, el, {"units": "m s-1", "long_name": "centroid speed"},
                                fn=lambda a: np.hypot(a[..., 0], a[..., 1]), dtype=np.float64)
        if "damage_loss_J" in g:
            data["damage_loss"] = xr.Variable(("time",), g["damage_loss_J"][:F], _attrs(
                g["damage_loss_J"], "J", "energy released by damage so far"))
        coords = {"time": xr.Variable(("time",), t, {"units": "s", "long_name": "time",
                                                     "standard_name": "time"}),
                  "element": np.arange(self.n_elements), "quaternion": ["x", "y", "z", "w"],
                  "axis": ["x", "y", "z"], "en": ["east", "north"]}
        self.frames = xr.Dataset(data, coords=coords)
        self.times = t

    def _read_energy(self):
        if "energy" not in self._f:
            self.energy = xr.Dataset()
            return
        g = self._f["energy"]
        names = [n for n in list(ENERGY_VARS) + ["t_s", "channels_J"] if n in g]
        # A live file may hold part of the next energy row: take the rows every series has.
        rows = min(g[n].shape[0] for n in names)
        data = {}
        for name, (var, units, long_name) in ENERGY_VARS.items():
            if name in g:
                data[var] = xr.Variable(("time",), g[name][:rows], _attrs(g[name], units,
                                                                           long_name))
        coords = {"time": xr.Variable(("time",), g["t_s"][:rows],
                                      {"units": "s", "long_name": "time", "standard_name": "time"})}
        if "channels_J" in g:
            ch = g["channels_J"]
            columns = _text(ch.attrs.get("columns", b""))
            if isinstance(columns, str):  # format 4: one comma-separated string
                columns = columns.split(",") if columns else []
            else:  # an array of names (bytes or str)
                columns = [str(_text(c)) for c in np.ravel(columns)]
            if len(columns) != ch.shape[1]:
                columns = [f"channel_{k}" for k in range(ch.shape[1])]
            values = ch[:rows]
            data["channels"] = xr.Variable(("time", "channel"), values, _attrs(
                ch, "J", "accumulated work per channel (inputs signed, losses >= 0)"))
            coords["channel"] = columns
            for k, name in enumerate(columns):
                data[name] = xr.Variable(("time",), values[:, k],
                                         {"units": "J", "long_name": f"accumulated {name}"})
        self.energy = xr.Dataset(data, coords=coords)

    def _contact_rows(self):
        """frame_start of the complete frames and the end row of the last of them."""
        g = self._f["contacts"]
        F = self.n_frames
        starts_all = g["frame_start"]
        starts = starts_all[:F]
        if "contact_count" in g and F > 0:
            # Format 5: each frame's row count, on disk with the frame (a writer killed during
            # the next frame may have exposed some of that frame's rows, or its start, already).
            end = int(starts[F - 1] + g["contact_count"][F - 1])
        elif starts_all.shape[0] > F:  # the next frame has begun: its start ends ours
            end = int(starts_all[F])
        else:
            end = int(g["bond"].shape[0])
        return starts, end

    def _read_contacts(self):
        if "contacts" not in self._f:
            self.contacts = xr.Dataset()
            self._starts = np.zeros(self.n_frames, dtype=np.int64)
            self._ends = self._starts
            return
        g = self._f["contacts"]
        starts, end = self._contact_rows()
        self._starts = starts
        self._ends = np.append(starts[1:], end).astype(np.int64)
        M = end
        data = {}
        pair = g["pair"]
        data["pair"] = _series(pair, M, ("contact", "side"), _attrs(
            pair, "1", "element indices (i < j; i's tangent plane is the contact plane)"))
        for name, (var, units, long_name) in CONTACT_VARS.items():
            if name in g:
                data[var] = _series(g[name], M, ("contact",), _attrs(g[name], units, long_name))
        starts_c = starts.copy()

        def frame_of(key):
            rows = np.arange(M)[key[0]]
            return np.searchsorted(starts_c, rows, side="right") - 1

        data["frame"] = _lazy_var(("contact",), (M,), np.int64, frame_of,
                                  {"units": "1", "long_name": "frame of the contact row"})
        data["frame_start"] = xr.Variable(("time",), starts, {"units": "1", "long_name":
                                                              "first contact row of the frame"})
        data["count"] = xr.Variable(("time",), self._ends - starts,
                                    {"units": "1", "long_name": "contacts in the frame"})
        self.contacts = xr.Dataset(data, coords={"time": self.frames["time"], "side": ["i", "j"]})

    def _read_events(self):
        if "events" not in self._f:
            self.events = xr.Dataset()
            return
        g = self._f["events"]
        names = [n for n in ("t_s", "pair", "mode", "became_collision") if n in g]
        rows = min(g[n].shape[0] for n in names)
        # Events belong to frames: keep those recorded by the last complete frame.
        if "restart/events" in self._f and self.n_frames > 0:
            rows = min(rows, int(self._f["restart/events"][self.n_frames - 1]))
        data = {}
        if "pair" in g:
            data["pair"] = xr.Variable(("event", "side"), g["pair"][:rows], {"units": "1"})
        if "mode" in g:
            data["mode"] = xr.Variable(("event",), g["mode"][:rows], {
                "units": "1", "flag_values": np.arange(5, dtype=np.uint8),
                "flag_meanings": " ".join(EVENT_MODE_NAMES)})
        if "became_collision" in g:
            data["became_collision"] = xr.Variable(("event",),
                                                   g["became_collision"][:rows].astype(bool))
        coords = {"side": ["i", "j"]}
        if "t_s" in g:
            coords["time"] = xr.Variable(("event",), g["t_s"][:rows], {"units": "s"})
        self.events = xr.Dataset(data, coords=coords)

    # -- frames and outlines --------------------------------------------------------------------
    def frame_index(self, time=None):
        """The frame at a time in seconds (the nearest frame), or the last frame for None.

        A time outside [first, last frame time] is refused (ValueError naming the range)."""
        if self.n_frames == 0:
            raise ValueError(f"{self.path}: no complete frames")
        if time is None:
            return self.n_frames - 1
        t = self.times
        span = max(abs(t[-1]), abs(t[0]), 1.0)
        slack = 1e-9 * span  # times printed with %g and parsed back
        if not (t[0] - slack <= time <= t[-1] + slack):
            raise ValueError(f"{self.path}: time {time:g} s is outside the run's frames "
                             f"({t[0]:g} to {t[-1]:g} s)")
        return int(np.argmin(np.abs(t - time)))

    def q(self, frame):
        """Attitudes [N, 4] (x, y, z, w) of one frame, read from the file."""
        return self._f["frames/q_xyzw"][self._check_frame(frame)]

    def _check_frame(self, frame):
        k = int(frame)
        if k < 0:
            k += self.n_frames
        if not 0 <= k < self.n_frames:
            raise IndexError(f"{self.path}: frame {frame} outside 0 to {self.n_frames - 1}")
        return k

    def vertex_units(self, frame):
        """Global unit vectors [V, 3] of every element's vertices at a frame."""
        return geometry.vertex_units(self.q(frame), self.vertices_local_m,
                                     self.element_of_vertex, self.radius_m)

    def centroid_units(self, frame):
        return geometry.centroid_unit(self.q(frame))

    def outlines(self, frame, proj="local"):
        """Each element's polygon at a frame, padded to [N, max_vertices, 2] by repeating its last
        vertex (n_vertices gives the real count).

        proj="local": x, y in km in the run's projection (self.projection, Lambert azimuthal
        equal-area about the mean centroid); proj="lonlat": lon, lat in degrees, each polygon's
        longitudes within 180 of its centroid's (so they may pass +-180 at the antimeridian)."""
        u = self.vertex_units(frame)
        if proj == "local":
            pts = self.projection.forward(u)
        elif proj == "lonlat":
            lon, lat = geometry.lonlat_from_unit(u)
            clon, _ = geometry.lonlat_from_unit(self.centroid_units(frame))
            lon = geometry.wrap_lon(lon, clon[self.element_of_vertex])
            pts = np.stack([lon, lat], axis=-1)
        else:
            raise ValueError(f"proj {proj!r}: allowed 'local' or 'lonlat'")
        return pts[self._pad_index]

    def centroids(self, frame, proj="local"):
        """Centroids [N, 2] at a frame in the same projections as outlines()."""
        u = self.centroid_units(frame)
        if proj == "local":
            return self.projection.forward(u)
        if proj == "lonlat":
            return np.stack(geometry.lonlat_from_unit(u), axis=-1)
        raise ValueError(f"proj {proj!r}: allowed 'local' or 'lonlat'")

    def _make_projection(self):
        """About the mean centroid of the first and last frames (unit vectors averaged, so the
        antimeridian does not matter), fixed for the whole run so that animations do not pan."""
        if self.n_frames == 0 or self.n_elements == 0:
            return geometry.AzimuthalEqualArea([0.0, 0.0, 1.0], self.radius_m)
        c = self.centroid_units(0).sum(axis=0) + self.centroid_units(-1).sum(axis=0)
        if not np.linalg.norm(c) > 0.0:
            c = self.centroid_units(0)[0]
        return geometry.AzimuthalEqualArea(c, self.radius_m)

    # -- contacts -------------------------------------------------------------------------------
    def contacts_at(self, frame):
        """Frame k's contact rows as an eager Dataset (dim contact)."""
        k = self._check_frame(frame)
        if not self.contacts.data_vars:
            return xr.Dataset()
        a, b = int(self._starts[k]), int(self._ends[k])
        return self.contacts.drop_vars(["frame_start", "count", "time"]).isel(
            contact=slice(a, b)).load()

    # -- lifetime -------------------------------------------------------------------------------
    def close(self):
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return (f"<qusi.Run {self.path!r}: case {self.case!r}, {self.n_elements} elements, "
                f"{self.n_frames} frames, format {self.format_version}>")


def open(path):  # noqa: A001 - qusi.open mirrors xarray.open_dataset's role
    """Open a qusi run file (HDF5, docs/output-format.md), also while its run is going."""
    return Run(path)

"""Floe pictures of a run: filled element polygons coloured by a field (docs/python.md).

    qusi.plot.snapshot(run, time=600, color="speed", out="snap.png")
    qusi.plot.animate(run, out="run.gif", color="damage", fps=8)

Elements are drawn in the run's local projection (Lambert azimuthal equal-area about the mean
centroid, km; ``run.projection``) as one matplotlib PolyCollection, which stays fast for 10^5
elements. Ice is coloured by the field; coast elements are grey and control elements ochre
whatever the field (except ``color="kind"``, which colours all three); ice elements that do not
move freely (prescribed or fixed motion, the drivers of the idealised cases) are hatched.

Fields (the table FIELDS; ``python -m qusi plot --color`` takes the same names):

- speed: centroid speed |v|, m/s.
- spin: Omega_z, the spin about the radial axis, rad/s.
- damage: per element, the mean of (1 - D_b) over the bonds it had in the first frame, a bond that
  has failed (gone from /contacts) counting 1: 0 intact, 1 every bond broken. Elements that had
  no bond are drawn as "no bonds" (light grey).
- stress: per element, the mean normal stress sigma_n of its contacts at the frame (bonds and
  collisions, compressive positive, /contacts/sigma_n_Pa); elements without contacts as
  "no contacts".
- stress_max: the largest |sigma_n| of its contacts.
- thickness: ice thickness, m.
- kind: ice, coast, control.
"""

import os
import shutil
import subprocess

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
    # A headless default: no display is needed to write files (an interactive session that
    # chose its own backend before importing qusi.plot keeps it).
    if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.patches as mpatches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker as mticker  # noqa: E402
import matplotlib.transforms as mtransforms  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from mpl_toolkits.axes_grid1 import make_axes_locatable  # noqa: E402

COAST_COLOUR = "0.55"
CONTROL_COLOUR = "#c8962e"
MISSING_COLOUR = "0.88"
KIND_COLOURS = ("#6baed6", COAST_COLOUR, CONTROL_COLOUR)  # ice, coast, control

STYLE = {"font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "xtick.labelsize": 9,
         "ytick.labelsize": 9, "legend.fontsize": 9, "axes.formatter.useoffset": False}


class Field:
    """A colour field: values(run, frame) -> [N] in SI units (NaN where undefined)."""

    def __init__(self, label, units, values, cmap, symmetric=False, fixed=None, missing=None,
                 scalable=True):
        self.label, self.units, self.values, self.cmap = label, units, values, cmap
        self.symmetric = symmetric  # limits +-max|v| about 0 (signed quantities)
        self.fixed = fixed  # fixed limits (vmin, vmax), e.g. (0, 1) for damage
        self.missing = missing  # legend label for NaN elements
        self.scalable = scalable  # SI prefix chosen from the values (mm/s, kPa, ...)


def _speed(run, k):
    return run.frames["speed"][k].values


def _spin(run, k):
    return run.frames["spin"][k].values


def _thickness(run, k):
    return run.elements["thickness"].values.astype(float)


def _per_element_mean(run, i, j, w):
    n = run.n_elements
    s = np.bincount(i, w, n) + np.bincount(j, w, n)
    c = np.bincount(i, None, n) + np.bincount(j, None, n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c > 0, s / c, np.nan)


def _stress(run, k):
    c = run.contacts_at(k)
    if "sigma_n" not in c:
        return np.full(run.n_elements, np.nan)
    p = c["pair"].values
    return _per_element_mean(run, p[:, 0], p[:, 1], c["sigma_n"].values)


def _stress_max(run, k):
    c = run.contacts_at(k)
    out = np.full(run.n_elements, -np.inf)
    if "sigma_n" not in c:
        return np.full(run.n_elements, np.nan)
    p = c["pair"].values
    a = np.abs(c["sigma_n"].values)
    np.maximum.at(out, p[:, 0], a)
    np.maximum.at(out, p[:, 1], a)
    out[np.isneginf(out)] = np.nan
    return out


def _bond_keys(run, contacts):
    p = contacts["pair"].values
    bond = contacts["bond"].values.astype(bool)
    p = p[bond]
    return p[:, 0] * run.n_elements + p[:, 1], contacts["durability"].values[bond]


def _damage(run, k):
    if run.contacts.sizes.get("contact", 0) == 0:
        return np.full(run.n_elements, np.nan)
    keys0, _ = _bond_keys(run, run.contacts_at(0))
    keys, dur = _bond_keys(run, run.contacts_at(k))
    order = np.argsort(keys)
    keys, dur = keys[order], dur[order]
    pos = np.clip(np.searchsorted(keys, keys0), 0, max(len(keys) - 1, 0))
    present = (keys[pos] == keys0) if len(keys) else np.zeros(len(keys0), dtype=bool)
    d = np.where(present, 1.0 - (dur[pos] if len(keys) else 0.0), 1.0)
    n = run.n_elements
    return _per_element_mean(run, keys0 // n, keys0 % n, d)


def _kind(run, k):
    return run.elements["kind"].values.astype(float)


FIELDS = {
    "speed": Field("speed", "m/s", _speed, "viridis"),
    "spin": Field("spin Ω_z", "rad/s", _spin, "RdBu_r", symmetric=True),
    "damage": Field("bond damage, mean 1 − D_b", "1", _damage, "magma_r", fixed=(0.0, 1.0),
                    missing="no bonds", scalable=False),
    "stress": Field("mean normal stress σ_n (compression > 0)", "Pa", _stress, "RdBu_r",
                    symmetric=True, missing="no contacts"),
    "stress_max": Field("largest |σ_n| of the contacts", "Pa", _stress_max, "inferno_r",
                        missing="no contacts"),
    "thickness": Field("thickness", "m", _thickness, "cividis"),
    "kind": Field("kind", "1", _kind, None, scalable=False),
}

PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"),
            (1e-9, "n"))


def unit_scale(max_abs, units):
    """(factor, label) such that max_abs / factor lies in [1, 1000): an SI prefix on the unit, so
    that no tick label needs an exponent or an offset."""
    if units in ("1", "") or not np.isfinite(max_abs) or max_abs <= 0.0:
        return 1.0, units
    base = {"m/s": "m/s", "rad/s": "rad/s", "Pa": "Pa", "m": "m"}.get(units)
    if base is None:
        return 1.0, units
    for factor, prefix in PREFIXES:
        if max_abs >= factor:
            return factor, prefix + base
    return PREFIXES[-1][0], PREFIXES[-1][1] + base


def field_names():
    return list(FIELDS)


def _field(color):
    if color not in FIELDS:
        raise ValueError(f"color {color!r}: allowed {', '.join(FIELDS)}")
    return FIELDS[color]


def limits(run, color, frames):
    """Colour limits (vmin, vmax) in SI units over the given frames (ice elements only)."""
    field = _field(color)
    if color == "kind":
        return (0.0, 2.0)
    if field.fixed is not None:
        return field.fixed
    ice = run.elements["kind"].values == 0
    lo, hi = np.inf, -np.inf
    for k in frames:
        v = field.values(run, k)[ice]
        v = v[np.isfinite(v)]
        if v.size:
            lo, hi = min(lo, v.min()), max(hi, v.max())
    if not np.isfinite(lo):
        return (0.0, 1.0)
    if field.symmetric:
        m = max(abs(lo), abs(hi))
        return (-m, m) if m > 0 else (-1.0, 1.0)
    if color in ("speed", "stress_max"):
        lo = 0.0
    if hi <= lo:
        hi = lo + (abs(lo) if lo != 0 else 1.0)
    return (lo, hi)


class _Drawing:
    """The artists of one picture, updated frame by frame by animate()."""

    def __init__(self, run, color, ax, vlim, frame0, legend=True):
        self.run, self.color, self.ax, self.frame0 = run, color, ax, frame0
        self.field = _field(color)
        kinds = run.elements["kind"].values
        self.ice = kinds == 0
        self.kinds = kinds
        vmin, vmax = vlim
        if color == "kind":
            self.factor, self.units = 1.0, "1"
            self.cmap = mcolors.ListedColormap(KIND_COLOURS)
            self.norm = mcolors.BoundaryNorm([-0.5, 0.5, 1.5, 2.5], 3)
        else:
            self.factor, self.units = (unit_scale(max(abs(vmin), abs(vmax)), self.field.units)
                                       if self.field.scalable else (1.0, self.field.units))
            self.cmap = plt.get_cmap(self.field.cmap).copy()
            self.cmap.set_bad(MISSING_COLOUR)
            self.norm = mcolors.Normalize(vmin / self.factor, vmax / self.factor)
        n = run.n_elements
        edge = 0.25 if n <= 3000 else (0.1 if n <= 20000 else 0.0)
        self.coll = PolyCollection(np.zeros((n, max(run.max_vertices, 1), 2)), cmap=self.cmap,
                                   norm=self.norm,
                                   edgecolors=(0.0, 0.0, 0.0, 0.4) if edge else "face",
                                   linewidths=edge if edge else 0.0, zorder=2)
        ax.add_collection(self.coll)
        # Ice elements that do not move freely (prescribed or fixed: the idealised cases' drivers)
        # are hatched over their colour.
        motion = run.elements["motion"].values if "motion" in run.elements else np.zeros(n)
        self.driven = (kinds == 0) & (motion != 0)
        self.overlay = None
        if self.driven.any():
            self.overlay = PolyCollection(np.zeros((int(self.driven.sum()),
                                                    max(run.max_vertices, 1), 2)),
                                          facecolors="none", edgecolors="0.5", hatch="///",
                                          linewidths=0.6, zorder=3)
            ax.add_collection(self.overlay)
        fixed_face = np.zeros((n, 4))
        fixed_face[kinds == 1] = mcolors.to_rgba(COAST_COLOUR)
        fixed_face[kinds == 2] = mcolors.to_rgba(CONTROL_COLOUR)
        self.fixed_face = fixed_face
        ax.set_aspect("equal")
        ax.set_xlabel("x (km, east)")
        ax.set_ylabel("y (km, north)")
        ax.ticklabel_format(useOffset=False, style="plain")
        fig = ax.figure
        mappable = matplotlib.cm.ScalarMappable(norm=self.norm, cmap=self.cmap)
        # A colour bar as tall as the equal-aspect axes, in an axes of its own beside them.
        cax = make_axes_locatable(ax).append_axes("right", size="4%", pad=0.1)
        cb = fig.colorbar(mappable, cax=cax)
        if color == "kind":
            cb.set_ticks([0, 1, 2])
            cb.set_ticklabels(["ice", "coast", "control"])
            cb.set_label("element kind")
        else:
            cb.set_label(f"{self.field.label} ({self.units})" if self.units != "1"
                         else f"{self.field.label}")
            cb.formatter = mticker.ScalarFormatter(useOffset=False)
            cb.formatter.set_powerlimits((-99, 99))
            cb.update_ticks()
        self.colorbar = cb
        if legend:
            handles = []
            if color != "kind":
                if (kinds == 1).any():
                    handles.append(mpatches.Patch(color=COAST_COLOUR, label="coast"))
                if (kinds == 2).any():
                    handles.append(mpatches.Patch(color=CONTROL_COLOUR, label="control"))
            for code, name in ((2, "prescribed"), (1, "fixed")):
                if (self.driven & (motion == code)).any():
                    handles.append(mpatches.Patch(facecolor="none", edgecolor="0.5",
                                                  hatch="///", label=name))
            missing = np.isnan(self.field.values(run, self.frame0)[self.ice]).any()
            if self.field.missing and missing:
                handles.append(mpatches.Patch(color=MISSING_COLOUR, label=self.field.missing))
            if handles:
                # Below the axes, so that it hides no element.
                # (32 pt below the axes: under the tick labels and the x label).
                below = mtransforms.offset_copy(ax.transAxes, fig=fig, y=-32, units="points")
                ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                          bbox_transform=below, ncol=len(handles), frameon=False)
        self.bounds = None

    def update(self, frame):
        run = self.run
        verts = run.outlines(frame, "local")
        self.coll.set_verts(verts)
        if self.overlay is not None:
            self.overlay.set_verts(verts[self.driven])
        values = self.field.values(run, frame) / self.factor
        if self.color == "kind":
            self.coll.set_array(None)
            self.coll.set_facecolor(self.cmap(self.norm(values)))
        else:
            rgba = self.cmap(self.norm(np.ma.masked_invalid(values)))
            fixed = ~self.ice
            rgba[fixed] = self.fixed_face[fixed]
            self.coll.set_array(None)
            self.coll.set_facecolor(rgba)
        t = float(run.times[frame])
        self.ax.set_title(f"{run.case}: t = {t:g} s (frame {frame}), "
                          f"{run.n_elements} elements")
        return verts

    def fit(self, frames):
        """Axis limits holding every element of the given frames, with a small margin."""
        lo, hi = np.array([np.inf, np.inf]), np.array([-np.inf, -np.inf])
        for k in frames:
            v = self.run.outlines(k, "local").reshape(-1, 2)
            lo, hi = np.minimum(lo, v.min(axis=0)), np.maximum(hi, v.max(axis=0))
        pad = 0.04 * max(hi - lo) if np.all(np.isfinite(hi - lo)) else 1.0
        pad = pad if pad > 0 else 1.0
        self.ax.set_xlim(lo[0] - pad, hi[0] + pad)
        self.ax.set_ylim(lo[1] - pad, hi[1] + pad)


SHORELINE_RESOLUTIONS = ("c", "l", "i", "h", "f")


def shorelines(run, resolution="h", frames=None, gshhg_dir="/usr/share/gmt-gshhg"):
    """GSHHG shorelines around the run's elements (those of frames, default the first and the
    last), as (n, 2) arrays in the run's local projection (km). Read by the compiled bindings'
    reader (qusi._core.gshhg_shorelines, the mesh generator's); resolution c, l, i, h or f."""
    from . import _core, geometry

    if resolution not in SHORELINE_RESOLUTIONS:
        raise ValueError(f"shoreline resolution {resolution!r}: allowed "
                         f"{', '.join(SHORELINE_RESOLUTIONS)}")
    if _core is None:
        raise RuntimeError("drawing GSHHG shorelines needs the compiled bindings qusi._core "
                           "(docs/python-bindings.md)")
    frames = sorted({0, run.n_frames - 1}) if frames is None else frames
    lonlat = np.concatenate([run.outlines(k, "lonlat").reshape(-1, 2) for k in frames])
    lonlat = lonlat[np.isfinite(lonlat).all(axis=1)]
    lon = geometry.wrap_lon(lonlat[:, 0], run.projection.lon_deg)
    lat = lonlat[:, 1]
    # A margin of a tenth of the extent (at least 0.05 deg) so that shores at the edge show.
    pad_lon = max(0.1 * (lon.max() - lon.min()), 0.05)
    pad_lat = max(0.1 * (lat.max() - lat.min()), 0.05)
    lines = _core.gshhg_shorelines(float(lon.min() - pad_lon), float(lon.max() + pad_lon),
                                   float(max(lat.min() - pad_lat, -89.9)),
                                   float(min(lat.max() + pad_lat, 89.9)), resolution, gshhg_dir)
    out = []
    for line in lines:
        u = geometry.unit_from_lonlat(line[:, 0], line[:, 1])
        out.append(run.projection.forward(u))
    return out


def _draw_shorelines(run, ax, resolution):
    """The GSHHG shorelines over the elements, without moving the axis limits."""
    lim = ax.get_xlim(), ax.get_ylim()
    for xy in shorelines(run, resolution):
        ax.plot(xy[:, 0], xy[:, 1], color="black", linewidth=0.6, zorder=4)
    ax.set_xlim(*lim[0])
    ax.set_ylim(*lim[1])


def _check_out(out, allowed):
    ext = os.path.splitext(str(out))[1].lower().lstrip(".")
    if ext not in allowed:
        raise ValueError(f"{out}: unknown file type {ext!r}; allowed extensions: "
                         f"{', '.join('.' + a for a in allowed)}")
    return ext


def snapshot(run, time=None, color="speed", ax=None, out=None, vlim=None, figsize=(7.5, 6.0),
             dpi=150, frames_for_limits=None, shoreline=None):
    """Draw the elements at a time (s; the nearest frame; None: the last frame).

    Returns the Axes. With out, writes the figure (PNG, PDF or SVG) at dpi (>= 150 for print)
    and closes it. vlim: colour limits in SI units (default: this frame's range, or the fixed
    range of the field). frames_for_limits: frames whose extent the axes fit (default: this
    one), so that several snapshots can share axes."""
    _field(color)
    if out is not None:
        _check_out(out, ("png", "pdf", "svg"))
    k = run.frame_index(time)
    with plt.rc_context(STYLE):
        own = ax is None
        if own:
            fig, ax = plt.subplots(figsize=figsize, dpi=dpi)
        d = _Drawing(run, color, ax, vlim if vlim is not None else limits(run, color, [k]), k)
        d.update(k)
        d.fit(frames_for_limits if frames_for_limits is not None else [k])
        if shoreline is not None:
            _draw_shorelines(run, ax, shoreline)
        if out is not None:
            fig = ax.figure
            fig.tight_layout()
            fig.savefig(out, dpi=dpi)
            if own:
                plt.close(fig)
    return ax


def animation_frames(run, max_frames=None):
    """Frame indices for an animation: every frame, or at most max_frames evenly spaced ones
    including the first and the last."""
    n = run.n_frames
    if max_frames is None or n <= max_frames:
        return list(range(n))
    if max_frames < 2:
        return [n - 1]
    return sorted(set(np.linspace(0, n - 1, max_frames).round().astype(int).tolist()))


def _frames_rgba(fig, d, frames):
    """RGBA images of the figure at each frame, each drawn once: the still parts (axes, ticks,
    colour bar, legend) are rendered once and restored, and only the elements and the title are
    drawn per frame (matplotlib's own writers redraw the whole figure, twice, per frame)."""
    moving = [d.coll, d.ax.title] + ([d.overlay] if d.overlay is not None else [])
    for artist in moving:
        artist.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    still = canvas.copy_from_bbox(fig.bbox)
    for k in frames:
        canvas.restore_region(still)
        d.update(k)
        for artist in moving:
            fig.draw_artist(artist)
        yield np.asarray(canvas.buffer_rgba()).copy()


def _write_gif(images, out, fps):
    """Through Pillow: one palette for every frame, made from the first (which holds the whole
    colour bar), without dithering, so the frames compress well and colours do not flicker."""
    from PIL import Image

    rgb = [Image.fromarray(im, "RGBA").convert("RGB") for im in images]
    palette = rgb[0].quantize(colors=255, dither=Image.Dither.NONE)
    pics = [palette] + [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in rgb[1:]]
    pics[0].save(out, save_all=True, append_images=pics[1:], duration=int(round(1000.0 / fps)),
                 loop=0)


def _write_mp4(images, out, fps, ffmpeg):
    """Through ffmpeg, as matplotlib's FFMpegWriter: raw RGBA frames on a pipe, H.264 out."""
    images = iter(images)
    first = next(images)
    h, w = first.shape[:2]
    cmd = [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba", "-s",
           f"{w}x{h}", "-r", f"{fps:g}", "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p",
           str(out)]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        proc.stdin.write(first.tobytes())
        for im in images:
            proc.stdin.write(im.tobytes())
        proc.stdin.close()
    except BrokenPipeError:
        pass
    err = proc.stderr.read().decode(errors="replace")
    if proc.wait() != 0:
        raise RuntimeError(f"{out}: ffmpeg failed ({' '.join(cmd)}): {err.strip()}")


def animate(run, out="run.gif", color="speed", fps=8, max_frames=None, figsize=(6.4, 5.2),
            dpi=100, shoreline=None):
    """Write an animation of every frame (or max_frames of them): GIF through Pillow, MP4 through
    ffmpeg (H.264, yuv420p). Colour limits are fixed over the frames shown so colours compare
    across time. Returns the path."""
    ext = _check_out(out, ("gif", "mp4"))
    _field(color)
    if not fps > 0:
        raise ValueError(f"fps {fps}: allowed a number > 0")
    ffmpeg = matplotlib.rcParams["animation.ffmpeg_path"]
    if ext == "mp4" and shutil.which(ffmpeg) is None:
        raise RuntimeError(f"{out}: writing MP4 needs ffmpeg ({ffmpeg!r} is not on PATH); "
                           "install it or write a .gif")
    frames = animation_frames(run, max_frames)
    if ext == "mp4":  # H.264 with yuv420p needs even pixel sizes
        figsize = tuple(2 * round(s * dpi / 2) / dpi for s in figsize)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=figsize, dpi=dpi)
        try:
            d = _Drawing(run, color, ax, limits(run, color, frames), frames[-1])
            d.fit(frames)
            if shoreline is not None:
                _draw_shorelines(run, ax, shoreline)
            d.update(frames[0])
            fig.tight_layout()
            images = _frames_rgba(fig, d, frames)
            if ext == "gif":
                _write_gif(list(images), str(out), fps)
            else:
                _write_mp4(images, str(out), fps, ffmpeg)
        finally:
            plt.close(fig)
    return str(out)


def watch(path, out="latest.png", color="speed", interval_s=2.0, stale_s=120.0,
          max_updates=None, dpi=150, on_update=None, shoreline=None):
    """Follow a run while it is written: every interval_s, open the file again (qusi.open reads a
    live file as a SWMR reader, cut to its complete frames) and, when it holds a new frame, draw
    the last one to out (written under a temporary name and renamed, so a viewer never reads a
    half-written picture). Waits up to stale_s for the file to appear (a run publishes it once
    its first frame can be written).

    Stops when the run is over (the file no longer carries the open-for-write flags: its writer
    closed it), after max_updates pictures, or when no new frame came for stale_s seconds (a
    writer that was killed leaves the flags set). on_update(run, frame) is called after each
    picture; shoreline as in snapshot. Returns the number of pictures drawn."""
    from .run import open as open_run

    _check_out(out, ("png", "pdf", "svg"))
    if not interval_s > 0 or not stale_s > 0:
        raise ValueError(f"interval_s {interval_s}, stale_s {stale_s}: allowed numbers > 0")
    import time

    drawn, last_frames = 0, 0
    last_change = time.monotonic()
    while True:
        live = True
        if os.path.exists(path):
            with open_run(path) as run:
                live = run.live
                if run.n_frames > last_frames:
                    k = run.n_frames - 1
                    root, ext = os.path.splitext(str(out))
                    tmp = f"{root}.partial-{os.getpid()}{ext}"
                    snapshot(run, time=float(run.times[k]), color=color, out=tmp, dpi=dpi,
                             shoreline=shoreline)
                    os.replace(tmp, out)
                    drawn += 1
                    last_frames = run.n_frames
                    last_change = time.monotonic()
                    if on_update is not None:
                        on_update(run, k)
        if not live or (max_updates is not None and drawn >= max_updates):
            return drawn
        if time.monotonic() - last_change > stale_s:
            return drawn
        time.sleep(interval_s)

"""Pictures and a summary of a strait's ice-arch diagnostics (docs/arch-diagnostics.md).

A run of a case with a ``[diagnostics.arch]`` table carries the group ``/diagnostics/arch``
(written by ``qusi run`` at the end, or by ``qusi diagnose CASE RUN.h5``). ``report(path, out)``
draws from it:

- ``arch-flux.png``: the ice area flux through the section (km² per day) per frame interval and
  averaged over the formation test's window, the threshold, and the formation time;
- ``arch-position.png``: the arch position (the stationary pack's downstream edge, km along the
  strait axis from the section, negative upstream) against time, and the edge profile across
  the strait (the arch's shape) at the chosen times;
- ``arch-speed-<t>s.png`` and ``arch-damage-<t>s.png``: the floes over the coastline coloured by
  speed and by bond damage at the chosen times;
- ``arch-speed.gif``: an animation of the frames;
- ``arch.md``: the summary (formed or not, when, where) and the pictures.

Units: the file is SI (m² s⁻¹, m, s); the pictures use km² per day, km and days, and say so.
"""

import os

import numpy as np

KM2_PER_DAY = 86400.0 / 1.0e6  # (m² s⁻¹) -> km² per day
DAY = 86400.0


class NoArchDiagnostics(ValueError):
    """The run file has no /diagnostics/arch group."""


def read(run):
    """The arch diagnostics of an open qusi.Run as a dict of numpy arrays and scalars."""
    f = run._f
    if "diagnostics/arch" not in f:
        raise NoArchDiagnostics(
            f"{run.path}: no /diagnostics/arch group; allowed: the output of a case with a "
            f"[diagnostics.arch] table (qusi run), or run qusi diagnose CASE {run.path}")
    g = f["diagnostics/arch"]
    d = {k: g[k][()] for k in g.keys() if k != "element"}
    # The group's attributes: the settings and the run's summary (some share a dataset's name:
    # arch_position_m is the series, d["final"]["arch_position_m"] its last value).
    final = {}
    for k, v in g.attrs.items():
        if k in ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME"):
            continue
        final[k] = v.decode() if isinstance(v, bytes) else v
    d["final"] = final
    return d


def _style():
    from .plot import STYLE
    return STYLE


def _formation_label(d):
    if int(d["final"]["arch_formed"]):
        return f"arch formed at {float(d['final']['arch_formation_time_s']) / DAY:.2f} d"
    return "no arch formed"


def flux_figure(d, out, dpi=150):
    import matplotlib.pyplot as plt

    t = d["time"] / DAY
    with plt.rc_context(_style()):
        fig, ax = plt.subplots(figsize=(7.0, 3.6), dpi=dpi)
        ax.plot(t, d["area_flux_m2_s"] * KM2_PER_DAY, lw=0.8, color="0.6",
                label="per frame interval")
        ax.plot(t, d["window_flux_m2_s"] * KM2_PER_DAY, lw=1.8, color="C0",
                label=f"mean over {float(d['final']['window_s']) / 3600:g} h")
        ax.axhline(float(d["final"]["flux_threshold_m2_s"]) * KM2_PER_DAY, color="C3", ls="--", lw=1.0,
                   label="arch threshold")
        if int(d["final"]["arch_formed"]):
            ax.axvline(float(d["final"]["arch_formation_time_s"]) / DAY, color="k", lw=1.0, ls=":",
                       label=_formation_label(d))
        ax.set_xlabel("time (days)")
        ax.set_ylabel("ice area flux (km²/day)")
        ax.set_title("ice area flux through the section, downstream positive")
        ax.legend(loc="upper right", fontsize=9)
        fig.tight_layout()
        fig.savefig(out, dpi=dpi)
        plt.close(fig)


def position_figure(d, out, times, dpi=150):
    import matplotlib.pyplot as plt

    t = d["time"]
    with plt.rc_context(_style()):
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.0, 3.8), dpi=dpi,
                                     gridspec_kw={"width_ratios": [1.4, 1.0]})
        a1.plot(t / DAY, d["arch_position_m"] / 1e3, color="C0", lw=1.5)
        a1.axhline(0.0, color="0.4", lw=0.8)
        a1.text(0.01, 0.02, "section", transform=a1.get_yaxis_transform(), fontsize=9,
                color="0.3")
        if int(d["final"]["arch_formed"]):
            a1.axvline(float(d["final"]["arch_formation_time_s"]) / DAY, color="k", lw=1.0, ls=":",
                       label=_formation_label(d))
            a1.legend(loc="best", fontsize=9)
        a1.set_xlabel("time (days)")
        a1.set_ylabel("arch position (km, downstream > 0)")
        a1.set_title("downstream edge of the stationary pack")
        across = d["across_m"] / 1e3
        for tt in times:
            k = int(np.argmin(np.abs(t - tt)))
            a2.plot(across, d["arch_edge_m"][k] / 1e3, marker="o", ms=3,
                    label=f"{t[k] / DAY:.2f} d")
        a2.axhline(0.0, color="0.4", lw=0.8)
        a2.set_xlabel("across the axis (km, left > 0)")
        a2.set_ylabel("edge (km along the axis)")
        a2.set_title("the arch's shape")
        a2.legend(loc="best", fontsize=9)
        fig.tight_layout()
        fig.savefig(out, dpi=dpi)
        plt.close(fig)


def default_times(run):
    """Four frame times: the start, a third and two thirds of the run, the end."""
    t = np.asarray(run.times, dtype=float)
    picks = [0, len(t) // 3, (2 * len(t)) // 3, len(t) - 1]
    return [float(t[k]) for k in sorted(set(picks))]


def report(path, out, times=None, shoreline="i", animate=True, max_frames=60, dpi=150):
    """Write the arch pictures and arch.md for the run file at path into the folder out.

    times: frame times (s) of the snapshots and edge profiles (default: default_times).
    shoreline: a GSHHG resolution to draw the coast with (None: none). Returns the paths."""
    from . import plot
    from . import run as qrun

    os.makedirs(out, exist_ok=True)
    written = []
    with qrun.open(path) as run:
        d = read(run)
        if times is None:
            times = default_times(run)
        flux = os.path.join(out, "arch-flux.png")
        flux_figure(d, flux, dpi=dpi)
        position = os.path.join(out, "arch-position.png")
        position_figure(d, position, times, dpi=dpi)
        written += [flux, position]
        frames = [run.frame_index(t) for t in times]
        snaps = []
        for color in ("speed", "damage"):
            vlim = plot.limits(run, color, frames)
            for k in frames:
                p = os.path.join(out, f"arch-{color}-{float(run.times[k]):g}s.png")
                plot.snapshot(run, time=float(run.times[k]), color=color, out=p, vlim=vlim,
                              frames_for_limits=frames, dpi=dpi, shoreline=shoreline)
                snaps.append((color, float(run.times[k]), p))
                written.append(p)
        gif = None
        if animate:
            gif = os.path.join(out, "arch-speed.gif")
            plot.animate(run, out=gif, color="speed", max_frames=max_frames, shoreline=shoreline)
            written.append(gif)
        md = os.path.join(out, "arch.md")
        with open(md, "w") as fh:
            fh.write(_markdown(run, d, flux, position, snaps, gif, out))
        written.append(md)
    return written


def _markdown(run, d, flux, position, snaps, gif, out):
    rel = lambda p: os.path.relpath(p, out)  # noqa: E731
    pos = float(d["final"]["arch_position_m"])
    lines = [
        f"# Ice arch: {run.case}",
        "",
        f"{_formation_label(d)}. Test (docs/arch-diagnostics.md): the flux through the section "
        f"averaged over {float(d['final']['window_s']) / 3600:g} h falls below "
        f"{float(d['final']['flux_threshold_m2_s']) * KM2_PER_DAY:g} km²/day and stays below it for at "
        f"least {float(d['final']['min_duration_s']) / 3600:g} h to the end, with a stationary pack "
        f"(slower than {float(d['final']['stationary_speed_m_s']) * 100:g} cm/s) upstream.",
        "",
        "| quantity | value |",
        "| --- | --- |",
        f"| arch formed | {'yes' if int(d['final']['arch_formed']) else 'no'} |",
        f"| formation time | {float(d['final']['arch_formation_time_s']) / DAY:.3f} d |"
        if int(d["final"]["arch_formed"]) else "| formation time | — |",
        f"| arch position at the end | {pos / 1e3:.1f} km "
        f"{'upstream of' if pos < 0 else 'downstream of'} the section |"
        if np.isfinite(pos) else "| arch position at the end | no stationary pack |",
        f"| net area through the section | {float(d['final']['total_area_m2']) / 1e6:.0f} km² |",
        f"| mean flux | {float(d['final']['mean_area_flux_m2_s']) * KM2_PER_DAY:.1f} km²/day |",
        f"| largest contact stress | {float(d['final']['max_stress_Pa']) / 1e3:.0f} kPa |",
        f"| bonds failed by the end | {100 * float(d['final']['failed_bond_fraction']):.1f} % |",
        f"| run time | {float(run.times[-1]) / DAY:.2f} d in {run.n_frames} frames |",
        "",
        f"![flux]({rel(flux)})",
        "",
        f"![arch position]({rel(position)})",
        "",
    ]
    for color, t, p in snaps:
        lines += [f"![{color} at {t / DAY:.2f} d]({rel(p)})", ""]
    if gif:
        lines += [f"![animation]({rel(gif)})", ""]
    return "\n".join(lines)

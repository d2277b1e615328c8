#!/usr/bin/python3
"""The suite report: DIR/report.md and DIR/index.html with PNG plots in DIR/plots/.

Usage: /usr/bin/python3 reports/make_report.py DIR

Reads what `qusi suite --out DIR` wrote (docs/suite.md): summary.json (checks, metrics,
provenance), runs/CASE.csv (the probe series of each idealised case, and CASE.twin.csv for a twin
run), runs/CASE.h5 (the HDF5 run output, docs/output-format.md: its root attributes are the
provenance stamped by the run) and the audits' convergence.json and energy.json. Plots are made
with matplotlib's Agg backend; nothing is computed here that a check depends on: the checks are the
suite's, this only shows them.
"""

import csv
import html
import json
import os
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

try:
    import h5py  # noqa: E402
except ImportError:  # the report still works without the provenance of the HDF5 files
    h5py = None

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
try:
    import qusi.plot  # noqa: E402 - the floe pictures (python/qusi, docs/python.md)
    import qusi.arch  # noqa: E402 - the ice-arch pictures (docs/arch-diagnostics.md)
except ImportError:  # the report still works without them
    qusi = None

# The report's figure style, shared by every plot: print quality (DPI for every savefig), no text
# below 9 pt (ticks and legends included), and colours that stay apart for colour-blind readers:
# Okabe & Ito's eight without yellow (too pale on white) and black (kept for reference lines),
# then dark tones of Tol's muted set; no pastel (tab20's light half). Beyond PALETTE's length a
# stepper is told apart by its marker (stepper_colours).
DPI = 150
MIN_FONT_PT = 9
PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#661100",
           "#882255", "#44AA99", "#999933", "#332288", "#AA4499"]
LINESTYLES = ["-", "--", "-.", ":"]
STYLE = {
    "figure.dpi": DPI, "savefig.dpi": DPI,
    "font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "figure.titlesize": 11,
    "xtick.labelsize": MIN_FONT_PT, "ytick.labelsize": MIN_FONT_PT,
    "legend.fontsize": MIN_FONT_PT, "legend.title_fontsize": MIN_FONT_PT,
    "axes.prop_cycle": matplotlib.cycler(color=PALETTE),
    "axes.formatter.useoffset": False, "axes.formatter.limits": (-99, 99),
    "lines.linewidth": 1.5, "grid.alpha": 0.3,
}
matplotlib.rcParams.update(STYLE)

SI_PREFIXES = {-15: "f", -12: "p", -9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M", 9: "G",
               12: "T", 15: "P", 18: "E"}
SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def si_prefix(magnitude):
    """(exponent, prefix) of the SI prefix for values up to |magnitude|: the largest power of
    1000 not above it, so that the tick labels read 1 .. 999 (3.2e9 J -> (9, "G"), 0.004 ->
    (-3, "m"), 0 -> (0, ""))."""
    if not np.isfinite(magnitude) or magnitude <= 0:
        return 0, ""
    e = int(np.floor(np.log10(magnitude) / 3 + 1e-9)) * 3
    e = min(max(e, min(SI_PREFIXES)), max(SI_PREFIXES))
    return e, SI_PREFIXES[e]


def si_units(ax, axis, quantity, unit):
    """Declare what an axis shows, in base SI units ("energy", "J"; unit "" for a pure number):
    finish_figure picks the prefix from the final limits and writes "energy (GJ)"."""
    getattr(ax, f"{axis}axis")._qusi_si = (quantity, unit)


class ScaledFormatter(matplotlib.ticker.Formatter):
    """Tick labels of value / 10^e, plain decimals (no offset, no exponent): the 10^e lives in the
    axis label as an SI prefix."""

    def __init__(self, exponent):
        self.scale = 10.0 ** exponent

    def __call__(self, x, pos=None):
        v = x / self.scale
        text = f"{v:.6g}"
        return "0" if text in ("-0", "0") else text.replace("-", "−")


def finish_figure(fig):
    """Apply the report's axis rules to every axis of a figure before it is saved: each linear
    axis gets plain tick labels with no offset or exponent text; an axis declared with si_units
    gets its SI prefix (or, for a pure number, a power of 1000) in its label, chosen from the
    largest |limit|. Log axes keep their decade labels (they have no offset text)."""
    for ax in fig.axes:
        for name in ("x", "y"):
            axis = getattr(ax, f"{name}axis")
            if axis.get_scale() != "linear" or not axis.get_visible():
                continue
            lo, hi = (ax.get_xlim() if name == "x" else ax.get_ylim())
            quantity, unit = getattr(axis, "_qusi_si", (None, None))
            if quantity is None:
                axis.set_major_formatter(ScaledFormatter(0))
                continue
            e, prefix = si_prefix(max(abs(lo), abs(hi)))
            power = f"10{str(e).translate(SUPERSCRIPT)}"
            if not e:
                label = f"{quantity} ({unit})" if unit else quantity
            elif unit and unit[-1] in "²³":  # km² would be 1e6 m²: a power of ten instead
                label = f"{quantity} ({power} {unit})"
            elif unit:
                label = f"{quantity} ({prefix}{unit})"
            else:
                label = f"{quantity} ({power})"
            axis.set_major_formatter(ScaledFormatter(e))
            axis.set_label_text(label)


def save_figure(fig, path, tight=False):
    """finish_figure, then save at DPI (tight: with the legends outside the axes, save_tight)."""
    finish_figure(fig)
    if tight:
        save_tight(fig, path)
    else:
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
    return path


GLOBAL = ["t_s", "kinetic_J", "bond_J", "collision_J", "total_J", "prescribed_work_J",
          "friction_loss_J", "viscous_loss_J", "damage_loss_J", "residual_J"]


def read_series(path):
    """Columns of a probe CSV as a dict of numpy arrays."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    if data.ndim == 1:
        data = data.reshape(1, -1)
    return {name: data[:, k] for k, name in enumerate(header)}


def pairs_of(series):
    return sorted({c.split(".")[0] for c in series if "." in c and c[0].isdigit()})


def shown(values, scale):
    """A secondary component worth a line: above 1e-3 of the main one (rounding noise is not)."""
    return np.nanmax(np.abs(np.nan_to_num(values))) > 1e-3 * max(scale, 1e-300)


def has_channel(series, name):
    """A budget channel the case has: its column exists and is nonzero somewhere."""
    return name in series and bool(np.any(np.nan_to_num(series[name]) != 0))


def width(k):
    """Pairs often coincide by symmetry: the first is drawn wide so the others show on top."""
    return 3.0 if k == 0 else 1.3


def masked(series, pair, field):
    """A pair's field where the contact exists (state > 0), NaN elsewhere."""
    v = series[f"{pair}.{field}"].copy()
    v[series[f"{pair}.state"] == 0] = np.nan
    return v


def cell(text):
    """Text for a Markdown table cell: a literal | (as in |σ_t|) would end the cell."""
    return str(text).replace("|", "\\|")


def fmt(v):
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (int, float)):
        return f"{v:.4g}"
    return str(v)


def plot_case(case, out_dir, run_dir):
    """The Part II-style series of one idealised case: stress, stress-strain, energies,
    durability, contact force and the energy budget."""
    s = read_series(os.path.join(run_dir, os.path.basename(case["csv"])))
    twin = None
    if case.get("twin_csv"):
        twin = read_series(os.path.join(run_dir, os.path.basename(case["twin_csv"])))
    t = s["t_s"]
    pairs = pairs_of(s)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(2, 3, figsize=(16, 9.6))
    fig.suptitle(f"{case['name']} ({case['section']}): {case.get('description', '')}")
    events = [e["t_s"] for e in case.get("events", [])]
    twin_label = case.get("twin_label", "twin")
    main_label = "" if twin is None else " (element-centric)"

    stress_scale = max(np.nanmax(np.abs(np.nan_to_num(masked(s, p, f)))) for p in pairs
                       for f in ("sigma_n_Pa", "sigma_s_Pa"))
    ax = axes[0, 0]
    for k, p in enumerate(pairs):
        c = colours[k % len(colours)]
        sn = masked(s, p, "sigma_n_Pa")
        if shown(sn, stress_scale):
            ax.plot(t, sn, color=c, lw=width(k), label=f"σ_n {p}{main_label}")
        ss = masked(s, p, "sigma_s_Pa")
        if shown(ss, stress_scale):
            ax.plot(t, ss, color=c, ls=":", lw=width(k), label=f"σ_s {p}")
        if twin is not None:
            ax.plot(twin["t_s"], masked(twin, p, "sigma_n_Pa"), color=c, ls="--", lw=1,
                    label=f"σ_n {p} ({twin_label})")
    ax.set(title="stress (compressive positive)", xlabel="t (s)")
    si_units(ax, "y", "stress", "Pa")

    ax = axes[0, 1]
    # Against strain, or against the relative rotation when the centroids do not move.
    strains = max(np.max(np.abs(s[f"{p}.strain_{x}"])) for p in pairs for x in "ns")
    by_rotation = strains < 1e-9 and max(np.max(np.abs(s[f"{p}.rotation_rad"])) for p in pairs) > 0
    for k, p in enumerate(pairs):
        c = colours[k % len(colours)]
        xn = s[f"{p}.rotation_rad"] if by_rotation else s[f"{p}.strain_n"]
        xs = s[f"{p}.rotation_rad"] if by_rotation else s[f"{p}.strain_s"]
        sn = masked(s, p, "sigma_n_Pa")
        if shown(sn, stress_scale):
            ax.plot(xn, sn, color=c, lw=width(k), label=f"σ_n {p}")
        ss = masked(s, p, "sigma_s_Pa")
        if shown(ss, stress_scale):
            ax.plot(xs, ss, color=c, ls=":", lw=width(k), label=f"σ_s {p}")
    if by_rotation:
        ax.set(title="stress vs rotation of J relative to I")
        si_units(ax, "x", "rotation", "rad")
    else:
        ax.set(title="stress vs strain (ε = displacement / (d_i + d_j))")
        si_units(ax, "x", "strain", "")
    si_units(ax, "y", "stress", "Pa")

    ax = axes[0, 2]
    for name, label, lw in [("total_J", "total (kinetic + bond + collision)", 3.0),
                            ("bond_J", "bond", 1.3), ("collision_J", "collision", 1.3),
                            ("kinetic_J", "kinetic", 1.3)]:
        if shown(s[name], np.max(np.abs(s["total_J"]))) or name in ("total_J", "kinetic_J"):
            ax.plot(t, s[name], lw=lw, label=label)
    if twin is not None:
        ax.plot(twin["t_s"], twin["bond_J"], ls="--", lw=1, label=f"bond ({twin_label})")
        # The comparison itself: the relative difference of the two bond energies.
        n = min(len(t), len(twin["t_s"]))
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = (s["bond_J"][:n] - twin["bond_J"][:n]) / twin["bond_J"][:n]
        axd = ax.twinx()
        axd.plot(t[:n], rel, color="purple", lw=1)
        si_units(axd, "y", f"(W_b − W_b {twin_label}) / W_b {twin_label}", "")
        axd.yaxis.label.set_color("purple")
        axd.tick_params(axis="y", colors="purple")
    ax.set(title="energy", xlabel="t (s)")
    si_units(ax, "y", "energy", "J")

    ax = axes[1, 0]
    for k, p in enumerate(pairs):
        c = colours[k % len(colours)]
        bond = np.where(s[f"{p}.state"] == 1, s[f"{p}.D"], np.nan)
        coll = np.where(s[f"{p}.state"] == 2, s[f"{p}.D"], np.nan)
        if np.any(np.isfinite(bond)):
            ax.plot(t, bond, color=c, lw=width(k), label=f"D_b {p}")
        if np.any(np.isfinite(coll)):
            ax.plot(t, coll, color=c, ls="--", lw=width(k), label=f"D_c {p}")
    ax.set(title="durability", xlabel="t (s)", ylim=(-0.05, 1.05))

    ax = axes[1, 1]
    # Force per stress is the contact face w h; a force below 1e-3 of the stress scale times that
    # is rounding (pure shear has none): keep such a curve on the scale of the case.
    ratios = []
    for p in pairs:
        f, sn = masked(s, p, "normal_force_N"), masked(s, p, "sigma_n_Pa")
        good = np.isfinite(f) & np.isfinite(sn) & (sn != 0)
        ratios += list(f[good] / sn[good])
    force_scale = stress_scale * float(np.median(ratios)) if ratios else 0.0
    fmax = max(np.nanmax(np.abs(np.nan_to_num(masked(s, p, "normal_force_N")))) for p in pairs)
    if 0 < fmax < 1e-3 * force_scale:
        ax.set_ylim(-force_scale, force_scale)
        ax.text(0.5, 0.9, "normal force ≈ 0 (rounding level)", transform=ax.transAxes,
                ha="center", fontsize=MIN_FONT_PT)
    area_ax = None
    for k, p in enumerate(pairs):
        c = colours[k % len(colours)]
        f = masked(s, p, "normal_force_N")
        if np.any(np.isfinite(f)):
            ax.plot(t, f, color=c, lw=width(k), label=f"F {p}")
        ao = masked(s, p, "A_o_m2")
        if np.nanmax(np.nan_to_num(ao)) > 0:
            if area_ax is None:
                area_ax = ax.twinx()
                si_units(area_ax, "y", "overlap A_i, offset A_o", "m²")
            area_ax.plot(t, masked(s, p, "A_i_m2"), color=c, lw=0.8, alpha=0.6,
                         label=f"A_i {p}")
            area_ax.plot(t, ao, color=c, lw=0.8, ls="--", alpha=0.6, label=f"A_o {p}")
    if area_ax is not None:
        area_ax.legend(loc="lower right")
    ax.set(title="contact normal force (bond F⊥ or collision |F|)", xlabel="t (s)")
    si_units(ax, "y", "force", "N")

    ax = axes[1, 2]
    # Only the channels the case has (nonzero somewhere): a case without prescribed elements
    # or without friction gets no flat zero line claiming otherwise.
    stored = s["total_J"] - s["total_J"][0]
    channels = [(c, label) for c, label in [("friction_loss_J", "friction loss"),
                                            ("viscous_loss_J", "viscous loss"),
                                            ("damage_loss_J", "damage loss")]
                if has_channel(s, c)]
    losses = sum((s[c] for c, _ in channels), np.zeros_like(t))
    work = s["prescribed_work_J"]
    if has_channel(s, "prescribed_work_J"):
        ax.plot(t, work, color="C0", lw=3.0, label="work by prescribed elements")
    # Inputs the series has no column for (a sea-surface slope, drag): what closes the budget.
    other = stored + losses - s["residual_J"] - work
    if shown(other, np.max(np.abs(stored)) + np.max(np.abs(losses))):
        ax.plot(t, other, color="C5", lw=2.0,
                label="other inputs (Δ stored + losses − residual"
                      + (" − prescribed)" if has_channel(s, "prescribed_work_J") else ")"))
    ax.plot(t, stored, color="C1", label="Δ(kinetic + bond + collision)")
    for k, (c, label) in enumerate(channels):
        ax.plot(t, s[c], color=f"C{2 + k}", lw=1.3, label=label)
    if channels:
        ax.plot(t, stored + losses, color="k", ls="--", lw=1,
                label="Δ stored + " + ("losses" if len(channels) > 1 else channels[0][1]))
    ax.set(title="energy budget", xlabel="t (s)")
    si_units(ax, "y", "energy", "J")
    ax3 = ax.twinx()
    ax3.plot(t, s["residual_J"], color="C7", lw=0.8, label="residual")
    si_units(ax3, "y", "residual", "J")
    ax3.yaxis.label.set_color("C7")
    ax3.tick_params(axis="y", colors="C7")

    for row in axes:
        for a in row:
            if a.get_xlabel() == "t (s)":  # bond failures as thin vertical lines
                for te in events:
                    a.axvline(te, color="k", lw=0.5, alpha=0.4)
            if a.get_legend_handles_labels()[0]:
                a.legend(loc="best")
            a.grid(alpha=0.3)
    # The budget panel's legend names the residual on its twin axis too.
    handles, labels = (a + b for a, b in zip(axes[1, 2].get_legend_handles_labels(),
                                             ax3.get_legend_handles_labels()))
    axes[1, 2].legend(handles, labels, loc="best")
    finish_figure(fig)  # the SI labels first, so that tight_layout sees their final width
    fig.tight_layout()
    return save_figure(fig, os.path.join(out_dir, f"{case['name']}.png"))


MARKERS = "osD^v<>pPXh*"
PANEL_ROWS = 6  # lines per convergence panel before a declared order moves to the next panel


def save_tight(fig, path):
    """Save with the legends that sit outside the axes (kept out of tight_layout, so the axes
    keep their size) inside the saved image."""
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    legends += [t for t in [getattr(fig, "_suptitle", None)] if t is not None]
    # bbox_extra_artists replaces the default artists: keep those (annotations near an edge).
    fig.savefig(path, dpi=DPI, bbox_inches="tight",
                bbox_extra_artists=fig.get_default_bbox_extra_artists() + legends)
    plt.close(fig)


def log_log(ax):
    """Log scales on both axes. matplotlib labels every minor tick of a short log axis and the
    labels overlap: on the x axis only those at 2 and 5 times a power of ten are labelled, and
    only while the axis spans at most two decades; on the y axis likewise, but only while it
    spans at most one decade (with one decade label or none it would have no scale)."""
    ax.set_xscale("log")
    ax.set_yscale("log")

    def minor(lim, decades):
        def label(v, _pos):
            lo, hi = lim()
            if v <= 0 or lo <= 0 or np.log10(hi / lo) > decades:
                return ""
            m = v / 10 ** np.floor(np.log10(v) + 1e-9)
            return f"{v:g}" if min(abs(m - 2), abs(m - 5)) < 1e-6 else ""
        return matplotlib.ticker.FuncFormatter(label)

    ax.xaxis.set_minor_formatter(minor(ax.get_xlim, 2.0))
    ax.yaxis.set_minor_formatter(minor(ax.get_ylim, 1.0))


def overlap_widths(curves):
    """For each (x, y) curve, how many curves drawn after it coincide with it (same points, y
    within 2 %): the first of a coinciding group is drawn widest, so that each member stays
    visible. Returns one integer per curve, 0 for the last (or only) member of its group."""
    group = []
    for j, (xj, yj) in enumerate(curves):
        g = j
        for i in range(j):
            xi, yi = curves[i]
            okj, oki = np.isfinite(yj) & (yj > 0), np.isfinite(yi) & (yi > 0)
            if (len(xi) == len(xj) and np.allclose(xi, xj) and np.array_equal(okj, oki)
                    and okj.any() and np.all(np.abs(yj[okj] / yi[okj] - 1) < 0.02)):
                g = group[i]
                break
        group.append(g)
    return [group[j + 1:].count(group[j]) for j in range(len(group))]


def finite(values):
    """A JSON list (null for non-finite) as a float array with NaN for the nulls."""
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def verdict(r):
    """A row's result as the plots and tables show it: an untested row never reads "pass"."""
    if not r.get("tested", True):
        return "NOT TESTED" + ("" if r["pass"] else ", FAIL")
    return "pass" if r["pass"] else "FAIL"


def stepper_colours(names):
    """One colour and marker per stepper, the same in every panel of a figure (sorted names;
    PALETTE's colours, repeating beyond its length with a different marker)."""
    names = sorted(set(names))
    return ({n: PALETTE[k % len(PALETTE)] for k, n in enumerate(names)},
            {n: MARKERS[k % len(MARKERS)] for k, n in enumerate(names)})


def limit_text(r):
    """A row's limit: the slope it must reach, an adaptive row's band, or for an exact flow the
    floors (every error within a few floors, no slope)."""
    if r["kind"] == "exact":
        return "the floors"
    if r.get("limit_high") is not None:
        return f"{fmt(r['limit'])}..{fmt(r['limit_high'])}"
    return fmt(r.get("limit"))


def conv_label(r, name):
    """integrator (kind, observed X, limit Y, pass|FAIL|NOT TESTED)."""
    return (f"{name} ({r['kind']}, observed {fmt(r['observed_order'])}, limit {limit_text(r)}, "
            f"{verdict(r)})")


def plot_convergence(rows, out_dir):
    """One figure per case and error unit (a case whose rows had two units would get two):
    error against the step, each axis in one unit, the y axes shared.

    Panels, only those with rows: the fixed-step steppers against dt; the adaptive steppers
    against rtol (a separate panel, not a second axis: their runs have no fixed dt, the
    tolerance is what the audit varies and fits the slope against); the ERK tables of
    arkode-erk ("arkode-erk:TABLE") against dt. Fixed-step steppers and ERK tables are split by
    expected order into panels of at most PANEL_ROWS lines, each with the expected order's
    slope drawn in black (slope 1 against rtol), so the legends stay readable.
    Each row is one line, labelled "integrator (kind, observed X, limit Y, pass|FAIL)" or "NOT
    TESTED" for a row with tested == false (never "pass"); filled markers are the levels the
    slope was fitted over (the row's `fitted`), hollow ones the others; the grey dashed lines
    are each row's round-off floor per level (identical floors drawn once). A failing row is
    drawn thicker and the panel title says FAIL. Errors that are exactly zero or null have no
    place on a log axis and are left out (the table in convergence.md has them). Markers are
    per stepper (per table) and the same in every case's figure; colours differ within a panel.
    Rows that coincide are told apart by width (the first in the legend widest). Returns
    [(title, path)].
    """
    by_case = {}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    # Markers per stepper, the same in every case's figure (steppers and ERK tables apart: they
    # never share a panel); colours per panel, so that no two lines of a panel share one.
    _, marker = stepper_colours(r["integrator"] for r in rows
                                if not r["integrator"].startswith("arkode-erk:"))
    marker.update(stepper_colours(r["integrator"] for r in rows
                                  if r["integrator"].startswith("arkode-erk:"))[1])
    by_units = {}
    for r in rows:
        by_units.setdefault(r["case"], set()).add(r["error_unit"])
    plots = []

    def panel(ax, rs, adaptive, short, orders):
        floors_drawn = set()
        failed = 0
        anchors = {}  # expected order -> (x, error) of each row's finest fitted level
        rs = sorted(rs, key=lambda r: r["integrator"])
        curves = [(finite(r["tolerances"] if adaptive else r["dts"]), finite(r["errors"]))
                  for r in rs]
        # Colours per panel (at most PANEL_ROWS lines, so all differ), markers per stepper.
        for line, (r, (x, errs), w) in enumerate(zip(rs, curves, overlap_widths(curves))):
            name = r["integrator"]
            label_name = name.split(":", 1)[1].replace("ARKODE_", "") if short else name
            ok = np.isfinite(errs) & (errs > 0) & np.isfinite(x)
            fit = np.zeros(len(errs), dtype=bool)
            for k in r.get("fitted", []):
                if 0 <= k < len(fit):
                    fit[k] = True
            c, m = PALETTE[line % len(PALETTE)], marker[name]
            bad = not r["pass"]
            failed += bad
            ls = ":" if not r.get("tested", True) else "-"
            # Coinciding rows (the RK4 family): the first drawn widest, so that each shows.
            lw = (2.6 if bad else 1.5) + 1.8 * w
            ms = 6 + 2.5 * w
            ax.plot(x[ok], errs[ok], ls=ls, lw=lw, color=c, marker=m, ms=ms, mfc="none", mec=c,
                    label=conv_label(r, label_name), zorder=4 if bad else 2)
            sel = ok & fit
            if sel.any():
                ax.plot(x[sel], errs[sel], ls="none", marker=m, ms=ms, mfc=c, mec=c)
                # The slope the row is held to: its expected order against dt, 1 against rtol
                # (the tolerance rows' band is around 1).
                p = 1 if adaptive else r.get("expected_order")
                if r["kind"] != "exact" and p:
                    j = np.flatnonzero(sel)[np.argmin(x[sel])]
                    anchors.setdefault(p, []).append((x[sel], errs[j] / x[j] ** p))
            fl = finite(r.get("floors", []))
            if len(fl) == len(x):
                good = np.isfinite(fl) & (fl > 0) & np.isfinite(x)
                key = (tuple(x[good]), tuple(fl[good]))
                if good.sum() and key not in floors_drawn:
                    floors_drawn.add(key)
                    ax.plot(x[good], fl[good], ls="--", lw=0.8, color="0.55", zorder=0)
        # The expected order (the declared one, or what the case limits it to) as a black
        # reference slope, a factor 3 below the rows of that order (through the median of their
        # finest fitted levels), over their fitted range.
        for k, (p, pts) in enumerate(sorted(anchors.items())):
            xs = np.concatenate([a for a, _ in pts])
            xr = np.array([xs.min(), xs.max()])
            ax.plot(xr, np.median([c for _, c in pts]) / 3 * xr ** p, color="k",
                    ls=LINESTYLES[(k + 1) % len(LINESTYLES)], lw=1.2, zorder=3,
                    label=f"slope {p:g} (expected{' against rtol' if adaptive else ' order'})")
        log_log(ax)
        ax.grid(alpha=0.3, which="both")
        ax.set_xlabel("rtol (no step cap)" if adaptive else "dt (s)")
        unit = rs[0]["error_unit"]
        ax.set_ylabel(f"error ({unit})")
        what = ("adaptive steppers: error vs rtol" if adaptive else
                "ERK tables (arkode-erk)" if short else "fixed-step steppers")
        what += "" if adaptive or not orders else (
            f", expected order {'/'.join(f'{o:g}' for o in orders)}")
        ax.set_title(what + (f" — {failed} FAIL" if failed else ""),
                     color="red" if failed else "black")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1, frameon=False)

    def by_order(rs):
        """Rows split into panels of at most PANEL_ROWS lines, whole declared orders together
        (an order with more rows keeps its own panel): [(rows, orders)]."""
        out = []
        for p in sorted({r["expected_order"] for r in rs}):
            of_p = [r for r in rs if r["expected_order"] == p]
            if out and len(out[-1][0]) + len(of_p) <= PANEL_ROWS:
                out[-1][0].extend(of_p)
                out[-1][1].append(p)
            else:
                out.append((of_p, [p]))
        return out

    # One figure per (case, error unit): every axis has one error quantity.
    for case, unit in sorted({(r["case"], r["error_unit"]) for r in rows}):
        rs = [r for r in by_case[case] if r["error_unit"] == unit]
        erk = [r for r in rs if not r["adaptive"] and r["integrator"].startswith("arkode-erk:")]
        fixed = [r for r in rs if not r["adaptive"] and r not in erk]
        adaptive = [r for r in rs if r["adaptive"]]
        groups = ([(g, False, False, o) for g, o in by_order(fixed)]
                  + ([(adaptive, True, False, [])] if adaptive else [])
                  + [(g, False, True, o) for g, o in by_order(erk)])
        units = [unit]
        cols = min(3, len(groups))
        nrow = (len(groups) + cols - 1) // cols
        legend_in = 0.25 * max(min(PANEL_ROWS, len(g)) + 1 for g, _, _, _ in groups)
        fig = plt.figure(figsize=(5.6 * cols, (3.9 + legend_in) * nrow + 1.1),
                         layout="constrained")
        axes = fig.subplots(nrow, cols, squeeze=False, sharey=True)
        for k, (g, a, s, o) in enumerate(groups):
            panel(axes.flat[k], g, a, s, o)
        for ax in axes.flat[len(groups):]:
            ax.remove()
        ref = sorted({r.get("reference", "") for r in rs} - {""})
        kinds = sorted({r["kind"] for r in rs})
        fails = sum(1 for r in rs if not r["pass"])
        untested = sum(1 for r in rs if not r.get("tested", True))
        head = (f"{case}: {len(rs)} rows ({', '.join(kinds)}), {fails} failed, {untested} not "
                f"tested; error in {', '.join(units)} against the "
                f"{' / '.join(ref) or 'reference'} solution")
        key = ("filled markers: the levels the slope was fitted over; hollow: the others; grey "
               "dashed: the round-off floor per level; black: the expected order's slope; "
               "dotted line: a row not tested; thick line: a failing row")
        chars = int(13 * 5.6 * cols)  # about 13 characters per inch at 10 pt
        fig.suptitle("\n".join(textwrap.wrap(head, chars) + textwrap.wrap(key, chars)),
                     color="red" if fails else "black")
        name = case if len(by_units[case]) == 1 else f"{case}-{unit.replace('/', '_')}"
        path = os.path.join(out_dir, f"convergence-{name}.png")
        save_figure(fig, path)
        plots.append((name, path))
    return plots


def plot_work_precision(entries, out_dir):
    """Work–precision, one panel per smooth case: RHS evaluations of the whole run (x, log)
    against its error (y, log, the case's own unit) for the adaptive steppers (one point per
    rtol, 1e-2 .. 1e-10, no step cap) and fixed-step RK4 (odeint-rk4, one point per dt level),
    from work_precision.json (the audit's own runs). Lower left is better: fewer evaluations for
    the same error. Each line's first and last point are labelled with their rtol or dt. Returns
    [(title, path)], empty when there are no entries."""
    by_case = {}
    for e in entries:
        by_case.setdefault(e["case"], []).append(e)
    if not by_case:
        return []
    colour, marker = stepper_colours(e["integrator"] for e in entries)
    none = ("" if any("rtol" in p for e in entries for p in e["points"])
            else " (this audit ran no adaptive stepper)")
    cases = sorted(by_case)
    # At most PAGE_PANELS cases a figure, so that each panel stays legible at print size.
    pages = [cases[k:k + PAGE_PANELS] for k in range(0, len(cases), PAGE_PANELS)]
    plots = []
    for page, chunk in enumerate(pages, 1):
        name = "work-precision" + (f"-{page}" if len(pages) > 1 else "")
        title = "work–precision" + (f" ({page}/{len(pages)})" if len(pages) > 1 else "")
        plots.append((title, work_precision_page(by_case, chunk, colour, marker, none,
                                                 os.path.join(out_dir, f"{name}.png"))))
    return plots


PAGE_PANELS = 6  # panels (cases) per work-precision or energy-level figure: 2 rows of 3


def work_precision_page(by_case, cases, colour, marker, none, path):
    """One work–precision figure over the given cases (plot_work_precision)."""
    cols = min(3, len(cases))
    nrows = (len(cases) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(5.4 * cols, 4.3 * nrows + 1.2), squeeze=False,
                             layout="constrained")
    for k, case in enumerate(cases):
        ax = axes[k // cols][k % cols]
        for e in sorted(by_case[case], key=lambda e: e["integrator"]):
            pts = e["points"]
            n = np.array([p["rhs_evaluations"] for p in pts], dtype=float)
            err = finite([p["error"] for p in pts])
            ok = np.isfinite(err) & (err > 0) & (n > 0)
            if not ok.any():
                continue
            name = e["integrator"]
            ax.plot(n[ok], err[ok], "-", marker=marker[name], ms=4, color=colour[name],
                    label=name)
            idx = np.flatnonzero(ok)
            for j in (idx[0], idx[-1]):
                p = pts[j]
                text = f"rtol {p['rtol']:g}" if "rtol" in p else f"dt {p.get('dt_s', 0):.3g} s"
                ax.annotate(text, (n[j], err[j]), fontsize=MIN_FONT_PT, color=colour[name],
                            xytext=(3, 3), textcoords="offset points")
        log_log(ax)
        ax.grid(alpha=0.3, which="both")
        ax.set_title(case)
        ax.set_xlabel("RHS evaluations")
        ax.set_ylabel(f"error ({by_case[case][0]['error_unit']})")
    for k in range(len(cases), nrows * cols):
        axes[k // cols][k % cols].axis("off")
    names = sorted({e["integrator"] for c in cases for e in by_case[c]})
    fig.legend([plt.Line2D([], [], color=colour[n], marker=marker[n]) for n in names], names,
               loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=len(names), frameon=False)
    fig.suptitle("\n".join(textwrap.wrap(
        "Work–precision per smooth case: RHS evaluations against error, adaptive steppers "
        "(rtol, no step cap) and fixed-step RK4 (dt levels); lower left is cheaper for the same "
        f"error{none}", int(13 * 5.4 * cols))))
    return save_figure(fig, path, tight=True)


def plot_boundedness(rows, out_dir):
    """The energy audit's long-horizon rows: relative energy drift after 50/100/200 periods
    (checkpoint_periods, checkpoint_drift) per stepper, log-log, one panel per Hamiltonian case.
    A bounded stepper is flat, a secular one grows like the periods (the black dotted guide has
    slope 1); each line is labelled with its classification and result. Steppers whose drifts
    coincide (the leapfrog family, the RK4 family on these cases) are told apart by width: the
    first of them in the legend is drawn widest. A drift of 1 or more, or a null one (the run blew up or stopped), is not drawn:
    those rows are listed in the panel. Returns [(title, path)], empty without boundedness rows.
    """
    rows = [r for r in rows if r["kind"] == "boundedness"]
    by_case = {}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    if not by_case:
        return []
    colour, marker = stepper_colours(r["integrator"] for r in rows)
    cases = sorted(by_case)
    fig, axes = plt.subplots(1, len(cases), figsize=(6.4 * len(cases), 5.0), squeeze=False)
    for ax, case in zip(axes[0], cases):
        lost = []
        lines = []
        for r in sorted(by_case[case], key=lambda r: r["integrator"]):
            name = r["integrator"]
            x = finite(r["checkpoint_periods"])
            y = finite(r["checkpoint_drift"])
            ok = np.isfinite(y) & (y > 0) & (y < 1) & np.isfinite(x)
            label = f"{name} ({r['classification'] or 'n/a'}, {verdict(r)})"
            if not ok.all() or not len(ok):
                lost.append(f"{name} ({r['classification'] or 'n/a'}, {verdict(r)}): drift "
                            + " / ".join(fmt(v) for v in r["checkpoint_drift"]))
            if ok.any():
                lines.append((r, x, y, ok, label))
        wider = overlap_widths([(x, np.where(ok, y, np.nan)) for _, x, y, ok, _ in lines])
        drawn = []
        for (r, x, y, ok, label), w in zip(lines, wider):
            name = r["integrator"]
            lw = 1.2 + 1.8 * w + (1.0 if not r["pass"] else 0.0)
            ax.plot(x[ok], y[ok], "-", color=colour[name], marker=marker[name], ms=4.0 + 2.0 * w,
                    lw=lw, label=label)
            drawn.append(y[ok][0] if ok[0] else np.nan)
        log_log(ax)
        base = np.nanmedian(drawn) if np.any(np.isfinite(drawn)) else np.nan
        if np.isfinite(base):
            # The guide for secular (linear) growth, a factor 2 below the median drift at 50.
            xs = np.array([50.0, 200.0])
            ax.plot(xs, 0.5 * base * xs / 50.0, ":", color="k", lw=1.5,
                    label="∝ periods (secular growth)")
            # The audit's threshold: bounded is at most this growth from 50 to 200 periods.
            growth = max((r["limit"] for r in by_case[case] if r.get("limit")), default=None)
            if growth:
                ax.plot(xs, 2.0 * base * np.array([1.0, growth]), "--", color="0.3", lw=1.5,
                        label=f"bounded limit: ×{growth:g} from 50 to 200 periods")
        if lost:
            ax.text(0.02, 0.98, "not drawn (drift ≥ 1 or none):\n" + "\n".join(lost),
                    transform=ax.transAxes, va="top", fontsize=MIN_FONT_PT, color="red")
        fails = sum(1 for r in by_case[case] if not r["pass"])
        ax.set_title(case + (f" — {fails} FAIL" if fails else ""),
                     color="red" if fails else "black")
        ax.set_xlabel("periods")
        ax.set_ylabel("relative energy drift")
        ax.set_xticks([50, 100, 200])
        ax.set_xticklabels(["50", "100", "200"])
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14),
                  frameon=False).set_in_layout(False)
    fig.suptitle("\n".join(textwrap.wrap(
        "Energy audit, boundedness on the Hamiltonian cases: drift after 50/100/200 periods at "
        "the stepper's coarsest in-range dt; bounded: grows at most 1.25x from 50 to 200 "
        "periods (a symplectic stepper must be)", int(13 * 6.4 * len(cases)))))
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    path = os.path.join(out_dir, "energy-boundedness.png")
    return [("boundedness", save_figure(fig, path, tight=True))]


# docs/verification.md, "Energy": a level is in range (tested) from 5 floors up to this value;
# above it a level is pre-asymptotic.
ENERGY_IN_RANGE_MAX = 1e-2


def plot_energy_levels(rows, kind, out_dir):
    """The energy audit's per-level rows of one kind ("drift": relative drift of the total
    energy on the conservative cases; "budget": budget residual relative to the largest term on
    the dissipative ones): value against dt per stepper, log-log, one panel per case (at most
    PAGE_PANELS a figure), one colour per stepper (the legend below is shared; steppers whose
    values coincide are told apart by width, the first in the legend widest). Filled markers:
    the levels the order was fitted over; hollow: the other levels (tested against the fit,
    floor, pre-asymptotic); crosses: "unstable (as predicted)", a blow-up the stepper's declared
    stability predicts; red stars: "blew up", one it does not (which fails). Values above 10 (and
    null ones, a non-finite or stopped run) are drawn at 10 with an upward triangle. A zero value
    has no place on the log axis and is left out. What the audit checks is drawn: the top of the
    tested range (ENERGY_IN_RANGE_MAX, grey dashed) and, per row with fitted levels, the slope its
    fit must reach (the row's limit, dotted in its colour, through its finest fitted level: the
    fitted levels must fall at least that steeply). Returns [(title, path)], empty without rows
    of that kind."""
    rows = [r for r in rows if r["kind"] == kind and r.get("dts")]
    by_case = {}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    if not by_case:
        return []
    colour, _ = stepper_colours(r["integrator"] for r in rows)
    cases = sorted(by_case)
    pages = [cases[k:k + PAGE_PANELS] for k in range(0, len(cases), PAGE_PANELS)]
    plots = []
    for page, chunk in enumerate(pages, 1):
        name = f"energy-{kind}" + (f"-{page}" if len(pages) > 1 else "")
        title = kind + (f" ({page}/{len(pages)})" if len(pages) > 1 else "")
        plots.append((title, energy_levels_page(by_case, chunk, kind, colour,
                                                os.path.join(out_dir, f"{name}.png"))))
    return plots


def energy_levels_page(by_case, cases, kind, colour, path):
    """One figure of plot_energy_levels over the given cases."""
    clip = 10.0
    # Beyond PALETTE's length the colours repeat: the repeats get a dashed line.
    dash = {n: LINESTYLES[(k // len(PALETTE)) % len(LINESTYLES)]
            for k, n in enumerate(sorted(colour))}
    cols = min(3, len(cases))
    nrows = (len(cases) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(5.4 * cols, 4.3 * nrows + 0.8), squeeze=False,
                             layout="constrained")
    for k, case in enumerate(cases):
        ax = axes[k // cols][k % cols]
        failing = []
        rs = sorted(by_case[case], key=lambda r: r["integrator"])
        curves = []
        for r in rs:
            v = finite(r["values"])
            curves.append((finite(r["dts"]), np.where(~np.isfinite(v) | (v > clip), clip, v)))
        for r, (x, y), w in zip(rs, curves, overlap_widths(curves)):
            name, c = r["integrator"], colour[r["integrator"]]
            v = finite(r["values"])
            status = list(r.get("level_status", [])) + [""] * len(v)
            clipped = ~np.isfinite(v) | (v > clip)
            ok = (y > 0) & np.isfinite(x)
            if not r["pass"]:
                failing.append(name)
            ax.plot(x[ok], y[ok], ls=dash[name], color=c,
                    lw=(3.0 if not r["pass"] else 1.5) + 1.5 * w, zorder=4 if not r["pass"] else 2)
            fit = [j for j in r.get("fitted", []) if 0 <= j < len(x) and ok[j]]
            if fit and r.get("limit") and r["kind"] in ("drift", "budget"):
                j = min(fit, key=lambda j: x[j])
                xr = np.array([x[j], max(x[i] for i in fit)])
                ax.plot(xr, y[j] * (xr / x[j]) ** r["limit"], ":", color=c, lw=1.5, zorder=3)
            ms = 5.5 + 2.0 * w
            for j in np.flatnonzero(ok):
                s = status[j]
                if s == "blew up":
                    ax.plot(x[j], y[j], "*", color="red", ms=11, zorder=5)
                elif s.startswith("unstable"):
                    ax.plot(x[j], y[j], "x", color=c, ms=ms + 1.5, mew=1.5)
                elif clipped[j]:
                    ax.plot(x[j], y[j], "^", color=c, ms=ms + 1.5, mfc="none")
                else:
                    ax.plot(x[j], y[j], "o", color=c, ms=ms, mfc=c if j in fit else "none")
        ax.axhline(ENERGY_IN_RANGE_MAX, color="0.4", ls="--", lw=1.2, zorder=1)
        log_log(ax)
        ax.grid(alpha=0.3, which="both")
        ax.set_xlabel("dt (s)")
        ax.set_ylabel("relative drift" if kind == "drift" else "residual / largest term")
        ax.set_title(case + (f" — FAIL: {', '.join(failing)}" if failing else ""),
                     color="red" if failing else "black")
    for k in range(len(cases), nrows * cols):
        axes[k // cols][k % cols].axis("off")
    names = sorted({r["integrator"] for c in cases for r in by_case[c]})
    handles = [plt.Line2D([], [], color=colour[n], ls=dash[n], marker="o", ms=5) for n in names]
    handles += [plt.Line2D([], [], ls="none", color="k", marker="o", ms=5.5),
                plt.Line2D([], [], ls="none", color="k", marker="o", ms=5.5, mfc="none"),
                plt.Line2D([], [], ls="none", color="k", marker="x", ms=7, mew=1.5),
                plt.Line2D([], [], ls="none", color="red", marker="*", ms=11),
                plt.Line2D([], [], ls="none", color="k", marker="^", ms=7, mfc="none"),
                plt.Line2D([], [], color="k", ls=":", lw=1.5),
                plt.Line2D([], [], color="0.4", ls="--", lw=1.2)]
    labels = names + ["fitted level", "other level (against the fit, floor, pre-asymptotic)",
                      "unstable (as predicted)", "blew up (not predicted: FAIL)",
                      f"above {clip:g} or non-finite (drawn at {clip:g})",
                      "slope the fit must reach (row's limit)",
                      f"top of the tested range ({ENERGY_IN_RANGE_MAX:g})"]
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
               ncol=min(4, len(labels)), frameon=False)
    what = ("relative drift of the total energy on the conservative cases" if kind == "drift"
            else "budget residual relative to the largest term on the dissipative cases")
    fig.suptitle("\n".join(textwrap.wrap(
        f"Energy audit, {kind} rows: {what}, per level from the stepper's own dt; thick line: "
        "a failing row", int(13 * 5.4 * cols))))
    return save_figure(fig, path, tight=True)


def floe_figures(case, run_dir, out_dir):
    """The case's elements from its run file (qusi.plot): the first and the last frame side by
    side (PNG) and, when anything moves (a speed or a spin above 0), a small GIF of at most 30
    frames. Coloured by bond damage when bonds failed, by speed otherwise. Returns the paths."""
    path = os.path.join(run_dir, os.path.basename(case.get("h5") or ""))
    if qusi is None or not case.get("h5") or not os.path.exists(path):
        return []
    out = []
    with qusi.open(path) as run:
        color = "damage" if run.events.sizes.get("event", 0) > 0 else "speed"
        frames = sorted({0, run.n_frames - 1})
        vlim = qusi.plot.limits(run, color, frames)
        fig, axes = plt.subplots(1, len(frames), figsize=(5.5 * len(frames), 4.4), squeeze=False)
        for ax, k in zip(axes[0], frames):
            qusi.plot.snapshot(run, time=float(run.times[k]), color=color, ax=ax, vlim=vlim,
                               frames_for_limits=frames)
            ax.set_title(f"t = {run.times[k]:g} s (frame {k})", fontsize=10)
        fig.suptitle(f"{case['name']}: {run.n_elements} elements", fontsize=11)
        aspect = np.ptp(axes[0, 0].get_ylim()) / np.ptp(axes[0, 0].get_xlim())
        fig.set_size_inches(5.5 * len(frames), min(max(3.9 * aspect + 1.7, 3.0), 6.5))
        png = os.path.join(out_dir, f"floes-{case['name']}.png")
        fig.tight_layout()
        out.append(save_figure(fig, png))
        speed = np.nanmax(run.frames["speed"].values, initial=0.0)
        spin = np.nanmax(np.abs(run.frames["spin"].values), initial=0.0)
        if speed > 0.0 or spin > 0.0:
            gif = os.path.join(out_dir, f"floes-{case['name']}.gif")
            qusi.plot.animate(run, out=gif, color=color, fps=6, max_frames=30,
                              figsize=(4.8, 3.6), dpi=72)
            out.append(gif)
    return out


def h5_provenance(run_dir, cases):
    if h5py is None:
        return {}
    for c in cases:
        if c.get("h5"):
            path = os.path.join(run_dir, os.path.basename(c["h5"]))
            if os.path.exists(path):
                with h5py.File(path, "r") as f:
                    attrs = {}
                    for k in ("code_version", "compiler", "build_flags", "format",
                              "format_version"):
                        if k in f.attrs:
                            v = f.attrs[k]
                            attrs[k] = v.decode() if isinstance(v, bytes) else str(v)
                    return attrs
    return {}


def main(argv):
    if len(argv) != 2:
        sys.stderr.write("usage: make_report.py DIR (the --out folder of qusi suite)\n")
        return 2
    out = argv[1]
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    run_dir = os.path.join(out, "runs")
    plot_dir = os.path.join(out, "plots")
    os.makedirs(plot_dir, exist_ok=True)
    cases = summary["cases"]
    idealised = [c for c in cases if c["kind"] == "idealised"]
    analytic = [c for c in cases if c["kind"] == "analytic"]
    prov = summary["provenance"]
    h5prov = h5_provenance(run_dir, idealised)

    case_plots = {}
    for c in idealised:
        if c.get("csv"):
            case_plots[c["name"]] = plot_case(c, plot_dir, run_dir)
    floe_plots = {c["name"]: floe_figures(c, run_dir, plot_dir) for c in idealised}
    conv_rows = []
    conv_file = os.path.join(out, "convergence.json")
    if os.path.exists(conv_file):
        with open(conv_file) as f:
            conv_rows = json.load(f)
    conv_plots = plot_convergence(conv_rows, plot_dir)
    wp_file = os.path.join(out, "work_precision.json")
    wp_plots = []
    if os.path.exists(wp_file):  # older audit outputs have none
        with open(wp_file) as f:
            wp_plots = plot_work_precision(json.load(f), plot_dir)
    energy_rows = []
    energy_file = os.path.join(out, "energy.json")
    if os.path.exists(energy_file):
        with open(energy_file) as f:
            energy_rows = json.load(f)
    energy_plots = (plot_boundedness(energy_rows, plot_dir)
                    + plot_energy_levels(energy_rows, "drift", plot_dir)
                    + plot_energy_levels(energy_rows, "budget", plot_dir))

    rel = lambda p: os.path.relpath(p, out)  # noqa: E731
    overall = "PASS" if summary["pass"] else "FAIL"
    md, h = [], []
    md.append(f"# QuSI-DEM suite report ({summary['tier']} tier): {overall}\n")
    h.append("<!DOCTYPE html><html><head><meta charset='utf-8'><title>QuSI-DEM suite report</title>"
             "<style>body{font-family:sans-serif;max-width:1400px;margin:auto}"
             "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
             "padding:2px 6px;vertical-align:top}.pass{color:#080}.fail{color:#c00;"
             "font-weight:bold}img{max-width:100%}</style></head><body>")
    h.append(f"<h1>QuSI-DEM suite report ({summary['tier']} tier): "
             f"<span class='{'pass' if summary['pass'] else 'fail'}'>{overall}</span></h1>")

    # Provenance.
    prov_rows = [("qusi --version", prov["version_line"]), ("code version", prov["code_version"]),
                 ("compiler", prov["compiler"]), ("build flags", prov["build_flags"]),
                 ("tier", summary["tier"]),
                 ("checks", f"{summary['checks']['total'] - summary['checks']['failed']}"
                            f"/{summary['checks']['total']} pass"),
                 ("suite wall time", f"{summary['wall_s']:.1f} s")]
    for k, v in h5prov.items():
        prov_rows.append((f"HDF5 root attribute {k}", v))
    md.append("## Provenance\n\n| | |\n|---|---|")
    md += [f"| {cell(k)} | {cell(v)} |" for k, v in prov_rows]
    md.append("\nEvery case's effective parameters are in summary.json (`cases[].parameters`) and "
              "in each run's HDF5 `/params` attributes; index.html lists them per case.\n")
    h.append("<h2>Provenance</h2><table>" + "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in prov_rows)
        + "</table>")

    # Pass/fail table.
    def status(ok):
        return "pass" if ok else "**FAIL**"

    md.append("## Pass/fail\n\n| case | kind | section | checks | result |\n|---|---|---|---|---|")
    h.append("<h2>Pass/fail</h2><table><tr><th>case</th><th>kind</th><th>section</th>"
             "<th>checks</th><th>result</th></tr>")
    for c in cases:
        n = len(c["checks"])
        good = sum(1 for k in c["checks"] if k["pass"])
        res = c["pass"]
        anchor = c["name"]
        md.append(f"| [{c['name']}](#{anchor}) | {c['kind']} | {c.get('section', '')} | "
                  f"{good}/{n} | {status(res)} |")
        h.append(f"<tr><td><a href='#{anchor}'>{html.escape(c['name'])}</a></td>"
                 f"<td>{c['kind']}</td><td>{c.get('section', '')}</td><td>{good}/{n}</td>"
                 f"<td class='{'pass' if res else 'fail'}'>{'pass' if res else 'FAIL'}</td></tr>")
    for name in ("convergence", "energy"):
        a = summary["audits"][name]
        ok = a["failed"] == 0
        md.append(f"| [{name} audit](#{name}-audit) | audit | | {a['rows'] - a['failed']}"
                  f"/{a['rows']} rows | {status(ok)} |")
        h.append(f"<tr><td><a href='#{name}-audit'>{name} audit</a></td><td>audit</td><td></td>"
                 f"<td>{a['rows'] - a['failed']}/{a['rows']} rows</td>"
                 f"<td class='{'pass' if ok else 'fail'}'>{'pass' if ok else 'FAIL'}</td></tr>")
    h.append("</table>")

    def check_table(checks):
        mdl = ["| check | value | limit | result | reason |", "|---|---|---|---|---|"]
        hl = ["<table><tr><th>check</th><th>value</th><th>limit</th><th>result</th>"
              "<th>reason</th></tr>"]
        for k in checks:
            mdl.append(f"| {cell(k['name'])} | {fmt(k['value'])} | {fmt(k['limit'])} | "
                       f"{status(k['pass'])} | {cell(k['reason'])} |")
            hl.append(f"<tr><td>{html.escape(k['name'])}</td><td>{fmt(k['value'])}</td>"
                      f"<td>{fmt(k['limit'])}</td><td class='{'pass' if k['pass'] else 'fail'}'>"
                      f"{'pass' if k['pass'] else 'FAIL'}</td><td>{html.escape(k['reason'])}</td>"
                      "</tr>")
        hl.append("</table>")
        return "\n".join(mdl) + "\n", "".join(hl)

    if summary.get("cross_case_checks"):
        m, hh = check_table(summary["cross_case_checks"])
        md.append("## Cross-case checks\n\n" + m)
        h.append("<h2>Cross-case checks</h2>" + hh)

    dense = [c for c in cases if c["kind"] == "dense"]
    if dense:
        md.append("## Dense packs\n\nMany-element runs (cases/dense/, shortened) held to the "
                  "energy budget and their own physics (docs/verification.md \"Dense packs\").\n")
        md.append("| run | t_end | residual / largest term | KE end (J) | bonds failed | "
                  "mean overlap / area | max overlap / area | live 1/ω (s) | result |\n"
                  "|---|---|---|---|---|---|---|---|---|")
        h.append("<h2>Dense packs</h2><table><tr><th>run</th><th>t_end</th>"
                 "<th>residual / largest term</th><th>KE end (J)</th><th>bonds failed</th>"
                 "<th>mean overlap / area</th><th>max overlap / area</th><th>live 1/ω (s)</th>"
                 "<th>result</th></tr>")
        for c in dense:
            fg = c.get("figures", {})
            vals = [fmt(fg.get("residual_fraction")), fmt(fg.get("kinetic_J")),
                    fmt(fg.get("bonds_failed_fraction")), fmt(fg.get("mean_overlap_fraction")),
                    fmt(fg.get("max_overlap_fraction")), fmt(fg.get("live_dt_limit_s"))]
            md.append(f"| <a id=\"{c['name']}\"></a>{c['name']} | {c['t_end_s']:g} s | "
                      + " | ".join(vals) + f" | {status(c['pass'])} |")
            h.append(f"<tr><td id='{html.escape(c['name'])}'>{html.escape(c['name'])}</td>"
                     f"<td>{c['t_end_s']:g} s</td>" + "".join(f"<td>{v}</td>" for v in vals)
                     + f"<td class='{'pass' if c['pass'] else 'fail'}'>"
                     f"{'pass' if c['pass'] else 'FAIL'}</td></tr>")
        h.append("</table>")
        md.append("")
        for c in dense:
            m, hh = check_table(c["checks"])
            md.append(f"### {c['name']}\n\n" + (f"Run failed: {c['failure']}\n\n"
                                                   if c.get("failure") else "") + m)
            h.append(f"<h3>{html.escape(c['name'])}</h3>" + hh)

    arches = [c for c in cases if c["kind"] == "arch"]
    if arches:
        md.append("## The Bering Strait ice arch\n\nThe realistic case of Part II "
                  "(cases/bering-arch.toml, docs/arch-diagnostics.md), shortened in the fast "
                  "tier.\n")
        h.append("<h2>The Bering Strait ice arch</h2><p>The realistic case of Part II "
                 "(cases/bering-arch.toml, docs/arch-diagnostics.md), shortened in the fast "
                 "tier.</p>")
    for c in arches:
        m, hh = check_table(c["checks"])
        md.append(f"<a id=\"{c['name']}\"></a>\n\n### {c['name']}\n\n{c['summary']} — "
                  f"{status(c['pass'])}, {c.get('steps', 0)} steps, {c.get('wall_s', 0):.1f} s."
                  "\n\n" + (f"Run failed: {c['failure']}\n\n" if c.get("failure") else "") + m)
        h.append(f"<h3 id='{html.escape(c['name'])}'>{html.escape(c['name'])}</h3><p>"
                 f"{html.escape(c['summary'])}</p>" + hh)
        path = os.path.join(run_dir, os.path.basename(c.get("h5") or ""))
        if qusi is None or not c.get("h5") or not os.path.exists(path):
            continue
        arch_dir = os.path.join(plot_dir, f"arch-{c['name']}")
        try:
            pictures = qusi.arch.report(path, arch_dir, shoreline="i", max_frames=40)
        except qusi.arch.NoArchDiagnostics as e:
            md.append(f"No arch diagnostics: {e}\n")
            h.append(f"<p class='fail'>No arch diagnostics: {html.escape(str(e))}</p>")
            continue
        for p in pictures:
            if p.endswith((".png", ".gif")):
                md.append(f"![{os.path.basename(p)}]({rel(p)})\n")
                h.append(f"<img src='{rel(p)}' alt='{html.escape(os.path.basename(p))}'>")

    md.append("## Idealised cases (Part II)\n")
    h.append("<h2>Idealised cases (Part II)</h2>")
    for c in idealised:
        md.append(f"<a id=\"{c['name']}\"></a>\n\n### {c['name']}\n\n{c['section']}: "
                  f"{c.get('description', c['summary'])}"
                  f" — {status(c['pass'])}, {c['steps']} steps, {c['wall_s']:.2f} s.\n")
        h.append(f"<h3 id='{c['name']}'>{html.escape(c['name'])}</h3><p>{c['section']}: "
                 f"{html.escape(c.get('description', c['summary']))} — "
                 f"<span class='{'pass' if c['pass'] else 'fail'}'>"
                 f"{'pass' if c['pass'] else 'FAIL'}</span>, {c['steps']} steps, "
                 f"{c['wall_s']:.2f} s. Output: <code>{html.escape(c.get('h5', ''))}</code>, "
                 f"series <code>{html.escape(c.get('csv', ''))}</code>.</p>")
        if c.get("failure"):
            md.append(f"Run failed: {c['failure']}\n")
            h.append(f"<p class='fail'>Run failed: {html.escape(c['failure'])}</p>")
        if c["name"] in case_plots:
            md.append(f"![{c['name']}]({rel(case_plots[c['name']])})\n")
            h.append(f"<img src='{rel(case_plots[c['name']])}' alt='{c['name']}'>")
        for path in floe_plots[c["name"]]:
            md.append(f"![{c['name']} floes]({rel(path)})\n")
            h.append(f"<img src='{rel(path)}' alt='{c['name']} floes'>")
        if c.get("events"):
            ev = "; ".join(f"t = {e['t_s']:.4g} s pair {e['pair']} {e['mode']}"
                           f"{' → collision' if e['became_collision'] else ''}"
                           for e in c["events"])
            md.append(f"Bond failures: {ev}\n")
            h.append(f"<p>Bond failures: {html.escape(ev)}</p>")
        m, hh = check_table(c["checks"])
        md.append(m)
        h.append(hh)
        if c.get("parameters"):
            h.append("<details><summary>effective parameters</summary><table>" + "".join(
                f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>"
                for k, v in c["parameters"]) + "</table></details>")

    md.append("## Analytic verification cases\n")
    h.append("<h2>Analytic verification cases</h2>")
    for c in analytic:
        md.append(f"<a id=\"{c['name']}\"></a>\n\n### {c['name']}\n\n{c['summary']}: "
                  f"{c['integrator']}, dt = {fmt(c['dt_s'])} s, "
                  f"error vs exact reference {fmt(c['error'])} {c['error_unit']} — "
                  f"{status(c['pass'])}.\n")
        h.append(f"<h3 id='{c['name']}'>{html.escape(c['name'])}</h3><p>"
                 f"{html.escape(c['summary'])}: {c['integrator']}, dt = {fmt(c['dt_s'])} s, error "
                 f"vs exact reference {fmt(c['error'])} {html.escape(c['error_unit'])} — "
                 f"<span class='{'pass' if c['pass'] else 'fail'}'>"
                 f"{'pass' if c['pass'] else 'FAIL'}</span>.</p>")
        m, hh = check_table(c["checks"])
        md.append(m)
        h.append(hh)

    def result_cell(r):
        """pass, FAIL, or n/t for an untested row that passes by a documented reason."""
        if not r["pass"]:
            return "**FAIL**", "<td class='fail'>FAIL</td>"
        if not r.get("tested", True):
            return "n/t", "<td>n/t</td>"
        return "pass", "<td class='pass'>pass</td>"

    def kind_counts(rows):
        """Rows, tested, not tested and failed per kind, as Markdown and HTML tables."""
        kinds = sorted({r["kind"] for r in rows})
        mdl = ["| kind | rows | tested | not tested | failed |", "|---|---|---|---|---|"]
        hl = ["<table><tr><th>kind</th><th>rows</th><th>tested</th><th>not tested</th>"
              "<th>failed</th></tr>"]
        for k in kinds + ["all"]:
            rs = [r for r in rows if k == "all" or r["kind"] == k]
            t = sum(1 for r in rs if r.get("tested", True))
            f = sum(1 for r in rs if not r["pass"])
            mdl.append(f"| {k} | {len(rs)} | {t} | {len(rs) - t} | {f if f == 0 else f'**{f}**'} |")
            hl.append(f"<tr><td>{k}</td><td>{len(rs)}</td><td>{t}</td><td>{len(rs) - t}</td>"
                      f"<td class='{'pass' if f == 0 else 'fail'}'>{f}</td></tr>")
        hl.append("</table>")
        return "\n".join(mdl) + "\n", "".join(hl)

    def row_list(rows, title):
        """The failing (or untested) rows with their reason and note."""
        if not rows:
            return
        md.append(f"{title}:\n")
        h.append(f"<p>{html.escape(title)}:</p><ul>")
        for r in rows:
            why = r["reason"] + (f" ({r['note']})" if r.get("note") else "")
            obs = (f"observed {fmt(r.get('observed_order'))}, limit {limit_text(r)}"
                   if r["kind"] != "boundedness" else f"{r.get('classification', '')}")
            md.append(f"- **{verdict(r)}** {cell(r['case'])} {cell(r['integrator'])} "
                      f"({r['kind']}, {obs}): {cell(why)}")
            h.append(f"<li><span class='{'pass' if r['pass'] else 'fail'}'>"
                     f"{html.escape(verdict(r))}</span> {html.escape(r['case'])} "
                     f"{html.escape(r['integrator'])} ({r['kind']}, {html.escape(obs)}): "
                     f"{html.escape(why)}</li>")
        md.append("")
        h.append("</ul>")

    def images(plots, what):
        for name, path in plots:
            md.append(f"![{what} {name}]({rel(path)})\n")
            h.append(f"<h4>{html.escape(name)}</h4><img src='{rel(path)}' "
                     f"alt='{html.escape(what)} {html.escape(name)}'>")

    a = summary["audits"]["convergence"]
    intro = (f"Every row says what it tested (kind) and whether it could (tested): order (the "
             f"slope of the error against dt over the fitted levels must reach the declared "
             f"order − margin), exact (a flow the stepper declares exact: every error at the "
             f"floor), non-smooth (contact onset: the order the case limits a stepper to), "
             f"tolerance (adaptive steppers, no step cap: the slope of the error against rtol "
             f"must lie in its band). {a['rows']} rows over "
             f"{len({r['case'] for r in conv_rows})} cases, {a['failed']} failed"
             f"{' (quick mode)' if a['quick'] else ''}. Table: convergence.md; "
             f"docs/verification.md \"Audits\".")
    md.append(f"<a id=\"convergence-audit\"></a>\n\n## Convergence audit\n\n{intro}\n")
    h.append(f"<h2 id='convergence-audit'>Convergence audit</h2><p>{html.escape(intro)} "
             "<a href='convergence.md'>convergence.md</a></p>")
    if conv_rows:
        m, hh = kind_counts(conv_rows)
        md.append(m)
        h.append(hh)
        row_list([r for r in conv_rows if not r["pass"]], "Failing rows")
        row_list([r for r in conv_rows if r["pass"] and not r.get("tested", True)],
                 "Rows not tested (passing by a documented reason)")
    images(conv_plots, "convergence")
    if wp_plots:
        md.append("### Work–precision\n\nRHS evaluations against error per smooth case "
                  "(work_precision.json; the table is at the end of convergence.md).\n")
        h.append("<h3>Work–precision</h3><p>RHS evaluations against error per smooth case "
                 "(work_precision.json; the table is at the end of convergence.md).</p>")
        images(wp_plots, "work–precision")

    a = summary["audits"]["energy"]
    intro = (f"drift: conservative cases, relative drift of the total energy; budget: "
             f"dissipative cases, budget residual relative to the largest term; both at five "
             f"levels from the stepper's own dt, each classified (tested, floor, "
             f"pre-asymptotic, unstable as predicted, blew up). exact: a flow the stepper "
             f"declares exact. boundedness: Hamiltonian cases, drift after 50/100/200 periods, "
             f"bounded or secular. {a['rows']} rows, {a['failed']} failed"
             f"{' (quick mode)' if a['quick'] else ''}. Table: energy.md.")
    md.append(f"<a id=\"energy-audit\"></a>\n\n## Energy audit\n\n{intro}\n")
    h.append(f"<h2 id='energy-audit'>Energy audit</h2><p>{html.escape(intro)} "
             "<a href='energy.md'>energy.md</a></p>")
    if energy_rows:
        m, hh = kind_counts(energy_rows)
        md.append(m)
        h.append(hh)
        bounded = [r for r in energy_rows if r["kind"] == "boundedness"]
        if bounded:
            cls = {}
            for r in bounded:
                cls[r["classification"] or "n/a"] = cls.get(r["classification"] or "n/a", 0) + 1
            text = ("Boundedness rows by classification: "
                    + ", ".join(f"{k} {v}" for k, v in sorted(cls.items())) + ".")
            md.append(text + "\n")
            h.append(f"<p>{html.escape(text)}</p>")
        row_list([r for r in energy_rows if not r["pass"]], "Failing rows")
        row_list([r for r in energy_rows if r["pass"] and not r.get("tested", True)],
                 "Rows not tested (passing by a documented reason)")
        images(energy_plots, "energy audit")
        h.append("<table><tr><th>case</th><th>integrator</th><th>kind</th><th>classification"
                 "</th><th>value</th><th>tested</th><th>result</th><th>reason</th></tr>")
        md.append("| case | integrator | kind | classification | value | tested | result |\n"
                  "|---|---|---|---|---|---|---|")
        for r in energy_rows:
            res_md, res_h = result_cell(r)
            tested = "yes" if r.get("tested", True) else "n/t"
            cls = r.get("classification") or ""
            md.append(f"| {r['case']} | {r['integrator']} | {r['kind']} | {cls} | "
                      f"{fmt(r['value'])} | {tested} | {res_md} |")
            why = r["reason"] + (f" — {r['note']}" if r.get("note") else "")
            h.append(f"<tr><td>{html.escape(r['case'])}</td><td>{html.escape(r['integrator'])}"
                     f"</td><td>{r['kind']}</td><td>{html.escape(cls)}</td>"
                     f"<td>{fmt(r['value'])}</td><td>{tested}</td>{res_h}"
                     f"<td>{html.escape(why)}</td></tr>")
        h.append("</table>")
        md.append("")

    md.append(f"## Metrics\n\n{len(summary['metrics'])} named metrics with tolerances are in "
              "summary.json (`metrics`); `qusi compare reports/baseline/summary.json "
              "DIR/summary.json` checks them against the committed baseline (docs/suite.md).\n")
    h.append(f"<h2>Metrics</h2><p>{len(summary['metrics'])} named metrics with tolerances are in "
             "summary.json; <code>qusi compare reports/baseline/summary.json DIR/summary.json"
             "</code> checks them against the committed baseline (docs/suite.md).</p>"
             "<details><summary>all metrics</summary><table><tr><th>metric</th><th>value</th>"
             "<th>tolerance</th><th>reason</th></tr>" + "".join(
                 f"<tr><td>{html.escape(k)}</td><td>{fmt(v['value'])}</td>"
                 f"<td>{fmt(v['tolerance'])}</td><td>{html.escape(v['reason'])}</td></tr>"
                 for k, v in summary["metrics"].items()) + "</table></details>")
    h.append("</body></html>")
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    with open(os.path.join(out, "index.html"), "w") as f:
        f.write("\n".join(h) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

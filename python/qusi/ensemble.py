"""Pictures of an ensemble run by ``qusi ensemble`` (docs/ensembles.md).

    python -m qusi ensemble-plots DIR [--out PLOTS]

reads DIR/ensemble.json and each member's run file and writes, into DIR/plots (or PLOTS):

- ``area-flux.png``: every member's ice area flux through the arch section (the member file's
  /diagnostics/arch/time in s and area_flux_m2_s in m2 s-1), in km2 per day against days;
- ``arch-vs-parameters.png``: the arch formation time and the arch position (the diagnostics
  ``arch_formation_time_s``, ``arch_position_m``, ``arch_formed``) against each varied key;
- ``seed-spread.png``: for each parameter combination, the spread over the seeds (every seed a
  dot, the min-max range a bar) of the formation time, the position and the mean area flux.

Members without those diagnostics (or that failed) are left out, and a panel with nothing to
show says so instead of failing. Figures follow the report's conventions (reports/make_report.py):
150 dpi, no text below 9 pt, SI-prefixed units in the axis labels.
"""

import json
import math
import os
import textwrap

DPI = 150
MIN_FONT_PT = 9
PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#661100",
           "#882255", "#44AA99", "#999933", "#332288", "#AA4499"]
SI_PREFIXES = {-9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}
DAY_S = 86400.0

FLUX_GROUP = "diagnostics/arch"


class BadEnsemble(Exception):
    """DIR is not an ensemble folder (no readable ensemble.json)."""


def _style():
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams.update({
        "figure.dpi": DPI, "savefig.dpi": DPI,
        "font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "figure.titlesize": 11,
        "xtick.labelsize": MIN_FONT_PT, "ytick.labelsize": MIN_FONT_PT,
        "legend.fontsize": MIN_FONT_PT, "legend.title_fontsize": MIN_FONT_PT,
        "axes.prop_cycle": matplotlib.cycler(color=PALETTE),
        "axes.formatter.useoffset": False, "lines.linewidth": 1.5, "grid.alpha": 0.3,
    })
    import matplotlib.pyplot as plt

    return plt


def si_scale(values):
    """(factor, prefix) for showing values in SI-prefixed units: the largest power of 1000 not
    above the largest |value| (2.3e4 m -> (1e3, "k")); (1, "") when there is nothing finite."""
    finite = [abs(v) for v in values if v is not None and math.isfinite(v) and v != 0]
    if not finite:
        return 1.0, ""
    e = int(math.floor(math.log10(max(finite)) / 3 + 1e-9)) * 3
    e = min(max(e, min(SI_PREFIXES)), max(SI_PREFIXES))
    return 10.0 ** e, SI_PREFIXES[e]


# Unit suffixes of case keys (docs/case-format.md) and how an axis label writes them.
UNIT_SUFFIXES = [("_N_s_m3", "N s m⁻³"), ("_m2_s", "m² s⁻¹"), ("_m_s", "m s⁻¹"),
                 ("_kg_m3", "kg m⁻³"), ("_Pa", "Pa"), ("_m", "m"), ("_s", "s"), ("_deg", "°")]


def key_axis(key, values):
    """(scale, label) of an axis showing a case key's values: a key with a unit suffix gets an
    SI-prefixed unit ("bond.tensile_strength_Pa", values near 1e5 -> (1e3, "bond.tensile_strength
    (kPa)")); one without (a number, e.g. forcing.wind.north in m s-1) is shown as it is unless
    its values need a power of 1000."""
    scale, prefix = si_scale(values)
    for suffix, unit in UNIT_SUFFIXES:
        if key.endswith(suffix):
            if unit in ("°",) or "⁻" in unit or "²" in unit:
                return 1.0, f"{key[:-len(suffix)]} ({unit})"
            return scale, f"{key[:-len(suffix)]} ({prefix}{unit})"
    finite = [abs(v) for v in values if v is not None and math.isfinite(v) and v != 0]
    # A plain number (a coefficient, a speed in m/s) reads best as it is between 1e-3 and 1e3.
    if scale == 1.0 or (finite and 1e-3 <= max(finite) < 1e3):
        return 1.0, key
    return scale, f"{key} (×{scale:g})"


def load_summary(folder):
    path = os.path.join(folder, "ensemble.json")
    try:
        with open(path, encoding="utf-8") as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        raise BadEnsemble(f"{path}: {e}; allowed: the folder of a qusi ensemble run "
                          "(with its ensemble.json)") from None
    if summary.get("format") != "qusi-ensemble-summary":
        raise BadEnsemble(f"{path}: not a qusi ensemble summary (format "
                          f"{summary.get('format')!r}); allowed: format 'qusi-ensemble-summary'")
    return summary


def read_flux(folder, row):
    """(t_s, area_flux_m2_s) of a member's run file, or None without /diagnostics/arch."""
    import h5py
    import numpy as np

    if not row.get("output"):
        return None
    path = os.path.join(folder, row["output"])
    if not os.path.isfile(path):
        return None
    with h5py.File(path, "r") as f:
        group = f.get(FLUX_GROUP)
        if group is None or "time" not in group or "area_flux_m2_s" not in group:
            return None
        return np.asarray(group["time"][()], float), np.asarray(group["area_flux_m2_s"][()], float)


def _diag(row, name):
    v = (row.get("diagnostics") or {}).get(name)
    return float("nan") if v is None else float(v)


def _has_arch(row):
    d = row.get("diagnostics") or {}
    return row.get("exit_status") == 0 and "arch_formed" in d


def _say(ax, text):
    """A panel with nothing to draw says why, wrapped to stay inside the smallest panel."""
    ax.text(0.5, 0.5, textwrap.fill(text, 36), transform=ax.transAxes, ha="center",
            va="center", fontsize=MIN_FONT_PT)
    ax.set_xticks([])
    ax.set_yticks([])


def _numeric(values):
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _combo_label(row, keys):
    return ", ".join(f"{k.split('.')[-1]} = {row['parameters'].get(k)}" for k in keys) or "all"


def figure_area_flux(plt, folder, summary):
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    curves = []
    for row in summary["rows"]:
        flux = read_flux(folder, row)
        if flux is not None:
            curves.append((row, flux))
    if not curves:
        _say(ax, "no member has an ice area flux (/diagnostics/arch in its run file): "
                 "the case has no arch diagnostics, or every member failed")
    else:
        for k, (row, (t, q)) in enumerate(curves):
            ax.plot(t / DAY_S, q * DAY_S / 1e6, color=PALETTE[k % len(PALETTE)],
                    label=f"member {row['index']}")
        ax.set_xlabel("time (d)")
        ax.set_ylabel("ice area flux (km² d⁻¹)")
        ax.grid(True)
        if len(curves) <= 12:
            ax.legend(loc="best")
    ax.set_title(f"{summary['name']}: ice area flux through the arch section")
    fig.tight_layout()
    return fig


def figure_arch_vs_parameters(plt, summary):
    keys = [v["key"] for v in summary["spec"]["vary"]]
    rows = [r for r in summary["rows"] if _has_arch(r)]
    ncols = max(1, len(keys))
    fig, axes = plt.subplots(2, ncols, figsize=(4.2 * ncols + 1.0, 6.5), squeeze=False)
    what = [("arch_formation_time_s", "arch formation time", "s"),
            ("arch_position_m", "arch position", "m")]
    for i, (name, quantity, unit) in enumerate(what):
        for j in range(ncols):
            ax = axes[i][j]
            if not keys:
                _say(ax, "no [[vary]] keys: nothing to plot against")
                continue
            if not rows:
                _say(ax, "no member has arch diagnostics (arch_formed): the case has none, "
                         "or every member failed")
                continue
            key = keys[j]
            formed = [r for r in rows if _diag(r, "arch_formed") >= 0.5
                      and math.isfinite(_diag(r, name))]
            # The pack's edge exists without a formed arch (the flux has not stopped yet, or
            # the run is too short for the test): shown open, so a short ensemble still shows
            # where each member's pack stands.
            edge_only = [r for r in rows if name == "arch_position_m"
                         and _diag(r, "arch_formed") < 0.5 and math.isfinite(_diag(r, name))]
            values = [r["parameters"].get(key) for r in rows]
            numeric = _numeric(values)
            xscale, xlabel = key_axis(key, values) if numeric else (1.0, key)
            ys = [_diag(r, name) for r in formed]
            ys_edge = [_diag(r, name) for r in edge_only]
            yscale, yprefix = si_scale(ys + ys_edge)
            categories = sorted({json.dumps(v) for v in values})

            def x_of(r):
                v = r["parameters"].get(key)
                return v / xscale if numeric else categories.index(json.dumps(v))

            if formed:
                ax.plot([x_of(r) for r in formed], [y / yscale for y in ys], "o",
                        color=PALETTE[0], label="arch formed")
            if edge_only:
                ax.plot([x_of(r) for r in edge_only], [y / yscale for y in ys_edge], "o",
                        mfc="none", color=PALETTE[1], label="pack edge, no arch")
            if formed or edge_only:
                ax.legend(loc="best", fontsize=MIN_FONT_PT)
            missing = len(rows) - len(formed)
            ax.set_title(f"{quantity}" + (f" ({missing} without an arch)" if missing else ""))
            ax.set_ylabel(f"{quantity} ({yprefix}{unit})")
            ax.set_xlabel(xlabel)
            if not numeric:
                ax.set_xticks(range(len(categories)), categories)
            ax.grid(True)
            if not formed and not edge_only:
                ax.text(0.5, 0.5, "no member formed an arch", transform=ax.transAxes,
                        ha="center", va="center", fontsize=MIN_FONT_PT)
    fig.suptitle(f"{summary['name']}: arch against the varied keys")
    fig.tight_layout()
    return fig


def figure_seed_spread(plt, summary):
    keys = [v["key"] for v in summary["spec"]["vary"]]
    what = [("arch_formation_time_s", "arch formation time", "s"),
            ("arch_position_m", "arch position", "m"),
            ("mean_area_flux_m2_s", "mean ice area flux", "m² s⁻¹")]
    groups = {}
    for r in summary["rows"]:
        groups.setdefault(_combo_label(r, keys), []).append(r)
    labels = list(groups)
    fig, axes = plt.subplots(1, len(what), figsize=(4.4 * len(what), 4.6), squeeze=False)
    seeded = summary["spec"].get("mesh") is not None
    for ax, (name, quantity, unit) in zip(axes[0], what):
        per = [[_diag(r, name) for r in groups[lab] if _has_arch(r)] for lab in labels]
        per = [[v for v in vs if math.isfinite(v)] for vs in per]
        if not any(per):
            _say(ax, f"no member has {name}: the case has no arch diagnostics, no arch "
                     "formed, or every member failed")
            ax.set_title(quantity)
            continue
        scale, prefix = si_scale([v for vs in per for v in vs])
        for k, vs in enumerate(per):
            if not vs:
                continue
            ax.plot([k, k], [min(vs) / scale, max(vs) / scale], "-", color=PALETTE[1], lw=3,
                    alpha=0.6)
            ax.plot([k] * len(vs), [v / scale for v in vs], "o", color=PALETTE[0])
        ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right")
        ax.set_xlim(-0.5, len(labels) - 0.5)
        if unit.startswith("m²"):
            ax.set_ylabel(f"{quantity} ({unit}" + (f", ×{scale:g})" if scale != 1 else ")"))
        else:
            ax.set_ylabel(f"{quantity} ({prefix}{unit})")
        ax.set_title(quantity + (" over the seeds" if seeded else ""))
        ax.grid(True)
    fig.suptitle(f"{summary['name']}: spread over the seeds (dots: members; bar: min to max)")
    fig.tight_layout()
    return fig


def make_plots(folder, out=None):
    """Every figure of the ensemble in folder; returns their paths."""
    summary = load_summary(folder)
    out = out or os.path.join(folder, "plots")
    os.makedirs(out, exist_ok=True)
    plt = _style()
    figures = [("area-flux.png", figure_area_flux(plt, folder, summary)),
               ("arch-vs-parameters.png", figure_arch_vs_parameters(plt, summary)),
               ("seed-spread.png", figure_seed_spread(plt, summary))]
    paths = []
    for name, fig in figures:
        path = os.path.join(out, name)
        # Through a temporary name: a reader never sees half a picture.
        tmp = os.path.join(out, f".{name}.tmp.png")
        fig.savefig(tmp, dpi=DPI)
        plt.close(fig)
        os.replace(tmp, path)
        paths.append(path)
    return paths

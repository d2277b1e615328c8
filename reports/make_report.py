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

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

try:
    import h5py  # noqa: E402
except ImportError:  # the report still works without the provenance of the HDF5 files
    h5py = None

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
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.2))
    fig.suptitle(f"{case['name']} ({case['section']}): {case.get('description', '')}",
                 fontsize=11)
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
            ax.plot(t, sn / 1e6, color=c, lw=width(k), label=f"σ_n {p}{main_label}")
        ss = masked(s, p, "sigma_s_Pa")
        if shown(ss, stress_scale):
            ax.plot(t, ss / 1e6, color=c, ls=":", lw=width(k), label=f"σ_s {p}")
        if twin is not None:
            ax.plot(twin["t_s"], masked(twin, p, "sigma_n_Pa") / 1e6, color=c, ls="--", lw=1,
                    label=f"σ_n {p} ({twin_label})")
    ax.set(title="stress (compressive positive)", xlabel="t (s)", ylabel="MPa")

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
            ax.plot(xn, sn / 1e6, color=c, lw=width(k), label=f"σ_n {p}")
        ss = masked(s, p, "sigma_s_Pa")
        if shown(ss, stress_scale):
            ax.plot(xs, ss / 1e6, color=c, ls=":", lw=width(k), label=f"σ_s {p}")
    if by_rotation:
        ax.set(title="stress vs rotation of J relative to I", xlabel="rotation (rad)",
               ylabel="MPa")
    else:
        ax.set(title="stress vs strain (ε = displacement / (d_i + d_j))",
               xlabel="strain", ylabel="MPa")
    ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))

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
        axd.set_ylabel(f"(W_b − W_b {twin_label}) / W_b {twin_label}", color="purple",
                       fontsize=8)
        axd.tick_params(axis="y", colors="purple")
    ax.set(title="energy", xlabel="t (s)", ylabel="J")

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
        ax.set_ylim(-force_scale / 1e6, force_scale / 1e6)
        ax.text(0.5, 0.9, "normal force ≈ 0 (rounding level)", transform=ax.transAxes,
                ha="center", fontsize=8)
    area_ax = None
    for k, p in enumerate(pairs):
        c = colours[k % len(colours)]
        f = masked(s, p, "normal_force_N")
        if np.any(np.isfinite(f)):
            ax.plot(t, f / 1e6, color=c, lw=width(k), label=f"F {p}")
        ao = masked(s, p, "A_o_m2")
        if np.nanmax(np.nan_to_num(ao)) > 0:
            if area_ax is None:
                area_ax = ax.twinx()
                area_ax.set_ylabel("overlap A_i, offset A_o (m²)")
            area_ax.plot(t, masked(s, p, "A_i_m2"), color=c, lw=0.8, alpha=0.6,
                         label=f"A_i {p}")
            area_ax.plot(t, ao, color=c, lw=0.8, ls="--", alpha=0.6, label=f"A_o {p}")
    if area_ax is not None:
        area_ax.legend(fontsize=7, loc="lower right")
    ax.set(title="contact normal force (bond F⊥ or collision |F|)", xlabel="t (s)", ylabel="MN")

    ax = axes[1, 2]
    stored = s["total_J"] - s["total_J"][0]
    losses = s["friction_loss_J"] + s["viscous_loss_J"] + s["damage_loss_J"]
    ax.plot(t, s["prescribed_work_J"], color="C0", lw=3.0, label="work by prescribed elements")
    ax.plot(t, stored, color="C1", label="Δ(kinetic + bond + collision)")
    ax.plot(t, losses, color="C2", label="losses (friction, viscous, damage)")
    ax.plot(t, stored + losses, color="k", ls="--", lw=1, label="Δ stored + losses")
    ax.set(title="energy budget", xlabel="t (s)", ylabel="J")
    ax3 = ax.twinx()
    ax3.plot(t, s["residual_J"], color="red", lw=0.8, label="residual")
    ax3.set_ylabel("residual (J)", color="red")
    ax3.tick_params(axis="y", colors="red")

    for row in axes:
        for a in row:
            if a.get_xlabel() == "t (s)":  # bond failures as thin vertical lines
                for te in events:
                    a.axvline(te, color="k", lw=0.5, alpha=0.4)
            if a.get_legend_handles_labels()[0]:
                a.legend(fontsize=7, loc="best")
            a.grid(alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out_dir, f"{case['name']}.png")
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def plot_convergence(rows, out_dir):
    """Error vs dt (rtol for adaptive steppers), log-log, per integrator, with the declared
    order's slope through the finest point; ERK tables share one grid figure."""
    by = {}
    for r in rows:
        by.setdefault(r["integrator"], []).append(r)
    plots = []
    steppers = [k for k in by if not k.startswith("arkode-erk:")]
    tables = [k for k in by if k.startswith("arkode-erk:")]

    colours = [plt.get_cmap("tab20")(k) for k in range(20)]
    case_names = sorted({r["case"] for r in rows})
    colour_of = {c: colours[k % len(colours)] for k, c in enumerate(case_names)}

    def anchor(r, x, errs):
        """The pair of errors the observed order was measured from (the audit's finest pair above
        its floor), so the declared slope is drawn where the order was tested."""
        obs = r["observed_order"]
        for k in range(len(errs) - 1, 0, -1):
            if errs[k] > 0 and errs[k - 1] > 0 and obs is not None:
                o = np.log(errs[k - 1] / errs[k]) / np.log(x[k - 1] / x[k])
                if abs(o - obs) < 1e-9 * max(1.0, abs(obs)):
                    return k
        return None

    def panel(ax, name, rs, legend=True, title_size=9):
        n = 0
        failed = False
        for r in rs:
            errs = np.array([np.nan if e is None else e for e in r["errors"]], dtype=float)
            x = np.array(r["tolerances"] if r["adaptive"] else r["dts"], dtype=float)
            ok = np.isfinite(errs) & (errs > 0)
            if ok.sum() < 2:
                continue
            c = colour_of[r["case"]]
            n += 1
            failed = failed or not r["pass"]
            lab = f"{r['case']} ({'pass' if r['pass'] else 'FAIL'}, obs {fmt(r['observed_order'])})"
            ax.loglog(x[ok], errs[ok], "o-" if r["pass"] else "x-", color=c, ms=3, label=lab)
            k = anchor(r, x, errs) if r["smooth"] and not r["adaptive"] else None
            if k is not None:
                # The declared order's slope through the measured pair, drawn a factor 3 below
                # it over the whole dt range so that it stays visible where the data follow it.
                p = r["declared_order"]
                xs = np.array([x[-1], x[0]])
                ax.loglog(xs, errs[k] / 3.0 * (xs / x[k]) ** p, ":", color=c, lw=1.2)
        ax.set_title(name + (" — FAIL" if failed else ""), fontsize=title_size,
                     color="red" if failed else "black")
        ax.set_xlabel("rtol" if rs and rs[0]["adaptive"] else "dt (s)")
        ax.set_ylabel("error (case units)")
        ax.grid(alpha=0.3, which="both")
        if n and legend:
            ax.legend(fontsize=6)

    for name in steppers:
        fig, ax = plt.subplots(figsize=(8, 5.5))
        kind = ("error vs rtol" if by[name][0]["adaptive"]
                else "dotted: the declared slope, ×1/3 below the measured pair")
        orders = "/".join(str(o) for o in sorted({r["declared_order"] for r in by[name]}))
        panel(ax, f"{name}: declared order {orders} per row ({kind})", by[name])
        fig.tight_layout()
        path = os.path.join(out_dir, f"convergence-{name}.png")
        fig.savefig(path, dpi=80)
        plt.close(fig)
        plots.append((name, path))
    if tables:
        cols = 5
        nrows = (len(tables) + cols - 1) // cols
        fig, axes = plt.subplots(nrows, cols, figsize=(4 * cols, 3.2 * nrows + 1.2),
                                 squeeze=False)
        for k, name in enumerate(tables):
            short = name.split(":", 1)[1].replace("ARKODE_", "")
            orders = "/".join(str(o) for o in sorted({r["declared_order"] for r in by[name]}))
            panel(axes[k // cols][k % cols], f"{short} (p = {orders})",
                  by[name], legend=False, title_size=8)
        for k in range(len(tables), nrows * cols):
            axes[k // cols][k % cols].axis("off")
        handles = [plt.Line2D([], [], color=colour_of[c], marker="o", ms=3) for c in case_names]
        fig.legend(handles, case_names, loc="lower center", ncol=5, fontsize=8)
        fig.suptitle("arkode-erk, every ERK table: error vs dt (dotted: the declared slope through "
                     "the pair the order was measured from, shifted down ×1/3; x: a failing row)", fontsize=10)
        fig.tight_layout(rect=(0, 0.08, 1, 0.97))
        path = os.path.join(out_dir, "convergence-arkode-erk-tables.png")
        fig.savefig(path, dpi=70)
        plt.close(fig)
        plots.append(("arkode-erk tables", path))
    return plots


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
    conv_rows = []
    conv_file = os.path.join(out, "convergence.json")
    if os.path.exists(conv_file):
        with open(conv_file) as f:
            conv_rows = json.load(f)
    conv_plots = plot_convergence(conv_rows, plot_dir)
    energy_rows = []
    energy_file = os.path.join(out, "energy.json")
    if os.path.exists(energy_file):
        with open(energy_file) as f:
            energy_rows = json.load(f)

    rel = lambda p: os.path.relpath(p, out)  # noqa: E731
    verdict = "PASS" if summary["pass"] else "FAIL"
    md, h = [], []
    md.append(f"# QuSI-DEM suite report ({summary['tier']} tier): {verdict}\n")
    h.append("<!DOCTYPE html><html><head><meta charset='utf-8'><title>QuSI-DEM suite report</title>"
             "<style>body{font-family:sans-serif;max-width:1400px;margin:auto}"
             "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
             "padding:2px 6px;vertical-align:top}.pass{color:#080}.fail{color:#c00;"
             "font-weight:bold}img{max-width:100%}</style></head><body>")
    h.append(f"<h1>QuSI-DEM suite report ({summary['tier']} tier): "
             f"<span class='{'pass' if summary['pass'] else 'fail'}'>{verdict}</span></h1>")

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

    a = summary["audits"]["convergence"]
    intro = (f"Each analytic case at dt, dt/2, dt/4, dt/8 (adaptive steppers: rtol), error against "
             f"the exact reference; {a['rows']} rows, {a['failed']} failed"
             f"{' (quick mode)' if a['quick'] else ''}. Table: convergence.md.")
    md.append(f"<a id=\"convergence-audit\"></a>\n\n## Convergence audit\n\n{intro}\n")
    h.append(f"<h2 id='convergence-audit'>Convergence audit</h2><p>{html.escape(intro)} "
             "<a href='convergence.md'>convergence.md</a></p>")
    failing = [r for r in conv_rows if not r["pass"]]
    for r in failing:
        md.append(f"- **FAIL** {r['case']} {r['integrator']}: observed {fmt(r['observed_order'])}, "
                  f"declared {r['declared_order']} ({r['note']})")
        h.append(f"<p class='fail'>FAIL {html.escape(r['case'])} {html.escape(r['integrator'])}: "
                 f"observed {fmt(r['observed_order'])}, declared {r['declared_order']}</p>")
    for name, path in conv_plots:
        md.append(f"![convergence {name}]({rel(path)})\n")
        h.append(f"<h4>{html.escape(name)}</h4><img src='{rel(path)}' alt='convergence {name}'>")

    a = summary["audits"]["energy"]
    intro = (f"Conservative cases: relative drift of the total energy; dissipative cases: budget "
             f"residual relative to the largest term; {a['rows']} rows, {a['failed']} failed"
             f"{' (quick mode)' if a['quick'] else ''}. Table: energy.md.")
    md.append(f"<a id=\"energy-audit\"></a>\n\n## Energy audit\n\n{intro}\n")
    h.append(f"<h2 id='energy-audit'>Energy audit</h2><p>{html.escape(intro)} "
             "<a href='energy.md'>energy.md</a></p>")
    if energy_rows:
        h.append("<table><tr><th>case</th><th>integrator</th><th>kind</th><th>value</th>"
                 "<th>result</th><th>note</th></tr>")
        md.append("| case | integrator | kind | value | result |\n|---|---|---|---|---|")
        for r in energy_rows:
            kind = "drift" if r["conservative"] else "budget"
            md.append(f"| {r['case']} | {r['integrator']} | {kind} | {fmt(r['value'])} | "
                      f"{status(r['pass'])} |")
            h.append(f"<tr><td>{html.escape(r['case'])}</td><td>{html.escape(r['integrator'])}"
                     f"</td><td>{kind}</td><td>{fmt(r['value'])}</td><td class="
                     f"'{'pass' if r['pass'] else 'fail'}'>{'pass' if r['pass'] else 'FAIL'}</td>"
                     f"<td>{html.escape(r['note'])}</td></tr>")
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

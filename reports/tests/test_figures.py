"""The report's figure rules (reports/make_report.py), on synthetic suite data.

Run: /usr/bin/python3 -m pytest reports/tests (Debian's matplotlib, numpy and Pillow).
Each test draws a figure through make_report's own helpers and checks what a reader gets: the
PNG's resolution, no offset or exponent text on any axis, an SI prefix in the axis label, no text
below 9 pt, one error unit per convergence axis with the expected slope drawn, the energy audit's
threshold drawn, and budget channels only where the case has them.
"""

import csv
import os
import sys

import matplotlib
import matplotlib.text
import numpy as np
import pytest
from PIL import Image

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import make_report as mr  # noqa: E402

FIELDS = ["state", "D", "sigma_n_Pa", "sigma_s_Pa", "normal_force_N", "energy_J", "A_i_m2",
          "A_o_m2", "delta_n_m", "delta_s_m", "strain_n", "strain_s", "rotation_rad"]


@pytest.fixture
def figures(monkeypatch):
    """The figures make_report saves, kept open (its plt.close is recorded instead) so that the
    test can inspect them as they were drawn."""
    kept, close = [], mr.plt.close
    monkeypatch.setattr(mr.plt, "close", lambda fig=None: kept.append(fig))
    yield kept
    for fig in kept:
        close(fig)


def write_series(path, prescribed=True, friction=False):
    """A probe CSV like qusi's: two bonded pairs loaded to 2 MPa with energies of a few GJ."""
    t = np.linspace(0.0, 20.0, 201)
    ramp = t / t[-1]
    cols = {"t_s": t, "kinetic_J": 1e6 * ramp, "bond_J": 3.2e9 * ramp ** 2,
            "collision_J": np.zeros_like(t)}
    cols["total_J"] = cols["kinetic_J"] + cols["bond_J"] + cols["collision_J"]
    cols["prescribed_work_J"] = cols["total_J"] if prescribed else np.zeros_like(t)
    cols["friction_loss_J"] = 1e7 * ramp if friction else np.zeros_like(t)
    cols["viscous_loss_J"] = np.zeros_like(t)
    cols["damage_loss_J"] = np.zeros_like(t)
    cols["residual_J"] = 1e-3 * np.sin(t)
    for name in ("ang_momentum_change_kg_m2_s", "max_free_speed_m_s", "missed_contacts"):
        cols[name] = np.zeros_like(t)
    for k, pair in enumerate(("0-1", "1-2")):
        values = {"state": np.ones_like(t), "D": np.ones_like(t),
                  "sigma_n_Pa": 2e6 * ramp * (1 + 0.1 * k), "sigma_s_Pa": 1e3 * ramp,
                  "normal_force_N": 2e9 * ramp, "energy_J": 1.6e9 * ramp ** 2,
                  "A_i_m2": np.zeros_like(t), "A_o_m2": np.zeros_like(t),
                  "delta_n_m": -2.0 * ramp, "delta_s_m": np.zeros_like(t),
                  "strain_n": -2.5e-3 * ramp, "strain_s": np.zeros_like(t),
                  "rotation_rad": np.zeros_like(t)}
        for f in FIELDS:
            cols[f"{pair}.{f}"] = values[f]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(cols))
        w.writerows(np.column_stack(list(cols.values())).tolist())


def case_figure(tmp_path, name="case-a", **kw):
    write_series(tmp_path / f"{name}.csv", **kw)
    case = {"name": name, "section": "II-0", "description": "synthetic", "csv": f"{name}.csv",
            "events": [{"t_s": 10.0}]}
    return mr.plot_case(case, str(tmp_path), str(tmp_path))


def conv_row(case, integrator, unit, order, adaptive=False):
    x = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6] if adaptive else [0.4, 0.2, 0.1, 0.05]
    slope = 1 if adaptive else order
    return {"case": case, "integrator": integrator, "error_unit": unit, "adaptive": adaptive,
            "kind": "tolerance" if adaptive else "order", "expected_order": order,
            "declared_order": order, "observed_order": float(slope), "limit": slope - 0.2,
            "limit_high": 1.3 if adaptive else None, "pass": True, "tested": True,
            "dts": [] if adaptive else x, "tolerances": x if adaptive else [],
            "errors": [3e-3 * v ** slope for v in x], "floors": [1e-12] * len(x),
            "fitted": [1, 2, 3], "reference": "closed form", "reason": "", "note": ""}


def energy_row(case, integrator, order):
    dts = [0.4, 0.2, 0.1, 0.05, 0.025]
    return {"case": case, "integrator": integrator, "kind": "drift", "dts": dts,
            "values": [0.5 * d ** order for d in dts], "fitted": [2, 3, 4],
            "level_status": ["pre-asymptotic", "tested (against the fit)", "tested", "tested",
                             "tested"], "limit": order - 0.2, "pass": True, "tested": True}


def all_text(fig):
    return [t for t in fig.findobj(matplotlib.text.Text) if t.get_visible() and t.get_text()]


def check_common(fig, path):
    """The rules every report figure keeps."""
    dpi = Image.open(path).info.get("dpi")
    assert dpi is not None and min(dpi) >= 149.5, f"{path}: {dpi} dpi"
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            text = axis.get_offset_text().get_text()
            assert text == "", f"{path}: offset text {text!r} on {axis.get_label_text()!r}"
    small = [(t.get_text(), t.get_fontsize()) for t in all_text(fig) if t.get_fontsize() < 9]
    assert not small, f"{path}: text below 9 pt: {small[:5]}"


@pytest.mark.parametrize("magnitude, exponent, prefix", [
    (3.2e9, 9, "G"), (999.0, 0, ""), (1000.0, 3, "k"), (2.0e6, 6, "M"), (4e-3, -3, "m"),
    (2.5e-7, -9, "n"), (7e-5, -6, "µ"), (0.0, 0, "")])
def test_si_prefix(magnitude, exponent, prefix):
    assert mr.si_prefix(magnitude) == (exponent, prefix)


def test_finish_figure_writes_the_prefix_into_the_label(figures):
    fig, ax = mr.plt.subplots()
    ax.plot([0.0, 1.0], [0.0, 3.2e9])
    mr.si_units(ax, "y", "energy", "J")
    ax.plot([0.0, 1.0], [0.0, 1.0])
    mr.finish_figure(fig)
    fig.canvas.draw()
    assert ax.get_ylabel() == "energy (GJ)"
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    assert "3" in labels and all(len(s) <= 4 for s in labels), labels
    assert ax.yaxis.get_offset_text().get_text() == ""
    mr.plt.close(fig)


def test_case_figure(tmp_path, figures):
    path = case_figure(tmp_path)
    img = Image.open(path)
    fig = figures[-1]
    w, h = fig.get_size_inches()
    assert img.size == (round(w * mr.DPI), round(h * mr.DPI))
    check_common(fig, path)
    labels = {ax.get_ylabel() for ax in fig.axes}
    assert {"energy (GJ)", "stress (MPa)", "force (GN)"} <= labels, labels
    assert "strain (10⁻³)" in {ax.get_xlabel() for ax in fig.axes}


def legend_texts(fig):
    return {t.get_text() for ax in fig.axes if ax.get_legend()
            for t in ax.get_legend().get_texts()}


def test_budget_channels_only_where_the_case_has_them(tmp_path, figures):
    case_figure(tmp_path, "none", prescribed=False, friction=False)
    without = legend_texts(figures[-1])
    case_figure(tmp_path, "both", prescribed=True, friction=True)
    with_both = legend_texts(figures[-1])
    assert "work by prescribed elements" not in without
    assert not any("friction" in t or "viscous" in t or "damage" in t for t in without)
    assert {"work by prescribed elements", "friction loss"} <= with_both
    assert not any("viscous" in t or "damage" in t for t in with_both)


def test_convergence_one_unit_per_axis_with_the_expected_slope(tmp_path, figures):
    rows = [conv_row("c", "lie-rk4", "m", 4), conv_row("c", "ab2", "m", 2),
            conv_row("c", "odeint-dopri5", "m", 5, adaptive=True),
            conv_row("c", "text-euler", "m/s", 1)]
    plots = mr.plot_convergence(rows, str(tmp_path))
    assert len(plots) == 2  # one figure per error unit
    for (_, path), fig in zip(plots, figures[-2:]):
        check_common(fig, path)
        units = {ax.get_ylabel() for ax in fig.axes}
        assert len(units) == 1, units
    texts = legend_texts(figures[-2]) | legend_texts(figures[-1])
    for want in ("slope 4 (expected order)", "slope 2 (expected order)",
                 "slope 1 (expected against rtol)", "slope 1 (expected order)"):
        assert want in texts, texts


def test_convergence_panels_stay_small(tmp_path, figures):
    rows = [conv_row("c", f"arkode-erk:ARKODE_T{k:02d}", "m", 2 + k % 5) for k in range(15)]
    mr.plot_convergence(rows, str(tmp_path))
    fig = figures[-1]
    for ax in fig.axes:
        lines = [t for t in ax.get_legend().get_texts() if not t.get_text().startswith("slope")]
        assert len(lines) <= 6  # legible: a legend of at most six steppers a panel


def test_energy_levels_draw_the_threshold(tmp_path, figures):
    rows = [energy_row(f"case-{k}", s, p) for k in range(7) for s, p in
            (("lie-rk4", 4), ("ab2", 2))]
    plots = mr.plot_energy_levels(rows, "drift", str(tmp_path))
    assert len(plots) == 2  # seven cases over pages of six
    for (_, path), fig in zip(plots, figures[-2:]):
        check_common(fig, path)
        for ax in fig.axes:
            if not ax.get_visible() or not ax.lines:
                continue
            flat = [ln for ln in ax.lines if np.allclose(ln.get_ydata(), mr.ENERGY_IN_RANGE_MAX)]
            assert flat, f"{path}: no line at the top of the tested range in {ax.get_title()}"


def test_work_precision_and_boundedness(tmp_path, figures):
    entries = [{"case": f"c{k}", "integrator": name, "error_unit": "m", "points": [
        {"rtol": 10.0 ** -j, "rhs_evaluations": 100 * j, "error": 10.0 ** -j} for j in
        range(2, 8)]} for k in range(3) for name in ("odeint-dopri5", "arkode-erk-adaptive")]
    (_, path), = mr.plot_work_precision(entries, str(tmp_path))
    check_common(figures[-1], path)
    rows = [{"case": "b", "integrator": name, "kind": "boundedness", "classification": cls,
             "checkpoint_periods": [50, 100, 200], "checkpoint_drift": drift, "limit": 1.25,
             "pass": True, "tested": True} for name, cls, drift in
            (("lie-verlet", "bounded", [2e-3, 2e-3, 2e-3]),
             ("lie-rk4", "secular", [1e-3, 2e-3, 4e-3]))]
    (_, path), = mr.plot_boundedness(rows, str(tmp_path))
    check_common(figures[-1], path)

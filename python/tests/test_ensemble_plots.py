"""The ensemble plots (qusi.ensemble, python -m qusi ensemble-plots) on fake ensembles: a summary
written here in the layout qusi ensemble writes (docs/ensembles.md) and member files with the arch
diagnostics' datasets made with h5py, so that the plots are tested before a case writes them."""

import json
import math
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

from qusi import ensemble

HERE = os.path.dirname(__file__)
PYTHON_DIR = os.path.abspath(os.path.join(HERE, ".."))

KEY = "bond.tensile_strength_Pa"


def fake_member(path, flux_m2_s, t_end_s=2 * 86400.0):
    t = np.linspace(0.0, t_end_s, 49)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "qusi-run"
        g = f.create_group("diagnostics/arch")
        g["time"] = t
        g["area_flux_m2_s"] = np.full_like(t, flux_m2_s)
        g["cumulative_area_m2"] = flux_m2_s * t
        g["arch_position_m"] = np.where(t > 86400.0, 3.0e4, np.nan)
        g["mean_stress_Pa"] = np.full_like(t, 1.0e4)
        g["max_stress_Pa"] = np.full_like(t, 5.0e4)


def fake_ensemble(folder, with_diagnostics=True):
    """Two strengths x two seeds; member 3 failed. Member k's flux is (k + 1) x 100 m2/s."""
    rows = []
    for k in range(4):
        strength = [-1.0e5, -3.0e5][k // 2]
        seed = [1, 2][k % 2]
        out = f"members/{k:03d}/run.h5"
        failed = k == 3
        diagnostics = {}
        if with_diagnostics and not failed:
            os.makedirs(os.path.join(folder, f"members/{k:03d}"), exist_ok=True)
            fake_member(os.path.join(folder, out), (k + 1) * 100.0)
            formed = k != 1
            diagnostics = {
                "arch_formed": 1.0 if formed else 0.0,
                "arch_formation_time_s": 86400.0 * (1 + k) if formed else None,
                "arch_position_m": 3.0e4 + 1.0e3 * k if formed else None,
                "mean_area_flux_m2_s": (k + 1) * 100.0,
                "max_stress_Pa": 5.0e4,
                "failed_bond_fraction": 0.1,
            }
        rows.append({"index": k, "parameters": {KEY: strength}, "seed": seed,
                     "output": None if failed else out, "log": f"members/{k:03d}/log.txt",
                     "diagnostics": diagnostics, "wall_s": 1.0, "steps": 100,
                     "exit_status": 3 if failed else 0,
                     "error": "NaN in element 4" if failed else None, "rank": k % 2})
    summary = {"format": "qusi-ensemble-summary", "format_version": 1, "name": "fake",
               "description": "", "spec": {"file": "fake.toml", "case": "case.toml",
                                           "combine": "product", "set": {},
                                           "vary": [{"key": KEY, "values": [-1.0e5, -3.0e5]}],
                                           "mesh": {"spec": "mesh.toml", "seeds": [1, 2]}},
               "code_version": "test", "ranks": 2, "members": 4, "failed": 1, "wall_s": 4.0,
               "rows": rows}
    with open(os.path.join(folder, "ensemble.json"), "w", encoding="utf-8") as f:
        json.dump(summary, f)
    return summary


def every_text(fig):
    out = []
    for ax in fig.axes:
        out += [ax.title, ax.xaxis.label, ax.yaxis.label] + ax.texts
        out += ax.get_xticklabels() + ax.get_yticklabels()
    return out + fig.texts


def test_area_flux_is_every_member_in_km2_per_day_against_days(tmp_path):
    summary = fake_ensemble(str(tmp_path))
    plt = ensemble._style()
    fig = ensemble.figure_area_flux(plt, str(tmp_path), summary)
    ax = fig.axes[0]
    lines = ax.get_lines()
    assert len(lines) == 3  # members 0, 1, 2; member 3 failed and has no file
    for k, line in enumerate(lines):
        assert line.get_label() == f"member {k}"
        assert np.allclose(line.get_ydata(), (k + 1) * 100.0 * 86400.0 / 1e6)  # km2 per day
        assert math.isclose(line.get_xdata()[-1], 2.0)  # days
    assert "km²" in ax.yaxis.label.get_text() and "(d)" in ax.xaxis.label.get_text()
    assert min(t.get_fontsize() for t in every_text(fig) if t.get_text()) >= 9
    plt.close(fig)


def test_arch_against_the_varied_key_shows_only_formed_arches(tmp_path):
    summary = fake_ensemble(str(tmp_path))
    plt = ensemble._style()
    fig = ensemble.figure_arch_vs_parameters(plt, summary)
    time_ax, position_ax = fig.axes[0], fig.axes[1]
    (points,) = time_ax.get_lines()
    # Members 0 and 2 formed an arch (1 did not, 3 failed), at 1 and 3 days; x in kPa.
    assert sorted(points.get_ydata()) == pytest.approx([86.4, 259.2])  # ks
    assert sorted(points.get_xdata()) == pytest.approx([-300.0, -100.0])
    assert "kPa" in time_ax.xaxis.label.get_text()
    assert "ks" in time_ax.yaxis.label.get_text()
    assert "1 without an arch" in time_ax.title.get_text()
    assert "km" in position_ax.yaxis.label.get_text()
    assert min(t.get_fontsize() for t in every_text(fig) if t.get_text()) >= 9
    plt.close(fig)


def test_seed_spread_groups_members_by_parameter_combination(tmp_path):
    summary = fake_ensemble(str(tmp_path))
    plt = ensemble._style()
    fig = ensemble.figure_seed_spread(plt, summary)
    flux_ax = fig.axes[2]
    labels = [t.get_text() for t in flux_ax.get_xticklabels()]
    assert labels == ["tensile_strength_Pa = -100000.0", "tensile_strength_Pa = -300000.0"]
    dots = [line for line in flux_ax.get_lines() if line.get_marker() == "o"]
    # Combination 0: seeds 1, 2 (members 0, 1); combination 1: member 2 (member 3 failed).
    assert [len(d.get_ydata()) for d in dots] == [2, 1]
    plt.close(fig)


def test_without_diagnostics_the_plots_say_so(tmp_path):
    fake_ensemble(str(tmp_path), with_diagnostics=False)
    paths = ensemble.make_plots(str(tmp_path))
    assert [os.path.basename(p) for p in paths] == ["area-flux.png", "arch-vs-parameters.png",
                                                     "seed-spread.png"]
    summary = ensemble.load_summary(str(tmp_path))
    plt = ensemble._style()
    fig = ensemble.figure_area_flux(plt, str(tmp_path), summary)
    said = " ".join(t.get_text().replace("\n", " ") for t in fig.axes[0].texts)
    assert "no member has an ice area flux" in said
    plt.close(fig)
    fig = ensemble.figure_arch_vs_parameters(plt, summary)
    said = " ".join(t.get_text().replace("\n", " ") for t in fig.axes[0].texts)
    assert "no member has arch diagnostics" in said
    plt.close(fig)


def test_the_command_writes_150_dpi_pictures_and_refuses_a_folder_without_a_summary(tmp_path):
    fake_ensemble(str(tmp_path))
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR, MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, "-m", "qusi", "ensemble-plots", str(tmp_path)],
                          capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    from PIL import Image

    for name in ("area-flux.png", "arch-vs-parameters.png", "seed-spread.png"):
        with Image.open(tmp_path / "plots" / name) as im:
            assert round(im.info["dpi"][0]) == 150
    assert not list((tmp_path / "plots").glob(".*tmp*"))
    empty = tmp_path / "empty"
    empty.mkdir()
    bad = subprocess.run([sys.executable, "-m", "qusi", "ensemble-plots", str(empty)],
                         capture_output=True, text=True, env=env)
    assert bad.returncode == 2
    assert "ensemble.json" in bad.stderr and "allowed" in bad.stderr
    assert not (empty / "plots").exists()

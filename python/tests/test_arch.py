"""qusi.arch: the ice-arch pictures and summary (docs/arch-diagnostics.md), on a run whose
answer is known: floes crossing the equator southwards at 1 m/s with no force acting (no drag,
no Coriolis) behind a pack at rest. The C++ test (tests/unit/test_arch_diagnostics.cpp) checks
the numbers; here the pictures and the summary must say the same."""

import os
import subprocess

import h5py
import numpy as np
import pytest

from conftest import PYTHON_DIR, qusi_binary, run_case

CASE = os.path.join(os.path.dirname(PYTHON_DIR), "tests", "data", "arch", "arch-kinematics.toml")


@pytest.fixture(scope="module")
def arch_file(work):
    return run_case(CASE, work / "arch.h5")


def test_report_draws_every_picture_and_the_summary_says_what_the_file_says(arch_file, work):
    from qusi import arch

    out = work / "arch-report"
    written = arch.report(arch_file, str(out), shoreline=None, max_frames=5)
    names = {os.path.basename(p) for p in written}
    assert {"arch-flux.png", "arch-position.png", "arch-speed.gif", "arch.md"} <= names
    assert sum(n.startswith("arch-damage-") for n in names) == 4
    assert sum(n.startswith("arch-speed-") and n.endswith(".png") for n in names) == 4
    for p in written:
        assert os.path.getsize(p) > 0, p
    with h5py.File(arch_file, "r") as f:
        g = f["diagnostics/arch"]
        formed = int(g.attrs["arch_formed"])
        t_a = float(g.attrs["arch_formation_time_s"])
        total = float(g.attrs["total_area_m2"])
    assert formed == 1
    md = (out / "arch.md").read_text()
    assert f"arch formed at {t_a / 86400:.2f} d" in md
    assert f"| net area through the section | {total / 1e6:.0f} km² |" in md


def test_read_separates_the_series_from_the_summary(arch_file):
    import qusi
    from qusi import arch

    with qusi.open(arch_file) as run:
        d = arch.read(run)
        assert d["arch_position_m"].shape == (run.n_frames,)
        assert d["arch_edge_m"].shape == (run.n_frames, 3)
        assert d["failed_bond_fraction"].shape == (run.n_frames, run.n_elements)
        assert d["final"]["arch_position_m"] == d["arch_position_m"][-1]


def test_cli_refuses_a_run_without_arch_diagnostics(work):
    plain = run_case(os.path.join(os.path.dirname(PYTHON_DIR), "cases", "sheet-wind.toml"),
                     work / "plain.h5", "--t-end", "10")
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR)
    done = subprocess.run(["/usr/bin/python3", "-m", "qusi", "arch", plain, "--out",
                           str(work / "none")], capture_output=True, text=True, env=env)
    assert done.returncode == 2
    assert "no /diagnostics/arch group" in done.stderr
    assert "qusi diagnose" in done.stderr
    assert not os.path.exists(work / "none")


def test_diagnose_writes_the_group_into_an_existing_run(arch_file, work):
    copy = work / "arch-copy.h5"
    with open(arch_file, "rb") as src, open(copy, "wb") as dst:
        dst.write(src.read())
    with h5py.File(copy, "a") as f:
        del f["diagnostics"]
    done = subprocess.run([qusi_binary(), "diagnose", CASE, str(copy)], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    assert "arch_formed = 1" in done.stdout
    with h5py.File(copy, "r") as a, h5py.File(arch_file, "r") as b:
        for k in ("cumulative_area_m2", "arch_position_m", "arch_edge_m"):
            assert np.array_equal(a["diagnostics/arch"][k][()], b["diagnostics/arch"][k][()],
                                  equal_nan=True), k


def test_a_field_without_values_is_named_once_in_the_legend(arch_file):
    # The floes are unbonded, so "damage" has no value anywhere: one "no bonds" entry, whatever
    # the number of motion kinds listed before it (it was once appended per kind).
    import matplotlib

    matplotlib.use("Agg")
    import qusi
    import qusi.plot

    with qusi.open(arch_file) as run:
        ax = qusi.plot.snapshot(run, color="damage")
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels.count("no bonds") == 1, labels

"""qusi.plot and the plot command line (python -m qusi plot, qusi plot)."""

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import qusi
import qusi.geometry
import qusi.plot

from conftest import PYTHON_DIR


@pytest.mark.parametrize("color", list(qusi.plot.FIELDS))
def test_snapshot_of_every_field(sheet_file, tmp_path, color):
    out = tmp_path / f"snap-{color}.png"
    with qusi.open(sheet_file) as run:
        qusi.plot.snapshot(run, time=60.0, color=color, out=out, figsize=(6.0, 5.0), dpi=150)
    with Image.open(out) as im:
        assert im.size == (900, 750)
        colours = im.convert("RGB").getcolors(maxcolors=1 << 20)
        assert len(colours) > 20  # polygons, a colour bar and text, not a blank page


def test_snapshot_time_outside_the_run(sheet_file):
    with qusi.open(sheet_file) as run:
        with pytest.raises(ValueError, match="outside.*0 to 120 s"):
            qusi.plot.snapshot(run, time=500.0)
        with pytest.raises(ValueError, match="allowed speed, spin, damage"):
            qusi.plot.snapshot(run, color="colour")


def test_damage_counts_the_failed_bonds(tension_file):
    """Both bonds of the row fail (two events): at the end every element has lost all of its
    bonds (damage 1); in the first frame none (damage 0)."""
    with qusi.open(tension_file) as run:
        assert run.events.sizes["event"] == 2
        field = qusi.plot.FIELDS["damage"]
        assert np.array_equal(field.values(run, 0), [0.0, 0.0, 0.0])
        assert np.array_equal(field.values(run, -1), [1.0, 1.0, 1.0])
        # Halfway through, before the failure at 17.3 s, the bonds are intact.
        assert np.array_equal(field.values(run, run.frame_index(10.0)), [0.0, 0.0, 0.0])


def test_stress_is_the_mean_of_the_element_contacts(sheet_file):
    with qusi.open(sheet_file) as run:
        c = run.contacts_at(1)
        pair, s = c["pair"].values, c["sigma_n"].values
        mean = qusi.plot.FIELDS["stress"].values(run, 1)
        for e in (0, 17, 500):
            mine = (pair[:, 0] == e) | (pair[:, 1] == e)
            assert mean[e] == pytest.approx(s[mine].mean(), rel=1e-14)


def test_animate_gif(sheet_file, tmp_path):
    out = tmp_path / "run.gif"
    with qusi.open(sheet_file) as run:
        qusi.plot.animate(run, out=out, color="speed", fps=4, figsize=(4.0, 3.2), dpi=100)
        frames = run.n_frames
    with Image.open(out) as im:
        assert im.size == (400, 320)
        assert im.n_frames == frames


def test_animate_mp4(sheet_file, tmp_path):
    out = tmp_path / "run.mp4"
    with qusi.open(sheet_file) as run:
        qusi.plot.animate(run, out=out, color="damage", fps=4, figsize=(4.0, 3.2), dpi=100)
    assert out.stat().st_size > 1000
    probe = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames",
                            "-show_entries", "stream=width,height,nb_read_frames", "-of", "csv=p=0",
                            str(out)], capture_output=True, text=True, check=True)
    assert probe.stdout.strip() == "400,320,3"


def test_animate_refuses_an_unknown_extension(sheet_file, tmp_path):
    with qusi.open(sheet_file) as run:
        with pytest.raises(ValueError, match=r"run.avi.*\.gif, \.mp4"):
            qusi.plot.animate(run, out=tmp_path / "run.avi")
    assert not (tmp_path / "run.avi").exists()


def test_animation_frames_keep_the_ends():
    class R:
        n_frames = 101

    assert qusi.plot.animation_frames(R(), 30)[0] == 0
    assert qusi.plot.animation_frames(R(), 30)[-1] == 100
    assert len(qusi.plot.animation_frames(R(), 30)) == 30
    assert qusi.plot.animation_frames(R(), None) == list(range(101))


# -- command line -------------------------------------------------------------------------------

def _python_cli(*args):
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR)
    return subprocess.run(["/usr/bin/python3", "-m", "qusi", "plot", *args], capture_output=True,
                          text=True, env=env)


def _qusi_cli(qusi_bin, *args):
    return subprocess.run([qusi_bin, "plot", *args], capture_output=True, text=True)


@pytest.fixture(params=["python", "qusi"])
def cli(request, qusi_bin):
    """Both entry points: python -m qusi plot, and the C++ qusi plot that runs it."""
    if request.param == "python":
        return _python_cli
    return lambda *a: _qusi_cli(qusi_bin, *a)


def test_cli_writes_snapshots_and_animation(cli, sheet_file, tmp_path):
    out = tmp_path / "plots"
    done = cli(sheet_file, "--out", str(out), "--times", "0,120", "--color", "stress",
               "--animate", "gif", "--fps", "5", "--dpi", "150")
    assert done.returncode == 0, done.stderr
    assert sorted(os.listdir(out)) == ["animation.gif", "snapshot-0s.png", "snapshot-120s.png"]
    for name in ("snapshot-0s.png", "snapshot-120s.png"):
        with Image.open(out / name) as im:
            assert im.size == (1125, 900)  # 7.5 x 6 in at 150 dpi
    with Image.open(out / "animation.gif") as im:
        assert im.n_frames == 3


@pytest.mark.parametrize("args, message", [
    (["{missing}"], "missing.h5: no such file"),
    (["{text}"], "case.toml: not an HDF5 file"),
    (["{run}", "--color", "colour"], "--color: invalid choice: 'colour' (choose from 'speed'"),
    (["{run}", "--times", "0,500"], "--times: 500 s is outside the run"),
    (["{run}", "--times", "0,x"], "--times: 'x' is not a number; allowed: comma-separated"),
    (["{run}", "--animate", "avi"], "--animate: invalid choice: 'avi' (choose from 'gif', 'mp4',"),
    (["{run}", "--fps", "0"], "--fps 0: allowed a number > 0"),
])
def test_cli_bad_input(cli, sheet_file, tmp_path, args, message):
    text = tmp_path / "case.toml"
    text.write_text("[case]\n")
    names = {"missing": str(tmp_path / "missing.h5"), "text": str(text), "run": sheet_file}
    out = tmp_path / "never"
    done = cli(*[a.format(**names) for a in args], "--out", str(out))
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert message in done.stderr
    assert not out.exists()


def test_cli_help_lists_the_fields(cli):
    done = cli("--help")
    assert done.returncode == 0
    for name in qusi.plot.FIELDS:
        assert name in done.stdout


def test_import_without_core_and_without_matplotlib():
    """import qusi loads neither matplotlib (qusi.plot is imported on first use) nor needs the
    compiled _core."""
    code = ("import sys, qusi; assert 'matplotlib' not in sys.modules; "
            "print(qusi.has_core, type(qusi.plot).__name__)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=PYTHON_DIR))
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[1] == "module"


def test_qusi_plot_takes_the_python_dir_from_the_environment(qusi_bin, tmp_path):
    """QUSI_PYTHON_DIR overrides the compiled-in source tree: an empty directory has no qusi
    package, so Python fails (exit 1) where the default one succeeds."""
    env = dict(os.environ, QUSI_PYTHON_DIR=str(tmp_path))
    env.pop("PYTHONPATH", None)  # qusi plot appends it after QUSI_PYTHON_DIR
    done = subprocess.run([qusi_bin, "plot", "--help"], capture_output=True, text=True, env=env)
    assert done.returncode == 1
    assert "No module named qusi" in done.stderr
    env["QUSI_PYTHON_DIR"] = PYTHON_DIR
    done = subprocess.run([qusi_bin, "plot", "--help"], capture_output=True, text=True, env=env)
    assert done.returncode == 0 and "--color" in done.stdout


# ---- watching a run while it is written ------------------------------------------------------

def test_watch_follows_a_live_run(qusi_bin, tmp_path):
    """A run that goes on for about 20 s (6000 model s at one thread, a frame every 60 s): watch
    draws its newest complete frame three times, each a later frame, while the file is live."""
    out = tmp_path / "live.h5"
    case = os.path.join(os.path.dirname(PYTHON_DIR), "cases", "sheet-wind.toml")
    writer = subprocess.Popen([qusi_bin, "run", case, "--out", str(out), "--quiet", "--threads",
                               "1", "--t-end", "6000"])
    try:
        seen = []
        picture = tmp_path / "latest.png"
        n = qusi.plot.watch(str(out), out=str(picture), interval_s=0.3, stale_s=60.0,
                            max_updates=3, dpi=60,
                            on_update=lambda run, k: seen.append((k, run.live)))
        assert writer.poll() is None, "the run ended before the watch did: make it longer"
    finally:
        writer.terminate()
        writer.wait()
    assert n == 3
    frames = [k for k, _ in seen]
    assert frames == sorted(set(frames)), frames  # each picture a later frame
    assert all(live for _, live in seen)
    assert Image.open(picture).format == "PNG"
    assert not [p for p in os.listdir(tmp_path) if "partial" in p]  # renamed into place


def test_watch_of_a_finished_run_draws_its_last_frame_once(sheet_file, tmp_path):
    seen = []
    n = qusi.plot.watch(sheet_file, out=str(tmp_path / "last.png"), interval_s=0.1,
                        on_update=lambda run, k: seen.append((k, run.live, run.n_frames)))
    assert n == 1
    (k, live, frames), = seen
    assert not live and k == frames - 1


def test_cli_watch_writes_latest_png(cli, sheet_file, tmp_path):
    done = cli(sheet_file, "--out", str(tmp_path / "w"), "--watch", "--interval", "0.1")
    assert done.returncode == 0, done.stderr
    assert Image.open(tmp_path / "w" / "latest.png").format == "PNG"
    bad = cli(sheet_file, "--out", str(tmp_path / "x"), "--watch", "--interval", "0")
    assert bad.returncode == 2 and "--interval" in bad.stderr
    assert not os.path.exists(tmp_path / "x")


# ---- GSHHG shorelines ------------------------------------------------------------------------

def _km_between(lon1, lat1, lon2, lat2):
    a = qusi.geometry.unit_from_lonlat(np.asarray(lon1), np.asarray(lat1))
    b = qusi.geometry.unit_from_lonlat(np.asarray(lon2), np.asarray(lat2))
    return 6371.0 * np.arccos(np.clip(a @ b, -1.0, 1.0))


def test_gshhg_shorelines_pass_through_the_strait_capes():
    """The Bering Strait's capes (their coordinates in cases/mesh/bering-strait.toml: Dezhnev
    169.7 W 66.08 N, Prince of Wales 168.1 W 65.62 N) lie on the high-resolution shoreline to
    within 3 km (the rounding of those coordinates to 0.01-0.02 deg is 1-2 km)."""
    from qusi import _core

    lines = _core.gshhg_shorelines(-171.0, -167.0, 65.0, 66.6, "h")
    assert lines and all(line.shape[1] == 2 for line in lines)
    pts = np.concatenate(lines)
    assert (pts[:, 0] >= -171.0).all() and (pts[:, 0] <= -167.0).all()
    assert (pts[:, 1] >= 65.0).all() and (pts[:, 1] <= 66.6).all()
    for lon, lat in ((-169.7, 66.08), (-168.1, 65.62)):
        assert _km_between(pts[:, 0], pts[:, 1], lon, lat).min() < 3.0
    with pytest.raises(ValueError, match="binned_GSHHS_x"):
        _core.gshhg_shorelines(-171.0, -167.0, 65.0, 66.6, "x")


def test_snapshot_draws_shorelines_in_the_local_projection(work, tmp_path):
    """A sheet off Cape Prince of Wales, its box across the Alaskan shore: the shorelines are
    drawn as lines in the same local km as the elements, and none is drawn without the option."""
    from conftest import run_case, sheet_variant

    case = sheet_variant(work, "strait", rows="16", cols="16", centre_lon_deg="-168.3",
                         centre_lat_deg="65.55", name='"sheet-strait"')
    run = qusi.open(run_case(case, tmp_path / "strait.h5", "--t-end", "60"))
    lines = qusi.plot.shorelines(run, "h")
    assert lines
    ax = qusi.plot.snapshot(run, color="speed", shoreline="h")
    drawn = [l for l in ax.get_lines() if l.get_color() == "black"]
    assert len(drawn) == len(lines)
    np.testing.assert_allclose(drawn[0].get_xydata(), lines[0])
    ax2 = qusi.plot.snapshot(run, color="speed")
    assert not ax2.get_lines()
    with pytest.raises(ValueError, match="allowed c, l, i, h, f"):
        qusi.plot.shorelines(run, "z")
    run.close()

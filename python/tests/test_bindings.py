"""Tests of qusi._core, the C++ model's Python bindings (docs/python-bindings.md).

The acceptance test builds cases/two-hexagons-oscillation.toml from Python data, the geometry of
its builder (cases/builders.cpp, hexagon-row) recomputed here in the same floating-point
operations, steps it, and compares every energy row with the file `qusi run` writes for the
case: bitwise (==), since the bindings run the same C++ code on the same numbers.

Run under ctest (python/CMakeLists.txt sets QUSI_BINARY and the paths), or by hand:
  PYTHONPATH=python:build/ci/python QUSI_BINARY=build/ci/app/qusi /usr/bin/python3 -m pytest python/tests
"""

import math
import os
import pathlib
import subprocess

import importlib

import h5py
import numpy as np
import pytest

# Imported, not taken from the package's attribute: a missing module fails here with the reason.
_core = importlib.import_module("qusi._core")

REPO = pathlib.Path(os.environ.get("QUSI_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
CASE = REPO / "cases" / "two-hexagons-oscillation.toml"

# The case's settings, as its file gives them (cases/two-hexagons-oscillation.toml).
CASE_PARAMS = {"time.dt_s": 0.25, "time.t_end_s": 120.0, "model.coriolis": False}
ENERGY_KEYS = ["kinetic_J", "bond_J", "collision_J", "total_J", "inputs_J", "losses_J",
               "damage_loss_J", "residual_J", "total_raw_J"]


def qusi_binary():
    path = os.environ.get("QUSI_BINARY")
    if not path:
        pytest.fail("QUSI_BINARY is not set: the path of the qusi program to compare with")
    if not os.access(path, os.X_OK):
        pytest.fail(f"QUSI_BINARY={path} is not an executable")
    return path


def hexagon_row(count=2, side_m=1000.0, gap_m=0.0, stagger_m=0.0):
    """The plane vertices (x east, y north, m) of the hexagon-row builder, by its own arithmetic
    (polygon_row in cases/builders.cpp), so that the doubles are the builder's."""
    s = side_m
    apothem = 0.5 * math.sqrt(3.0) * s
    pitch = 2.0 * apothem + gap_m
    x0 = 0.5 * ((count - 1) * pitch + 2.0 * apothem)

    def left(k):
        return k * pitch - x0

    def right(k):
        return left(k + 1) if gap_m == 0.0 else left(k) + 2.0 * apothem

    out = []
    for k in range(count):
        l, r = left(k), right(k)
        c, y0 = 0.5 * (l + r), k * stagger_m
        out.append(np.array([[r, y0 + 0.5 * s], [c, y0 + s], [l, y0 + 0.5 * s],
                             [l, y0 - 0.5 * s], [c, y0 - s], [r, y0 - 0.5 * s]]))
    return out


def two_hexagons(velocity=((0.0, 0.0), (0.01, 0.0)), **kw):
    """The two-hexagons-oscillation case from Python data: the builder's defaults (lon 0, lat 80,
    h 1 m, E 1e9 Pa, G = E / 2.6, density 900) and the case's [[elements.set]] velocity."""
    return _core.Simulation.from_elements(
        hexagon_row(), coords="local", origin_deg=(0.0, 80.0), thickness_m=1.0,
        youngs_modulus_Pa=1.0e9, shear_modulus_Pa=1.0e9 / 2.6, velocity_en_m_s=velocity,
        params=dict(CASE_PARAMS), name="two-hexagons-oscillation", **kw)


@pytest.fixture(scope="module")
def cpp_run(tmp_path_factory):
    """`qusi run` of the case file: its /energy rows and /frames."""
    out = tmp_path_factory.mktemp("cpp") / "two-hexagons.h5"
    subprocess.run([qusi_binary(), "run", str(CASE), "--out", str(out), "--quiet"], check=True)
    with h5py.File(out, "r") as f:
        energy = {k: f["energy"][k][:] for k in f["energy"].keys()}
        frames = {k: f["frames"][k][:] for k in ("step", "t_s", "y", "q_xyzw", "omega_rad_s")}
    return energy, frames


def same_energy(a, b):
    """Two energy() dicts equal bitwise, entry by entry."""
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], np.ndarray):
            assert np.array_equal(a[k], b[k]), k
        else:
            assert a[k] == b[k], (k, a[k], b[k])


def run_recording(sim, energy_steps, frame_steps):
    """Run sim to its t_end, recording energy() and the state at the given steps."""
    rows, states = {}, {}

    def record(s):
        if s.steps in energy_steps:
            rows[s.steps] = s.energy()
        if s.steps in frame_steps:
            states[s.steps] = (s.q, s.omega, s.channels_J)

    record(sim)
    sim.run(callback=record)
    return rows, states


def compare_with_cpp(sim, cpp_run):
    energy, frames = cpp_run
    steps = [int(s) for s in energy["step"]]
    rows, states = run_recording(sim, set(steps), set(int(s) for s in frames["step"]))
    assert sorted(rows) == steps
    assert sim.steps == steps[-1] == 480
    for r, step in enumerate(steps):
        e = rows[step]
        assert e["t_s"] == energy["t_s"][r], step
        for key in ENERGY_KEYS:
            assert e[key] == energy[key][r], (step, key, e[key], energy[key][r])
        # each channel (wind_work ... control_damping_loss, /energy/channels_J's columns)
        assert np.array_equal(e["channels_J"], energy["channels_J"][r]), step
    n = 2
    for r, step in enumerate(frames["step"]):
        q, omega, channels = states[int(step)]
        y = frames["y"][r]
        assert np.array_equal(q.ravel(), y[:4 * n]), step
        assert np.array_equal(omega.ravel(), y[4 * n:7 * n]), step
        assert np.array_equal(channels, y[7 * n:]), step
        assert np.array_equal(q, frames["q_xyzw"][r]), step
        assert np.array_equal(omega, frames["omega_rad_s"][r]), step
    return rows


# ---- the acceptance test -------------------------------------------------------------------------

def test_python_data_matches_qusi_run_bitwise(cpp_run):
    """Two hexagons built from numpy arrays, stepped by the bindings: every energy row (kinetic,
    bond, collision, total, the 9 channels, inputs, losses, damage, residual, raw total) and every
    saved state equal, bit for bit, to those of `qusi run cases/two-hexagons-oscillation.toml`."""
    sim = two_hexagons()
    assert sim.integrator == "text-euler"
    rows = compare_with_cpp(sim, cpp_run)
    # Not a trivial run: the pair oscillates, energy moving between kinetic and bond.
    bond = [rows[s]["bond_J"] for s in rows]
    assert max(bond) > 0.1 * rows[0]["kinetic_J"] > 0.0


def test_case_file_matches_qusi_run_bitwise(cpp_run):
    compare_with_cpp(_core.Simulation.from_case_file(str(CASE)), cpp_run)


def test_case_text_matches_case_file():
    a = _core.Simulation.from_case_file(str(CASE))
    b = _core.Simulation.from_case_text(CASE.read_text(), name="two.toml", base_dir=str(REPO))
    for _ in range(5):
        a.step()
        b.step()
    assert np.array_equal(a.q, b.q) and np.array_equal(a.omega, b.omega)
    same_energy(a.energy(), b.energy())


def test_velocity_setter_at_start_gives_the_case(cpp_run):
    """The pair built at rest, then given the case's velocity through the setter (the same
    omega_from_velocity as the case reader): the same run, bitwise, E(0) included."""
    sim = two_hexagons(velocity=None)
    assert sim.energy()["kinetic_J"] < 1e-12  # the bond's rounding at rest, half a kick of it
    sim.velocity_en_m_s = [[0.0, 0.0], [0.01, 0.0]]
    compare_with_cpp(sim, cpp_run)


# ---- the step callback ---------------------------------------------------------------------------

def test_callback_once_per_step_with_its_time():
    sim = two_hexagons()
    seen = []
    sim.run(t_end=5.0, callback=lambda s: seen.append((s.steps, s.t)))
    assert [k for k, _ in seen] == list(range(1, 21))
    assert all(t == k * 0.25 for k, t in seen)
    assert sim.steps == 20 and sim.t == 5.0
    every = []
    sim.run(t_end=10.0, callback=lambda s: every.append(s.steps), every=4)
    assert every == [24, 28, 32, 36, 40]


def test_run_cuts_the_last_step_onto_t_end():
    sim = two_hexagons()
    sim.run(t_end=1.1)
    assert sim.steps == 5 and sim.t == 1.1


def test_callback_exception_stops_the_run_and_propagates():
    class Stop(Exception):
        pass

    sim = two_hexagons()

    def boom(s):
        if s.steps == 3:
            raise Stop("at step 3")

    with pytest.raises(Stop, match="at step 3"):
        sim.run(callback=boom)
    assert sim.steps == 3 and sim.t == 0.75
    sim.step()  # the simulation goes on from there
    assert sim.steps == 4


def test_reentrant_run_is_refused():
    sim = two_hexagons()
    with pytest.raises(RuntimeError, match="inside its callback"):
        sim.run(callback=lambda s: s.step())


def test_setting_omega_to_itself_changes_nothing():
    a, b = two_hexagons(), two_hexagons()

    def same(s):
        s.omega = s.omega.copy()
        s.q = s.q.copy()

    a.run(t_end=10.0, callback=same)
    b.run(t_end=10.0)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.omega, b.omega)
    same_energy(a.energy(), b.energy())


def test_pair_put_to_rest_in_a_callback_follows_the_resting_pair():
    """At step 10 the oscillating pair is put back where it started, with zero velocities: from
    there it moves exactly as the pair built at rest moves from t = 0 (no forcing, so the time
    does not matter; the bond's rounding at rest, ~1e-14 J, makes that motion small, not zero)."""
    rest = two_hexagons(velocity=None)
    q0 = rest.q
    resting = [(rest.q, rest.omega)]
    rest.run(t_end=10.0, callback=lambda s: resting.append((s.q, s.omega)))

    sim = two_hexagons()
    after = []
    residual_before = []

    def to_rest(s):
        if s.steps == 10:
            assert s.omega.any()
            residual_before.append(s.energy()["residual_J"])
            s.q = q0
            s.omega = np.zeros((2, 3))
        if s.steps >= 10:
            after.append((s.q, s.omega))

    sim.run(t_end=10.0, callback=to_rest)
    assert len(after) == 31
    for k, ((q, omega), (q_rest, omega_rest)) in enumerate(zip(after, resting)):
        assert np.array_equal(q, q_rest), k
        assert np.array_equal(omega, omega_rest), k
    e = sim.energy()
    assert e["kinetic_J"] < 1e-12 and e["bond_J"] < 1e-12
    # What was taken out is booked as external work: the residual is the integration error it
    # was before (the pair's kinetic energy, 1.2e5 J, went out of it).
    assert e["external_J"] < -1e5
    assert abs(e["residual_J"] - residual_before[0]) <= 1e-9 * abs(e["external_J"])


# ---- state arrays and validation -----------------------------------------------------------------

def test_state_arrays():
    sim = two_hexagons()
    assert sim.q.shape == (2, 4) and sim.omega.shape == (2, 3)
    assert np.allclose(np.linalg.norm(sim.q, axis=1), 1.0, rtol=0, atol=1e-15)
    assert list(sim.free_elements) == [0, 1]
    ll = sim.lonlat_deg
    assert ll.shape == (2, 2) and ll[1, 0] > ll[0, 0] > -1.0  # element 1 east of element 0
    assert abs(ll[0, 1] - 80.0) < 1e-3
    v = sim.velocity_en_m_s
    assert np.allclose(v, [[0.0, 0.0], [0.01, 0.0]], rtol=0, atol=1e-15)
    el = sim.elements()
    assert el["kind"] == ["ice", "ice"] and el["motion"] == ["free", "free"]
    assert el["vertices_m"][0].shape == (6, 2)
    area = 1.5 * math.sqrt(3.0) * 1000.0 ** 2
    assert np.allclose(el["area_m2"], area, rtol=1e-6)
    assert np.allclose(el["mass_kg"], 900.0 * 1.0 * el["area_m2"], rtol=1e-12)
    b = sim.bonds()
    assert b["pairs"].tolist() == [[0, 1]] and b["durability"].tolist() == [1.0]
    c = sim.contacts()
    assert c["pairs"].tolist() == [[0, 1]] and c["bond"].tolist() == [True]
    sim.run(t_end=2.0)
    # The bond's stored energy is the budget's bond energy (both of the positions alone).
    bond_J = sim.energy()["bond_J"]
    assert bond_J > 0.0 and sim.contacts()["energy_J"].sum() == pytest.approx(bond_J, rel=1e-12)


@pytest.mark.parametrize("name, value, match", [
    ("q", np.zeros((2, 3)), r"^q: shape \(2, 3\), expected \(2, 4\)"),
    ("q", np.array([[0.0, 0.0, 0.0, 2.0], [0.0, 0.0, 0.0, 1.0]]), r"^q: row 0 has \|q\| = 2"),
    ("q", [[0.0, 0.0, 0.0, float("nan")], [0.0, 0.0, 0.0, 1.0]], r"^q: entry 3 .* finite"),
    ("omega", np.zeros((3, 3)), r"^omega: shape \(3, 3\), expected \(2, 3\)"),
    ("omega", [[0.0, 0.0, float("inf")], [0.0, 0.0, 0.0]], r"^omega: entry 2 .* finite"),
    ("omega", "fast", r"^omega: "),
    ("velocity_en_m_s", np.zeros(4), r"^velocity_en_m_s: shape \(4,\), expected \(2, 2\)"),
])
def test_bad_setters_raise_value_error_naming_the_argument(name, value, match):
    sim = two_hexagons()
    q, omega = sim.q, sim.omega
    with pytest.raises(ValueError, match=match):
        setattr(sim, name, value)
    assert np.array_equal(sim.q, q) and np.array_equal(sim.omega, omega)  # nothing changed


def test_input_errors_are_value_errors_with_the_message():
    with pytest.raises(ValueError, match="coriolis"):
        two_hexagons_params({"model.coriolisx": False})
    with pytest.raises(_core.InputError, match="stiffness limit"):
        two_hexagons_params({"time.dt_s": 10.0})
    with pytest.raises(ValueError, match="elements of this case come from the program"):
        two_hexagons_params({"elements.source": "lattice"})
    with pytest.raises(ValueError, match="cannot open case file"):
        _core.Simulation.from_case_file(str(REPO / "cases" / "no-such-case.toml"))
    with pytest.raises(ValueError, match="unknown|allowed"):
        _core.Simulation.from_case_file(str(CASE), integrator="no-such-stepper")
    with pytest.raises(ValueError, match=r"^kind\[1\]: 'rock' is not allowed"):
        _core.Simulation.from_elements(hexagon_row(), coords="local", origin_deg=(0.0, 80.0),
                                       kind=["ice", "rock"], params=dict(CASE_PARAMS))
    assert issubclass(_core.RunFault, RuntimeError)


def two_hexagons_params(extra):
    params = dict(CASE_PARAMS)
    params.update(extra)
    return _core.Simulation.from_elements(
        hexagon_row(), coords="local", origin_deg=(0.0, 80.0), params=params)


def test_lonlat_vertices_and_motion():
    """Vertices as lon/lat degrees; a coast element is fixed, a set motion is applied."""
    sq = [np.array([[-0.01, 79.99], [0.01, 79.99], [0.01, 80.01], [-0.01, 80.01]]),
          np.array([[0.05, 79.99], [0.07, 79.99], [0.07, 80.01], [0.05, 80.01]])]
    sim = _core.Simulation.from_elements(sq, kind=["ice", "coast"], velocity_en_m_s=None,
                                         params=dict(CASE_PARAMS))
    assert list(sim.free_elements) == [0]
    assert sim.elements()["motion"] == ["free", "fixed"]
    sim2 = _core.Simulation.from_elements(sq, motion=[None, "fixed"], params=dict(CASE_PARAMS))
    assert list(sim2.free_elements) == [0]
    assert sim2.params["time.dt_s"] == "0.25"


def test_run_fault_is_a_runtime_error_and_keeps_the_faulted_steps_whole_state():
    """An ice square moved (by the q setter) inside a coast square: the next step finds the
    containment and raises qusi::RunFault as _core.RunFault, a RuntimeError, with its message."""
    big = np.array([[-0.05, 79.95], [0.05, 79.95], [0.05, 80.05], [-0.05, 80.05]])
    small = np.array([[0.2, 79.99], [0.21, 79.99], [0.21, 80.01], [0.2, 80.01]])
    sim = _core.Simulation.from_elements([small, big], kind=["ice", "coast"], force_dt=True,
                                         params={"time.dt_s": 0.01, "time.t_end_s": 1.0})
    assert list(sim.free_elements) == [0]
    # Turn the small square about the polar axis onto the big one (p = local -> global, so a
    # global rotation r acts as r p).
    a = math.radians(-0.205) / 2
    x2, y2, z2, w2 = sim.q[0]
    x1, y1, z1, w1 = 0.0, 0.0, math.sin(a), math.cos(a)
    q = np.array([[w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                   w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2]])
    sim.q = q / np.linalg.norm(q)
    assert abs(sim.lonlat_deg[0, 0]) < 1e-3
    before = sim.q
    with pytest.raises(_core.RunFault, match="entirely inside the other") as err:
        sim.step()
    assert isinstance(err.value, RuntimeError)
    # Containment is found once the step's discrete part is done: the step counts, and the
    # state is that step's (the contacts' too), not the one before it.
    assert sim.steps == 1 and sim.t == 0.01
    assert not np.array_equal(sim.q, before)
    assert np.isfinite(sim.energy()["total_J"])

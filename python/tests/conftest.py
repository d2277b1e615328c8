"""Run files for the tests, made once per session by the qusi binary.

The binary is $QUSI_BINARY, or build/ci/app/qusi of this source tree. A missing binary is a
failure with instructions, not a skip: these tests are about what the binary writes.
"""

import os
import subprocess
import sys

import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PYTHON_DIR = os.path.join(REPO, "python")
sys.path.insert(0, PYTHON_DIR)


def qusi_binary():
    path = os.environ.get("QUSI_BINARY", os.path.join(REPO, "build", "ci", "app", "qusi"))
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        pytest.fail(f"the qusi binary {path} is missing: build it (cmake --preset ci && cmake "
                    "--build build/ci --target qusi) or set QUSI_BINARY to one", pytrace=False)
    return path


def run_case(case, out, *extra):
    cmd = [qusi_binary(), "run", case, "--out", str(out), "--overwrite", "--quiet",
           "--threads", "1", *extra]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr}", pytrace=False)
    return str(out)


@pytest.fixture(scope="session")
def qusi_bin():
    return qusi_binary()


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("qusi-py")


@pytest.fixture(scope="session")
def sheet_file(work):
    """The 32 x 32 bonded sheet under wind (1,024 hexagons, 1 km sides, 72 N 170 W), 120 s:
    frames at 0, 60, 120 s."""
    return run_case(os.path.join(REPO, "cases", "sheet-wind.toml"), work / "sheet.h5",
                    "--t-end", "120")


def sheet_variant(work, stem, **replace):
    """A copy of cases/sheet-wind.toml with some lines replaced (key = value at line start)."""
    with open(os.path.join(REPO, "cases", "sheet-wind.toml")) as f:
        lines = f.read().splitlines()
    out = []
    for line in lines:
        key = line.split("=")[0].strip()
        out.append(f"{key} = {replace[key]}" if key in replace and "=" in line else line)
    path = work / f"{stem}.toml"
    path.write_text("\n".join(out) + "\n")
    return str(path)


@pytest.fixture(scope="session")
def antimeridian_file(work):
    """An 8 x 8 sheet centred on the antimeridian at 72 N: elements on both sides of +-180."""
    case = sheet_variant(work, "antimeridian", rows="8", cols="8", centre_lon_deg="180.0",
                         name='"sheet-antimeridian"')
    return run_case(case, work / "antimeridian.h5", "--t-end", "120")


@pytest.fixture(scope="session")
def tension_file(work):
    """Three hexagons pulled apart until both bonds fail (abrupt), Part II 2.2.1."""
    return run_case(os.path.join(REPO, "cases", "idealised", "ii-2.2.1-tension-abrupt.toml"),
                    work / "tension.h5")

"""qusi: read QuSI-DEM run files into xarray, draw the floes, and drive the model from Python.

    import qusi
    run = qusi.open("sheet-wind.h5")
    run.frames.speed.isel(time=-1)
    qusi.plot.snapshot(run, color="speed", out="snap.png")

    sim = qusi.Simulation.from_case_file("cases/two-hexagons-oscillation.toml")
    sim.run(callback=lambda s: print(s.t, s.energy()["total_J"]))

``qusi.plot`` is imported on first use (it loads matplotlib). ``qusi._core`` is the compiled
pybind11 bindings to the C++ model (docs/python-bindings.md); the reader and the plots do not
need it, and ``qusi.has_core`` says whether it is there. It is built into ``<build>/python/qusi/``:
that folder is found through ``$QUSI_CORE_DIR``, any ``qusi/`` folder on ``sys.path``, or else the
repository's own ``build/release`` and ``build/ci`` folders (in that order).
"""

import importlib
import os as _os
import pathlib as _pathlib
import pkgutil as _pkgutil

from .run import NotARunFile, Run, open  # noqa: A004 - qusi.open is the package's entry point

__path__ = _pkgutil.extend_path(__path__, __name__)
if _os.environ.get("QUSI_CORE_DIR"):
    __path__.append(_os.environ["QUSI_CORE_DIR"])
else:
    _repo = _pathlib.Path(__file__).resolve().parents[2]
    for _preset in ("release", "ci"):
        _dir = _repo / "build" / _preset / "python" / "qusi"
        if any(_dir.glob("_core*.so")):
            __path__.append(str(_dir))
            break

try:
    from . import _core  # noqa: F401 - the pybind11 module, built separately
    from ._core import Simulation  # noqa: F401
    has_core = True
except ImportError:  # the bindings are not built: the reading and plotting parts still work
    _core = None
    has_core = False

__all__ = ["open", "Run", "NotARunFile", "plot", "has_core", "Simulation"]


def __getattr__(name):
    if name == "plot":
        return importlib.import_module(".plot", __name__)
    if name == "Simulation":
        raise ImportError("qusi.Simulation needs the compiled bindings qusi._core: build them "
                          "(cmake --build build/release --target qusi_python, "
                          "docs/python-bindings.md) or set QUSI_CORE_DIR to the folder holding them")
    raise AttributeError(f"module 'qusi' has no attribute {name!r}")

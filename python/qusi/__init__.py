"""qusi: read QuSI-DEM run files into xarray and draw the floes (docs/python.md).

    import qusi
    run = qusi.open("sheet-wind.h5")
    run.frames.speed.isel(time=-1)
    qusi.plot.snapshot(run, color="speed", out="snap.png")

``qusi.plot`` is imported on first use (it loads matplotlib). ``qusi._core``, the compiled
bindings to the C++ model, is optional: the reader and the plots do not need it, and
``qusi.has_core`` says whether it is there.
"""

import importlib

from .run import NotARunFile, Run, open  # noqa: A004 - qusi.open is the package's entry point

try:
    from . import _core  # noqa: F401 - the pybind11 module, built separately
    has_core = True
except ImportError:
    _core = None
    has_core = False

__all__ = ["open", "Run", "NotARunFile", "plot", "has_core"]


def __getattr__(name):
    if name == "plot":
        return importlib.import_module(".plot", __name__)
    raise AttributeError(f"module 'qusi' has no attribute {name!r}")

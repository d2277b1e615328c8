"""QuSI-DEM's Python package (minimal stand-in of the bindings branch; the package's own
__init__ replaces it). The compiled model, qusi._core, is built into <build>/python/qusi/:
the package path takes in every qusi/ folder on sys.path and $QUSI_CORE_DIR, so that
PYTHONPATH=<repo>/python:<build>/python finds it (docs/python-bindings.md)."""

import os as _os
import pkgutil as _pkgutil

__path__ = _pkgutil.extend_path(__path__, __name__)
if _os.environ.get("QUSI_CORE_DIR"):
    __path__.append(_os.environ["QUSI_CORE_DIR"])

try:
    from . import _core
    from ._core import Simulation
except ImportError:  # the bindings are not built: the reading and plotting parts still work
    _core = None

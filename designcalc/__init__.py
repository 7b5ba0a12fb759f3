"""designcalc: transient torsional dynamics of vehicle clutch dampers and drivelines.

The package is layered (imports point down):

* numerical core: :mod:`designcalc.damper`, :mod:`designcalc.excitation`,
  :mod:`designcalc.sdof`, :mod:`designcalc.solvers`, :mod:`designcalc.metrics`
  (never open files, print or plot);
* results: :mod:`designcalc.results`;
* edges: :mod:`designcalc.units` and :mod:`designcalc.casefile` (unit conversion and case files),
  :mod:`designcalc.io` (atomic output), :mod:`designcalc.cli` (command line).

Everything inside is SI: angles in rad, torques in N·m, inertias in kg·m², times in s.
"""

import hashlib as _hashlib
import os as _os
from importlib.metadata import PackageNotFoundError, version as _version
from pathlib import Path as _Path


def _numba_cache_dir() -> None:
    """Keep numba's on-disk cache per version of the package sources.

    numba invalidates a cached function only when *its own* file changes; a compiled solver that
    calls compiled helpers of another module would keep the old helpers after an update (seen:
    a fixed ``closed_form`` segment still gave NaN through the cached ``sdof_exact`` kernel). The
    cache therefore lives in ``$XDG_CACHE_HOME/designcalc/numba/<hash of the package's .py
    files>`` (``~/.cache`` by default), unless ``NUMBA_CACHE_DIR`` is set. Runs before any
    function is compiled; hashing ~130 files takes a few milliseconds.
    """
    if _os.environ.get("NUMBA_CACHE_DIR"):
        return
    h = _hashlib.sha256()
    root = _Path(__file__).resolve().parent
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    base = _Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache")
    path = str(base / "designcalc" / "numba" / h.hexdigest()[:16])
    try:
        _os.makedirs(path, exist_ok=True)
    except OSError:  # no writable cache home: numba's default (next to the sources)
        return
    _os.environ["NUMBA_CACHE_DIR"] = path
    import sys as _sys

    if "numba" in _sys.modules:  # numba already imported by the caller: its config was read
        _sys.modules["numba"].config.CACHE_DIR = path


_numba_cache_dir()

try:
    __version__ = _version("designcalc")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.1.0+src"

__all__ = ["__version__"]

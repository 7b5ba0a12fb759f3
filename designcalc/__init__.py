"""designcalc: transient torsional dynamics of vehicle clutch dampers and drivelines.

The public API is three functions (see ``docs/api.md``)::

    import designcalc
    case = designcalc.load_case("cases/krak2016-single.toml")
    result = designcalc.run(case)          # the case's analysis: a step response here
    result.metrics["t_ss_ni"]              # the metrics.json document
    result.to_dataframe()                  # the time series
    bundle = designcalc.run_all(case)      # everything the case's report shows, computed once

The package is layered, imports point down (``docs/architecture.md``; a test enforces it):
``elements`` and ``signals`` -> ``sdof`` -> ``chain``, ``runup``, ``sizing`` -> ``diagnosis`` (the
numerical core: never opens files, prints or plots) -> ``files`` (units, case files, measured
files, outputs) -> ``app`` (case -> result -> documents) -> ``sweep``, ``report`` -> ``cli``.

Everything inside is SI: angles in rad, torques in N·m, inertias in kg·m², times in s.
"""

import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path

from ._version import __version__


def _numba_cache_dir() -> None:
    """Keep numba's on-disk cache per version of the package sources.

    numba invalidates a cached function only when *its own* file changes; a compiled solver that
    calls compiled helpers of another module would keep the old helpers after an update (seen:
    a fixed ``closed_form`` segment still gave NaN through the cached ``sdof_exact`` kernel). The
    cache therefore lives in ``$XDG_CACHE_HOME/designcalc/numba/<hash of the package's .py
    files>`` (``~/.cache`` by default), unless ``NUMBA_CACHE_DIR`` is set. Runs before any
    function is compiled (this module is imported before any of its submodules); hashing ~130
    files takes a few milliseconds.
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


def __getattr__(name):
    """``load_case``, ``run`` and ``run_all`` are imported on first use (``import designcalc`` stays
    light)."""
    if name in ("load_case", "run"):
        from . import app

        return getattr(app, name)
    if name == "run_all":
        from .app.bundle import compute

        return compute
    raise AttributeError(f"module 'designcalc' has no attribute {name!r}")


__all__ = ["__version__", "load_case", "run", "run_all"]

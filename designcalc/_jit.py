"""Optional compilation with numba.

:func:`njit` compiles a function with ``numba.njit(cache=True)`` when numba is importable and the
environment variable ``DESIGNCALC_NO_NUMBA`` is not set; otherwise it returns the function
unchanged, so the same source runs as plain Python with identical arithmetic (the fallback path,
tested in ``tests/test_fast_solver.py``).
"""

from __future__ import annotations

import os

try:  # pragma: no cover - depends on the installation
    if os.environ.get("DESIGNCALC_NO_NUMBA"):
        raise ImportError("disabled by DESIGNCALC_NO_NUMBA")
    import numba

    COMPILED = True
except ImportError:  # pragma: no cover
    numba = None
    COMPILED = False


def njit(fn=None, **options):
    """Compile ``fn`` with numba (cached on disk, ``nogil``) when available, else return it
    unchanged. Use as ``@njit`` or with numba options, ``@njit(parallel=True)``."""
    if fn is None:
        return lambda f: njit(f, **options)
    if not COMPILED:
        return fn
    return numba.njit(cache=True, **{"nogil": True, **options})(fn)


def prange(*args):
    """numba's parallel range inside an ``@njit(parallel=True)`` function; ``range`` otherwise."""
    return range(*args)


if COMPILED:  # pragma: no cover - depends on the installation
    prange = numba.prange  # noqa: F811

"""Optional compilation with numba, tiered: a kernel runs as Python until it is hot.

:func:`njit` wraps a function in a :class:`Kernel`. The same source runs either as plain Python or
compiled by ``numba.njit(cache=True, nogil=True)``, with identical arithmetic (tested in
``tests/test_fast_solver.py``). Which one runs is decided per kernel and per process:

* A kernel starts as Python. Compiling the exact step solver and its callees takes 15-30 s on a
  cold cache and loading numba costs about 0.5 s even on a warm one, while one Python run of the
  flagship step case takes about 20 ms; a command that simulates a case once is fastest without
  numba at all.
* When a kernel has spent :data:`WARM_SECONDS` in Python (:data:`WARM_SECONDS_LOADED` once numba
  is imported), numba is imported and the kernel is promoted if its compiled code is in numba's
  on-disk cache (loading is cheap). With a cold cache
  it stays Python until :data:`COLD_SECONDS`, then it is compiled (a one-line notice on
  stderr, :func:`notice`) and runs compiled for the rest of the process, and for every later
  process from the cache. Sweeps, fits and diagnoses, which call a kernel thousands of times,
  promote within their first points.
* ``@njit(parallel=True)`` kernels, and those given ``eager=True``, do all their work in one call
  (a whole batch of cases), so they are compiled at their first call.

The environment variable ``DESIGNCALC_JIT`` sets the policy: ``tiered`` (default), ``eager``
(every kernel compiled at its first call: benchmarks use it) or ``off`` (never compile, as does
``DESIGNCALC_NO_NUMBA=1``). A compiled kernel that calls another kernel calls the other kernel's
numba dispatcher (:class:`Kernel` is typed by numba as that dispatcher).
"""

from __future__ import annotations

import functools
import importlib.util
import os
import sys
import threading
import time
import types

#: Python seconds after which a kernel is promoted when its compiled code is in the disk cache
#: (before numba is imported: the import costs ~0.5 s)
WARM_SECONDS = 0.2
#: the same once numba is imported (loading a cached kernel costs milliseconds)
WARM_SECONDS_LOADED = 0.02
#: Python seconds after which a kernel is compiled when the disk cache does not hold it: at most
#: COLD_SECONDS, less for a small kernel (its compile time, estimated from its bytecode and that of
#: the kernels it calls: ~0.5 s for a 300-byte loop, 15-30 s for the step solver), so that a kernel
#: that is cheap to compile but called thousands of times per run does not stay Python forever
COLD_SECONDS = 2.0

POLICIES = ("tiered", "eager", "off")


def _policy() -> str:
    if os.environ.get("DESIGNCALC_NO_NUMBA"):
        return "off"
    value = os.environ.get("DESIGNCALC_JIT", "tiered").strip().lower() or "tiered"
    return value if value in POLICIES else "tiered"


POLICY = _policy()
#: numba is installed and compilation is allowed (it may not have been imported yet)
COMPILED = POLICY != "off" and importlib.util.find_spec("numba") is not None

_numba = None
_lock = threading.RLock()
_noticed = False


def _load_numba():
    """Import numba once, and teach it that a :class:`Kernel` is its dispatcher (so that compiled
    code calling a kernel calls the compiled kernel). Returns the module or None."""
    global _numba, COMPILED
    if _numba is not None or not COMPILED:
        return _numba
    try:
        import numba
        from numba.core import types as nbtypes
        from numba.extending import typeof_impl
    except ImportError:  # pragma: no cover - a broken installation: stay Python
        COMPILED = False
        return None

    @typeof_impl.register(Kernel)
    def _typeof_kernel(val, c):
        return nbtypes.Dispatcher(val.dispatcher())

    _numba = numba
    return numba


def notice(stream=None) -> None:
    """Say once per process, in one line on stderr (on a terminal or not: a log file of a long run
    shows it too), that kernels are being compiled (a cold cache after an install or an update:
    15-30 s that would otherwise look like a hang)."""
    global _noticed
    stream = sys.stderr if stream is None else stream
    if _noticed:
        return
    _noticed = True
    print("designcalc: compiling the numerical kernels for this installation (once, 15-30 s) ...",
          file=stream, flush=True)


class Kernel:
    """A function that runs as Python until it is hot, then compiled by numba (module docstring).

    Attributes
    ----------
    py_func : callable
        The Python function.
    python_seconds : float
        Time spent running it as Python in this process [s].
    compiled : bool
        Whether calls now go to the numba dispatcher.
    """

    def __init__(self, fn, options: dict, eager: bool):
        functools.update_wrapper(self, fn)
        self.py_func = fn
        self.python_seconds = 0.0
        self.compiled = False
        self._options = {"nogil": True, **options}
        self._eager = eager or POLICY == "eager" or bool(options.get("parallel"))
        self._dispatcher = None
        self._cached: bool | None = None
        self._cold: float | None = None
        self._call = fn

    def dispatcher(self):
        """numba's dispatcher of this kernel (created, not compiled, on first use).

        numba compiles a copy of the function whose globals are a snapshot of its module's with
        every other kernel replaced by that kernel's dispatcher and this module's ``prange`` by
        numba's: so that numba sees its own dispatchers (``inline="always"`` works, calls are
        direct) and a ``prange`` loop is parallel, while the module itself, and every kernel still
        running as Python, keep the Python objects."""
        with _lock:
            if self._dispatcher is None:
                numba = _load_numba()
                self._dispatcher = "creating"  # a cycle of kernels falls back to numba's typeof
                fn = self.py_func
                g = dict(fn.__globals__)
                for name in _global_names(fn.__code__):
                    value = g.get(name)
                    if value is prange:
                        g[name] = numba.prange
                    elif isinstance(value, Kernel) and value is not self and value._dispatcher != "creating":
                        g[name] = value.dispatcher()
                twin = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
                twin.__qualname__, twin.__module__, twin.__doc__ = fn.__qualname__, fn.__module__, fn.__doc__
                twin.__kwdefaults__ = fn.__kwdefaults__
                self._dispatcher = numba.njit(cache=True, **self._options)(twin)
            return self._dispatcher

    def in_cache(self) -> bool:
        """Whether numba's disk cache holds compiled code of this kernel (its index file)."""
        if self._cached is None:
            try:
                self._cached = os.path.exists(self.dispatcher()._cache._cache_file._index_path)
            except AttributeError:  # pragma: no cover - numba internals changed: assume cold
                self._cached = False
        return self._cached

    def promote(self) -> None:
        """Send every later call to the compiled code (compiled on the next call if not cached)."""
        if self.compiled or not COMPILED:
            return
        with _lock:
            if _load_numba() is None:
                return
            disp = self.dispatcher()
            if not self.in_cache():
                notice()
            self._call = disp
            self.compiled = True

    def __call__(self, *args, **kwargs):
        if self.compiled:
            return self._call(*args, **kwargs)
        if COMPILED and self._eager:
            self.promote()
            return self._call(*args, **kwargs)
        t0 = time.perf_counter()
        try:
            return self.py_func(*args, **kwargs)
        finally:
            self.python_seconds += time.perf_counter() - t0
            if COMPILED and self.python_seconds >= (WARM_SECONDS if _numba is None else WARM_SECONDS_LOADED):
                if self.python_seconds >= self.cold_seconds() or self.in_cache():
                    self.promote()

    def cold_seconds(self) -> float:
        """Python seconds after which this kernel is compiled on a cold cache (:data:`COLD_SECONDS`)."""
        if self._cold is None:
            self._cold = min(COLD_SECONDS, 0.25 + 1.5e-3 * self._bytecode(set()))
        return self._cold

    def _bytecode(self, seen: set) -> int:
        if id(self) in seen:
            return 0
        seen.add(id(self))
        code = self.py_func.__code__
        n = len(code.co_code)
        for name in _global_names(code):
            value = self.py_func.__globals__.get(name)
            if isinstance(value, Kernel):
                n += value._bytecode(seen)
        return n

    def __repr__(self) -> str:
        return f"<designcalc kernel {self.__qualname__} ({'compiled' if self.compiled else 'python'})>"


def _global_names(code) -> set[str]:
    """The global names a code object (and the functions defined in it) refers to."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _global_names(const)
    return names


def njit(fn=None, *, eager: bool = False, **options):
    """Make ``fn`` a :class:`Kernel` (tiered numba compilation, cached on disk, ``nogil``). Use as
    ``@njit``, with numba options (``@njit(parallel=True)``, ``@njit(inline="always")``) or with
    ``eager=True`` for a kernel whose single call does a whole batch. Without numba, or with
    ``DESIGNCALC_JIT=off``, the kernel always runs as Python."""
    if fn is None:
        return lambda f: njit(f, eager=eager, **options)
    return Kernel(fn, options, eager)


def prange(*args):
    """numba's parallel range inside a compiled ``@njit(parallel=True)`` kernel; ``range`` when the
    kernel runs as Python."""
    return range(*args)


def threads() -> int:
    """numba's thread count for parallel kernels (1 when numba is not used)."""
    numba = _load_numba()
    return numba.get_num_threads() if numba is not None else 1

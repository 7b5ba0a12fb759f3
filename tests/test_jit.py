"""Tiered compilation (designcalc._jit): a kernel runs as Python until it is hot, then compiled,
with the same results; compiled kernels call kernels; the policies of DESIGNCALC_JIT."""

import importlib
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from designcalc import _jit

from conftest import ROOT

MODULE = textwrap.dedent('''
    import numpy as np
    from designcalc._jit import njit, prange

    @njit
    def inner(x):
        return 0.5 * x * x + 1.0

    @njit
    def outer(a):
        s = 0.0
        for i in range(a.shape[0]):
            s += inner(a[i])
        return s

    @njit(parallel=True)
    def batch(a, out):
        for i in prange(a.shape[0]):
            out[i] = inner(a[i])
''')


@pytest.fixture
def kernels(tmp_path, monkeypatch):
    name = f"jit_probe_{os.getpid()}_{abs(hash(str(tmp_path))) % 10**8}"
    (tmp_path / f"{name}.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    return importlib.import_module(name)


def test_a_kernel_starts_as_python_and_is_promoted_when_hot(kernels, monkeypatch):
    if not _jit.COMPILED or _jit.POLICY != "tiered":
        pytest.skip("numba is not used or the policy is not tiered")
    a = np.linspace(0.0, 2.0, 101)
    expected = float(np.sum(0.5 * a * a + 1.0))
    assert kernels.outer(a) == pytest.approx(expected, rel=1e-15)
    assert not kernels.outer.compiled and kernels.outer.python_seconds > 0
    for name in ("WARM_SECONDS", "WARM_SECONDS_LOADED", "COLD_SECONDS"):  # numba may be imported already
        monkeypatch.setattr(_jit, name, 0.0)
    kernels.outer(a)  # this call's time crosses the threshold: later calls are compiled
    assert kernels.outer.compiled
    # the compiled caller calls the callee's dispatcher (its globals hold numba's dispatcher)
    assert kernels.outer(a) == pytest.approx(expected, rel=1e-15)
    assert kernels.outer.dispatcher().py_func.__globals__["inner"] is kernels.inner.dispatcher()
    assert kernels.inner is kernels.outer.py_func.__globals__["inner"]  # the module is unchanged
    assert "compiled" in repr(kernels.outer)


def test_parallel_kernels_are_compiled_at_their_first_call(kernels):
    if not _jit.COMPILED:
        pytest.skip("numba is not used")
    a = np.linspace(0.0, 1.0, 64)
    out = np.empty_like(a)
    kernels.batch(a, out)
    assert kernels.batch.compiled
    assert np.array_equal(out, 0.5 * a * a + 1.0)
    assert kernels.prange is _jit.prange  # the module keeps Python's; the compiled copy has numba's
    assert kernels.batch.dispatcher().py_func.__globals__["prange"] is not _jit.prange


SCRIPT = """
import json
import numpy as np
from designcalc import _jit
from designcalc.sdof import exact
print(json.dumps({"policy": _jit.POLICY, "compiled": _jit.COMPILED}))
"""


@pytest.mark.parametrize("env, policy", [({"DESIGNCALC_JIT": "eager"}, "eager"), ({"DESIGNCALC_JIT": "off"}, "off"),
                                         ({"DESIGNCALC_NO_NUMBA": "1"}, "off"), ({"DESIGNCALC_JIT": "bogus"}, "tiered")])
def test_policy_from_the_environment(env, policy):
    base = {k: v for k, v in os.environ.items() if k not in ("DESIGNCALC_JIT", "DESIGNCALC_NO_NUMBA")}
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True,
                          env=dict(base, PYTHONPATH=str(ROOT), **env))
    got = json.loads(proc.stdout)
    assert got["policy"] == policy
    if policy == "off":
        assert got["compiled"] is False


def test_a_single_simulation_does_not_import_numba():
    """A command that simulates a case once runs the kernels as Python (about 20 ms for the
    flagship) instead of paying numba's import and cache load (about 1 s)."""
    code = ("import sys; from designcalc.app import load_case, run; "
            "run(load_case(sys.argv[1])); print('numba' in sys.modules)")
    base = {k: v for k, v in os.environ.items() if k not in ("DESIGNCALC_JIT", "DESIGNCALC_NO_NUMBA")}
    proc = subprocess.run([sys.executable, "-c", code, str(ROOT / "cases" / "krak2016-single.toml")],
                          capture_output=True, text=True, check=True, env=dict(base, PYTHONPATH=str(ROOT)))
    assert proc.stdout.strip() == "False"


def test_small_kernels_compile_sooner_on_a_cold_cache(kernels):
    """The cold-cache threshold follows the compile cost: a small loop compiles after well under a
    second of Python, the step solver (and its callees) after COLD_SECONDS."""
    from designcalc.sdof import exact

    assert 0.25 < kernels.inner.cold_seconds() < kernels.outer.cold_seconds() < 1.0
    assert exact.solve.cold_seconds() == _jit.COLD_SECONDS

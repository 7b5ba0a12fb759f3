"""The compiled fast path and its pure-Python fallback give the same results."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from designcalc.files.cases import load_case
from designcalc import _jit
from designcalc.sdof import exact as sdof_exact
from designcalc.timegrid import sample_times

from conftest import CASES, ROOT

SCRIPT = """
import json, sys
import numpy as np
from designcalc.files.cases import load_case
from designcalc import _jit
from designcalc.sdof import exact as sdof_exact
from designcalc.timegrid import sample_times
case = load_case(sys.argv[1])
sim = case.validated.simulation
t = sample_times(sim.duration, sim.sample_period)
out, ev = sdof_exact.run(case.model, t, sim.duration)
print(json.dumps({"compiled": _jit.COMPILED, "theta": out[:, 0].tolist(), "events": ev.tolist()}))
"""


@pytest.mark.parametrize("name", ["krak2016-single", "krak2016-dual"])
def test_fallback_matches_compiled(name):
    case = load_case(CASES / f"{name}.toml")
    sim = case.validated.simulation
    t = sample_times(sim.duration, sim.sample_period)
    out, ev = sdof_exact.run(case.model, t, sim.duration)
    env = dict(os.environ, DESIGNCALC_NO_NUMBA="1", PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(CASES / f"{name}.toml")],
                          capture_output=True, text=True, env=env, check=True)
    plain = json.loads(proc.stdout)
    assert plain["compiled"] is False
    # same algorithm, same floating-point operations; LLVM may contract a*b+c into one fused
    # multiply-add, so allow a few ulps of the angle
    assert np.max(np.abs(np.array(plain["theta"]) - out[:, 0])) < 1e-13
    assert np.allclose(np.array(plain["events"]), ev, rtol=0, atol=1e-12)


def test_numba_is_used_when_installed():
    pytest.importorskip("numba", reason="numba not installed: the fallback path is in use")
    if os.environ.get("DESIGNCALC_NO_NUMBA"):
        pytest.skip("DESIGNCALC_NO_NUMBA is set")
    assert _jit.COMPILED
    assert hasattr(sdof_exact.solve, "py_func")

"""The located slip segments (``designcalc.sdof.located``): the exact solver's event loop with the
slip segments of a velocity-dependent model integrated by Dormand–Prince 5(4), checked against
the independent DOP853 path (``sdof.reference.run_event_located``: scipy's integrator and event
finder, its own event loop) and against itself under refinement.

Every bound is derived from the solvers' own change between two tolerances: a solver's change
from step tolerance r to r/100 bounds its error at r (the error at r/100 is smaller by about
100^(4/5) for a 5th-order pair with error-per-step control, by more for the 8th-order reference),
so |located − reference| ≤ 2 × (located change + reference change) leaves a factor 2 of margin.

``python -m pytest -q -s tests/test_located_solver.py`` prints the figures quoted in
docs/case-format.md ("Velocity-dependent friction and quadratic drag").
"""

import dataclasses
import json
import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from designcalc.app import case_from_document
from designcalc.errors import SimulationError
from designcalc.sdof import exact, reference
from designcalc.timegrid import sample_times

from conftest import CASES, ROOT

T_END = 2.5
TAU = 0.781e-3

#: krak2016-single with each velocity term and both; T_c, T_s [N·m], v_s [rad/s], c_q [N·m·s²/rad²]
VARIANTS = {
    "stribeck": dict(coulomb_torque=2.0, static_friction_torque=5.0, stribeck_velocity=0.15),
    "drag": dict(quadratic_drag=0.5),
    "stribeck+drag, delta 1": dict(coulomb_torque=2.0, static_friction_torque=5.0, stribeck_velocity=0.15,
                                   stribeck_exponent=1.0, quadratic_drag=0.5),
}


def _krak():
    return case_from_document(tomllib.loads((CASES / "krak2016-single.toml").read_text())).model


@pytest.fixture(scope="module")
def krak():
    return _krak()


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_located_agrees_with_the_dop853_reference(krak, name):
    m = dataclasses.replace(krak, **VARIANTS[name])
    t = sample_times(T_END, TAU)
    out, ev = exact.run(m, t, T_END)
    out12 = exact.run(m, t, T_END, located_rtol=1e-12)[0]
    th_r, om_r, _, slip_r, ev_r = reference.run_event_located(m, t, T_END, rtol=1e-12)
    th_r10 = reference.run_event_located(m, t, T_END, rtol=1e-10)[0]
    change_l = float(np.max(np.abs(out12[:, 0] - out[:, 0])))
    change_r = float(np.max(np.abs(th_r10 - th_r)))
    err = float(np.max(np.abs(out[:, 0] - th_r)))
    err_v = float(np.max(np.abs(out[:, 1] - om_r)))
    print(f"\n{name}: {len(ev)} events; max |theta_located - theta_DOP853| = {err:.2e} rad, "
          f"|omega| {err_v:.2e} rad/s (located change 1e-10 -> 1e-12: {change_l:.2e} rad, "
          f"reference change: {change_r:.2e} rad)")
    assert err <= 2.0 * (change_l + change_r)
    # the same events in the same order, at the same times within the same bound's time scale
    assert len(ev) == len(ev_r)
    assert np.array_equal(ev[:, 1], ev_r[:, 1]) and np.array_equal(ev[:, 3], ev_r[:, 3])
    assert float(np.max(np.abs(ev[:, 0] - ev_r[:, 0]))) < 1e-7
    np.testing.assert_array_equal(out[:, 3], slip_r)


def test_located_converges_under_refinement(krak):
    """Against the located path at step tolerance 1e-13 the angle error falls by at least 10 for
    each factor 100 of the tolerance (the global error of a 5th-order pair under error-per-step
    control scales about as rtol^(4/5), i.e. by 40 per factor 100); the event kinds stay."""
    m = dataclasses.replace(krak, **VARIANTS["stribeck+drag, delta 1"])
    t = sample_times(T_END, TAU)
    best, ev_best = exact.run(m, t, T_END, located_rtol=1e-13)
    errs = []
    for rtol in (1e-6, 1e-8, 1e-10):
        out, ev = exact.run(m, t, T_END, located_rtol=rtol)
        errs.append(float(np.max(np.abs(out[:, 0] - best[:, 0]))))
        assert np.array_equal(ev[:, 1], ev_best[:, 1])
    print("\nlocated convergence: max |theta - theta(1e-13)| "
          + ", ".join(f"rtol {r:g}: {e:.1e} rad" for r, e in zip((1e-6, 1e-8, 1e-10), errs)))
    assert errs[0] > 10 * errs[1] > 100 * errs[2]


SCRIPT = """
import dataclasses, json, sys, tomllib
import numpy as np
from designcalc import _jit
from designcalc.app import case_from_document
from designcalc.sdof import exact
from designcalc.timegrid import sample_times
m = case_from_document(tomllib.loads(open(sys.argv[1]).read())).model
m = dataclasses.replace(m, **json.loads(sys.argv[2]))
t = sample_times(2.5, 0.781e-3)
out, ev = exact.run(m, t, 2.5)
print(json.dumps({"compiled": _jit.COMPILED, "theta": out[:, 0].tolist(), "events": ev.tolist()}))
"""


def test_python_fallback_matches_the_compiled_segments(krak):
    """Without numba the same source runs as Python: the same steps are taken, so the results
    agree to rounding (LLVM may fuse a multiply-add, which can move an accepted step's error by
    ulps; allow 1e-12 rad, far below the located path's own error of ~1e-10 rad)."""
    kw = VARIANTS["stribeck+drag, delta 1"]
    m = dataclasses.replace(krak, **kw)
    t = sample_times(T_END, TAU)
    out, ev = exact.run(m, t, T_END)
    env = dict(os.environ, DESIGNCALC_NO_NUMBA="1", PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(CASES / "krak2016-single.toml"), json.dumps(kw)],
                          capture_output=True, text=True, env=env, check=True)
    plain = json.loads(proc.stdout)
    assert plain["compiled"] is False
    assert np.max(np.abs(np.array(plain["theta"]) - out[:, 0])) < 1e-12
    assert np.allclose(np.array(plain["events"]), ev, rtol=0, atol=1e-12)


def test_a_period_below_the_resolution_is_refused_before_integrating(krak):
    """A stiffest-segment period far below the record length would take millions of steps: refused
    at once (SimulationError naming inertia.J), never a hang."""
    m = dataclasses.replace(krak, inertia=1e-9, damping=0.0, quadratic_drag=0.01)  # period 1.6 µs: 1.6e6 periods
    t = sample_times(T_END, TAU)
    with pytest.raises(SimulationError, match="inertia.J"):
        exact.run(m, t, T_END)

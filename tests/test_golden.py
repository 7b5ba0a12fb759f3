"""Golden regression: every shipped case, run through the command line, reproduces the JSON
documents and time-series fingerprints stored in ``tests/golden`` (written by
``tests/golden/generate.py``; regenerate deliberately and review the diff).

Tolerance: relative 1e-12 (plus 1e-15 absolute for values at zero). The stored numbers were made
by the same code on the same kind of machine; the exact solvers are deterministic to rounding, so
a larger difference is a change of behaviour that must be explained, not a tolerance to widen.

One exception, measured rather than guessed: the averaged slow-flow estimate of the run-up
(``runup.averaged``; keys ``*_slowflow`` and ``slowflow_error``) integrates through a backbone
table whose roots are found to Brent's absolute tolerance, so a one-ulp change of an input (another
CPU's or libm's last bit) moves it by up to about 2e-9 relative;
:func:`test_slowflow_estimate_moves_by_less_than_its_tolerance_under_rounding` measures that bound
and the keys are compared at ``REL_SLOWFLOW`` = 1e-7 (the goldens made on one machine and re-run
on another differed by 1.6e-9).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "golden"
CASES = HERE.parent / "cases"
REL, ABS = 1e-12, 1e-15
REL_SLOWFLOW = 1e-7

sys.path.insert(0, str(GOLDEN))
from generate import run_case  # noqa: E402


def _diff(a, b, where: str, out: list) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'golden' if k in a else 'new'}")
            else:
                _diff(a[k], b[k], f"{where}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} -> {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, f"{where}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        key = where.rsplit(".", 1)[-1]
        rel = REL_SLOWFLOW if key.endswith("_slowflow") or key == "slowflow_error" else REL
        if not math.isclose(a, b, rel_tol=rel, abs_tol=ABS):
            out.append(f"{where}: {a!r} -> {b!r}")
    elif a != b:
        out.append(f"{where}: {a!r} -> {b!r}")


@pytest.mark.parametrize("name", sorted(p.stem for p in GOLDEN.glob("*.json")))
def test_shipped_case_reproduces_its_golden_documents(name):
    golden = json.loads((GOLDEN / f"{name}.json").read_text())
    fresh = json.loads(json.dumps(run_case(CASES / f"{name}.toml")))
    diffs: list = []
    _diff(golden, fresh, name, diffs)
    assert not diffs, "\n".join(diffs[:40])


def test_every_shipped_case_has_a_golden_file():
    from conftest import shipped_cases

    assert {p.stem for p in shipped_cases()} == {p.stem for p in GOLDEN.glob("*.json")}


def test_slowflow_estimate_moves_by_less_than_its_tolerance_under_rounding():
    """The bound behind REL_SLOWFLOW: one-ulp changes of each input of the averaged slow flow of
    the shipped start-up case move Emax and Omega_p by less than REL_SLOWFLOW / 10."""
    from designcalc.runup.averaged import averaged_estimate
    from designcalc.runup.model import RunupParams

    golden = json.loads((GOLDEN / "li2015-startup-measured.json").read_text())
    p = golden["runup"]["runup.json"]["parameters"]
    ref = averaged_estimate(RunupParams(**p))
    worst = 0.0
    for key, value in p.items():
        if not isinstance(value, float) or value == 0.0:
            continue
        for sign in (1, -1):
            q = dict(p, **{key: value * (1 + sign * 2.3e-16)})
            est = averaged_estimate(RunupParams(**q))
            worst = max(worst, abs(est.Emax / ref.Emax - 1), abs(est.Omega_p / ref.Omega_p - 1))
    assert worst < REL_SLOWFLOW / 10, worst

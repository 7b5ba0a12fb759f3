"""Golden regression: every shipped case, run through the command line, reproduces the JSON
documents and time-series fingerprints stored in ``tests/golden`` (written by
``tests/golden/generate.py``; regenerate deliberately and review the diff).

Tolerance: relative 1e-12 (plus 1e-15 absolute for values at zero). The stored numbers were made
by the same code on the same kind of machine; the exact solvers are deterministic to rounding, so
a larger difference is a change of behaviour that must be explained, not a tolerance to widen.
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
        if not math.isclose(a, b, rel_tol=REL, abs_tol=ABS):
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

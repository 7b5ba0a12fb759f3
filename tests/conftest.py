import math
import os
from pathlib import Path

import pytest

from designcalc import _jit
from designcalc.elements.damper import ClutchDamper
from designcalc.elements.excitation import TorqueTable
from designcalc.sdof.model import SdofStepModel

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"
DEG = math.pi / 180

# Off a terminal the verbs write progress lines every few seconds and the compile notice on stderr
# (issue 26); tests that count the stderr lines of a refusal after a long run would see them on a
# slow or cold machine. Both are off here (the processes the tests start inherit the interval) and
# on in the tests of them (tests/test_cli_terminal.py, tests/test_cli.py set them).
os.environ.setdefault("DESIGNCALC_PROGRESS_SECONDS", "3600")
_jit._noticed = True


def shipped_cases():
    """The shipped case files (``cases/*.toml`` with a ``[case]`` table; the target and
    measured-metrics files of ``designcalc fit`` and ``diagnose --measured-metrics`` live beside
    them)."""
    import tomllib

    return sorted(p for p in CASES.glob("*.toml") if "case" in tomllib.loads(p.read_text(encoding="utf-8")))


def linear_damper(stiffness: float, hysteresis: float = 0.0) -> ClutchDamper:
    """T_K = K θ everywhere, constant H."""
    return ClutchDamper.from_breakpoints([[-1.0, -stiffness], [1.0, stiffness]], [[0.0, hysteresis]])


@pytest.fixture
def example_damper() -> ClutchDamper:
    """The example damper of the tests (clearance, preload, asymmetric stages)."""
    d = DEG
    return ClutchDamper.from_breakpoints(
        [[-10 * d, -1500], [-6 * d, -300], [-0.5 * d, 0], [0.5 * d, 0], [8 * d, 150], [8 * d, 400], [16 * d, 2000]],
        [[-10 * d, 10], [-0.5 * d, 10], [0.5 * d, 5], [8 * d, 5], [8 * d, 40], [16 * d, 40]],
    )


@pytest.fixture
def example_model(example_damper) -> SdofStepModel:
    return SdofStepModel(2.9, 5.5, example_damper, TorqueTable.ramp(1200.0, 100.0, 0.004))


# Property tests: random exploration on a developer's machine (examples saved in .hypothesis/ and
# replayed), a fixed derandomized example set in CI (CI=true), so that a green main stays green on
# a fresh clone; a failure found locally is fixed and kept as a regression test.
try:
    from hypothesis import settings as _hsettings

    _hsettings.register_profile("ci", derandomize=True, database=None, print_blob=True)
    import os as _os

    if _os.environ.get("CI"):
        _hsettings.load_profile("ci")
except ImportError:  # pragma: no cover - hypothesis is a dev dependency
    pass

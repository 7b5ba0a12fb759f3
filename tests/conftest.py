import math
from pathlib import Path

import numpy as np
import pytest

from designcalc.damper import ClutchDamper
from designcalc.excitation import TorqueTable
from designcalc.sdof import SdofStepModel

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"
DEG = math.pi / 180


def linear_damper(stiffness: float, hysteresis: float = 0.0) -> ClutchDamper:
    """T_K = K θ everywhere, constant H."""
    return ClutchDamper.from_breakpoints([[-1.0, -stiffness], [1.0, stiffness]], [[0.0, hysteresis]])


@pytest.fixture
def example_damper() -> ClutchDamper:
    """The example damper of the foundation issue (clearance, preload, asymmetric stages)."""
    d = DEG
    return ClutchDamper.from_breakpoints(
        [[-10 * d, -1500], [-6 * d, -300], [-0.5 * d, 0], [0.5 * d, 0], [8 * d, 150], [8 * d, 400], [16 * d, 2000]],
        [[-10 * d, 10], [-0.5 * d, 10], [0.5 * d, 5], [8 * d, 5], [8 * d, 40], [16 * d, 40]],
    )


@pytest.fixture
def example_model(example_damper) -> SdofStepModel:
    return SdofStepModel(2.9, 5.5, example_damper, TorqueTable.ramp(1200.0, 100.0, 0.004))

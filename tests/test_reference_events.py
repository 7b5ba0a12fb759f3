"""The event-located reference sees an excursion beyond an edge that begins and ends inside one
DOP853 step (a grazing double crossing), which scipy's endpoint sign test misses."""

import numpy as np
import pytest

from designcalc.elements.damper import ClutchDamper
from designcalc.elements.excitation import TorqueTable
from designcalc.sdof.model import SdofStepModel
from designcalc.sdof.response import run_step_response

D = np.pi / 180


@pytest.mark.parametrize("J, torques, T_f", [
    # the rig overshoots the inactive edge at 10° by 4e-4 rad for 3 ms in a soft stage where DOP853
    # takes ~10 ms steps: in and out inside one step (before: two stage events missed, 4e-7 rad)
    (2.0, (-30.0, -20, -10, 0, 10, 369, 993, 1003), 341.0),
    # the step is cut by the velocity zero at the top of an excursion beyond the edge, before its
    # end test could see the crossing (before: one stage event missed, 3.9e-8 rad)
    (3.0, (-30.0, -20, -10, 0, 11, 370, 1071, 1081), 351.0),
])
def test_grazing_excursion_beyond_an_edge_is_an_event(J, torques, T_f):
    # both found by hypothesis (tests/test_properties.py::test_exact_and_reference_agree, whose
    # bound is 1e-7 of the swing)
    a = np.array([-3, -2, -1, 0, 6, 7, 9, 10]) * D
    damper = ClutchDamper(a, np.array(torques), a, np.array([0.0, 0, 0, 0, 0, 0, 0, 1]))
    model = SdofStepModel(J, 0.0, damper, TorqueTable(np.array([0.0, 0.0]), np.array([4.0, T_f])))
    exact = run_step_response(model, 0.2, 5e-4)
    ref = run_step_response(model, 0.2, 5e-4, method="reference")
    assert [e.kind for e in ref.events] == [e.kind for e in exact.events]
    assert np.max(np.abs(exact.theta - ref.theta)) < 1e-7 * np.ptp(exact.theta)

"""The event-located reference sees an excursion beyond an edge that begins and ends inside one
DOP853 step (a grazing double crossing), which scipy's endpoint sign test misses."""

import numpy as np

from designcalc.elements.damper import ClutchDamper
from designcalc.elements.excitation import TorqueTable
from designcalc.sdof.model import SdofStepModel
from designcalc.sdof.response import run_step_response

D = np.pi / 180


def test_grazing_excursion_beyond_an_edge_is_an_event():
    # found by hypothesis: the rig overshoots the inactive edge at 10° by 4e-4 rad for 3 ms in a
    # soft stage where DOP853 takes ~10 ms steps; before the fix the reference missed the two stage
    # events and erred by 4e-7 rad (the bound of tests/test_properties.py is 1e-7 of the swing)
    a = np.array([-3, -2, -1, 0, 6, 7, 9, 10]) * D
    damper = ClutchDamper(a, np.array([-30.0, -20, -10, 0, 10, 369, 993, 1003]), a,
                          np.array([0.0, 0, 0, 0, 0, 0, 0, 1]))
    model = SdofStepModel(2.0, 0.0, damper, TorqueTable(np.array([0.0, 0.0]), np.array([4.0, 341.0])))
    exact = run_step_response(model, 0.2, 5e-4)
    ref = run_step_response(model, 0.2, 5e-4, method="reference")
    assert [e.kind for e in ref.events] == [e.kind for e in exact.events]
    assert np.max(np.abs(exact.theta - ref.theta)) < 1e-7 * np.ptp(exact.theta)

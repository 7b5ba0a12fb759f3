"""Stiffness error of one stage (designcalc.elements.variants) and its case key."""

import math

import numpy as np
import pytest

from designcalc.files.cases import parse_case
from designcalc.elements.damper import ClutchDamper
from designcalc.errors import InputError
from designcalc.elements.variants import scalable_stages, scale_stage_stiffness

D = math.pi / 180
DAMPER = ClutchDamper.from_breakpoints(
    [[-10 * D, -1500], [-6 * D, -300], [-0.5 * D, 0], [0.5 * D, 0], [8 * D, 150], [8 * D, 400], [16 * D, 2000]],
    [[-10 * D, 10], [-0.5 * D, 10], [0.5 * D, 5], [8 * D, 5], [8 * D, 40], [16 * D, 40]])


def stiffness_by_stage(d):
    return {s.short: s.stiffness for s in d.stages}


@pytest.mark.parametrize("stage", ["III+", "I+", "I-", "II-"])
@pytest.mark.parametrize("factor", [0.8, 1.25])
def test_scales_one_stage_keeps_others_and_continuity(stage, factor):
    new = scale_stage_stiffness(DAMPER, stage, factor)
    k0, k1 = stiffness_by_stage(DAMPER), stiffness_by_stage(new)
    extension = {"III+": "IV+", "II-": "III-"}.get(stage)  # the end interval carries its extension
    for s, k in k0.items():
        want = k * factor if s in (stage, extension) else k
        assert k1[s] == pytest.approx(want, rel=1e-12)
    # the curve between θ = 0 and the stage is unchanged; preload jump heights are kept
    assert new.elastic_torque(0.0) == DAMPER.elastic_torque(0.0)
    assert np.allclose(np.diff(new.elastic_torques)[np.diff(new.elastic_angles) == 0],
                       np.diff(DAMPER.elastic_torques)[np.diff(DAMPER.elastic_angles) == 0])
    # continuity: T_K evaluated just below and above every breakpoint except preloads
    for x in np.unique(new.elastic_angles):
        lo, _, hi, _ = new.limits_at(float(x))
        lo0, _, hi0, _ = DAMPER.limits_at(float(x))
        assert hi - lo == pytest.approx(hi0 - lo0, abs=1e-9)


def test_refuses_bad_stage_or_factor():
    assert "0" not in scalable_stages(DAMPER) and "IV+" not in scalable_stages(DAMPER)
    with pytest.raises(InputError):
        scale_stage_stiffness(DAMPER, "IV+", 1.1)
    with pytest.raises(InputError):
        scale_stage_stiffness(DAMPER, "III+", -0.1)
    with pytest.raises(InputError):
        scale_stage_stiffness(DAMPER, 5, 1.1)  # no stage V


def test_stage_number_scales_both_sides():
    new = scale_stage_stiffness(DAMPER, 1, 0.5)
    k0, k1 = stiffness_by_stage(DAMPER), stiffness_by_stage(new)
    for s, k in k0.items():
        assert k1[s] == pytest.approx(k * 0.5 if s in ("I+", "I-") else k, rel=1e-12)
    both = scale_stage_stiffness(scale_stage_stiffness(DAMPER, "I+", 0.5), "I-", 0.5)
    assert np.array_equal(new.elastic_torques, both.elastic_torques)


CASE = '''[case]
id = "k"
title = "t"
model = "sdof-step"
[inertia]
J = 2.9
[damping]
C = 5.5
[damper]
elastic = [["-10 deg", "-1500 N*m"], ["-6 deg", "-300 N*m"], ["-0.5 deg", "0 N*m"], ["0.5 deg", "0 N*m"], ["8 deg", "150 N*m"], ["8 deg", "400 N*m"], ["16 deg", "2000 N*m"]]
hysteresis = [["-10 deg", "10 N*m"], ["16 deg", "10 N*m"]]
{extra}
[excitation]
type = "ramp"
initial_torque = 1200
final_torque = 100
ramp_time = 0.004
[simulation]
duration = 0.5
sample_period = 0.001
'''


def test_case_key():
    model = parse_case(CASE.format(extra='stage_stiffness_scale = [["III+", 1.1]]')).model
    assert stiffness_by_stage(model.damper)["III+"] == pytest.approx(1.1 * stiffness_by_stage(DAMPER)["III+"])
    with pytest.raises(InputError) as e:
        parse_case(CASE.format(extra='stage_stiffness_scale = [["V+", 1.1]]'))
    assert e.value.field == "damper.stage_stiffness_scale[0][0]"
    with pytest.raises(InputError) as e:
        parse_case(CASE.format(extra='stage_stiffness_scale = [["III+", 0.0]]'))
    assert e.value.field == "damper.stage_stiffness_scale[0][1]"

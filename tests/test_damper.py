"""The clutch-damper element: curves, stages, regularized form, quasi-static loop."""


import numpy as np
import pytest

from designcalc.elements.damper import ClutchDamper
from designcalc.errors import InputError

from conftest import DEG


def test_elastic_torque_breakpoints_and_extension(example_damper):
    d = example_damper
    assert d.elastic_torque(0.0) == 0.0
    assert d.elastic_torque(4.25 * DEG) == pytest.approx(75.0)  # midway in stage I+
    assert d.elastic_torque(8 * DEG) == pytest.approx(400.0)  # right-continuous at the preload
    assert d.elastic_torque(20 * DEG) == pytest.approx(2000 + 4 * 200)  # last slope extended
    assert d.elastic_torque(-12 * DEG) == pytest.approx(-1500 - 2 * 300)  # first slope extended
    assert d.hysteresis(0.0) == pytest.approx(7.5)
    assert d.hysteresis(30 * DEG) == pytest.approx(40.0)  # held constant beyond its ends
    assert d.stiffness(10 * DEG) == pytest.approx(200 / DEG)


def test_stages_follow_krak_naming(example_damper):
    labels = [s.short for s in example_damper.stages]
    assert labels == ["III-", "II-", "I-", "0", "I+", "II+", "III+", "IV+"]
    assert example_damper.stages[5].preload
    assert example_damper.clearance == pytest.approx((-0.5 * DEG, 0.5 * DEG))
    assert example_damper.stage_at(12 * DEG).label == "stage III drive"


def test_regularized_converges_to_exact(example_damper):
    theta = np.linspace(-15 * DEG, 18 * DEG, 2001)
    exact = example_damper.elastic_torque(theta)
    errors = []
    for gamma in (1e3, 1e4, 1e5):
        reg = example_damper.regularized_elastic_torque(theta, gamma)
        # away from the breakpoints (within 5/γ) tanh is within 1e-4 of a step
        far = np.min(np.abs(theta[:, None] - example_damper.segments.edges[None, :]), axis=1) > 5 / gamma
        errors.append(np.max(np.abs(reg - exact)[far]))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.05  # N·m, i.e. a tanh tail of e^-10 times the largest jump


def test_loop_area_equals_dissipated_energy(example_damper):
    lo, hi = -8 * DEG, 12 * DEG
    tl, Tl, tu, Tu = example_damper.quasi_static_loop(lo, hi, 2000)
    # polygon area (shoelace) of loading then unloading branch
    x = np.concatenate([tl, tu])
    y = np.concatenate([Tl, Tu])
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    assert area == pytest.approx(example_damper.loop_energy(lo, hi), rel=1e-9)


def test_potential_energy_is_integral_of_torque(example_damper):
    theta = np.linspace(-12 * DEG, 18 * DEG, 30001)
    v = example_damper.potential_energy(theta)
    dv = np.gradient(v, theta)
    inner = np.min(np.abs(theta[:, None] - example_damper.segments.edges[None, :]), axis=1) > 1e-3
    inner[[0, -1]] = False  # np.gradient is one-sided at the ends
    assert np.allclose(dv[inner], example_damper.elastic_torque(theta)[inner], rtol=1e-6, atol=1e-6)
    assert example_damper.potential_energy(0.0) == 0.0


@pytest.mark.parametrize("elastic, hysteresis, field", [
    ([[0.0, 0.0], [-0.1, 10.0]], [[0.0, 1.0]], "damper.elastic[1][0]"),
    ([[0.0, 0.0], [0.1, -10.0]], [[0.0, 1.0]], "damper.elastic[1][1]"),
    ([[0.0, 0.0], [0.1, 10.0]], [[0.0, -1.0]], "damper.hysteresis[0][1]"),
    ([[0.0, 0.0], [0.1, 10.0], [0.1, 20.0], [0.1, 30.0], [0.2, 40.0]], [[0.0, 1.0]], "damper.elastic[3][0]"),
    ([[0.0, 0.0], [0.1, 10.0], [0.1, 20.0]], [[0.0, 1.0]], "damper.elastic[2][0]"),
])
def test_bad_curves_are_refused_with_the_field(elastic, hysteresis, field):
    with pytest.raises(InputError) as info:
        ClutchDamper.from_breakpoints(elastic, hysteresis)
    assert info.value.field == field


def test_elastic_limits_are_limits_at_vectorised(example_damper):
    d = example_damper
    theta = np.concatenate([np.linspace(-0.3, 0.3, 1001), d.elastic_angles])
    lo, hi = d.elastic_limits(theta)
    ref = np.array([d.limits_at(float(x)) for x in theta])
    assert np.array_equal(lo, ref[:, 0]) and np.array_equal(hi, ref[:, 2])
    assert np.any(hi > lo)  # the preload angle has two limits

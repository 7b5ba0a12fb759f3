"""The torque transducer's gain where the record demands it (issue 24 item 3): no channel declares a
``gain_uncertainty``, the load cell reads 3 % high or low. Before, the diagnosis named a stiffness
error at its bound (×0.5) or three mechanisms; now the gain is tried against the causes it can pass
for (``designcalc.diagnosis.core._torque_gain_alternative``) and, when it explains the record
better by the evidence rules, fitted as a nuisance of every model, said in a warning.

Records of the independent generator ``tests/daq_truth.py`` with no sidecar (nothing declared)."""

from __future__ import annotations

import pytest

from daq_diagnose import diagnose_scenario


def _diagnose(tmp_path, name, sidecar="none"):
    return diagnose_scenario(tmp_path, name, sidecar=sidecar)


def test_an_undeclared_gain_error_is_the_nuisance_not_a_stiffness_error(tmp_path):
    """Rig A, the load cell reading 3 % high, nothing declared: no cause, the nuisance torque_gain
    within 3 standard errors of 1.03, and the warning says the record demanded it."""
    doc, scn, _ = _diagnose(tmp_path, "A/torque_gain/0")
    assert doc["causes"] == ["none"]
    g = doc["nuisance"]["torque_gain"]
    assert abs(g["value"] - scn.torque_gain) <= 3 * g["stderr"] + 1e-4
    alt = doc["torque_gain_alternative"]
    assert alt["better"] and alt["score"] < alt["score_named"]
    assert any("record demands it" in w for w in doc["warnings"])


@pytest.mark.slow
def test_a_gain_error_beside_a_real_cause_keeps_the_cause(tmp_path):
    """Rig B with stage damping and the load cell reading 3 % high, nothing declared: stage damping
    named with its value within 3 SE or 2 % of the truth, and the gain as the nuisance."""
    doc, scn, truth = _diagnose(tmp_path, "B/stage_damping+torque_gain/0")
    assert doc["causes"] == ["stage_damping"]
    p, t = doc["parameters"]["stage_damping"], truth["stage_damping"]["stage_damping"]
    assert abs(p["value"] - t) <= max(3 * p["stderr"], 0.02 * t)
    g = doc["nuisance"]["torque_gain"]
    assert abs(g["value"] - scn.torque_gain) <= 3 * g["stderr"] + 1e-4


def test_a_true_stiffness_error_is_not_taken_for_a_gain(tmp_path):
    """Rig B with a stage stiffness error and an exact load cell, nothing declared: the stiffness
    error stays the cause and no gain is fitted (the record tells them apart: the stage's
    frequency changes too)."""
    doc, _, truth = _diagnose(tmp_path, "B/stiffness_error/0", sidecar="truth")  # declares gain 1, no uncertainty
    assert doc["causes"] == ["stiffness_error"]
    assert "torque_gain" not in doc["nuisance"]
    alt = doc["torque_gain_alternative"]
    assert alt is None or not alt["better"]


def test_a_declared_gain_uncertainty_needs_no_alternative(tmp_path):
    """With the gain uncertainty declared (sidecar), the gain is a nuisance of every model from the
    start and the alternative is not tried."""
    doc, scn, _ = _diagnose(tmp_path, "A/torque_gain/0", sidecar="gain_uncertainty")
    assert doc["torque_gain_alternative"] is None
    g = doc["nuisance"]["torque_gain"]
    assert abs(g["value"] - scn.torque_gain) <= 3 * g["stderr"] + 1e-4

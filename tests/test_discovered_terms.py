"""Discovered terms (designcalc/diagnosis/terms.py): an effect outside the diagnosis' vocabulary
found as a data-driven extra torque term, reported as ``extension`` with the verdict ``extended``,
written into the extended case as ``[[extra_torque]]`` tables that designcalc simulates.

The records come from the independent truth simulator tests/rig_truth.py (its own equations,
scipy LSODA, no designcalc code): its ``load_friction`` effect is a friction μ|T_K(θ)| sgn θ̇
proportional to the transmitted load, outside the physical vocabulary (no mechanism has it). The
seeds of the slow test are new (``seed`` 1001–1004: rigs and noise the code was not tuned on).
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import rig_truth as rt  # noqa: E402

from designcalc.cli import main  # noqa: E402
from designcalc.diagnosis import mechanisms as mech  # noqa: E402
from designcalc.diagnosis import run_diagnosis, terms  # noqa: E402
from designcalc.files.cases import parse_case  # noqa: E402
from designcalc.files.measured import read_measured  # noqa: E402


def _scenario(name: str, seed: int | None = None):
    scn = next(s for s in rt.scenarios("quick") if s.name == name)
    return scn if seed is None else dataclasses.replace(scn, seed=seed, name=f"{name}@{seed}")


def _files(tmp_path, scn):
    text, frame, truth = scn.build()
    case = tmp_path / "case.toml"
    case.write_text(text)
    csv = tmp_path / "record.csv"
    frame.to_csv(csv, index=False)
    return case, csv, truth


def _check_load_friction(tmp_path, scn):
    case, csv, truth = _files(tmp_path, scn)
    out = tmp_path / "diag"
    assert main(["diagnose", str(case), "--measured", str(csv), "--out", str(out)]) == 0
    doc = json.loads((out / "diagnosis.json").read_text())
    assert doc["causes"] == ["none"] and doc["verdict"] == "extended", (doc["causes"], doc["verdict"])
    (entry,) = doc["extension"]
    assert entry["term"] == "load_friction" and entry["unit"] == "-"
    mu = truth["load_friction"]
    assert abs(entry["value"] - mu) <= max(3 * entry["stderr"], 0.02 * mu), (entry["value"], entry["stderr"], mu)
    # the held-out gain beyond the noise: the raw gain 1 − error_ext/error_base is capped by the
    # record's white noise (a perfect model keeps it), which on a noisy seed is half the baseline's
    # error (B@1002: raw gain 0.47, gain_excess 1.00); the verdict says the rest is noise
    assert doc["gain_excess"] >= 0.5 and doc["gain"] >= 0.4, (doc["gain"], doc["gain_excess"])
    assert "data-driven" in doc["discrepancies"][1] and "data-driven" in entry["description"]
    # the extended case carries the term, designcalc simulates it, and it explains the record
    ext = out / "extended_case.toml"
    assert '[[extra_torque]]\nterm = "load_friction"' in ext.read_text()
    assert main(["simulate", str(ext), "--out", str(tmp_path / "sim")]) == 0
    again = run_diagnosis(parse_case(ext.read_text()).model, [read_measured(csv)])
    assert again.causes == ("none",) and again.verdict == "explained" and again.extension == []
    return entry, mu, f"{doc['gain']:.2f} (beyond the noise {doc['gain_excess']:.2f})"


def test_load_friction_record_is_extended_with_the_load_friction_term(tmp_path):
    entry, mu, gain = _check_load_friction(tmp_path, _scenario("B/load_friction/0"))
    print(f"\nB/load_friction/0: mu = {entry['value']:.5f} +/- {entry['stderr']:.1g} (truth {mu:.5f}), gain {gain}")


@pytest.mark.slow
@pytest.mark.parametrize("name, seed", [("A/load_friction/0", None), ("A/load_friction/0", 1001),
                                        ("B/load_friction/0", 1002), ("A/load_friction/0", 1003),
                                        ("B/load_friction/0", 1004)])
def test_load_friction_records_on_new_seeds(tmp_path, name, seed):
    entry, mu, gain = _check_load_friction(tmp_path, _scenario(name, seed))
    print(f"\n{name}@{seed}: mu = {entry['value']:.5f} +/- {entry['stderr']:.1g} (truth {mu:.5f}), gain {gain}")


@pytest.mark.parametrize("name", ["B/none/0", "A/velocity_offset/0"])
def test_records_without_such_an_effect_get_no_extension(tmp_path, name):
    """A null record (explained by the baseline: the term stage is never tried) and a record with a
    velocity sensor offset the vocabulary cannot explain (not explained: the term stage runs and
    must not invent a term)."""
    case, csv, _ = _files(tmp_path, _scenario(name))
    result = run_diagnosis(parse_case(case.read_text()).model, [read_measured(csv)])
    assert result.causes == ("none",) and result.extension == []
    assert result.verdict != "extended"
    assert not any(f.candidate is not None and f.candidate.terms for f in [result.accepted] if f is not None)


def test_terms_are_candidates_of_the_single_inertia_rig_only_and_never_causes():
    import diagnosis_synth as synth

    sdof = parse_case(synth.case_text(synth.rig_parameters())).model
    k = float(sdof.damper.stiffness(sdof.initial_state()[0]))
    ctx = mech.Context(k, float(np.sqrt(k / sdof.inertia)), 1600.0, ("III+", "I+"), velocity_scale=5.0)
    cands = terms.candidates(sdof, ctx)
    names = {c.cause for c in cands}
    assert names == {terms.PREFIX + t for t in ("load_friction", "angle_friction", "stage_friction", "cubic_damping",
                                                "load_damping", "angle_damping", "stage_viscous", "friction_rise")}
    assert all(c.parameters[0].lower == 0.0 == c.parameters[0].nominal < c.parameters[0].upper for c in cands)
    # a combination: causes leave the terms out, the case patch lists every term's table
    drag = mech.candidates(sdof, ctx, ("viscous_damping",))[0]
    a = next(c for c in cands if c.cause == "term:load_friction")
    b = next(c for c in cands if c.cause == "term:stage_viscous" and c.variant == "III+")
    both = mech.combine(drag, a, b)
    assert both.causes == ("viscous_damping",) and len(both.terms) == 2
    patch = both.case_patch(np.array([1.0, 0.01, 2.0]))
    assert patch["extra_torque"] == [{"term": "load_friction", "coefficient": 0.01},
                                     {"term": "stage_viscous", "coefficient": 2.0, "stage": "III+"}]
    model = both.build(sdof, np.array([1.0, 0.01, 2.0]))
    assert [t.term for t in model.extra_torque] == ["stage_viscous"]
    chain = synth.chain_rig(synth.chain_case_text())
    kc = float(chain.damper.stiffness(chain.initial_angle))
    assert terms.candidates(chain, mech.Context(kc, float(np.sqrt(kc / chain.inertia)), 1600.0, ("III+",))) == []

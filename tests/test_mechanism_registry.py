"""The mechanism registry is the one source of the diagnosis vocabulary (docs/architecture.md,
"Adding a mechanism"): every mechanism is one complete object, the report, the residual hints,
the docs and the test generators read the registry, and no module of the diagnosis dispatches on
the kind of model (ChainRig / SdofStepModel) but through the rig protocol (diagnosis/sdofrig.py)."""

import ast
import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import diagnosis_synth as synth  # noqa: E402
import daq_truth as dq  # noqa: E402
import rig_truth as rt  # noqa: E402

from designcalc.diagnosis import mechanisms as mech  # noqa: E402
from designcalc.diagnosis import residuals  # noqa: E402
from designcalc.diagnosis.chainrig import ChainRig  # noqa: E402
from designcalc.diagnosis.sdofrig import SdofRig, as_rig  # noqa: E402
from designcalc.files.cases import parse_case  # noqa: E402
from designcalc.report.equations import equation  # noqa: E402
from designcalc.app.diagnose import mechanism_equation  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DIAGNOSIS = ROOT / "designcalc" / "diagnosis"

#: the JSON contract (docs/diagnosis.md, "Candidate vocabulary"): changing it breaks diagnosis.json readers
CONTRACT = ("stage_damping", "viscous_damping", "coulomb_friction", "hysteresis_level", "stiffness_error",
            "spline_compliance", "hysteresis_asymmetry", "quadratic_drag", "stribeck_friction")
NUISANCE_CONTRACT = ("initial_angle", "trigger_delay", "torque_levels", "torque_gain", "start_angle")


def test_registry_names_are_the_contract():
    assert tuple(mech.REGISTRY) == CONTRACT
    assert mech.vocabulary() == CONTRACT + ("none",)
    assert mech.NUISANCES == NUISANCE_CONTRACT and mech.NONE == "none"
    assert tuple(mech.BUILDERS) == CONTRACT


@pytest.mark.parametrize("name", CONTRACT)
def test_every_mechanism_is_complete(name):
    m = mech.mechanism(name)
    assert m.name == name and callable(m.candidates)
    for field in ("equation", "description", "citation", "words", "validity"):
        value = getattr(m, field)
        assert isinstance(value, str) and len(value.strip()) > 10, (name, field)
    assert m.status in ("SEED", "DERIVED", "RECON"), m.status
    assert re.search(r"\b(19|20)\d\d\b", m.citation), m.citation  # an author-year citation
    assert m.validity.count(". ") == 0, "the validity range is one sentence"
    if m.absent is not None:
        assert m.expressible is not None, "a mechanism that may be absent says when it is expressible"
    for structure, rank, phrase in m.hints:
        assert structure in ("natural_frequency", "stage") and isinstance(rank, int) and name in phrase


@pytest.mark.parametrize("name", CONTRACT)
def test_the_report_renders_an_equation_for_each_mechanism(name):
    latex, desc, cite, status = mechanism_equation(name)
    block = equation(latex, desc, cite, status)
    assert block is not None


def test_the_vocabulary_the_docs_show_is_the_registry():
    text = (ROOT / "docs" / "diagnosis.md").read_text(encoding="utf-8")
    table = text.split("## Candidate vocabulary", 1)[1].split("\n\n", 2)[1]
    causes = tuple(c for c in re.findall(r"^\| `(\w+)` \|", table, flags=re.M) if c != "cause")
    assert causes == mech.vocabulary()
    arch = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    walkthrough = arch.split("## Adding a mechanism", 1)[1]
    for field in ("name", "candidates", "equation", "description", "citation", "status", "words", "validity",
                  "hints", "absent", "expressible"):
        assert f"`{field}`" in walkthrough, field
    assert all(f.name in walkthrough for f in mech.Mechanism.__dataclass_fields__.values())


def test_the_test_generators_derive_or_match_the_vocabulary():
    assert synth.MECHANISMS == tuple(m for m in mech.vocabulary() if m not in mech.ABSENT)
    # the chain rigs: every mechanism but the velocity-dependent ones (absent there: no such law)
    assert set(synth.CHAIN_MECHANISMS) | {"quadratic_drag", "stribeck_friction"} == set(mech.vocabulary())
    # the independent rig simulators implement the mechanisms themselves (no designcalc import):
    # a new mechanism is added there too
    sdof = parse_case(synth.case_text(synth.rig_parameters())).model
    # hysteresis_asymmetry needs a record that visits both sides (the rig suite's releases come to
    # rest on the drive side): its independent records are made in tests/test_hysteresis_asymmetry.py
    own_generator = ("hysteresis_asymmetry",)
    assert rt.VOCABULARY == tuple(m for m in mech.REGISTRY if m not in mech.absent(sdof) and m not in own_generator)
    assert set(dq.CHAIN_VOCABULARY) <= set(mech.REGISTRY)


def test_absent_and_residual_hints_come_from_the_registry():
    sdof = parse_case(synth.case_text(synth.rig_parameters())).model
    assert mech.absent(sdof) == {"spline_compliance": mech.mechanism("spline_compliance").absent}
    assert mech.ABSENT == {m.name: m.absent for m in mech.mechanisms() if m.absent}
    assert {"spline_compliance", "quadratic_drag", "stribeck_friction"} <= set(mech.ABSENT)
    assert as_rig(sdof).contacts == () and isinstance(as_rig(sdof), SdofRig)
    assert mech.hints("stage", stage="II+") == ("its stiffness (stiffness_error in II+)",
                                                 "its hysteresis (hysteresis_level)", "its damping (stage_damping)")
    assert mech.hints("natural_frequency") == ("stiffness_error", "stage_damping", "viscous_damping")
    # every mechanism name the residual analysis still writes in its own sentences is registered
    source = Path(residuals.__file__).read_text(encoding="utf-8")
    named = set(re.findall(r"\(([a-z]+_[a-z_]+)[ ,)]", source))
    assert {"spline_compliance", "coulomb_friction", "stiffness_error"} <= named
    assert {n for n in named if n.endswith(("_damping", "_friction", "_level", "_error", "_compliance"))} \
        <= set(mech.REGISTRY)


def test_the_cli_ranking_vocabulary_is_the_registry():
    """diagnosis.json's ``absent`` and ``ranking`` causes come from the registry (the ranking of a
    single-inertia diagnosis holds every expressible mechanism and the baseline)."""
    from designcalc.diagnosis import ABSENT, vocabulary

    assert vocabulary is mech.vocabulary and ABSENT is mech.ABSENT


def _isinstance_on_model_kinds(path: Path) -> list[int]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance" and len(node.args) == 2:
            names = {n.id for n in ast.walk(node.args[1]) if isinstance(n, ast.Name)}
            names |= {n.attr for n in ast.walk(node.args[1]) if isinstance(n, ast.Attribute)}
            if names & {"ChainRig", "SdofStepModel", "SdofRig"}:
                lines.append(node.lineno)
    return lines


def test_no_dispatch_on_the_model_kind_in_the_diagnosis():
    found = {str(p.relative_to(ROOT)): ln for p in sorted(DIAGNOSIS.rglob("*.py"))
             if (ln := _isinstance_on_model_kinds(p))}
    assert not found, f"isinstance on ChainRig/SdofStepModel (use the rig protocol of sdofrig.py): {found}"


def test_both_model_kinds_implement_the_protocol():
    protocol = ("contacts", "starts_at_static_rest", "heavy_simulation", "with_damper", "with_torques",
                "with_excitation", "damper_key", "with_viscous_damping", "viscous_damping_patch", "coulomb_range",
                "with_coulomb_torque", "coulomb_key", "implied_patch", "initial_twist", "visited_span", "sample")
    for cls in (ChainRig, SdofRig):
        missing = [name for name in protocol if not hasattr(cls, name) and name not in cls.__dataclass_fields__]
        assert not missing, (cls.__name__, missing)


def test_one_parameter_type_for_the_diagnosis_and_the_fit():
    """A mechanism's fitted parameter and a fit's [[free]] parameter are the same type
    (designcalc.optimize.Parameter): bounds, log scale, unit-cube mapping."""
    from designcalc import optimize
    from designcalc.files import targets
    from designcalc.files.paths import resolve

    assert mech.ParameterSpec is optimize.Parameter and targets.Free is optimize.Parameter
    case = parse_case(synth.case_text(synth.rig_parameters()))
    free = optimize.Parameter.of_path(resolve(case, "damper.hysteresis_scale", "test"), 0.5, 2.0, log=True)
    assert free.text == "damper.hysteresis_scale" and free.value == free.nominal == 1.0 and free.also == ()
    for p in (free, optimize.Parameter("c", "N·m", 0.0, 4.0, 1.0)):
        for u in (0.0, 0.3, 1.0):
            assert p.coordinate(p.at(u)) == pytest.approx(u, abs=1e-12)
    assert free.at(0.5) == pytest.approx(1.0)  # the geometric middle of [0.5, 2]

"""Sizing relations (Krak 2016, Eqs. 1-10): round-trips, derivations, dimensional consistency."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from designcalc.sizing import derive
from designcalc.sizing.dimensions import check_relation, dimension_of
from designcalc.sizing.equations import CONSTRAINTS, PRINTED, RELATIONS, SYMBOLS
from designcalc.sizing.solve import evaluate, solutions, solve_for, solver

CASES = [(key, unknown) for key, rel in RELATIONS.items() for unknown in rel.unknowns]


def _base_values(key: str, seed: int = 7) -> dict:
    """Positive values for the right-hand side symbols and the resulting left-hand side."""
    rel = RELATIONS[key]
    rng = np.random.default_rng(seed)
    values = {}
    for name in sorted(n for n in rel.unknowns if SYMBOLS[n].symbol != rel.lhs):
        values[name] = float(rng.uniform(0.5, 2.0))
    if key in ("stiffness_III",):
        values["Theta_III"] = values["Theta_II"] + 0.3
        values["T_KIII"] = values["T_KII"] + 1.0
    if key in ("eq9_lower", "eq9_upper", "eq10", "eq10_min"):
        values["T_KII"] = values["T_A"] + 0.7
        values["T_KIII"] = values["T_A"] + 1.9
    if key == "eq4":  # keep J_A > 0
        values["J_B"] = 0.1 * values["K_III"] * (values["tau_n"] / (2 * math.pi))**2
    if key == "eq5_tail":  # a tail shorter than the arm
        values["L_x"] = 1.3 * values["L_A"]
    values = {k: v for k, v in values.items() if k in rel.unknowns}
    values[_lhs_name(key)] = float(evaluate(key, **values))
    return values


def _lhs_name(key):
    return next(n for n, info in SYMBOLS.items() if info.symbol == RELATIONS[key].lhs)


@pytest.mark.parametrize("key,unknown", CASES)
def test_every_relation_round_trips_for_every_unknown(key, unknown):
    values = _base_values(key)
    truth = values.pop(unknown)
    roots = solutions(key, unknown, **values)
    # 1e-9: the closed-form roots (cubic formula for Eq. 3 in L_x, L_y) lose a few digits to
    # cancellation, far below any engineering tolerance
    assert any(math.isclose(r, truth, rel_tol=1e-9) for r in roots), (key, unknown, truth, roots)


def test_solver_is_cached_and_returns_floats():
    assert solver("eq10", "d") is solver("eq10", "d")
    d = solve_for("eq10", "d", p_max=690e3, T_KIII=2000.0, T_A=60.0, L_A=0.68)
    assert isinstance(d, float)
    # by hand: d = sqrt(2 (2000 - 60) / (pi 0.68 690e3)) = sqrt(3880 / 1.474035e6)
    #        = sqrt(2.63222e-3) = 0.051305 m
    assert d == pytest.approx(math.sqrt(3880 / (math.pi * 0.68 * 690e3)), rel=1e-12)
    assert d == pytest.approx(0.051305, abs=1e-6)


def test_solve_for_refuses_ambiguous_roots():
    # Eq. 3 is quadratic in L_A: two positive roots for a tailed bar
    vals = dict(J_A=1.0, rho=7850.0, L_x=0.8, L_y=0.05, L_z=0.05)
    roots = [r for r in solutions("eq3", "L_A", **vals) if r > 0]
    if len(roots) > 1:
        with pytest.raises(ValueError, match="positive roots"):
            solve_for("eq3", "L_A", **vals)


def test_unknown_symbol_is_refused():
    with pytest.raises(KeyError):
        solver("eq5", "E")


# ------------------------------------------------------------------ derivations == transcription
def test_eq3_derived_by_integration_equals_transcription():
    assert sp.simplify(derive.arm_inertia() - RELATIONS["eq3"].rhs) == 0


def test_eq5_derived_weight_moment_equals_transcription():
    assert sp.simplify(derive.weight_moment(False) - RELATIONS["eq5"].rhs) == 0
    assert sp.simplify(derive.weight_moment(True) - RELATIONS["eq5_tail"].rhs) == 0
    from designcalc.sizing.equations import L_A, L_x
    assert sp.simplify(RELATIONS["eq5_tail"].rhs.subs(L_x, L_A) - RELATIONS["eq5"].rhs) == 0


def test_eq6_derived_from_euler_bernoulli_equals_corrected_transcription():
    assert sp.simplify(derive.flexural_period() - RELATIONS["eq6"].rhs) == 0
    _, det = derive.cantilever_characteristic()
    x = derive.x_
    assert sp.simplify(det - 2 * (1 + sp.cos(x) * sp.cosh(x))) == 0


def test_cantilever_roots_match_the_literature():
    # Blevins, Formulas for natural frequency and mode shape, Table 8-1: 1.87510407, 4.69409113
    r1, r2 = derive.cantilever_roots(2)
    assert r1 == pytest.approx(1.87510407, abs=1e-8)
    assert r2 == pytest.approx(4.69409113, abs=1e-8)
    for r in (r1, r2):
        assert abs(math.cos(r) * math.cosh(r) + 1.0) < 1e-10


def test_steel_arm_frequency_constant_of_equations_md():
    # equations.md section 1: steel, L_y/L_A = 0.1 gives f_1 ~ 81.5 Hz*m / L_A
    x1 = derive.cantilever_roots(1)[0]
    tau = evaluate("eq6", x_r=x1, L_A=1.0, L_y=0.1, E=200e9, rho=7850.0)
    assert 1.0 / tau == pytest.approx(81.5, abs=0.1)


# ------------------------------------------------------------------ dimensions
@pytest.mark.parametrize("key", list(RELATIONS))
def test_every_corrected_relation_is_dimensionally_consistent(key):
    result = check_relation(RELATIONS[key])
    assert result.consistent, result.reason


def test_printed_eq4_is_rejected():
    result = check_relation(PRINTED["eq4"])
    assert not result.consistent
    assert "sum of unlike dimensions" in result.reason


def test_printed_eq6_is_rejected():
    result = check_relation(PRINTED["eq6"])
    assert not result.consistent
    # the printed form has units s/m^2 when beta_1 = 1.875 is dimensionless
    assert "length^-2" in result.rhs_dimension


def test_dimension_of_rejects_dimensional_function_argument():
    from designcalc.sizing.dimensions import DimensionMismatch
    from designcalc.sizing.equations import L_A
    with pytest.raises(DimensionMismatch):
        dimension_of(sp.sin(L_A))


def test_constraints_carry_citations_and_latex():
    for c in CONSTRAINTS.values():
        assert c.citation.startswith("Krak 2016, Eq.")
        assert c.latex


def test_symbol_table_is_complete():
    for rel in list(RELATIONS.values()):
        for name in rel.unknowns:
            info = SYMBOLS[name]
            assert info.description
        assert rel.citation.startswith("Krak 2016")
        assert rel.tag in ("SEED", "FIX", "DERIVED")
    assert RELATIONS["eq4"].tag == "FIX" and RELATIONS["eq6"].tag == "FIX"

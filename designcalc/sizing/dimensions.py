"""Dimensional-consistency check of the sizing relations (sympy.physics.units).

Each symbol carries a physical dimension (:data:`designcalc.sizing.equations.SYMBOLS`). The
dimension of an expression is built bottom-up: a product multiplies dimensions, a power raises
them (rational exponents), a sum requires every term to have the same dimension, and the argument
of a transcendental function (sin, cos, exp, ...) must be dimensionless. A relation is consistent
when both sides have the same dimension. Angles are dimensionless (SI), so a torsional stiffness
[N·m/rad] has the dimension of a torque.

This is what catches the two misprints of Krak 2016: the printed Eq. 4 adds a stiffness, a squared
time and an inertia; the printed Eq. 6 (with the dimensionless wave number β₁ = 1.875 the text
quotes) gives a period in s/m².
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.physics.units import Dimension
from sympy.physics.units.systems.si import dimsys_SI

from .equations import PRINTED_DIMENSIONS, SYMBOLS, Relation

_DIMS: dict[sp.Symbol, Dimension] = {info.symbol: info.dimension for info in SYMBOLS.values()}
_DIMS.update(PRINTED_DIMENSIONS)


class DimensionMismatch(ValueError):
    """Raised when the terms of a sum, or the two sides of a relation, differ in dimension."""


def _same(a: Dimension, b: Dimension) -> bool:
    return dimsys_SI.equivalent_dims(a, b)


def _show(dim: Dimension) -> str:
    deps = dimsys_SI.get_dimensional_dependencies(dim)
    if not deps:
        return "1"
    return "·".join(f"{k.name if hasattr(k, 'name') else k}^{v}" if v != 1 else f"{k.name if hasattr(k, 'name') else k}"
                    for k, v in sorted(deps.items(), key=lambda kv: str(kv[0])))


def dimension_of(expr: sp.Expr, dims: dict[sp.Symbol, Dimension] | None = None) -> Dimension:
    """The physical dimension of ``expr``; raises :class:`DimensionMismatch` when inconsistent."""
    dims = _DIMS if dims is None else dims
    if expr.is_Number or expr in (sp.pi, sp.E):
        return Dimension(1)
    if expr.is_Symbol:
        if expr not in dims:
            raise KeyError(f"no dimension for symbol {expr}")
        return dims[expr]
    if expr.is_Mul:
        out = Dimension(1)
        for arg in expr.args:
            out = out * dimension_of(arg, dims)
        return out
    if expr.is_Pow:
        base, exponent = expr.args
        if not exponent.is_Rational:
            if not _same(dimension_of(exponent, dims), Dimension(1)) or not _same(dimension_of(base, dims), Dimension(1)):
                raise DimensionMismatch(f"non-rational power of a dimensional quantity in {expr}")
            return Dimension(1)
        return dimension_of(base, dims) ** exponent
    if expr.is_Add:
        terms = [(arg, dimension_of(arg, dims)) for arg in expr.args]
        first_arg, first = terms[0]
        for arg, dim in terms[1:]:
            if not _same(dim, first):
                raise DimensionMismatch(f"sum of unlike dimensions: {sp.sstr(first_arg)} [{_show(first)}] "
                                        f"+ {sp.sstr(arg)} [{_show(dim)}]")
        return first
    if isinstance(expr, sp.Function):
        for arg in expr.args:
            if not _same(dimension_of(arg, dims), Dimension(1)):
                raise DimensionMismatch(f"argument of {expr.func.__name__} is not dimensionless: {expr}")
        return Dimension(1)
    raise TypeError(f"cannot take the dimension of {expr!r}")


@dataclass(frozen=True)
class DimensionCheck:
    """Outcome of :func:`check_relation`: ``consistent`` and, if not, the reason."""

    key: str
    citation: str
    consistent: bool
    reason: str
    lhs_dimension: str
    rhs_dimension: str

    def to_dict(self) -> dict:
        return dict(key=self.key, citation=self.citation, consistent=self.consistent, reason=self.reason,
                    lhs_dimension=self.lhs_dimension, rhs_dimension=self.rhs_dimension)


def check_relation(relation: Relation) -> DimensionCheck:
    """Check that both sides of a relation are well formed and of the same dimension."""
    try:
        left = dimension_of(relation.lhs)
    except DimensionMismatch as exc:
        return DimensionCheck(relation.key, relation.citation, False, f"left side: {exc}", "?", "?")
    try:
        right = dimension_of(relation.rhs)
    except DimensionMismatch as exc:
        return DimensionCheck(relation.key, relation.citation, False, f"right side: {exc}", _show(left), "?")
    if not _same(left, right):
        return DimensionCheck(relation.key, relation.citation, False,
                              f"left side is [{_show(left)}], right side is [{_show(right)}]",
                              _show(left), _show(right))
    return DimensionCheck(relation.key, relation.citation, True, "", _show(left), _show(right))

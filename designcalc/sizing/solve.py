"""Solve any sizing relation for any of its symbols: sympy once, lambdify once, floats after.

:func:`solver` solves a relation of :data:`designcalc.sizing.equations.RELATIONS` for one unknown
with ``sympy.solve`` and lambdifies every root over the remaining symbols (in sorted name order);
both steps are cached, so numeric callers only ever evaluate NumPy functions on floats or arrays.

Roots are evaluated in complex arithmetic (a cubic's real roots can pass through complex
intermediates) and only the real ones are returned (imaginary part below 1e-9 of the magnitude,
well above the round-off of the closed-form root expressions).

Examples
--------
>>> from designcalc.sizing.solve import solve_for
>>> round(solve_for("eq10", "d", p_max=690e3, T_KIII=2000.0, T_A=60.0, L_A=0.68), 5)
0.05131
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np
import sympy as sp

from .equations import NAME_OF, RELATIONS, SYMBOLS

#: relative size of an imaginary part below which a root counts as real
IMAG_TOL = 1e-9


@dataclass(frozen=True)
class SolvedRelation:
    """Roots of one relation for one unknown.

    Attributes
    ----------
    key, unknown : str
    arguments : tuple of str
        Names of the known symbols, the order of the lambdified function's arguments.
    roots : tuple of sympy.Expr
        Every root sympy found (the symbols are declared positive, which removes roots that are
        negative for all positive inputs).
    function : callable
        ``function(*arguments) -> tuple`` of the roots, NumPy-vectorized.
    """

    key: str
    unknown: str
    arguments: tuple[str, ...]
    roots: tuple[sp.Expr, ...]
    function: Callable

    def real_roots(self, **values: float) -> list[float]:
        """Real roots [SI unit of the unknown] for scalar known values (keyword per argument)."""
        args = _arguments(self, values)
        out = []
        for value in self.function(*[complex(a) for a in args]):
            z = complex(value)
            if np.isfinite(z.real) and np.isfinite(z.imag) and abs(z.imag) <= IMAG_TOL * max(abs(z), 1e-300):
                out.append(z.real)
        return out


def _arguments(solved: SolvedRelation, values: dict) -> list[float]:
    missing = [a for a in solved.arguments if a not in values]
    extra = [k for k in values if k not in solved.arguments]
    if missing or extra:
        raise TypeError(f"relation {solved.key} solved for {solved.unknown} needs {list(solved.arguments)}; "
                        f"missing {missing}, unexpected {extra}")
    return [float(values[a]) for a in solved.arguments]


@lru_cache(maxsize=None)
def solver(key: str, unknown: str) -> SolvedRelation:
    """Solve relation ``key`` for symbol ``unknown`` (cached)."""
    rel = RELATIONS[key]
    if unknown not in rel.unknowns:
        raise KeyError(f"{unknown} is not a symbol of relation {key} ({', '.join(rel.unknowns)})")
    sym = SYMBOLS[unknown].symbol
    roots = tuple(sp.solve(sp.Eq(rel.lhs, rel.rhs), sym))
    if not roots:
        raise ValueError(f"sympy found no closed-form root of {key} for {unknown}")
    arguments = tuple(n for n in rel.unknowns if n != unknown)
    function = sp.lambdify([SYMBOLS[a].symbol for a in arguments], roots, modules="numpy")
    return SolvedRelation(key, unknown, arguments, roots, function)


def solutions(key: str, unknown: str, **values: float) -> list[float]:
    """All real roots of relation ``key`` for ``unknown`` given the other symbols [SI]."""
    return solver(key, unknown).real_roots(**values)


def solve_for(key: str, unknown: str, **values: float) -> float:
    """The unique positive real root of relation ``key`` for ``unknown`` [SI].

    Raises
    ------
    ValueError
        When there is no positive root or more than one (then call :func:`solutions`).
    """
    roots = sorted({round(r, 12): r for r in solutions(key, unknown, **values) if r > 0}.values())
    if len(roots) != 1:
        raise ValueError(f"relation {key} has {len(roots)} positive roots for {unknown}: {roots}")
    return roots[0]


@lru_cache(maxsize=None)
def evaluator(key: str) -> tuple[tuple[str, ...], Callable]:
    """(argument names, NumPy function) of the right-hand side of relation ``key`` (cached)."""
    rel = RELATIONS[key]
    arguments = tuple(sorted(NAME_OF[s] for s in rel.rhs.free_symbols))
    return arguments, sp.lambdify([SYMBOLS[a].symbol for a in arguments], rel.rhs, modules="numpy")


def evaluate(key: str, **values):
    """Evaluate the right-hand side of relation ``key`` (floats or NumPy arrays) [SI of its lhs].

    Extra keyword values are ignored, so a dictionary of all known quantities can be passed.
    """
    arguments, function = evaluator(key)
    missing = [a for a in arguments if a not in values]
    if missing:
        raise TypeError(f"relation {key} needs {list(arguments)}; missing {missing}")
    return function(*[values[a] for a in arguments])

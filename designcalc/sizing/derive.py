"""Derivations of the rig relations from first principles (Krak 2016, Eqs. 3, 5, 6).

Each function returns the derived right-hand side as a sympy expression over the symbols of
:mod:`designcalc.sizing.equations`; the tests check that it equals the transcribed (corrected)
relation symbolically.

* Eq. 3: the bar occupies s ∈ [L_A − L_x, L_A] along the arm (s from the shaft axis),
  y ∈ [−L_y/2, L_y/2], z ∈ [−L_z/2, L_z/2]; J_A = ∫ ρ (s² + y²) dV about the shaft axis (z).
* Eq. 5: the arm horizontal, the weight moment about the shaft axis is T_A = ∫ ρ g s dV.
* Eq. 6: Euler–Bernoulli beam E I w'''' + ρ A ẅ = 0, clamped at the shaft (s = 0), free at
  s = L_A, bending in the plane of rotation (I = L_z L_y³/12, A = L_y L_z). The clamped-free
  boundary conditions give the characteristic equation cos x cosh x = −1 with x = β L_A, whose
  roots are found numerically; ω_r = (x_r/L_A)² (E I/ρ A)^½.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp
from scipy.optimize import brentq

from .equations import E, L_A, L_x, L_y, L_z, g, rho, x_r

s_, y_, z_ = sp.symbols("s y z", real=True)


@lru_cache(maxsize=None)
def arm_inertia() -> sp.Expr:
    """J_A [kg·m²] of the bar about the shaft axis by integration (Krak 2016, Eq. 3).

    Valid for a rigid prismatic bar of uniform density whose far end is at L_A from the axis
    (0 < L_x; a tail of L_x − L_A behind the axis when L_x > L_A).
    """
    integrand = rho * (s_**2 + y_**2)
    out = sp.integrate(integrand, (z_, -L_z / 2, L_z / 2), (y_, -L_y / 2, L_y / 2), (s_, L_A - L_x, L_A))
    return sp.expand(out)


@lru_cache(maxsize=None)
def weight_moment(tail: bool = False) -> sp.Expr:
    """T_A [N·m] of the horizontal bar's weight about the shaft axis (Krak 2016, Eq. 5).

    With ``tail=False`` the bar ends at the axis (L_x = L_A, the paper's Eq. 5); with ``tail=True``
    it extends L_x − L_A behind the axis, whose weight counteracts.
    """
    start = (L_A - L_x) if tail else sp.Integer(0)
    out = sp.integrate(rho * g * s_, (z_, -L_z / 2, L_z / 2), (y_, -L_y / 2, L_y / 2), (s_, start, L_A))
    return sp.factor(out)


# ---------------------------------------------------------------------------- Euler-Bernoulli
x_ = sp.Symbol("x", positive=True)


@lru_cache(maxsize=None)
def cantilever_characteristic() -> tuple[sp.Matrix, sp.Expr]:
    """Boundary-condition matrix and its determinant for the clamped-free beam.

    Mode shape X(s) = C1 cos βs + C2 sin βs + C3 cosh βs + C4 sinh βs with x = β L_A. The
    conditions X(0) = X'(0) = 0 (clamped) and X''(L_A) = X'''(L_A) = 0 (free) are a linear system
    M·C = 0 (rows divided by β^k); non-trivial modes need det M = 0, and det M simplifies to
    2 (1 + cos x cosh x).
    """
    beta, s = sp.symbols("beta s", positive=True)
    basis = [sp.cos(beta * s), sp.sin(beta * s), sp.cosh(beta * s), sp.sinh(beta * s)]
    rows = []
    for order, at in ((0, 0), (1, 0), (2, L_A), (3, L_A)):
        row = [sp.diff(f, s, order).subs(s, at) / beta**order for f in basis]
        rows.append([sp.simplify(v.subs(beta, x_ / L_A)) for v in row])
    matrix = sp.Matrix(rows)
    det = sp.simplify(matrix.det())
    return matrix, det


def cantilever_roots(count: int = 2) -> tuple[float, ...]:
    """The first ``count`` roots x_r of cos x cosh x = −1 [-] (clamped-free beam).

    f(x) = cos x cosh x + 1 changes sign exactly once on each ((r − 1)π, rπ) (cos x changes sign
    once there and |cosh x| > 1), so brentq brackets the r-th root there.
    Known values: 1.87510407, 4.69409113, 7.85475744.
    """
    f = lambda x: np.cos(x) * np.cosh(x) + 1.0  # noqa: E731
    return tuple(float(brentq(f, (r - 1) * np.pi, r * np.pi, xtol=1e-14)) for r in range(1, count + 1))


@lru_cache(maxsize=None)
def flexural_period() -> sp.Expr:
    """τ_r [s] of flexural mode r of the arm from Euler–Bernoulli theory (Krak 2016, Eq. 6, corrected).

    ω_r = β_r² (E I / ρ A)^½ with β_r = x_r / L_A, I = L_z L_y³/12, A = L_y L_z; τ_r = 2π/ω_r.
    Valid for a slender arm (L_y/L_A ≈ 0.1; shear and rotary inertia neglected) rigidly clamped at
    the shaft axis.
    """
    inertia_moment = L_z * L_y**3 / 12
    area = L_y * L_z
    beta = x_r / L_A
    omega = beta**2 * sp.sqrt(E * inertia_moment / (rho * area))
    return sp.simplify(2 * sp.pi / omega)

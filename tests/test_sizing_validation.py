"""Independent numerical checks of the sizing relations (not derived from the same sympy code).

* Eq. 3 and Eq. 5 against scipy quadrature of the bar's mass distribution.
* Eq. 6 (corrected) against a finite-element Euler-Bernoulli cantilever (Hermite cubic elements,
  consistent mass), which converges to the exact frequencies as h^4.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import tplquad
from scipy.linalg import eigh

from designcalc.sizing.derive import cantilever_roots
from designcalc.sizing.solve import evaluate


@pytest.mark.parametrize("L_A,L_x,L_y,L_z", [(0.68, 0.68, 0.068, 0.051), (0.5, 0.7, 0.06, 0.03)])
def test_eq3_and_eq5_against_quadrature(L_A, L_x, L_y, L_z):
    rho, g = 7850.0, 9.80665
    # s along the arm from the shaft axis, y across (in the plane of rotation), z along the shaft
    J, _ = tplquad(lambda z, y, s: rho * (s * s + y * y), L_A - L_x, L_A, -L_y / 2, L_y / 2, -L_z / 2, L_z / 2)
    T, _ = tplquad(lambda z, y, s: rho * g * s, L_A - L_x, L_A, -L_y / 2, L_y / 2, -L_z / 2, L_z / 2)
    vals = dict(rho=rho, g=g, L_A=L_A, L_x=L_x, L_y=L_y, L_z=L_z)
    # quadrature of polynomials is exact to round-off: 1e-10
    assert float(evaluate("eq3", **vals)) == pytest.approx(J, rel=1e-10)
    assert float(evaluate("eq5_tail", **vals)) == pytest.approx(T, rel=1e-10)
    if L_x == L_A:
        assert float(evaluate("eq5", **vals)) == pytest.approx(T, rel=1e-10)


def fe_cantilever_frequencies(length, E, rho, L_y, L_z, n_elements=40, modes=2):
    """First natural frequencies [Hz] of a clamped-free beam bending about z (height L_y)."""
    EI = E * L_z * L_y**3 / 12.0
    mA = rho * L_y * L_z
    h = length / n_elements
    k = EI / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                              [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    m = mA * h / 420.0 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                   [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    n = 2 * (n_elements + 1)
    K = np.zeros((n, n))
    M = np.zeros((n, n))
    for e in range(n_elements):
        idx = slice(2 * e, 2 * e + 4)
        K[idx, idx] += k
        M[idx, idx] += m
    K, M = K[2:, 2:], M[2:, 2:]  # clamp w and w' at the shaft end
    w2 = eigh(K, M, eigvals_only=True, subset_by_index=[0, modes - 1])
    return np.sqrt(w2) / (2 * math.pi)


def test_corrected_eq6_against_finite_elements():
    L_A, L_y, L_z, E, rho = 0.68, 0.068, 0.051, 200e9, 7850.0
    fe = fe_cantilever_frequencies(L_A, E, rho, L_y, L_z)
    eq6 = [1.0 / float(evaluate("eq6", x_r=x, L_A=L_A, L_y=L_y, E=E, rho=rho)) for x in cantilever_roots(2)]
    # 40 cubic elements: discretization error ~1e-8 for mode 1 and ~1e-7 for mode 2
    assert eq6[0] == pytest.approx(fe[0], rel=1e-6)
    assert eq6[1] == pytest.approx(fe[1], rel=1e-6)
    # the printed Eq. 6 (beta_1 = 1.875 dimensionless) would give a period in s/m^2: numerically
    # 2 pi / (1.875^2 * sqrt(E L_y^2 / 12 rho)), a "frequency" off by the factor L_A^2
    printed_f = 1.875**2 * math.sqrt(E * L_y**2 / (12 * rho)) / (2 * math.pi)
    assert printed_f / fe[0] == pytest.approx(L_A**2, rel=1e-3)

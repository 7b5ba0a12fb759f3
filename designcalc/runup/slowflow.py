"""Linear passage through resonance: the universal Emax and Ωp curves, computed here.

For the linear oscillator θ'' + 2ζ ω_n θ' + ω_n² θ = (γa ω_n²) cos ψ with ψ' = Ω(t) = ω_n ± α t,
write θ = b e^{iω_n t} + c.c. (variation of parameters, averaging over the fast phase) and
u = √ᾱ ω_n t with ᾱ = α/ω_n².  With b = γa/(2√ᾱ) B the slow flow is (notes §5 [DERIVED])

    dB/du = −x B − (i/2) e^{±iu²/2},        x = ζ/√ᾱ,                                   (SF)

so the envelope E = 2|b| = (γa/√ᾱ) |B| and the excitation frequency Ω/ω_n − 1 = ±√ᾱ u depend on
x only: **Emax·√ᾱ/γa = G(x) = max_u |B|** and **(Ωp/ω_n − 1)/√ᾱ = ±D(x)** with D = u at the
maximum (the sign of the sweep).  Run-up and run-down give the same G and D in (SF) (complex
conjugation); they differ only at higher order in √ᾱ, which the direct integration in the tests
shows (≈ 1 % at ᾱ = 0.03).

Limits (checked in ``tests/test_runup_slowflow.py``):

* undamped, x → 0: B(u) = −(i/2)∫_{−∞}^u e^{is²/2} ds (Cornu spiral): G(0) = 1.4672, D(0) = 2.1575;
* slow sweep, x → ∞: quasi-steady B = −(i/2) e^{iu²/2}/(x + iu) ⇒ G → 1/(2x) (Emax → γa/(2ζ))
  and the maximum is delayed: D → 2/x (a delay Δt = 2/(ζ ω_n) in time) [DERIVED; see
  :func:`slow_sweep_limit`].

References
----------
.. [1] M. Markert, M. Seidler, "Analytically based estimation of the maximum amplitude during
   passage through resonance", Int. J. Solids Struct. 38, 1975–1992, 2001 (the linear theory
   Li 2015 builds on).
.. [2] ``notes/equations.md`` §5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import PchipInterpolator
from scipy.optimize import minimize_scalar

from ..errors import InputError

#: Undamped limits of the universal curves (Fresnel integrals; checked by the tests).
G_UNDAMPED = 1.4672
D_UNDAMPED = 2.1575


@dataclass(frozen=True)
class SlowFlowPeak:
    """Maximum of |B| of (SF) for one x: ``G`` = max|B|, ``D`` = u at the maximum."""

    x: float
    G: float
    D: float


def solve_slow_flow(x: float, u_start: float = -15.0, u_end: float = 15.0, rtol: float = 1e-11):
    """Integrate (SF) for a run-up, in the rotating form C = B e^{−iu²/2}.

    dC/du = −(x + iu) C − i/2 has no oscillating forcing; |B| = |C|.  The start is the
    quasi-steady asymptotic series C = Σ c_n (x+iu)^{−(2n+1)}, c_0 = −i/2, c_{n+1} = (2n+1) i c_n
    (four terms: relative error below 1e-8 at u = −15).

    Parameters
    ----------
    x : float
        ζ/√ᾱ [-] (≥ 0).
    u_start, u_end : float
        Slow-time range [-]; the global maximum of |B| lies in (0, 2.2] for every x ≥ 0.
    rtol : float
        DOP853 relative tolerance.

    Returns
    -------
    OdeSolution: ``sol(u)`` returns (Re C, Im C).
    """
    if not (math.isfinite(x) and x >= 0):
        raise InputError("x", x, "must be >= 0")
    z = x + 1j * u_start
    c, c0 = 0j, -0.5j
    for n in range(4):
        c += c0 * z ** (-(2 * n + 1))
        c0 = (2 * n + 1) * 1j * c0

    def rhs(u, y):
        cc = y[0] + 1j * y[1]
        d = -(x + 1j * u) * cc - 0.5j
        return [d.real, d.imag]

    sol = solve_ivp(rhs, (u_start, u_end), [c.real, c.imag], method="DOP853", rtol=rtol,
                    atol=1e-14, dense_output=True)
    return sol.sol


def slow_flow_magnitude(u, x: float):
    """|B(u)| of (SF) in closed form (run-up from the quasi-steady state at u → −∞) [DERIVED].

    Solving dC/du = −(x+iu)C − i/2 (C = B e^{−iu²/2}) by completing the square,
    C(u) = −(i/2) e^{−xu−iu²/2} ∫_{−∞}^u e^{xs+is²/2} ds = −(i/2) √(π/2) e^{iπ/4} w(z),
    z = e^{−3iπ/4} (u − ix)/√2, with w the Faddeeva function (scipy.special.wofz), so
    |B(u)| = ½ √(π/2) |w(z)|.  Checks: x = 0, u → ∞ gives √(π/2) = 1.2533 (the Fresnel
    integral); the ODE :func:`solve_slow_flow` agrees to 1e-9.
    """
    from scipy.special import wofz

    u = np.asarray(u, dtype=float)
    z = np.exp(-0.75j * np.pi) * (u - 1j * x) / math.sqrt(2.0)
    return 0.5 * math.sqrt(0.5 * math.pi) * np.abs(wofz(z))


def slow_flow_peak(x: float, method: str = "closed") -> SlowFlowPeak:
    """G(x) = max|B| and D(x) = u at the maximum of (SF) (the first maximum is the global one).

    Parameters
    ----------
    x : float
        ζ/√ᾱ [-] (≥ 0).
    method : {'closed', 'ode'}
        Closed form (:func:`slow_flow_magnitude`) or integration of (SF)
        (:func:`solve_slow_flow`) — the latter is the independent check.
    """
    if not (math.isfinite(x) and x >= 0):
        raise InputError("x", x, "must be >= 0")
    if method == "closed":
        def mag(uu):
            return slow_flow_magnitude(uu, x)
    elif method == "ode":
        sol = solve_slow_flow(x)

        def mag(uu):
            y = sol(uu)
            return np.hypot(y[0], y[1])
    else:
        raise InputError("method", method, "must be 'closed' or 'ode'")
    u = np.linspace(-5.0, 15.0, 8001)
    m = mag(u)
    i = int(np.argmax(m))
    lo, hi = u[max(i - 1, 0)], u[min(i + 1, u.size - 1)]
    res = minimize_scalar(lambda uu: -float(mag(uu)), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-11})
    return SlowFlowPeak(x=float(x), G=float(-res.fun), D=float(res.x))


def slow_sweep_limit(x: float) -> SlowFlowPeak:
    """Asymptotic form for x → ∞ [DERIVED]: G = 1/(2x), D = 2/x.

    With C = B e^{−iu²/2}: dC/du = −(x+iu)C − i/2, whose quasi-steady series is
    C = −(i/2)/(x+iu) + (1/2)/(x+iu)³ + …, so |C|² = [1 + 4xu/(x²+u²)² + …] / (4(x²+u²)).
    Its maximum is at u = 2/x (a delay Δt = 2/(ζ ω_n), notes §5) with |C| = 1/(2x)(1 + O(x⁻⁴)).
    """
    return SlowFlowPeak(x=float(x), G=0.5 / x, D=2.0 / x)


@lru_cache(maxsize=1)
def _table():
    xs = np.concatenate([[0.0], np.geomspace(1e-3, 30.0, 121)])
    peaks = [slow_flow_peak(float(v)) for v in xs]
    return xs, np.array([p.G for p in peaks]), np.array([p.D for p in peaks])


def universal_curves():
    """The tabulated curves (x, G(x), D(x)) of (SF) (closed form; cached)."""
    xs, G, D = _table()
    return xs.copy(), G.copy(), D.copy()


def G_of_x(x):
    """Emax·√ᾱ/γa of the linear oscillator, from (SF) (interpolated; exact limits outside)."""
    xs, G, _ = _table()
    x = np.asarray(x, dtype=float)
    big = x > xs[-1]
    f = PchipInterpolator(np.log(xs[1:]), np.log(G[1:]))
    out = np.where(x <= xs[1], np.interp(x, xs[:2], G[:2]), np.exp(f(np.log(np.clip(x, xs[1], xs[-1])))))
    out = np.where(big, 0.5 / np.maximum(x, 1e-300) * (G[-1] * 2 * xs[-1]), out)
    return out if out.ndim else float(out)


def D_of_x(x):
    """(Ωp/ω_n − 1)/√ᾱ of the linear oscillator for a run-up, from (SF) (run-down: −D)."""
    xs, _, D = _table()
    x = np.asarray(x, dtype=float)
    big = x > xs[-1]
    f = PchipInterpolator(np.log(xs[1:]), D[1:])
    out = np.where(x <= xs[1], np.interp(x, xs[:2], D[:2]), f(np.log(np.clip(x, xs[1], xs[-1]))))
    out = np.where(big, D[-1] * xs[-1] / np.maximum(x, 1e-300), out)
    return out if out.ndim else float(out)

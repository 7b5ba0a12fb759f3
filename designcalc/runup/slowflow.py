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

from .._jit import njit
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


@lru_cache(maxsize=1)
def curve_tables():
    """The interpolation data of :func:`G_of_x` and :func:`D_of_x`, built once per process.

    The curves are monotone cubic (PCHIP, Fritsch–Carlson) interpolants of the tabulated (SF)
    maxima :func:`universal_curves`: log G and D against log x on the 121 points
    x ∈ [1e-3, 30], linear in x on [0, 1e-3], and the slow-sweep limits G ∝ 1/x, D ∝ 1/x
    (:func:`slow_sweep_limit`, scaled to be continuous) beyond x = 30 (notes §5).

    Returns
    -------
    tuple
        ``(x0, x1, x_top, g0, g1, g_tail, d0, d1, d_tail, breaks, coef_G, coef_D)``: the two
        first abscissae and values of the linear piece, the last abscissa x_top = 30 [-], the tail
        constants G(x_top)·2x_top and D(x_top)·x_top [-], the PCHIP breakpoints log x [-] and the
        piecewise-polynomial coefficients (scipy ``PPoly`` layout, shape (4, 120)) of log G and
        of D in the local variable log x − breaks[i].
    """
    xs, G, D = _table()
    lx = np.log(xs[1:])
    fg = PchipInterpolator(lx, np.log(G[1:]))
    fd = PchipInterpolator(lx, D[1:])
    breaks, coef_g, coef_d = (np.array(a, dtype=float, order="C") for a in (fg.x, fg.c, fd.c))
    for a in (breaks, coef_g, coef_d):
        a.flags.writeable = False  # shared by every call (cached)
    return (float(xs[0]), float(xs[1]), float(xs[-1]), float(G[0]), float(G[1]),
            float(G[-1] * 2 * xs[-1]), float(D[0]), float(D[1]), float(D[-1] * xs[-1]),
            breaks, coef_g, coef_d)


@njit
def _ppoly_value(breaks, coef, s):
    """Value at s of the cubic piecewise polynomial (breaks, coef), extrapolating the end pieces.

    The same arithmetic as scipy's ``PPoly.__call__`` (interval i with breaks[i] ≤ s <
    breaks[i+1], the last one closed on the right; Σ_k coef[3−k, i] (s − breaks[i])^k summed
    from k = 0 with the powers built by repeated multiplication).
    """
    n = breaks.size
    if s >= breaks[n - 1]:
        i = n - 2
    elif s < breaks[0]:
        i = 0
    else:
        lo, hi = 0, n - 2
        while lo < hi:  # breaks[lo] <= s < breaks[hi + 1]
            mid = (lo + hi) // 2
            if s < breaks[mid]:
                hi = mid
            elif s >= breaks[mid + 1]:
                lo = mid + 1
            else:
                lo = mid
                break
        i = lo
    d = s - breaks[i]
    res = 0.0
    z = 1.0
    for k in range(3, -1, -1):
        res = res + coef[k, i] * z
        if k > 0:
            z *= d
    return res


@njit
def _linear_piece(x, x0, x1, v0, v1):
    """numpy.interp(x, [x0, x1], [v0, v1]) for x ≤ x1 (same arithmetic and end values)."""
    if x < x0 or x == x0:
        return v0
    if x == x1:
        return v1
    slope = (v1 - v0) / (x1 - x0)
    return slope * (x - x0) + v0


@njit
def _g_value(x, x0, x1, x_top, g0, g1, g_tail, breaks, coef):
    """G(x) = Emax·√ᾱ/γa of the linear passage, (SF) of notes §5, for one x = ζ/√ᾱ [-] (≥ 0).

    Valid for every x ≥ 0: interpolated on the tabulated range, G = G(x_top)·x_top/x (the
    slow-sweep limit 1/(2x) of :func:`slow_sweep_limit`, continuous at x_top) beyond it.
    """
    if x > x_top:
        return 0.5 / x * g_tail
    if x <= x1:
        return _linear_piece(x, x0, x1, g0, g1)
    return math.exp(_ppoly_value(breaks, coef, math.log(x)))


@njit
def _d_value(x, x0, x1, x_top, d0, d1, d_tail, breaks, coef):
    """D(x) = (Ωp/ω_n − 1)/√ᾱ of the linear run-up, (SF) of notes §5, for one x = ζ/√ᾱ [-] (≥ 0).

    Valid for every x ≥ 0: interpolated on the tabulated range, D = D(x_top)·x_top/x (the delay
    limit 2/x of :func:`slow_sweep_limit`, continuous at x_top) beyond it.
    """
    if x > x_top:
        return d_tail / x
    if x <= x1:
        return _linear_piece(x, x0, x1, d0, d1)
    return _ppoly_value(breaks, coef, math.log(x))


@njit
def _curve_values(x, out, which, x0, x1, x_top, v0, v1, tail, breaks, coef):
    """G (``which`` = 0) or D (1) of (SF) at every element of the 1-D array x, into ``out``."""
    for i in range(x.size):
        if which == 0:
            out[i] = _g_value(x[i], x0, x1, x_top, v0, v1, tail, breaks, coef)
        else:
            out[i] = _d_value(x[i], x0, x1, x_top, v0, v1, tail, breaks, coef)
    return out


def _curve(x, which):
    """G (``which`` = 0) or D (1) at x: a float for a Python or numpy float, else an array."""
    x0, x1, x_top, g0, g1, g_tail, d0, d1, d_tail, breaks, cg, cd = curve_tables()
    args = ((x0, x1, x_top, g0, g1, g_tail, breaks, cg) if which == 0
            else (x0, x1, x_top, d0, d1, d_tail, breaks, cd))
    if isinstance(x, (float, int)) and not isinstance(x, bool):
        return (_g_value if which == 0 else _d_value)(float(x), *args)
    arr = np.asarray(x, dtype=float)
    flat = np.ascontiguousarray(arr).ravel()
    out = _curve_values(flat, np.empty_like(flat), which, *args)
    out = out.reshape(arr.shape)
    return out if out.ndim else float(out)


def G_of_x(x):
    """Emax·√ᾱ/γa of the linear oscillator, from (SF) (notes §5) [-].

    Interpolated (:func:`curve_tables`) for x = ζ/√ᾱ ∈ [0, 30], the slow-sweep limit beyond.

    Parameters
    ----------
    x : float or array_like
        ζ/√ᾱ [-] (≥ 0).

    Returns
    -------
    float or ndarray
        G(x) [-], a float for a scalar x.
    """
    return _curve(x, 0)


def D_of_x(x):
    """(Ωp/ω_n − 1)/√ᾱ of the linear oscillator for a run-up, from (SF) (notes §5; run-down: −D).

    Interpolated (:func:`curve_tables`) for x = ζ/√ᾱ ∈ [0, 30], the slow-sweep limit beyond.

    Parameters
    ----------
    x : float or array_like
        ζ/√ᾱ [-] (≥ 0).

    Returns
    -------
    float or ndarray
        D(x) [-], a float for a scalar x.
    """
    return _curve(x, 1)

"""Closed-form segments for a linear single-inertia equation, and robust root location on them.

Between events the rig's equation (Krak 2016, Eq. 15) with a piecewise-linear damper is linear:

    J x'' + C x' + K x = F0 + F1 τ,     x(0) = x0, x'(0) = v0,                         (1)

with τ the time since the segment started, K = K_j + s·H'_j the segment stiffness plus the slope of
the friction amplitude times the slip direction s, C the viscous damping (plus c_s·K_j for the
stage-proportional damping of Saleh 2015, Eq. 11) and F0 + F1 τ the linear part of the forcing.
Its solution is x(τ) = h(τ) + p(τ): a homogeneous part h of one of the kinds

    OSC   e^{στ}(A cos ωτ + B sin ωτ)        (C² < 4JK, under-damped)
    REAL  A e^{r1 τ} + B e^{r2 τ}            (C² > 4JK; also K = 0 with r2 = 0, B = 0)
    REP   (A + Bτ) e^{rτ}                    (C² = 4JK, critically damped)
    NONE  0                                  (K = 0 and C = 0)

and a polynomial particular part p of degree ≤ 3.

Roots are located without sampling, by the *derivative chain*: differentiating removes the
polynomial part, and the zeros of a pure homogeneous part are known in closed form (equally
spaced for OSC, at most one for REAL and REP). Between consecutive zeros of f' the function f is
monotone, so each sign change brackets exactly one root, which Brent's method polishes to machine
precision. Repeating this from the top of the chain down gives every zero of x − c or x' on an
interval, with no chance of stepping over a grazing crossing.

All functions use only floats, ints and NumPy arrays, so that they compile unchanged with numba
(:mod:`designcalc.sdof.exact` decides whether to compile them).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

KIND_NONE = 0
KIND_OSC = 1
KIND_REAL = 2
KIND_REP = 3

MAX_ZEROS = 64
#: at most this many half-period windows in one zero search (see :func:`first_zero`)
MAX_WINDOWS = 1_000_000


@njit
def segment_coefficients(J, C, K, F0, F1, x0, v0, k_zero):
    """Solve Eq. (1) in closed form.

    Parameters
    ----------
    J : float
        Inertia [kg·m²], > 0.
    C : float
        Viscous damping [N·m·s/rad], ≥ 0.
    K : float
        Segment stiffness [N·m/rad] (may be 0 or negative).
    F0, F1 : float
        Forcing F0 + F1 τ: F0 [N·m], F1 [N·m/s].
    x0, v0 : float
        Initial angle [rad] and velocity [rad/s].
    k_zero : float
        |K| at or below which K is treated as exactly zero [N·m/rad].

    Returns
    -------
    tuple
        (kind, A, B, r1, r2, P0, P1, P2, P3). For OSC, r1 = σ and r2 = ω.
    """
    if abs(K) > k_zero:
        P1 = F1 / K
        P0 = (F0 - C * P1) / K
        xh = x0 - P0
        vh = v0 - P1
        disc = C * C - 4.0 * J * K
        tol = 1e-12 * (C * C + 4.0 * J * abs(K))
        if disc < -tol:
            sig = -C / (2.0 * J)
            om = math.sqrt(-disc) / (2.0 * J)
            return KIND_OSC, xh, (vh - sig * xh) / om, sig, om, P0, P1, 0.0, 0.0
        if disc > tol:
            sq = math.sqrt(disc)
            q = -0.5 * (C + sq)
            r1 = q / J
            r2 = K / q
            A = (vh - r2 * xh) / (r1 - r2)
            return KIND_REAL, A, xh - A, r1, r2, P0, P1, 0.0, 0.0
        r = -C / (2.0 * J)
        return KIND_REP, xh, vh - r * xh, r, r, P0, P1, 0.0, 0.0
    if C > 1e-12 * J:  # below, C/J < 1e-12 /s changes θ̇ by < 1e-12 of itself per second, while
        # the exponential form A e^(−Cτ/J) + P1 τ + … overflows (P1 = F0/C; C = 1e-265 gave NaN)
        r = -C / J
        P2 = F1 / (2.0 * C)
        P1 = (F0 - 2.0 * J * P2) / C
        A = (v0 - P1) / r
        return KIND_REAL, A, 0.0, r, 0.0, x0 - A, P1, P2, 0.0
    return KIND_NONE, 0.0, 0.0, 0.0, 0.0, x0, v0, F0 / (2.0 * J), F1 / (6.0 * J)


@njit
def homogeneous_derivative(kind, A, B, r1, r2, d):
    """Coefficients (A_d, B_d) of the d-th derivative of the homogeneous part (same kind)."""
    if kind == KIND_OSC:
        for _ in range(d):
            A, B = r1 * A + r2 * B, r1 * B - r2 * A
    elif kind == KIND_REAL:
        A = A * r1 ** d
        B = B * r2 ** d
    elif kind == KIND_REP:
        for _ in range(d):
            A, B = r1 * A + B, r1 * B
    else:
        A = 0.0
        B = 0.0
    return A, B


@njit
def polynomial_derivative(P0, P1, P2, P3, d):
    """Coefficients of the d-th derivative of P0 + P1 τ + P2 τ² + P3 τ³."""
    for _ in range(d):
        P0, P1, P2, P3 = P1, 2.0 * P2, 3.0 * P3, 0.0
    return P0, P1, P2, P3


@njit
def evaluate(kind, A, B, r1, r2, P0, P1, P2, P3, tau):
    """Value at τ of h + p for (already differentiated) coefficients."""
    if kind == KIND_OSC:
        h = math.exp(r1 * tau) * (A * math.cos(r2 * tau) + B * math.sin(r2 * tau))
    elif kind == KIND_REAL:
        h = A * math.exp(r1 * tau)
        if B != 0.0:
            h += B * math.exp(r2 * tau)
    elif kind == KIND_REP:
        h = (A + B * tau) * math.exp(r1 * tau)
    else:
        h = 0.0
    return h + P0 + tau * (P1 + tau * (P2 + tau * P3))


@njit
def evaluate_derivative(c, d, tau):
    """d-th derivative at τ of the segment solution with coefficient tuple ``c``."""
    A, B = homogeneous_derivative(c[0], c[1], c[2], c[3], c[4], d)
    P0, P1, P2, P3 = polynomial_derivative(c[5], c[6], c[7], c[8], d)
    return evaluate(c[0], A, B, c[3], c[4], P0, P1, P2, P3, tau)


@njit
def state_coefficients(c):
    """Coefficients of x, x' and x'' for :func:`evaluate_state` (computed once per segment)."""
    A0, B0 = c[1], c[2]
    A1, B1 = homogeneous_derivative(c[0], c[1], c[2], c[3], c[4], 1)
    A2, B2 = homogeneous_derivative(c[0], c[1], c[2], c[3], c[4], 2)
    return A0, B0, A1, B1, A2, B2


@njit
def evaluate_state(c, h, tau):
    """(x, x', x'') at τ with one evaluation of the exponentials and trigonometric functions.

    ``h`` are the coefficients from :func:`state_coefficients`; the result equals
    :func:`evaluate_derivative` for orders 0, 1, 2 (same formulas, shared sub-expressions).
    """
    kind, r1, r2 = c[0], c[3], c[4]
    P0, P1, P2, P3 = c[5], c[6], c[7], c[8]
    if kind == KIND_OSC:
        e = math.exp(r1 * tau)
        co = math.cos(r2 * tau)
        si = math.sin(r2 * tau)
        x = e * (h[0] * co + h[1] * si)
        v = e * (h[2] * co + h[3] * si)
        a = e * (h[4] * co + h[5] * si)
    elif kind == KIND_REAL:
        e1 = math.exp(r1 * tau)
        x = h[0] * e1
        v = h[2] * e1
        a = h[4] * e1
        if c[2] != 0.0:
            e2 = math.exp(r2 * tau)
            x += h[1] * e2
            v += h[3] * e2
            a += h[5] * e2
    elif kind == KIND_REP:
        e = math.exp(r1 * tau)
        x = (h[0] + h[1] * tau) * e
        v = (h[2] + h[3] * tau) * e
        a = (h[4] + h[5] * tau) * e
    else:
        x = 0.0
        v = 0.0
        a = 0.0
    x += P0 + tau * (P1 + tau * (P2 + tau * P3))
    v += P1 + tau * (2.0 * P2 + tau * 3.0 * P3)
    a += 2.0 * P2 + 6.0 * P3 * tau
    return x, v, a


@njit
def brent(kind, A, B, r1, r2, P0, P1, P2, P3, a, b, fa, fb):
    """Root of f = h + p on [a, b] with f(a)·f(b) < 0 (Brent 1973, zeroin), to machine precision."""
    c = a
    fc = fa
    d = b - a
    e = d
    for _ in range(200):
        if fb * fc > 0.0:
            c = a
            fc = fa
            d = b - a
            e = d
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 4.0 * 2.220446049250313e-16 * abs(b) + 1e-300
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b
        if abs(e) < tol or abs(fa) <= abs(fb):
            d = m
            e = m
        else:
            s = fb / fa
            if a == c:
                p = 2.0 * m * s
                q = 1.0 - s
            else:
                q = fa / fc
                r = fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e = d
                d = p / q
            else:
                d = m
                e = m
        a = b
        fa = fb
        if abs(d) > tol:
            b += d
        elif m > 0.0:
            b += tol
        else:
            b -= tol
        fb = evaluate(kind, A, B, r1, r2, P0, P1, P2, P3, b)
    return b


@njit
def _top_zeros(kind, A, B, r1, r2, lo, hi, out):
    """Zeros in (lo, hi] of a pure homogeneous function; returns their count (written to out)."""
    n = 0
    if kind == KIND_OSC:
        R = math.hypot(A, B)
        if R == 0.0:
            return 0
        phi = math.atan2(B, A)
        k = float(math.floor((r2 * lo - phi - 0.5 * math.pi) / math.pi))
        tau = (phi + 0.5 * math.pi + k * math.pi) / r2
        while tau <= lo:
            k += 1.0
            tau = (phi + 0.5 * math.pi + k * math.pi) / r2
        while tau <= hi and n < out.shape[0]:
            out[n] = tau
            n += 1
            k += 1.0
            tau = (phi + 0.5 * math.pi + k * math.pi) / r2
    elif kind == KIND_REAL:
        if A != 0.0 and r1 != r2:
            ratio = -B / A
            if ratio > 0.0:
                tau = math.log(ratio) / (r1 - r2)
                if lo < tau <= hi:
                    out[0] = tau
                    n = 1
    elif kind == KIND_REP:
        if B != 0.0:
            tau = -A / B
            if lo < tau <= hi:
                out[0] = tau
                n = 1
    return n


@njit
def zeros_of_derivative(c, d, target, lo, hi, out):
    """All zeros in (lo, hi] of x^(d)(τ) − target, sorted; returns their count (written to out).

    Parameters
    ----------
    c : tuple
        Segment coefficients from :func:`segment_coefficients`.
    d : int
        Derivative order (0 for the angle, 1 for the velocity).
    target : float
        Level to cross.
    lo, hi : float
        Interval (lo, hi] [s]; a root exactly at ``lo`` is not reported.
    out : ndarray
        Work array of length :data:`MAX_ZEROS` that receives the zeros.
    """
    kind = c[0]
    # find the top of the derivative chain: the first order whose polynomial part vanishes
    top = d
    while True:
        P0, P1, P2, P3 = polynomial_derivative(c[5], c[6], c[7], c[8], top)
        if top == d:
            P0 -= target
        if P0 == 0.0 and P1 == 0.0 and P2 == 0.0 and P3 == 0.0:
            break
        top += 1
    prev = np.empty(MAX_ZEROS)
    cur = np.empty(MAX_ZEROS)
    if kind == KIND_NONE:
        # pure polynomial: order top-1 is a non-zero constant without zeros
        n_prev = 0
        top -= 1
        if top < d:
            return 0
    else:
        A, B = homogeneous_derivative(kind, c[1], c[2], c[3], c[4], top)
        n_prev = _top_zeros(kind, A, B, c[3], c[4], lo, hi, prev)
    level = top - 1
    while level >= d:
        A, B = homogeneous_derivative(kind, c[1], c[2], c[3], c[4], level)
        P0, P1, P2, P3 = polynomial_derivative(c[5], c[6], c[7], c[8], level)
        if level == d:
            P0 -= target
        n_cur = 0
        a = lo
        fa = evaluate(kind, A, B, c[3], c[4], P0, P1, P2, P3, a)
        for i in range(n_prev + 1):
            b = prev[i] if i < n_prev else hi
            if b <= a:
                continue
            fb = evaluate(kind, A, B, c[3], c[4], P0, P1, P2, P3, b)
            if n_cur < cur.shape[0]:
                if fb == 0.0:
                    cur[n_cur] = b
                    n_cur += 1
                elif fa * fb < 0.0:
                    cur[n_cur] = brent(kind, A, B, c[3], c[4], P0, P1, P2, P3, a, b, fa, fb)
                    n_cur += 1
            a = b
            fa = fb
        prev, cur = cur, prev
        n_prev = n_cur
        level -= 1
    for i in range(n_prev):
        out[i] = prev[i]
    return n_prev


@njit
def first_zero(c, d, target, tau_max, out, direction=0):
    """First τ in (0, τ_max] with x^(d)(τ) = target, or +inf when there is none.

    With ``direction`` = ±1 only zeros through which x^(d) − target decreases in that direction
    count (``direction`` · x^(d+1)(τ) < 0): a velocity zero is a reversal of a motion in direction
    s only if the inertia decelerates there. This also rejects the spurious zeros that rounding
    creates next to τ = 0 when a segment starts from rest (there x^(d+1) has the sign of the motion).

    The search runs in windows of half a damped period for oscillatory segments (so that the
    number of zeros per window stays small), and over the whole interval otherwise. A velocity
    zero of an oscillation lies in its first window, so more than :data:`MAX_WINDOWS` windows, or a
    window below the resolution of τ, means time scales out of all proportion (a period of 1e-27 s
    over a record of seconds): the search gives up and returns −1 (the caller reports it).
    """
    if c[0] == KIND_OSC:
        window = math.pi / c[4]
        if tau_max > MAX_WINDOWS * window:
            return -1.0
    else:
        window = tau_max
    lo = 0.0
    while lo < tau_max:
        hi = min(tau_max, lo + window)
        if hi <= lo:  # the window is below the resolution of τ
            return -1.0
        n = zeros_of_derivative(c, d, target, lo, hi, out)
        for i in range(n):
            if direction == 0 or direction * evaluate_derivative(c, d + 1, out[i]) < 0.0:
                return out[i]
        lo = hi
    return math.inf


@njit
def root_in(c, target, a, b):
    """Root of x(τ) − target on [a, b] where x is monotone and changes sign (or ends on it)."""
    A, B = c[1], c[2]
    P0 = c[5] - target
    fa = evaluate(c[0], A, B, c[3], c[4], P0, c[6], c[7], c[8], a)
    fb = evaluate(c[0], A, B, c[3], c[4], P0, c[6], c[7], c[8], b)
    if fb == 0.0:
        return b
    if fa == 0.0:
        return a
    if fa * fb > 0.0:
        return b if abs(fb) < abs(fa) else a
    return brent(c[0], A, B, c[3], c[4], P0, c[6], c[7], c[8], a, b, fa, fb)

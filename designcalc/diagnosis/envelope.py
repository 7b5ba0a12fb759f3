"""Peak-based decay analysis of a step response (``equations.md`` §6, [DERIVED]).

For a free decay on one linear stage of stiffness K with viscous damping ratio ζ and a Coulomb
friction torque H, the amplitude of successive maxima A_k (measured from the final angle) obeys

    A_k − A_(k+1) = a + b A_k,   b = 1 − ρ² [-],   a = (1+ρ)² H/K [rad],   ρ = exp(−πζ/√(1−ζ²))   (§6)

so regressing the per-cycle decrement on the amplitude separates the exponential (viscous) part,
the slope b, from the linear (Coulomb) part, the intercept a. Peak-based estimates are preferred to
Hilbert-based ones, which are biased for friction decay (§6, Feldman 1994).

For a multi-stage damper the law holds only piecewise, so the cycles are grouped by the stage that
holds their maximum ("per stage"), and the results are *equivalent* damping descriptions of the
measured envelope, for comparing a measurement with a simulation. The equivalent values are
labelled as such in reports.

The regression itself is :func:`designcalc.signals.envelope.decrement_regression` (``per="period"``),
the same one that :func:`designcalc.signals.envelope.decay_regression` applies to the half-cycle
swings of a free decay; this module only adds the law classification used in the findings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..signals.envelope import decrement_regression


@dataclass(frozen=True)
class DecayFit:
    """Result of :func:`stage_decay`.

    Attributes
    ----------
    n_cycles : int
        Number of decrements used.
    slope : float
        b [-] per cycle (exponential part).
    intercept : float
        a [rad] per cycle (linear part).
    damping_ratio : float
        Equivalent ζ = δ/√(π²+δ²), δ = −ln √(1 − b) [-] (NaN when b ≥ 1).
    friction_over_stiffness : float
        Equivalent H/K = a/(1+ρ)² [rad] (a/4 for light damping).
    mean_decrement : float
        Mean of A_k − A_(k+1) [rad].
    mean_amplitude : float
        Mean A_k [rad].
    law : str
        ``"exponential"`` (viscous part dominates at the mean amplitude, b Ā > 2a), ``"linear"``
        (Coulomb part dominates, a > 2 b Ā), ``"mixed"``, or ``"undetermined"`` (fewer than
        three decrements: only the mean decrement is given).
    """

    n_cycles: int
    slope: float
    intercept: float
    damping_ratio: float
    friction_over_stiffness: float
    mean_decrement: float
    mean_amplitude: float
    law: str


def stage_decay(amplitudes) -> DecayFit:
    """Regress per-cycle decrements on amplitude: A_k − A_(k+1) = a + b A_k (``equations.md`` §6).

    Parameters
    ----------
    amplitudes : array_like
        Successive peak amplitudes A_0, A_1, ... [rad] (> 0, from the final angle).

    Returns
    -------
    DecayFit
        Least-squares slope and intercept with the equivalent ζ and H/K. Valid for a decay on one
        linear stage; for a multi-stage damper an equivalent description.
    """
    A = np.asarray(amplitudes, dtype=float)
    if len(A) < 2:
        nan = float("nan")
        return DecayFit(0, nan, nan, nan, nan, nan, nan, "undetermined")
    x = A[:-1]
    y = A[:-1] - A[1:]
    nan = float("nan")
    if len(x) >= 3 and np.ptp(x) > 0:
        fit = decrement_regression(A, per="period")
        b, a = fit.slope, fit.intercept
        xm = float(np.mean(x))
        if b * xm > 2 * abs(a):
            law = "exponential"
        elif abs(a) > 2 * abs(b) * xm:
            law = "linear"
        else:
            law = "mixed"
        zeta, hk = fit.zeta, fit.friction_ratio
    else:
        b = a = zeta = hk = nan
        law = "undetermined"
    return DecayFit(n_cycles=len(x), slope=b, intercept=a, damping_ratio=zeta, friction_over_stiffness=hk,
                    mean_decrement=float(np.mean(y)), mean_amplitude=float(np.mean(x)), law=law)


def peak_amplitudes(t: np.ndarray, theta: np.ndarray, bounds, theta_final: float):
    """θ at the period bounds (the maxima of :func:`designcalc.sdof.metrics.period_boundaries`) minus
    the final angle: (times [s], amplitudes [rad]). The first bound (t = 0) is kept."""
    bt = np.asarray(bounds, dtype=float)
    return bt, np.interp(bt, t, theta) - theta_final

"""Hilbert envelopes, instantaneous frequency, FREEVIB damping and the decay regression.

* :func:`hilbert_envelope` — E(t) = |x_c + i H[x_c]| of the signal about its mean (Li 2015,
  "Illustrative design studies"; notes §5), with mean (quasi-static) removal, optional
  zero-phase band-limiting around the excited order, and padding against the edge artefacts of
  the FFT-based Hilbert transform; the samples within ``edge_periods`` of the record ends are
  flagged as not trustworthy.
* :func:`envelope_peak` — Emax = max E, its time, Ωp = Ω(t at Emax), and a warning when the
  maximum lies in an edge region.
* :func:`freevib` — Feldman's FREEVIB instantaneous damping and backbone of a free decay
  (Feldman 1994; notes §6 [DERIVED]).
* :func:`decay_regression` — peak-based separation of viscous and Coulomb damping in a free decay
  (notes §6 [DERIVED]): the decrement of successive swings regressed on the swing.

All functions take plain arrays (time in any consistent unit; frequencies in rad per that unit)
and never print, plot or open files.

References
----------
.. [1] M. Feldman, "Non-linear system vibration analysis using Hilbert transform — I. Free
   vibration analysis method 'FREEVIB'", Mech. Syst. Signal Process. 8(2), 119–127, 1994.
.. [2] L. Li, R. Singh, SAE Int. J. Passeng. Cars - Mech. Syst. 8(2), 2015 (Li 2015).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import butter, hilbert, sosfiltfilt

from ..errors import InputError

MEAN_MODES = ("extrema", "lowpass", "moving", "constant", "none")


def _check_signal(t, x):
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or x.shape != t.shape:
        raise InputError("x", x.shape, f"must be a 1-D array of the same length as t ({t.shape})")
    if t.size < 16:
        raise InputError("t", t.size, "needs at least 16 samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise InputError("x", "...", "must be finite")
    dt = np.diff(t)
    if not np.all(dt > 0) or np.ptp(dt) > 1e-6 * np.mean(dt):
        raise InputError("t", "...", "must be uniformly sampled and increasing")
    return t, x, float(np.mean(dt))


@dataclass(frozen=True)
class Envelope:
    """Analytic-signal quantities of a record.

    Attributes
    ----------
    t : ndarray
        Time.
    centered : ndarray
        The signal after mean removal (and band-limiting).
    mean : ndarray
        The removed mean (quasi-static part).
    envelope : ndarray
        E(t) = |x_c + i H[x_c]|.
    phase : ndarray
        Unwrapped phase of the analytic signal [rad].
    frequency : ndarray
        Instantaneous frequency dφ/dt [rad per time unit].
    valid : ndarray of bool
        False inside the edge regions (``edge_periods`` reference periods from either end).
    """

    t: np.ndarray
    centered: np.ndarray
    mean: np.ndarray
    envelope: np.ndarray
    phase: np.ndarray
    frequency: np.ndarray
    valid: np.ndarray


def _moving_mean(t, x, period):
    """Average of x over [t − P/2, t + P/2] (P(t) per sample), trapezoid-exact, clipped at ends."""
    dt = t[1] - t[0]
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * dt)])
    lo = np.clip(t - 0.5 * period, t[0], t[-1])
    hi = np.clip(t + 0.5 * period, t[0], t[-1])
    width = np.maximum(hi - lo, dt)
    return (np.interp(hi, t, cum) - np.interp(lo, t, cum)) / width


def _extrema_mean(t, x, period=None):
    """Local mean as the midpoint of the upper and lower envelopes through the local maxima and
    minima (cubic splines, as in one sifting step of the empirical mode decomposition), held
    constant beyond the first and last extremum.  Works on records only a few cycles long and
    follows a slowly drifting centre of oscillation (e.g. a bilinear spring).

    Extrema whose prominence is below 5 % of the local swing (max − min over two reference
    periods) are ignored: plateaus of a stick–slip response carry tiny wiggles that would
    otherwise pull both envelopes onto the plateau.
    """
    from scipy.interpolate import CubicSpline
    from scipy.ndimage import maximum_filter1d, minimum_filter1d
    from scipy.signal import find_peaks

    dt = t[1] - t[0]
    if period is None:
        P = float(t[-1] - t[0]) / 8
    else:
        P = float(np.median(period))
    win = int(min(max(2 * P / dt, 3), x.size))
    swing = maximum_filter1d(x, win) - minimum_filter1d(x, win)
    thr = 0.05 * float(np.median(swing)) if np.all(swing == 0) else None
    imax, pmax = find_peaks(x, prominence=0.0)
    imin, pmin = find_peaks(-x, prominence=0.0)
    imax = imax[pmax["prominences"] >= 0.05 * swing[imax]] if thr is None else imax
    imin = imin[pmin["prominences"] >= 0.05 * swing[imin]] if thr is None else imin
    if imax.size < 2 or imin.size < 2:
        return np.full_like(x, x.mean())

    def env(idx):
        tt, yy = t[idx], x[idx]
        if idx.size < 3:
            return np.interp(t, tt, yy)
        return CubicSpline(tt, yy, bc_type="natural")(np.clip(t, tt[0], tt[-1]))

    return 0.5 * (env(imax) + env(imin))


def _padded_filter(sos, x, n_pad):
    """Zero-phase filter with even-reflection padding of ``n_pad`` samples per side (keeps the
    local mean of an oscillation at the ends, unlike an odd reflection)."""
    n_pad = int(min(max(n_pad, 3), x.size - 1))
    return sosfiltfilt(sos, x, padtype="even", padlen=n_pad)


def _ar_extend(x, n_fit, n_ext, order):
    """Forward linear-prediction extension of ``x`` by ``n_ext`` samples.

    An AR(order) model is fitted by least squares (covariance method) to the last ``n_fit``
    samples; a locally sinusoidal record (a few components with slowly varying amplitude) is
    continued smoothly, which removes the truncation jump that causes the Hilbert edge
    artefacts.  Poles outside the unit circle are reflected inside (no growth).  Returns None
    when the fit is not possible.
    """
    n_fit = int(min(n_fit, x.size))
    if n_fit < 4 * order:
        return None
    seg = x[-n_fit:]
    A = np.column_stack([seg[order - i - 1: n_fit - i - 1] for i in range(order)])
    y = seg[order:]
    # normal equations (12×12) with a tiny ridge: as accurate as an SVD least-squares solve for
    # this use (a smooth continuation) and ~500× cheaper than LAPACK gelsd on a loaded machine
    M = A.T @ A
    M[np.diag_indices_from(M)] += 1e-12 * np.trace(M) / order
    try:
        coef = np.linalg.solve(M, A.T @ y)
    except np.linalg.LinAlgError:
        return None
    roots = np.roots(np.concatenate([[1.0], -coef]))
    if np.any(np.abs(roots) > 1.0):
        roots = np.where(np.abs(roots) > 1.0, roots / np.abs(roots) ** 2, roots)
        coef = -np.real(np.poly(roots))[1:]
    # the prediction x_n = Σ c_i x_{n−i} is the all-pole filter 1/(1 − Σ c_i z^{−i}) run on zeros
    from scipy.signal import lfilter, lfiltic

    a_poly = np.concatenate([[1.0], -coef])
    zi = lfiltic([1.0], a_poly, seg[-order:][::-1])
    out, _ = lfilter([1.0], a_poly, np.zeros(n_ext), zi=zi)
    if not np.all(np.isfinite(out)):
        return None
    return out


def _analytic(x, n_pad, n_fit, order=12):
    """Analytic signal of ``x``; the record is first extended at both ends by linear prediction
    (``n_pad`` samples, fitted on ``n_fit`` samples; even reflection when the fit fails), the
    extensions tapered to zero (cosine) so that the FFT's periodic continuation is smooth, and
    the result trimmed back to the record."""
    n = x.size
    n_pad = int(max(n_pad, 0))
    if n_pad == 0:
        return hilbert(x)
    right = _ar_extend(x, n_fit, n_pad, order)
    left = _ar_extend(x[::-1], n_fit, n_pad, order)
    k = min(n_pad, n - 1)
    if right is None:
        right = np.concatenate([x[-2:-k - 2:-1], np.zeros(n_pad - k)])
    if left is None:
        left = np.concatenate([x[1:k + 1], np.zeros(n_pad - k)])
    ramp = 0.5 * (1.0 + np.cos(np.pi * np.arange(1, n_pad + 1) / (n_pad + 1)))
    y = np.concatenate([(left * ramp)[::-1], x, right * ramp])
    n_fft = 1 << int(math.ceil(math.log2(y.size)))
    z = hilbert(y, N=n_fft)[: y.size]
    return z[n_pad:n_pad + n]


def hilbert_envelope(t, x, mean: str | np.ndarray = "extrema", reference_frequency=None,
                     cutoff: float | None = None, band: tuple[float, float] | None = None,
                     pad: bool = True, pad_periods: float = 4.0, fit_periods: float = 6.0,
                     edge_periods: float = 1.0) -> Envelope:
    """Hilbert envelope and instantaneous frequency of a record about its mean.

    Parameters
    ----------
    t : ndarray
        Uniform sample times [s or -].
    x : ndarray
        The signal (e.g. θ [rad]).
    mean : {'extrema', 'lowpass', 'moving', 'constant', 'none'} or ndarray
        Quasi-static part to remove: 'extrema' (default) = midpoint of the spline envelopes
        through the local maxima and minima (robust on short records and for a drifting centre);
        'lowpass' = zero-phase 4th-order Butterworth low-pass at ``cutoff`` (needs a record many
        times 2π/cutoff long, otherwise its transient corrupts the mean); 'moving' = average over
        one local reference period 2π/Ω(t) (removes a sinusoid at Ω exactly, but leaks
        components at other frequencies, e.g. the free vibration after a resonance passage);
        'constant' = the record mean; 'none'; or an array to subtract.
    reference_frequency : float or ndarray, optional
        The excited frequency Ω(t) [rad per time unit] (scalar or per sample). Sets the default
        low-pass cutoff (0.5·min Ω), the moving window, the pad length and the edge regions.
        Without it, the frequency of the largest FFT peak is used.
    cutoff : float, optional
        Low-pass cutoff for ``mean='lowpass'`` [rad per time unit].
    band : (float, float), optional
        Band-limit the centered signal to [lo, hi] [rad per time unit] (zero-phase 4th-order
        Butterworth band-pass) — e.g. around the excited order.
    pad : bool
        Extend the record by ``pad_periods`` reference periods per side before the FFT Hilbert
        transform, by linear prediction (AR(12) fitted on the last ``fit_periods`` periods),
        tapered to zero.
    edge_periods : float
        Width of the edge regions flagged in ``valid``, in periods of the faster of the
        reference frequency at that end and the record's dominant frequency (the instantaneous
        frequency weighted by E²), plus two periods of the low-pass cutoff or the lower band
        edge for the end transients of those filters (with the
        linear-prediction padding the artefact is ≈ 1e-3 of the amplitude at the very edge for a
        smooth AM/FM record, see the tests).

    Returns
    -------
    Envelope

    Notes
    -----
    E(t) = |x_c(t) + i H[x_c](t)|, φ(t) = arg(·) unwrapped, ω(t) = dφ/dt (centered differences).
    The FFT-based transform treats the record as periodic; the jump between its ends leaks into
    the envelope over a few periods; the linear-prediction padding removes most of it for
    locally sinusoidal records and ``valid`` flags what remains.  Validated on
    analytic AM/FM signals (``tests/test_envelope.py``).
    """
    t, x, dt = _check_signal(t, x)
    nyq = math.pi / dt
    if reference_frequency is None:
        spec = np.abs(np.fft.rfft(x - x.mean()))
        w = 2 * math.pi * np.fft.rfftfreq(x.size, dt)
        ref = np.full(x.size, float(w[1 + np.argmax(spec[1:])]))
    else:
        ref = np.broadcast_to(np.asarray(reference_frequency, dtype=float), x.shape).astype(float)
        if not (np.all(np.isfinite(ref)) and np.all(ref > 0)):
            raise InputError("reference_frequency", "...", "must be finite and > 0")
    period = 2 * math.pi / ref
    settle = 0.0  # extra edge width for a filter's end transient
    if isinstance(mean, str):
        if mean not in MEAN_MODES:
            raise InputError("mean", mean, f"must be one of {MEAN_MODES} or an array")
        if mean == "extrema":
            m = _extrema_mean(t, x, period)
        elif mean == "lowpass":
            wc = 0.5 * float(ref.min()) if cutoff is None else float(cutoff)
            if not (0 < wc < nyq):
                raise InputError("cutoff", wc, f"must be in (0, {nyq:g}) rad per time unit")
            sos = butter(4, wc / nyq, btype="low", output="sos")
            m = _padded_filter(sos, x, int(4 * 2 * math.pi / wc / dt))
            settle = 2 * 2 * math.pi / wc
        elif mean == "moving":
            m = _moving_mean(t, x, period)
        elif mean == "constant":
            m = np.full_like(x, x.mean())
        else:
            m = np.zeros_like(x)
    else:
        m = np.broadcast_to(np.asarray(mean, dtype=float), x.shape).astype(float)
    xc = x - m
    if band is not None:
        lo, hi = float(band[0]), float(band[1])
        if not (0 < lo < hi < nyq):
            raise InputError("band", band, f"must satisfy 0 < lo < hi < {nyq:g}")
        sos = butter(4, [lo / nyq, hi / nyq], btype="band", output="sos")
        xc = _padded_filter(sos, xc, int(4 * 2 * math.pi / lo / dt))
        settle = max(settle, 2 * 2 * math.pi / lo)
    n_pad = int(pad_periods * period[[0, -1]].max() / dt) if pad else 0
    n_fit = int(fit_periods * period[[0, -1]].max() / dt)
    z = _analytic(xc, n_pad, n_fit)
    env = np.abs(z)
    phase = np.unwrap(np.angle(z))
    freq = np.gradient(phase, dt)
    # edge width: edge_periods periods of the faster of the reference frequency at that end and
    # the dominant frequency of the record (instantaneous frequency weighted by E²): the
    # artefact matters for the components that are large, and a slow quasi-static start (e.g.
    # Ω0 = 0.1 at a fast sweep) must not declare the whole record untrustworthy
    w2 = env * env
    w_dom = float(np.sum(w2 * np.abs(freq)) / max(float(np.sum(w2)), 1e-300))
    w_lo = max(float(ref[0]), w_dom)
    w_hi = max(float(ref[-1]), w_dom)
    edge_lo = t[0] + edge_periods * 2 * math.pi / w_lo + settle
    edge_hi = t[-1] - edge_periods * 2 * math.pi / w_hi - settle
    valid = (t >= edge_lo) & (t <= edge_hi)
    return Envelope(t=t, centered=xc, mean=m, envelope=env, phase=phase, frequency=freq, valid=valid)


@dataclass(frozen=True)
class EnvelopePeak:
    """Maximum of an envelope.

    Attributes
    ----------
    value : float
        Emax = max E over the trusted part of the record (outside the edge regions).
    time : float
        Time of the maximum (parabolic refinement between samples).
    index : int
        Sample index of the maximum.
    frequency : float
        Ωp: the excitation frequency at the maximum when given, else the instantaneous frequency.
    in_edge : bool
        The maximum over the trusted part lies on its border (E still rises into an edge
        region, where it is not trustworthy).
    warnings : tuple of str
    """

    value: float
    time: float
    index: int
    frequency: float
    in_edge: bool
    warnings: tuple[str, ...] = field(default=())


def envelope_peak(env: Envelope, excitation_frequency=None) -> EnvelopePeak:
    """Emax, t_p and Ωp of an :class:`Envelope`; warns when the maximum is in an edge region.

    Parameters
    ----------
    env : Envelope
    excitation_frequency : ndarray or callable, optional
        Ω(t) of the excitation [rad per time unit]; Ωp = Ω(t_p) (Li 2015). Without it Ωp is the
        instantaneous frequency of the signal at t_p.

    The edge regions are those of ``env.valid`` (set by :func:`hilbert_envelope`).
    """
    E = env.envelope
    i_all = int(np.argmax(E))
    if env.valid.any():
        idx = np.nonzero(env.valid)[0]
        i = int(idx[np.argmax(E[idx])])
        at_border = i in (int(idx[0]), int(idx[-1]))
    else:
        i, at_border = i_all, True
    tp, Ep = float(env.t[i]), float(E[i])
    if 0 < i < E.size - 1:  # parabolic refinement
        y0, y1, y2 = E[i - 1], E[i], E[i + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            d = 0.5 * (y0 - y2) / den
            dt = env.t[1] - env.t[0]
            tp = float(env.t[i] + d * dt)
            Ep = float(y1 - 0.25 * (y0 - y2) * d)
    if excitation_frequency is None:
        Wp = float(np.interp(tp, env.t, env.frequency))
    elif callable(excitation_frequency):
        Wp = float(excitation_frequency(tp))
    else:
        Wp = float(np.interp(tp, env.t, np.broadcast_to(excitation_frequency, env.t.shape)))
    in_edge = bool(at_border)
    warns = ()
    if in_edge:
        where = "start" if i < E.size // 2 else "end"
        warns = (f"the envelope maximum (t = {tp:.6g}) lies at the {where} edge region of the "
                 "record, where the Hilbert envelope is not trustworthy: extend the frequency "
                 "range",)
    return EnvelopePeak(value=Ep, time=tp, index=i, frequency=Wp, in_edge=in_edge, warnings=warns)


@dataclass(frozen=True)
class FreeVibResult:
    """FREEVIB estimates (Feldman 1994) along a free decay.

    Attributes
    ----------
    t, amplitude, frequency : ndarray
        Time, envelope A(t), instantaneous frequency ω(t) [rad per time unit].
    natural_frequency : ndarray
        ω0(t), the backbone (plot against ``amplitude``).
    damping : ndarray
        h(t) = ζ ω0 [1 per time unit], the instantaneous damping coefficient of x'' + 2h x' + ω0² x = 0.
    damping_ratio : ndarray
        h/ω0 [-].
    valid : ndarray of bool
    """

    t: np.ndarray
    amplitude: np.ndarray
    frequency: np.ndarray
    natural_frequency: np.ndarray
    damping: np.ndarray
    damping_ratio: np.ndarray
    valid: np.ndarray


def freevib(t, x, smooth_periods: float = 1.0, mean: str | np.ndarray = "constant",
            edge_periods: float = 3.0) -> FreeVibResult:
    """Instantaneous damping and backbone of a free decay (Feldman 1994, FREEVIB).

    Parameters
    ----------
    t, x : ndarray
        Uniformly sampled free decay.
    smooth_periods : float
        Moving-average length applied to A, ω before differentiation [periods] (0: none).
    mean, edge_periods
        As in :func:`hilbert_envelope`.

    Notes
    -----
    With A = |z|, ω = φ' of the analytic signal z (Feldman 1994, Eqs. 8–9; notes §6):
    h = −A'/A − ω'/(2ω),  ω0² = ω² − A''/A + 2A'²/A² + A'ω'/(Aω).
    Accurate for viscous decay; for a pure Coulomb decay h is biased (notes §6: ≈ 13 %), use
    :func:`decay_regression` there.
    """
    env = hilbert_envelope(t, x, mean=mean, edge_periods=edge_periods)
    dt = env.t[1] - env.t[0]
    A, w = env.envelope, env.frequency
    if smooth_periods > 0:
        P = 2 * math.pi / max(float(np.median(w[env.valid])) if env.valid.any() else float(np.median(w)), 1e-300)
        A = _moving_mean(env.t, A, np.full(A.size, smooth_periods * P))
        w = _moving_mean(env.t, w, np.full(w.size, smooth_periods * P))
    dA = np.gradient(A, dt)
    ddA = np.gradient(dA, dt)
    dw = np.gradient(w, dt)
    h = -dA / A - dw / (2 * w)
    w0sq = w * w - ddA / A + 2 * dA * dA / (A * A) + dA * dw / (A * w)
    w0 = np.sqrt(np.maximum(w0sq, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(w0 > 0, h / w0, np.nan)
    return FreeVibResult(t=env.t, amplitude=A, frequency=w, natural_frequency=w0, damping=h,
                         damping_ratio=ratio, valid=env.valid)


@dataclass(frozen=True)
class DecayRegression:
    """Result of :func:`decay_regression`.

    Attributes
    ----------
    zeta : float
        Viscous damping ratio ζ [-] (from the slope).
    friction_ratio : float
        H/K, Coulomb friction torque over stiffness [rad] (from the intercept).
    friction_torque : float or None
        H [N·m] when ``stiffness`` was given.
    natural_frequency : float
        Damped frequency from the half-period of the extrema [rad per time unit].
    slope, intercept : float
        Of the regression ΔP_n = slope·P_n + intercept (per half cycle).
    r_squared : float
    swings : ndarray
        The swings P_n (half-cycle peak-to-peak) used.
    extremum_times : ndarray
        Times of the extrema.
    """

    zeta: float
    friction_ratio: float
    friction_torque: float | None
    natural_frequency: float
    slope: float
    intercept: float
    r_squared: float
    swings: np.ndarray
    extremum_times: np.ndarray


def _extrema(t, x, prominence: float = 0.0):
    """Alternating local extrema (times, values; parabolic refinement) of a sampled signal.

    Extrema with a prominence below ``prominence`` (absolute) are ignored, and of two successive
    maxima (minima) only the larger (smaller) is kept, so measurement noise does not create
    spurious swings.
    """
    from scipy.signal import find_peaks

    imax, _ = find_peaks(x, prominence=prominence if prominence > 0 else None)
    imin, _ = find_peaks(-x, prominence=prominence if prominence > 0 else None)
    idx = np.concatenate([imax, imin])
    kind = np.concatenate([np.ones(imax.size), -np.ones(imin.size)])
    order = np.argsort(idx)
    idx, kind = idx[order], kind[order]
    keep_i: list[int] = []
    keep_k: list[float] = []
    for i, k in zip(idx, kind):
        if keep_k and keep_k[-1] == k:  # same kind twice: keep the more extreme one
            if k * x[i] > k * x[keep_i[-1]]:
                keep_i[-1] = int(i)
            continue
        keep_i.append(int(i))
        keep_k.append(float(k))
    dt = t[1] - t[0]
    times, values = [], []
    for i in keep_i:
        if 0 < i < x.size - 1:
            y0, y1, y2 = x[i - 1], x[i], x[i + 1]
            den = y0 - 2 * y1 + y2
            if den != 0:
                dd = 0.5 * (y0 - y2) / den
                if abs(dd) <= 1:
                    times.append(t[i] + dd * dt)
                    values.append(y1 - 0.25 * (y0 - y2) * dd)
                    continue
        times.append(t[i])
        values.append(x[i])
    return np.array(times), np.array(values)


@dataclass(frozen=True)
class DecrementFit:
    """Result of :func:`decrement_regression`.

    Attributes
    ----------
    slope, intercept : float
        Of the regression ΔA_n = slope·A_n + intercept (intercept [rad]).
    r_squared : float
    zeta : float
        Viscous damping ratio ζ [-] (NaN when the amplitudes do not decay, slope ≥ 1).
    friction_ratio : float
        H/K [rad].
    n : int
        Number of decrements used.
    """

    slope: float
    intercept: float
    r_squared: float
    zeta: float
    friction_ratio: float
    n: int


def decrement_regression(amplitudes, per: str = "half") -> DecrementFit:
    """Regress the decrement of successive amplitudes on the amplitude (notes §6 [DERIVED]).

    Parameters
    ----------
    amplitudes : array_like
        ``per="half"``: the swings P_n [rad] between successive extrema (half cycles);
        ``per="period"``: the amplitudes A_k [rad] of successive maxima (one per cycle) measured
        from the centre of oscillation. At least 3 values (2 decrements).
    per : {"half", "period"}

    Returns
    -------
    DecrementFit

    Notes
    -----
    With viscous damping ζ and Coulomb friction H on stiffness K the half-cycle map is
    A_{n+1} + H/K = ρ (A_n − H/K), ρ = exp(−πζ/√(1−ζ²)). For swings it gives
    ΔP_n = (1−ρ) P_n + 2(1+ρ) H/K (see :func:`decay_regression`); over a full cycle
    ΔA_k = (1−ρ²) A_k + (1+ρ)² H/K. So ρ = (1 − slope)^(1/m) with m = 1 (half) or 2 (period),
    ζ = δ/√(π²+δ²) with δ = −ln ρ, and H/K = intercept/(2(1+ρ)) or intercept/(1+ρ)².
    Pure viscous decay: zero intercept; pure Coulomb: zero slope (4H/K per cycle). Valid for a
    linear stiffness; for a piecewise stiffness an equivalent description of one stage's decay.
    """
    if per not in ("half", "period"):
        raise InputError("per", per, "'half' or 'period'")
    P = np.asarray(amplitudes, dtype=float)
    if P.size < 3:
        raise InputError("amplitudes", P.size, "at least 3 amplitudes (2 decrements)")
    Pn, Pn1 = P[:-1], P[1:]
    dP = Pn - Pn1
    A = np.vstack([Pn, np.ones_like(Pn)]).T
    (slope, intercept), *_ = np.linalg.lstsq(A, dP, rcond=None)
    fit = slope * Pn + intercept
    ss_res = float(np.sum((dP - fit) ** 2))
    ss_tot = float(np.sum((dP - dP.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    m = 1 if per == "half" else 2
    rho = (1.0 - slope) ** (1.0 / m) if slope < 1.0 else 0.0
    if rho <= 0:
        zeta = math.nan
    else:
        delta = -math.log(rho)  # negative when the amplitudes grow (not a decay)
        zeta = delta / math.sqrt(math.pi ** 2 + delta ** 2)
    h_over_k = intercept / (2.0 * (1.0 + rho)) if m == 1 else intercept / (1.0 + rho) ** 2
    return DecrementFit(slope=float(slope), intercept=float(intercept), r_squared=r2, zeta=float(zeta),
                        friction_ratio=float(h_over_k), n=int(Pn.size))


def decay_regression(t, x, stiffness: float | None = None, min_swing: float = 1e-3,
                     max_swings: int | None = None, prominence: float = 0.0) -> DecayRegression:
    """Separate viscous and Coulomb damping in a free decay from its extrema.

    Parameters
    ----------
    t : ndarray
        Uniform sample times [s or -].
    x : ndarray
        Free decay of a (nearly) linear-stiffness oscillator [rad]; offsets do not matter.
    stiffness : float, optional
        K [N·m/rad]; when given, the friction torque H = K·(H/K) is returned too.
    min_swing : float
        Swings below ``min_swing`` × the first swing are ignored (the motion has stuck) [-].
    max_swings : int, optional
        Use at most this many swings.
    prominence : float
        Ignore extrema less prominent than this [rad] (set it to a few times the noise level of
        a measured record; 0 = every sign change of the slope).

    Returns
    -------
    DecayRegression

    Notes
    -----
    Between reversals an oscillator with viscous damping ζ and Coulomb friction H on stiffness K
    oscillates about the shifted equilibrium ∓H/K, so the half-cycle amplitudes obey exactly
    A_{n+1} + H/K = ρ (A_n − H/K), ρ = exp(−πζ/√(1−ζ²)) (notes §6 [DERIVED]).  The swings
    P_n = |x_{n+1} − x_n| between successive extrema (offset-free) obey

        P_{n+1} = ρ P_n − 2(1+ρ) H/K,

    so the decrement per half cycle, regressed on the swing, ΔP_n = P_n − P_{n+1} =
    (1−ρ) P_n + 2(1+ρ) H/K, has slope 1−ρ (→ ζ = δ/√(π²+δ²), δ = −ln ρ) and intercept
    2(1+ρ) H/K (→ H/K).  Pure viscous decay: zero intercept (constant log decrement); pure
    Coulomb: zero slope (linear envelope, 4H/K per cycle).  Valid for linear stiffness; for a
    piecewise stiffness apply it to the part of the decay inside one stage.
    """
    t, x, _ = _check_signal(t, x)
    te, xe = _extrema(t, x, prominence)
    if te.size < 4:
        raise InputError("x", te.size, "needs at least 4 extrema (2 cycles) of a free decay")
    P = np.abs(np.diff(xe))
    keep = P >= min_swing * P[0]
    # stop at the first swing below the threshold (the motion has stuck)
    if not keep.all():
        P = P[: int(np.argmin(keep))]
    if max_swings is not None:
        P = P[:max_swings]
    if P.size < 3:
        raise InputError("x", P.size, "needs at least 3 swings above min_swing")
    fit = decrement_regression(P, per="half")
    slope, intercept, r2, zeta, h_over_k = fit.slope, fit.intercept, fit.r_squared, fit.zeta, fit.friction_ratio
    half_periods = np.diff(te[: P.size + 1])
    wd = math.pi / float(np.mean(half_periods))
    return DecayRegression(zeta=float(zeta), friction_ratio=float(h_over_k),
                           friction_torque=None if stiffness is None else float(stiffness * h_over_k),
                           natural_frequency=wd, slope=float(slope), intercept=float(intercept),
                           r_squared=r2, swings=P, extremum_times=te[: P.size + 1])

"""The forcing of a simulation from a measured torque record: a noise-aware piecewise-linear fit.

The rig's excitation is a ramp from the initial torque T_o to the final torque T_f over t_e
starting at t = 0 (Krak 2016, Section 6: "T(t): ramp from T_o to T_f over t_e"; notes
``equations.md`` §2). A load cell records that ramp with white noise. A simplification that keeps
every sample farther than a tolerance from its polyline (Douglas–Peucker) turns the noise itself
into knots on a noisy record; this module fits instead a continuous piecewise-linear function by
least squares and adds a knot only when the data pay for it against the noise:

* :func:`fit_forcing` — the free-knot fit (greedy forward insertion with an exact gain scan, a
  continuous refinement and relocation of the knot times, a BIC-type acceptance threshold and a
  backward pruning), or, for a clean record, Douglas–Peucker within 1e-6 of the range;
* :func:`acceptance_threshold` — the χ² reduction a knot must bring;
* :func:`estimate_noise` — the white-noise level of a record from the median of its second
  differences (robust to the ramp's corners);
* :class:`ForcingFit` — the knots and the figures of the fit.

Plain arrays in, a frozen result out; no file access, no printing.

References
----------
.. [1] Krak, M. D., Dreyer, J. T., and Singh, R., "Step-response of a torsional device with
   multiple discontinuous non-linearities: Formulation of a vibratory experiment," 2016
   (Krak 2016), Section 6.
.. [2] G. Schwarz, "Estimating the dimension of a model", Ann. Statist. 6(2), 461–464, 1978 (BIC).
.. [3] D. H. Douglas, T. K. Peucker, "Algorithms for the reduction of the number of points
   required to represent a digitized line or its caricature", Cartographica 10(2), 112–122, 1973.
.. [4] K. Takahashi, J. Fagan, M.-S. Chin, "Formation of a sparse bus impedance matrix and its
   application to short circuit study", Proc. 8th PICA Conference, 1973 (selected inversion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solveh_banded
from scipy.optimize import minimize

from ..errors import InputError

#: Probability bound that pure white noise gains one false knot [-] (sets the threshold margin).
FALSE_KNOT_RATE = 0.01
#: Knot budget when ``max_knots`` is not given [-] (a ramp needs 4, a staircase 2 per step + 2).
DEFAULT_MAX_KNOTS = 64
#: A record is clean when 3σ is within this fraction of its range [-] (Douglas–Peucker path).
CLEAN_TOLERANCE = 1e-6
#: Smallest Douglas–Peucker tolerance [N·m] (a constant record).
_TOLERANCE_FLOOR = 1e-9
#: σ = MAD / Φ⁻¹(3/4) for a Gaussian [-].
_MAD_TO_SIGMA = 1.0 / 0.6744897501960817

METHODS = ("douglas-peucker", "free-knot-bic")


@dataclass(frozen=True)
class ForcingFit:
    """A piecewise-linear forcing fitted to a measured torque record.

    Attributes
    ----------
    times : ndarray
        Knot times [s], strictly increasing; the first and last are the record's first and last
        sample times.
    torques : ndarray
        Torque at the knots [N·m] (least-squares values, not noisy samples, for ``free-knot-bic``;
        the samples themselves for ``douglas-peucker``).
    sigma : float
        White-noise level the fit was judged against [N·m] (given or estimated; see
        :func:`estimate_noise`).
    residual_rms : float
        Root mean square of the record minus the fitted forcing at the samples [N·m]; about
        ``sigma`` when the record is piecewise linear.
    n_knots : int
        Number of knots [-].
    method : str
        ``"free-knot-bic"`` (noisy record) or ``"douglas-peucker"`` (clean record).
    warnings : tuple of str
        One sentence each, e.g. when the knot budget stopped a fit the data would have extended.
    """

    times: np.ndarray
    torques: np.ndarray
    sigma: float
    residual_rms: float
    n_knots: int
    method: str
    warnings: tuple[str, ...] = field(default=())

    def __post_init__(self):
        times = np.asarray(self.times, dtype=float)
        torques = np.asarray(self.torques, dtype=float)
        if times.ndim != 1 or times.shape != torques.shape or len(times) < 2:
            raise InputError("times", times.shape, "times and torques of equal length >= 2")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(torques))):
            raise InputError("times", "non-finite", "finite knot times [s] and torques [N·m]")
        if np.any(np.diff(times) <= 0):
            raise InputError("times", times.tolist(), "strictly increasing knot times [s]")
        if self.n_knots != len(times):
            raise InputError("n_knots", self.n_knots, f"the number of knots, {len(times)}")
        if self.method not in METHODS:
            raise InputError("method", self.method, f"one of {METHODS}")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "torques", torques)

    def evaluate(self, t) -> np.ndarray:
        """The fitted forcing at times ``t`` [s] [N·m], constant outside the knots."""
        return np.interp(np.asarray(t, dtype=float), self.times, self.torques)

    def to_dataframe(self):
        """The knots as a ``pandas.DataFrame`` with columns ``time`` [s] and ``torque`` [N·m]."""
        import pandas as pd

        return pd.DataFrame({"time": self.times, "torque": self.torques})


# --------------------------------------------------------------------------------------------
# input checks and the noise level


def _check_record(t, torque) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(torque, dtype=float)
    if t.ndim != 1:
        raise InputError("t", t.shape, "a 1-D array of sample times [s]")
    if y.ndim != 1:
        raise InputError("torque", y.shape, "a 1-D array of torques [N·m]")
    if len(t) != len(y):
        raise InputError("torque", f"{len(y)} samples for {len(t)} times", "one torque per sample time")
    if len(t) < 2:
        raise InputError("t", len(t), "at least 2 samples")
    for name, x, unit in (("t", t, "sample times [s]"), ("torque", y, "torques [N·m]")):
        bad = ~np.isfinite(x)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"{name}[{i}]", float(x[i]), f"finite {unit} ({int(bad.sum())} are not)")
    step = np.diff(t)
    if np.any(step <= 0):
        i = int(np.argmax(step <= 0)) + 1
        raise InputError(f"t[{i}]", float(t[i]),
                         f"strictly increasing sample times [s] (t[{i - 1}] = {t[i - 1]!r})")
    return t, y


def estimate_noise(t, torque) -> float:
    """White-noise standard deviation of a record from the median of its second differences [N·m].

    Parameters
    ----------
    t : array_like
        Sample times [s], strictly increasing (uniform or not).
    torque : array_like
        Samples [N·m].

    Returns
    -------
    float
        σ [N·m]; 0 for fewer than 4 samples.

    Notes
    -----
    The estimate of :func:`designcalc.signals.measurement.difference_noise`, std(Δ²y)/√6, made
    robust. Each interior sample is compared with the line through its two neighbours,
    e_i = y_i − (w₋ y_{i−1} + w₊ y_{i+1}) with w₋ = (t_{i+1} − t_i)/(t_{i+1} − t_{i−1}),
    w₊ = 1 − w₋, and scaled by √(1 + w₋² + w₊²) so that it has the standard deviation σ of white
    noise (on a uniform grid e_i = −Δ²y_i/2 and the scale is √(3/2): e_i/√(3/2) = Δ²y_i/√6 up to
    sign, the quantity of ``difference_noise``). A line contributes nothing; each corner of a
    piecewise-linear record spoils one value. The standard deviation of ``difference_noise`` is
    inflated by those few large values (a 4-ms ramp of 857 N·m sampled at 0.781 ms has second
    differences of ~170 N·m at its corners, which raise std(Δ²y)/√6 from 0.5 to ~2 N·m on a 2-s
    record); the median absolute deviation, σ = MAD(e)/Φ⁻¹(3/4), ignores them (breakdown point
    50 %) and uses the whole record. The alternative, ``difference_noise`` on the record's final
    tenth, assumes that the last tenth is at rest, which a staircase or a late ramp violates, and
    uses a tenth of the samples.

    A clean record (every e_i zero or at rounding level) gives 0 (or a rounding-level σ). A record
    quantised coarser than its noise, with more than half its second differences exactly zero,
    also gives 0: give ``sigma`` to :func:`fit_forcing` explicitly for such a record.
    """
    t, y = _check_record(t, torque)
    if len(y) < 4:
        return 0.0
    dt_prev = t[1:-1] - t[:-2]
    dt_next = t[2:] - t[1:-1]
    w_prev = dt_next / (dt_prev + dt_next)
    w_next = 1.0 - w_prev
    e = (y[1:-1] - (w_prev * y[:-2] + w_next * y[2:])) / np.sqrt(1.0 + w_prev**2 + w_next**2)
    return float(_MAD_TO_SIGMA * np.median(np.abs(e - np.median(e))))


def acceptance_threshold(n_samples: int) -> float:
    """Smallest χ² reduction ΔSSE/σ² [-] that pays for one knot in a record of ``n_samples``.

    c = 2 ln n + 2 ln(1/α) with α = :data:`FALSE_KNOT_RATE` (BIC's 2 ln n for the knot's two
    parameters plus the margin 2 ln 100 = 9.21); see :func:`fit_forcing`, Notes.
    """
    return 2.0 * math.log(max(n_samples, 2)) + 2.0 * math.log(1.0 / FALSE_KNOT_RATE)


# --------------------------------------------------------------------------------------------
# the clean path


def simplify_polyline(t: np.ndarray, y: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices of the knots of a piecewise-linear simplification of (t, y) (Douglas–Peucker [3]).

    Every dropped sample lies within ``tolerance`` (vertical distance, unit of y) of the kept
    polyline. The first and last samples are always kept."""
    n = len(t)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        seg_t = t[a + 1:b]
        line = y[a] + (y[b] - y[a]) * (seg_t - t[a]) / (t[b] - t[a])
        dev = np.abs(y[a + 1:b] - line)
        i = int(np.argmax(dev))
        if dev[i] > tolerance:
            m = a + 1 + i
            keep[m] = True
            stack.append((a, m))
            stack.append((m, b))
    return np.nonzero(keep)[0]


# --------------------------------------------------------------------------------------------
# the least-squares machinery
#
# Sums of a group of samples "about a knot" T: the moments (N, Σs, Σs², Σy, Σs y) with s the
# distance to T (s >= 0). The normal equations of a segment need five sums of its samples,
# (Σw², Σwu, Σu², Σwy, Σuy) with u = (t − T_a)/(T_b − T_a) and w = 1 − u, which follow from its
# moments about either end; so a segment split, merged or moved costs the few samples that change
# side, never the whole segment, and no n × m matrix exists.

_N, _S1, _S2, _Y0, _Y1 = range(5)


def _moments(s: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """(N, Σs, Σs², Σy, Σs y) of samples at distances s from a knot."""
    return np.array([len(s), s.sum(), s @ s, ys.sum(), s @ ys])


def _stats_from_moments(mom: np.ndarray, length: float, from_right: bool) -> np.ndarray:
    """(Σw², Σwu, Σu², Σwy, Σuy) of a segment of ``length`` from the moments of its samples about
    its left knot (s = t − T_a, u = s/L) or, ``from_right``, its right knot (s = T_b − t, w = s/L)."""
    N, S1, S2, Y0, Y1 = mom
    x1, x2, xy = S1 / length, S2 / length**2, Y1 / length  # Σx, Σx², Σx y of x = s/L
    if from_right:  # x = w
        return np.array([x2, x1 - x2, N - 2.0 * x1 + x2, xy, Y0 - xy])
    return np.array([N - 2.0 * x1 + x2, x1 - x2, x2, Y0 - xy, xy])  # x = u


def _moments_from_stats(stats: np.ndarray, length: float, from_right: bool) -> np.ndarray:
    """Inverse of :func:`_stats_from_moments`."""
    ww, wu, uu, wy, uy = stats
    if from_right:
        return np.array([ww + 2.0 * wu + uu, length * (ww + wu), length**2 * ww, wy + uy, length * wy])
    return np.array([ww + 2.0 * wu + uu, length * (uu + wu), length**2 * uu, wy + uy, length * uy])


def _flip(mom: np.ndarray, length: float) -> np.ndarray:
    """Moments about the other end of an interval of ``length`` (s → L − s)."""
    N, S1, S2, Y0, Y1 = mom
    return np.array([N, N * length - S1, N * length**2 - 2.0 * length * S1 + S2, Y0, length * Y0 - Y1])


def _solve_stats(stats: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Diagonal and super-diagonal of AᵀA and the knot values c of AᵀA c = Aᵀy (banded solve)."""
    m = len(stats) + 1
    diag = np.zeros(m)
    diag[:-1] += stats[:, 0]
    diag[1:] += stats[:, 2]
    off = stats[:, 1].copy()
    rhs = np.zeros(m)
    rhs[:-1] += stats[:, 3]
    rhs[1:] += stats[:, 4]
    banded = np.zeros((2, m))
    banded[0, 1:] = off
    banded[1] = diag
    return diag, off, solveh_banded(banded, rhs)


def _inverse_band(diag: np.ndarray, off: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Diagonal, first and second super-diagonal of the inverse of a tridiagonal SPD matrix, O(m)
    (LDLᵀ, then Z_ij = δ_ij/D_i − l_i Z_(i+1)j for j >= i, [4])."""
    m = len(diag)
    D = np.empty(m)
    lower = np.empty(max(m - 1, 0))
    D[0] = diag[0]
    for i in range(m - 1):
        lower[i] = off[i] / D[i]
        D[i + 1] = diag[i + 1] - lower[i] * off[i]
    z0, z1, z2 = np.empty(m), np.zeros(max(m - 1, 0)), np.zeros(max(m - 2, 0))
    z0[-1] = 1.0 / D[-1]
    for i in range(m - 2, -1, -1):
        z1[i] = -lower[i] * z0[i + 1]
        z0[i] = 1.0 / D[i] - lower[i] * z1[i]
        if i + 2 < m:
            z2[i] = -lower[i] * z1[i + 1]
    return z0, z1, z2


def _gain(h, hp, L, left, right, Z):
    """Exact SSE reduction of a new knot at T inside the segment (T_a, T_b) [unit of y²].

    h = T − T_a, hp = T_b − T, L = T_b − T_a; ``left`` = (Σs, Σs², Σs r) over the segment's
    samples left of T with s = t − T_a, ``right`` = (Σs', Σs'², Σs' r) over those right of T
    with s' = T_b − t; r is the current residual (orthogonal to the current basis) and
    Z = (Z_aa, Z_ab, Z_bb) the block of the inverse normal matrix. The new hat φ is s/h on the
    left and s'/hp on the right, and ΔSSE = (φᵀr)² / (φᵀφ − gᵀ Z g) with g = (φᵀφ_a, φᵀφ_b),
    φ_a = s'/L, φ_b = s/L: the projection of φ off the current span. Elementwise on arrays.
    """
    M1, M2, R1 = left
    N1, N2, Q1 = right
    num = R1 / h + Q1 / hp
    phi2 = M2 / h**2 + N2 / hp**2
    g_b = M2 / (h * L) + (L * N1 - N2) / (hp * L)
    g_a = (L * M1 - M2) / (h * L) + N2 / (hp * L)
    za, zab, zb = Z
    den = phi2 - (za * g_a**2 + 2.0 * zab * g_a * g_b + zb * g_b**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 1e-12 * phi2, num**2 / np.where(den > 0, den, 1.0), 0.0)


def _gain_at(h: float, hp: float, L: float, left, right, Z) -> float:
    """:func:`_gain` for one knot, in plain floats (the continuous refinement calls it often)."""
    M1, M2, R1 = left
    N1, N2, Q1 = right
    num = R1 / h + Q1 / hp
    phi2 = M2 / (h * h) + N2 / (hp * hp)
    g_b = M2 / (h * L) + (L * N1 - N2) / (hp * L)
    g_a = (L * M1 - M2) / (h * L) + N2 / (hp * L)
    za, zab, zb = Z
    den = phi2 - (za * g_a * g_a + 2.0 * zab * g_a * g_b + zb * g_b * g_b)
    return num * num / den if den > 1e-12 * phi2 else 0.0


_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def _golden_max(f, lo: float, hi: float, xtol: float) -> tuple[float, float]:
    """Maximum of a unimodal ``f`` on [lo, hi] by golden-section search: (x, f(x))."""
    a, b = lo, hi
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    while b - a > xtol:
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - _GOLDEN * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLDEN * (b - a)
            fd = f(d)
    return (c, fc) if fc >= fd else (d, fd)


@dataclass
class _Split:
    """A new knot at ``time`` inside a segment: the SSE reduction [unit of y²] and the moments of
    the samples left of it (about the segment's left knot) and right of it (about its right)."""

    gain: float
    time: float
    left: np.ndarray
    right: np.ndarray


_CHUNK = 1 << 16  # candidates evaluated per block (bounds the temporaries of the gain)
_SETTLE_LIMIT = 16  # relocations per change (the new knot, its neighbours, theirs when they move)


def _scan(ts, ys, Ta, Tb, ca, cb, Z, base_left, base_right, at_end) -> _Split | None:
    """Best knot among the samples ``ts`` of the segment (T_a, T_b) [s], then its time refined
    continuously between the neighbouring samples.

    ``ca``, ``cb``: the current fit's values at T_a, T_b; ``base_left``, ``base_right``: moments
    of the segment's samples before and after ``ts`` (about T_a and T_b); ``at_end``: 1 when a
    sample sits at T_b (it counts for the next segment). The gain of every candidate is exact
    (:func:`_gain`, cumulative sums: about ten arrays of ``len(ts)`` floats); each new segment
    keeps at least two samples, its ends included, for a well-posed fit.
    """
    n_w = len(ts)
    if n_w == 0:
        return None
    L = float(Tb - Ta)
    Z = tuple(float(z) for z in Z)
    s = ts - Ta
    sp = Tb - ts
    r = ys - (ca * (1.0 - s / L) + cb * (s / L))

    def residual_sum(mom, from_right):  # Σ s r of a group from its moments and the fit
        N, S1, S2, Y0, Y1 = mom
        if from_right:
            return Y1 - (ca * S2 / L + cb * (S1 - S2 / L))
        return Y1 - (ca * (S1 - S2 / L) + cb * S2 / L)

    def cumulative(x, base, reverse):  # [base + Σ x[:i]] or [base + Σ x[i:]], i = 0..n_w
        out = np.empty(n_w + 1)
        if reverse:
            out[n_w] = 0.0
            np.cumsum(x[::-1], out=out[:n_w][::-1])
        else:
            out[0] = 0.0
            np.cumsum(x, out=out[1:])
        out += base
        return out

    tmp = np.empty(n_w)
    F = [cumulative(s, base_left[_S1], False),
         cumulative(np.multiply(s, s, out=tmp), base_left[_S2], False),
         cumulative(np.multiply(s, r, out=tmp), residual_sum(base_left, False), False)]
    B = [cumulative(sp, base_right[_S1], True),
         cumulative(np.multiply(sp, sp, out=tmp), base_right[_S2], True),
         cumulative(np.multiply(sp, r, out=tmp), residual_sum(base_right, True), True)]
    del tmp, r
    count_left = base_left[_N] + np.arange(n_w + 1)        # samples before index i
    count_right = base_right[_N] + n_w - np.arange(n_w + 1)  # samples from index i on
    # a knot at sample k: left closed [T_a, t_k] has count_left[k+1], right closed [t_k, T_b]
    # count_right[k] (+ at_end) samples
    k_lo = int(np.searchsorted(count_left[1:], 2.0))
    k_hi = n_w - 1 - max(0, int(np.ceil(2.0 - at_end - base_right[_N])) - 1)
    if k_hi < k_lo:
        return None
    best_gain, k = -1.0, -1
    for c0 in range(k_lo, k_hi + 1, _CHUNK):
        kk = np.arange(c0, min(c0 + _CHUNK, k_hi + 1))
        gains = _gain(s[kk], sp[kk], L, [x[kk + 1] for x in F], [x[kk + 1] for x in B], Z)
        i = int(np.argmax(gains))
        if gains[i] > best_gain:
            best_gain, k = float(gains[i]), int(kk[i])

    def groups(i):  # moments of the samples before index i (about T_a) and from i (about T_b)
        left = base_left + _moments(s[:i], ys[:i])
        right = base_right + _moments(sp[i:], ys[i:])
        return left, right

    time, split_at = float(ts[k]), k  # the sample k counts for the right segment
    # between samples lo and lo+1: left = F[lo+1], right = B[lo+1]
    for lo in (k - 1, k):
        if lo < 0 or lo + 1 >= n_w or count_left[lo + 1] < 2 or count_right[lo + 1] + at_end < 2:
            continue
        left, right = [float(x[lo + 1]) for x in F], [float(x[lo + 1]) for x in B]
        h_lo, width = float(ts[lo] - Ta), float(ts[lo + 1] - ts[lo])

        def gain_at(x, left=left, right=right, h_lo=h_lo, width=width):
            h = h_lo + x * width
            return _gain_at(h, L - h, L, left, right, Z)

        x, gain = _golden_max(gain_at, 0.0, 1.0, 1e-4)
        candidate = float(ts[lo] + x * width)
        if gain > best_gain and ts[lo] < candidate < ts[lo + 1]:
            best_gain, time, split_at = gain, candidate, lo + 1
    left, right = groups(split_at)
    return _Split(best_gain, time, left, right)


class _PiecewiseFit:
    """Continuous piecewise-linear least-squares fit of (t, y) on given knot times [s].

    Segment j holds the samples knots[j] <= t < knots[j+1] (the last sample in the last one) and
    keeps its five sums (:func:`_stats_from_moments`): inserting, removing or moving a knot costs
    the samples that change side plus O(m) for the tridiagonal solve.
    """

    def __init__(self, t: np.ndarray, y: np.ndarray, knots: np.ndarray):
        self.t, self.y = t, y
        self.knots = np.asarray(knots, dtype=float).copy()
        self.bounds = np.searchsorted(t, self.knots, side="left")
        self.bounds[-1] = len(t)
        self.stats = np.array([self._explicit_stats(j) for j in range(len(self.knots) - 1)])
        self._solve()

    def copy(self) -> "_PiecewiseFit":
        other = object.__new__(_PiecewiseFit)
        other.__dict__.update({k: (v.copy() if isinstance(v, np.ndarray) and k not in ("t", "y") else v)
                               for k, v in self.__dict__.items()})
        return other

    # --- sums
    def _explicit_stats(self, j: int) -> np.ndarray:
        a, b = self.bounds[j], self.bounds[j + 1]
        Ta, Tb = self.knots[j], self.knots[j + 1]
        return _stats_from_moments(_moments(self.t[a:b] - Ta, self.y[a:b]), Tb - Ta, False)

    def _left_moments(self, j: int) -> np.ndarray:
        return _moments_from_stats(self.stats[j], self.knots[j + 1] - self.knots[j], False)

    def _right_moments(self, j: int) -> np.ndarray:
        return _moments_from_stats(self.stats[j], self.knots[j + 1] - self.knots[j], True)

    def _samples(self, i0: int, i1: int, ref: float, from_right: bool) -> np.ndarray:
        s = ref - self.t[i0:i1] if from_right else self.t[i0:i1] - ref
        return _moments(s, self.y[i0:i1])

    def _solve(self) -> None:
        self.diag, self.off, self.values = _solve_stats(self.stats)

    def _at_end(self, j: int) -> int:
        b = self.bounds[j + 1]
        return int(b < len(self.t) and self.t[b] == self.knots[j + 1])

    # --- residual
    def residual(self) -> np.ndarray:
        """y minus the fit at every sample."""
        r = np.empty_like(self.y)
        for j in range(len(self.knots) - 1):
            a, b = self.bounds[j], self.bounds[j + 1]
            u = (self.t[a:b] - self.knots[j]) / (self.knots[j + 1] - self.knots[j])
            r[a:b] = self.y[a:b] - (self.values[j] + (self.values[j + 1] - self.values[j]) * u)
        return r

    def sse(self) -> float:
        r = self.residual()
        return float(r @ r)

    # --- changes
    def insert(self, split: _Split) -> int:
        """Insert the knot of ``split`` (found in the segment it falls in); returns its index."""
        q = int(np.searchsorted(self.knots, split.time, side="right"))
        Ta, Tb = self.knots[q - 1], self.knots[q]
        rows = [_stats_from_moments(split.left, split.time - Ta, False),
                _stats_from_moments(split.right, Tb - split.time, True)]
        self.knots = np.insert(self.knots, q, split.time)
        self.bounds = np.insert(self.bounds, q, np.searchsorted(self.t, split.time, side="left"))
        self.stats = np.insert(np.delete(self.stats, q - 1, axis=0), q - 1, rows, axis=0)
        self._solve()
        return q

    def _merged(self, q: int) -> np.ndarray:
        """Moments about knots[q−1] of the samples of the segments either side of knot q."""
        length = self.knots[q + 1] - self.knots[q - 1]
        return self._left_moments(q - 1) + _flip(self._right_moments(q), length)

    def remove(self, q: int) -> None:
        """Remove the interior knot ``q``."""
        merged = _stats_from_moments(self._merged(q), self.knots[q + 1] - self.knots[q - 1], False)
        self.knots = np.delete(self.knots, q)
        self.bounds = np.delete(self.bounds, q)
        self.stats = np.delete(self.stats, q, axis=0)
        self.stats[q - 1] = merged
        self._solve()

    # --- the exact gains and costs
    def removal_costs(self) -> np.ndarray:
        """SSE increase of removing each interior knot: the constraint that the slope does not
        change there, dᵀc = 0, costs (dᵀĉ)²/(dᵀ(AᵀA)⁻¹d) (exact, all values refitted)."""
        c = self.values
        z0, z1, z2 = _inverse_band(self.diag, self.off)
        h = np.diff(self.knots)
        d0, d2 = 1.0 / h[:-1], 1.0 / h[1:]
        d1 = -(d0 + d2)
        dc = d0 * c[:-2] + d1 * c[1:-1] + d2 * c[2:]
        var = (d0**2 * z0[:-2] + d1**2 * z0[1:-1] + d2**2 * z0[2:]
               + 2.0 * (d0 * d1 * z1[:-1] + d1 * d2 * z1[1:] + d0 * d2 * z2))
        return dc**2 / var

    def best_insertion(self) -> _Split | None:
        """The knot that reduces the SSE most, over every sample of every segment (O(n))."""
        z0, z1, _ = _inverse_band(self.diag, self.off)
        best = None
        for j in range(len(self.knots) - 1):
            a, b = self.bounds[j], self.bounds[j + 1]
            split = _scan(self.t[a:b], self.y[a:b], self.knots[j], self.knots[j + 1], self.values[j],
                          self.values[j + 1], (z0[j], z1[j], z0[j + 1]), np.zeros(5), np.zeros(5),
                          self._at_end(j))
            if split is not None and (best is None or split.gain > best.gain):
                best = split
        return best

    def relocate(self, q: int, tolerance: float, window: int = 2048) -> bool:
        """Move interior knot ``q`` to the best time between its neighbours (all values refitted),
        searched over the ``window`` samples either side of it, when that lowers the SSE by more
        than ``tolerance``; True if it moved. O(window + m)."""
        cost = float(self.removal_costs()[q - 1])
        Ta, Tq, Tb = self.knots[q - 1], self.knots[q], self.knots[q + 1]
        a, iq, b = int(self.bounds[q - 1]), int(self.bounds[q]), int(self.bounds[q + 1])
        w0, w1 = max(a, iq - window), min(b, iq + window)
        reduced = np.delete(self.stats, q, axis=0)
        reduced[q - 1] = _stats_from_moments(self._merged(q), Tb - Ta, False)
        diag, off, c = _solve_stats(reduced)
        z0, z1, _ = _inverse_band(diag, off)
        base_left = (self._left_moments(q - 1) - self._samples(w0, iq, Ta, False)) if w0 > a else np.zeros(5)
        base_right = (self._right_moments(q) - self._samples(iq, w1, Tb, True)) if w1 < b else np.zeros(5)
        split = _scan(self.t[w0:w1], self.y[w0:w1], Ta, Tb, c[q - 1], c[q], (z0[q - 1], z1[q - 1], z0[q]),
                      base_left, base_right, self._at_end(q))
        if split is None or split.gain <= cost + tolerance or split.time == Tq:
            return False
        self.knots[q] = split.time
        self.bounds[q] = np.searchsorted(self.t, split.time, side="left")
        self.stats[q - 1] = _stats_from_moments(split.left, split.time - Ta, False)
        self.stats[q] = _stats_from_moments(split.right, Tb - split.time, True)
        self._solve()
        return True

    def settle(self, around, tolerance: float, limit: int) -> None:
        """Relocate the knots in ``around`` and, when one moves, its neighbours (at most
        ``limit`` relocations): a coordinate descent on the knot times."""
        queue = [q for q in around if 0 < q < len(self.knots) - 1]
        done = 0
        while queue and done < limit:
            q = queue.pop(0)
            if not 0 < q < len(self.knots) - 1:
                continue
            done += 1
            if self.relocate(q, tolerance):
                queue.extend(p for p in (q - 1, q + 1) if p not in queue and 0 < p < len(self.knots) - 1)

    def polish_pair(self, q: int, tolerance: float, margin: int = 2) -> bool:
        """Move the interior knots ``q`` and ``q+1`` jointly, each by at most ``margin`` samples,
        when that lowers the SSE by more than ``tolerance``; True if they moved.

        Two knots around a segment of few samples (a ramp's two corners) are coupled: the line
        between them rests on those few samples, and moving one knot alone across a sample can
        raise the SSE while moving both lowers it, a trap for :meth:`relocate`. Nelder–Mead on
        (T_q, T_(q+1)); each evaluation costs the samples near the pair (the outer segments
        enter through their moments) and the O(m) solve.
        """
        t, y = self.t, self.y
        T_prev, T_next = self.knots[q - 1], self.knots[q + 2]
        a, iq, iq1, b = (int(self.bounds[i]) for i in (q - 1, q, q + 1, q + 2))
        p0, p1 = max(a, iq - margin - 1), min(b, iq1 + margin + 1)
        left_base = (self._left_moments(q - 1) - self._samples(p0, iq, T_prev, False)) if p0 > a else np.zeros(5)
        right_base = (self._right_moments(q + 1) - self._samples(iq1, p1, T_next, True)) if p1 < b else np.zeros(5)
        tr, yr = t[p0:p1], y[p0:p1]
        at_end = self._at_end(q + 1)

        def rows_for(x):
            Tq, Tq1 = float(x[0]), float(x[1])
            if not (max(tr[0], T_prev) < Tq < Tq1 < min(tr[-1], T_next)):
                return None
            in_left, in_right = tr < Tq, tr >= Tq1
            in_mid = ~(in_left | in_right)
            left = left_base + _moments(tr[in_left] - T_prev, yr[in_left])
            right = right_base + _moments(T_next - tr[in_right], yr[in_right])
            mid = _moments(tr[in_mid] - Tq, yr[in_mid])
            if (left[_N] + np.count_nonzero(tr == Tq) < 2 or mid[_N] + np.count_nonzero(tr == Tq1) < 2
                    or right[_N] + at_end < 2):  # two samples per segment, its ends included
                return None
            return np.array([_stats_from_moments(left, Tq - T_prev, False),
                             _stats_from_moments(mid, Tq1 - Tq, False),
                             _stats_from_moments(right, T_next - Tq1, True)])

        def sse_of(x):  # up to the constant Σy²: −cᵀAᵀy
            rows = rows_for(x)
            if rows is None:
                return np.inf
            stats = self.stats.copy()
            stats[q - 1:q + 2] = rows
            return -float(_solve_stats(stats)[2] @ _rhs_of(stats))

        start = self.knots[q:q + 2].copy()
        current = sse_of(start)
        if len(tr) < 2 or not np.isfinite(current):
            return False
        step = 0.5 * float(np.median(np.diff(tr)))
        simplex = np.array([start, start + [step, 0.0], start + [0.0, step]])
        res = minimize(sse_of, start, method="Nelder-Mead",
                       options={"initial_simplex": simplex, "xatol": 1e-4 * step, "fatol": 1e-3 * tolerance,
                                "maxiter": 400})
        if not res.fun < current - tolerance:
            return False
        rows = rows_for(res.x)
        self.knots[q:q + 2] = res.x
        self.bounds[q:q + 2] = np.searchsorted(t, res.x, side="left")
        self.stats[q - 1:q + 2] = rows
        self._solve()
        return True

    def polish(self, pairs, tolerance: float, short: int = 16) -> bool:
        """:meth:`polish_pair` on each pair (q, q+1) of interior knots among ``pairs`` whose
        segment holds at most ``short`` samples, then :meth:`settle` around a moved pair."""
        moved = False
        for q in pairs:
            if not 1 <= q < len(self.knots) - 2 or self.bounds[q + 1] - self.bounds[q] > short:
                continue
            if self.polish_pair(q, tolerance):
                moved = True
                self.settle([q - 1, q, q + 1, q + 2], tolerance, limit=_SETTLE_LIMIT)
        return moved

    def prune(self, threshold: float, tolerance: float) -> bool:
        """Remove the knot whose removal, with its neighbours then relocated, costs least, when
        that is below ``threshold`` [unit of y²]; True if one went."""
        if len(self.knots) <= 2:
            return False
        costs = self.removal_costs()
        sse = -float(self.values @ _rhs_of(self.stats))
        for q in np.argsort(costs)[:8] + 1:
            if costs[q - 1] >= 100.0 * threshold:
                break
            trial = self.copy()
            trial.remove(int(q))
            trial.settle([int(q) - 1, int(q)], tolerance, limit=_SETTLE_LIMIT)
            if -float(trial.values @ _rhs_of(trial.stats)) - sse < threshold:
                self.__dict__.update(trial.__dict__)
                return True
        return False


def _rhs_of(stats: np.ndarray) -> np.ndarray:
    rhs = np.zeros(len(stats) + 1)
    rhs[:-1] += stats[:, 3]
    rhs[1:] += stats[:, 4]
    return rhs


# --------------------------------------------------------------------------------------------
# the fit


def fit_forcing(t, torque, sigma: float | None = None, *, max_knots: int | None = None) -> ForcingFit:
    """Piecewise-linear forcing of a simulation from a measured torque record.

    Parameters
    ----------
    t : array_like
        Sample times [s], strictly increasing (a measured record: uniform, e.g. 0.781 ms).
    torque : array_like
        Measured torque at ``t`` [N·m], finite.
    sigma : float, optional
        White-noise standard deviation of ``torque`` [N·m], >= 0. Default: estimated from the
        record by :func:`estimate_noise` (median of the second differences, robust to the ramp).
    max_knots : int, optional
        Knot budget [-], >= 2, including the two end knots. Default ``min(64, n)``.

    Returns
    -------
    ForcingFit
        Knot times [s] and torques [N·m], the σ used, the residual rms, the method.

    Raises
    ------
    InputError (a ValueError)
        Naming ``t``, ``torque``, ``sigma`` or ``max_knots``: lengths that differ, fewer than 2
        samples, non-finite values, times not strictly increasing, σ < 0, a budget below 2.

    Notes
    -----
    **Model.** A continuous piecewise-linear function with knots at free times T_0 = t_1 <
    T_1 < … < T_m = t_n (the first and last sample times are always knots), f = Σ c_k φ_k with
    the hat functions φ_k; for fixed knot times the values c follow from linear least squares,
    AᵀA c = Aᵀy, with a tridiagonal AᵀA assembled from five sums per segment and solved banded
    (no n × m matrix; a knot split, merge or move updates the sums from the samples that change
    side). Each segment keeps at least two samples, its ends included, so that the fit is
    well posed.

    **Knot selection.** Greedy forward insertion from the two end knots. At each step every
    sample t_p of every segment (T_j, T_(j+1)) is scored by the exact SSE reduction of a knot
    there with all values refitted,

        ΔSSE(p) = (φ_pᵀ r)² / (φ_pᵀ φ_p − gᵀ Z g),

    where r is the current residual, φ_p the new hat (it spans T_j … T_(j+1)), g its overlaps
    with φ_j and φ_(j+1) and Z the 2 × 2 block of (AᵀA)⁻¹: the projection of φ_p off the current
    span (O(n) per step by cumulative sums, the inverse's band in O(m) [4]). This is the matched
    filter of the residual with the hat function, the exact form of "where a moving average of
    the residual deviates most". The best sample's knot time is refined continuously between
    its neighbouring samples (a ramp's corner generally falls between samples: one knot at the
    right time replaces two at the bracketing samples). The new knot and its neighbours are then
    relocated, each to its best time between its neighbours (the same exact scan, ±2048
    samples around it, and the neighbours of a knot that moved in turn), and two knots around a
    segment of at most 16 samples (a ramp's corners) are moved jointly by Nelder–Mead, since
    moving either alone across a sample can raise the SSE while moving both lowers it. The step
    is kept when the SSE drop of the whole step passes

        ΔSSE / σ² > c = 2 ln n + 2 ln(1/α),   α = 0.01 (FALSE_KNOT_RATE), c = 24.9 for n = 2561.

    Insertion stops at the first step that does not pass, or at ``max_knots``. Backward, a knot
    is removed when its removal, its neighbours then relocated, raises the SSE by less than
    c σ² (the removal of a knot alone costs (dᵀĉ)²/(dᵀ(AᵀA)⁻¹d) exactly, d the slope change at
    the knot), the cheapest first.

    **Derivation of the threshold.** With σ known, −2 ln(likelihood) = SSE/σ² + const; the
    Bayesian information criterion [2] charges ln n per parameter and a knot brings two (its
    time and its value): a knot is worth 2 ln n. The margin makes pure white noise add no knot:
    for a fixed position the gain of the best knot there is σ² χ²₁ (φ_p projected is a fixed
    direction), so the union bound over the n − 2 sample positions with the Gaussian tail
    P(χ²₁ > c) <= √(2/(π c)) e^(−c/2) gives

        P(false knot) <= n √(2/(π c)) e^(−c/2) = α √(2/(π c)) < α  for  c = 2 ln n + 2 ln(1/α).

    The bound is loose (neighbouring hats are almost the same direction, √(2/(πc)) ≈ 0.16), which
    covers the continuous refinement between samples; on pure white noise the measured rate of a
    false knot is below 1 % (tests/test_forcing.py, 200 seeds). A real corner is found when its
    gain exceeds c σ²: for a ramp of height ΔT between plateaus of many samples, the gain is of
    order ΔT²·(samples)/σ², i.e. always for a load-cell step.

    **Clean records.** When 3σ is within 1e-6 of the record's range (a simulated or noise-free
    record; σ = 0), the knots are those of Douglas–Peucker [3] within max(3σ, 1e-6·range,
    1e-9 N·m) and the values the samples: the same knots as
    ``designcalc.diagnosis.simulate.simplify_polyline`` at that tolerance (a sampled ramp gives
    its corner samples, exact). If that needs more than ``max_knots`` knots, the least-squares
    fit above is used with σ = that tolerance / 3 and the budget.

    **Validity.** Records whose torque is piecewise linear: the rig's ramp from T_o to T_f over
    t_e (Krak 2016, Section 6), steps, staircases, with white noise of a constant σ. The
    residual rms is then σ and the knots are the corners (a corner between samples is located to
    a small fraction of a sample; a step faster than one sample becomes a one-sample ramp).
    Coloured or drifting noise looks like signal and adds knots. A smooth torque (a sine, a
    drift) is not piecewise linear: it gets as many knots as the data support against σ, up to
    ``max_knots``; when the budget stops the fit the result carries a warning and its residual
    rms exceeds σ. Below the budget the residual rms also stays above σ, since each further knot
    would gain less than c σ² (a 2-Hz sine of 10 N·m and of 50 N·m amplitude with 0.5 N·m noise
    over 2 s: 20 and 46 knots, residual rms 1.17 σ and 1.16 σ; with ``max_knots=8``, 8 knots,
    a warning and 3.0 and 15 N·m). The work is
    O(n) per knot plus O(2048 + m) per relocation, in about a dozen arrays of n floats (n = 1e6
    samples of a noisy ramp: 2–4 s, 100 MB).

    Examples
    --------
    >>> import numpy as np
    >>> t = -0.05 + 0.781e-3 * np.arange(2561)
    >>> ramp = np.interp(t, [0.0, 0.004], [957.5, 100.0])
    >>> fit = fit_forcing(t, ramp + np.random.default_rng(0).normal(0.0, 0.5, t.size))
    >>> fit.n_knots, fit.method
    (4, 'free-knot-bic')
    >>> np.round(fit.times[1:3] * 1e3, 2)  # the ramp's corners [ms]
    array([0., 4.])
    """
    t, y = _check_record(t, torque)
    n = len(t)
    if sigma is None:
        sigma_used = estimate_noise(t, y)
    else:
        if (isinstance(sigma, bool) or not isinstance(sigma, (int, float, np.floating, np.integer))
                or not math.isfinite(sigma) or sigma < 0):
            raise InputError("sigma", sigma, "a noise level >= 0 N·m")
        sigma_used = float(sigma)
    if max_knots is None:
        budget = min(DEFAULT_MAX_KNOTS, n)
    else:
        if isinstance(max_knots, bool) or not isinstance(max_knots, (int, np.integer)) or max_knots < 2:
            raise InputError("max_knots", max_knots, "an integer >= 2")
        budget = int(min(max_knots, n))
    offset = float(np.mean(y))
    tolerance = max(CLEAN_TOLERANCE * float(np.ptp(y)), _TOLERANCE_FLOOR)
    if 3.0 * sigma_used <= tolerance:  # clean: Douglas–Peucker within max(3σ, 1e-6 range, 1e-9)
        index = simplify_polyline(t, y, tolerance)
        if len(index) <= budget:
            residual = y - np.interp(t, t[index], y[index])
            return ForcingFit(times=t[index], torques=y[index], sigma=sigma_used,
                              residual_rms=float(np.sqrt(np.mean(residual**2))), n_knots=len(index),
                              method="douglas-peucker")
    noise = max(sigma_used, tolerance / 3.0)
    threshold = acceptance_threshold(n) * noise**2
    settle_tolerance = 1e-3 * noise**2  # a move must gain a thousandth of a noise variance
    fit = _PiecewiseFit(t, y - offset, np.array([t[0], t[-1]]))
    sse = fit.sse()
    budget_stopped = False
    while True:  # forward: the best knot, its neighbours relocated, kept while it pays
        split = fit.best_insertion()
        if split is None or split.gain <= threshold:
            break
        if len(fit.knots) >= budget:
            budget_stopped = True
            break
        trial = fit.copy()
        q = trial.insert(split)
        trial.settle([q - 1, q, q + 1], settle_tolerance, limit=_SETTLE_LIMIT)
        trial.polish(range(q - 1, q + 1), settle_tolerance)
        trial_sse = trial.sse()
        if sse - trial_sse <= threshold:
            break
        fit, sse = trial, trial_sse
    for _ in range(3):  # backward: polish coupled pairs, drop the knots that no longer pay
        moved = fit.polish(range(1, len(fit.knots) - 2), settle_tolerance)
        pruned = False
        while fit.prune(threshold, settle_tolerance):
            pruned = True
        if not (moved or pruned):
            break
    sse = fit.sse()
    warnings = ()
    if budget_stopped:
        warnings = (f"the knot budget ({budget}) stopped the fit while the record supported more "
                    f"knots (residual rms {math.sqrt(sse / n):.3g} N·m against a noise of "
                    f"{noise:.3g} N·m): the torque is not piecewise linear (smooth or oscillating) "
                    "or the noise is not white; raise max_knots or check the record",)
    return ForcingFit(times=fit.knots.copy(), torques=fit.values + offset, sigma=sigma_used,
                      residual_rms=math.sqrt(sse / n), n_knots=len(fit.knots),
                      method="free-knot-bic", warnings=warnings)


# --------------------------------------------------------------------------------------------
# the plateaus


@dataclass(frozen=True)
class Plateaus:
    """The flat stretches of a fitted forcing: samples on the initial plateau (before the first
    corner; the pre-trigger) and on the final one (after the last corner), and their levels [N·m]
    (0 samples: no such plateau)."""

    initial_samples: int
    final_samples: int
    initial_level: float
    final_level: float


def level_plateaus(fit: ForcingFit, t, torque, *, min_samples: int = 16) -> tuple[ForcingFit, Plateaus]:
    """The forcing with its first and last segments held flat, refitted by least squares.

    Parameters
    ----------
    fit : ForcingFit
        A fit of the record (:func:`fit_forcing`), its knot times kept.
    t, torque : array_like
        The record [s], [N·m].
    min_samples : int
        A first (last) segment counts as a plateau when it holds at least this many samples.

    Returns
    -------
    (ForcingFit, Plateaus)
        The refitted forcing (knot times unchanged; values by least squares with the plateau
        segments constant) and the plateaus found.

    Notes
    -----
    A rig is loaded to T_o and held there before the release (Krak 2016, Section 6: a ramp from
    T_o to T_f): the torque before the first corner is a constant, not a line. A free slope there
    makes T(0) the end of a line fitted to noise, whose error is about twice the plateau mean's
    (2σ/√n against σ/√n for n samples): 0.27 N·m on a 1200-N·m step with 0.2 % load-cell noise,
    which moved the initial equilibrium by 2.3e-5 rad and let every candidate "explain" the
    offset. Holding the plateau flat ties both hat functions of the segment to one value, the
    plateau mean corrected for the ramp that shares its corner knot. A record with a single
    segment (no corner: a constant torque, a record that starts after the ramp) becomes a
    constant. A clean record (``douglas-peucker``) is returned as it is.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(torque, dtype=float)
    knots = np.asarray(fit.times, dtype=float)
    m = len(knots)
    if fit.method == "douglas-peucker" or m < 2:
        return fit, Plateaus(0, 0, float(fit.torques[0]), float(fit.torques[-1]))
    first = int(np.count_nonzero(t < knots[1])) if m > 2 else len(t)
    last = int(np.count_nonzero(t > knots[-2])) if m > 2 else len(t)
    flat_first = first >= min_samples
    flat_last = last >= min_samples
    # column of each knot after tying: knots 0 and 1 share one value (a flat first segment), and
    # so do the last two
    col = np.arange(m)
    if m == 2:
        col[:] = 0
    else:
        if flat_first:
            col[1:] -= 1
        if flat_last:
            col[-1] = col[-2]
    ncol = int(col[-1]) + 1
    # hat-function weights of every sample on its segment's two knots
    j = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, m - 2)
    w1 = (t - knots[j]) / (knots[j + 1] - knots[j])
    w1 = np.clip(w1, 0.0, 1.0)
    from scipy.sparse import csr_matrix

    rows = np.concatenate([np.arange(len(t)), np.arange(len(t))])
    cols = np.concatenate([col[j], col[j + 1]])
    vals = np.concatenate([1.0 - w1, w1])
    a = csr_matrix((vals, (rows, cols)), shape=(len(t), ncol))
    ata = (a.T @ a).toarray()
    aty = a.T @ y
    c = np.linalg.solve(ata, aty)
    values = c[col]
    residual = y - np.interp(t, knots, values)
    out = ForcingFit(times=knots, torques=values, sigma=fit.sigma,
                     residual_rms=float(np.sqrt(np.mean(residual ** 2))), n_knots=m, method=fit.method,
                     warnings=fit.warnings)
    return out, Plateaus(first if (flat_first or m == 2) else 0, last if (flat_last or m == 2) else 0,
                         float(values[0]), float(values[-1]))

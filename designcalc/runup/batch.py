"""Batched run-up sweep: integration + Hilbert-envelope Emax/Ωp of many cases in one compiled call.

:func:`sweep_emax` returns, for each :class:`designcalc.runup.model.RunupParams`, the same Emax,
t_p, Ωp and edge flag as :func:`designcalc.runup.simulate.run_runup` (fast method), without
building per-case Python objects: the integrator (:func:`designcalc.runup.rk4.integrate_chirp`)
and the whole envelope post-processing of :func:`designcalc.signals.envelope.hilbert_envelope`
(``mean='extrema'``, linear-prediction padding, FFT Hilbert transform, edge regions) and
:func:`designcalc.signals.envelope.envelope_peak` are re-expressed here as numba loops, and the
cases run in a ``prange`` loop (``parallel=True``; the thread count is numba's, see
:func:`numba.set_num_threads`).

The metric is *the same definition* as the scalar path, step by step:

* local mean = midpoint of natural cubic splines through the local maxima and minima whose
  prominence is ≥ 5 % of the local swing (max − min over two median reference periods) —
  scipy's ``find_peaks`` plateau rule and prominence search (stopped early once the 5 % test is
  decided, which gives the same decision);
* AR(12) least-squares forward/backward extension by 4 periods (fitted on 6), poles outside the
  unit circle reflected, cosine taper, zero padding to a power of two;
* analytic signal by FFT (own code: numba has no FFT) of the same length, E = |z|;
* edge regions of one period of max(Ω at the end, E²-weighted instantaneous frequency);
* Emax = maximum over the trusted part with parabolic refinement, Ωp = Ω(t_p).

Only the arithmetic is organized differently, for speed (a case of the benchmark sweep takes
about 0.4–0.5 ms of one core, a little less than half of it the integration):

* the FFT of the real padded record is one half-length complex FFT (real-input packing) written
  straight into bit-reversed order, radix-2 butterflies done two stages per pass over unit-stride
  views (vectorized by the compiler); the inverse likewise (:func:`_hilbert_imag`);
* the phase increments of the instantaneous frequency are the principal arguments of
  z_i·conj(z_{i−1}) (what ``np.unwrap(np.angle(z))`` differences are), by a half-angle series
  for the small steps of a record sampled finely (:func:`_arg`, within 3 ulp of atan2);
* the spline mean is evaluated interval by interval, the AR normal equations by vectorized dot
  products (:func:`_dot`).

Agreement with the scalar path is tested in ``tests/test_runup_sweep.py`` (relative 1e-7 for
Emax and Ωp: the two differ only by floating-point summation order, FFT algorithm and
eigenvalue solver, amplified by the cancellation in the mean removal; measured ≤ 1e-9).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import COMPILED as NUMBA
from .._jit import njit, prange
from .rk4 import integrate_chirp
from .simulate import MAX_EVENTS, SNAP, time_grid

ORDER = 12  # AR order of the padding (signal.envelope._analytic)


@njit
def _fft_br(re, im, twr, twi, inverse):
    """In-place iterative radix-2 decimation-in-time FFT (Cooley & Tukey, Math. Comp. 19, 297–301,
    1965) of ``re + i·im`` given in bit-reversed order (power-of-two length); output in natural
    order.  Twiddles from the stage-ordered table of :func:`_twiddles` (``tw[h + k] =
    exp(−iπk/h)``, k < h, h = 1, 2, 4, …: contiguous access in every stage).  Two successive
    radix-2 stages (half lengths h and 2h) are done in one pass over the data (the same
    butterflies, a quarter of the memory passes; the first pass has the twiddles 1 and −i).
    Unnormalized (no 1/n in the inverse)."""
    n = re.shape[0]
    sgn = -1.0 if inverse else 1.0
    stages = 0
    m = n
    while m > 1:
        m >>= 1
        stages += 1
    half = 1
    if stages % 2 == 1:  # one radix-2 stage of length 2 (w = 1)
        for p in range(0, n - 1, 2):
            ur = re[p]
            ui = im[p]
            re[p] = ur + re[p + 1]
            im[p] = ui + im[p + 1]
            re[p + 1] = ur - re[p + 1]
            im[p + 1] = ui - im[p + 1]
        half = 2
    elif n >= 4:  # the stages of lengths 2 and 4: twiddles 1, 1 and −i (forward) / +i (inverse)
        for p in range(0, n, 4):
            x0r, x0i = re[p], im[p]
            x1r, x1i = re[p + 1], im[p + 1]
            x2r, x2i = re[p + 2], im[p + 2]
            x3r, x3i = re[p + 3], im[p + 3]
            a0r, a0i = x0r + x1r, x0i + x1i
            a1r, a1i = x0r - x1r, x0i - x1i
            a2r, a2i = x2r + x3r, x2i + x3i
            a3r, a3i = x2r - x3r, x2i - x3i
            # (−i·sgn)·a3
            br, bi = sgn * a3i, -sgn * a3r
            re[p], im[p] = a0r + a2r, a0i + a2i
            re[p + 2], im[p + 2] = a0r - a2r, a0i - a2i
            re[p + 1], im[p + 1] = a1r + br, a1i + bi
            re[p + 3], im[p + 3] = a1r - br, a1i - bi
        half = 4
    while half < n:  # stages of half lengths h and 2h in one pass
        h = half
        # unit-stride views of the four quarters of each block and of the three twiddle rows
        # (this form lets the compiler vectorize the loop over k)
        t1r = twr[h:2 * h]
        t1i = twi[h:2 * h]
        t2r = twr[2 * h:3 * h]
        t2i = twi[2 * h:3 * h]
        t3r = twr[3 * h:4 * h]
        t3i = twi[3 * h:4 * h]
        for start in range(0, n, 4 * h):
            r0 = re[start:start + h]
            r1 = re[start + h:start + 2 * h]
            r2 = re[start + 2 * h:start + 3 * h]
            r3 = re[start + 3 * h:start + 4 * h]
            i0 = im[start:start + h]
            i1 = im[start + h:start + 2 * h]
            i2 = im[start + 2 * h:start + 3 * h]
            i3 = im[start + 3 * h:start + 4 * h]
            for k in range(h):
                w1r = t1r[k]
                w1i = sgn * t1i[k]
                w2r = t2r[k]
                w2i = sgn * t2i[k]
                w3r = t3r[k]
                w3i = sgn * t3i[k]
                x0r = r0[k]
                x0i = i0[k]
                x1r = r1[k]
                x1i = i1[k]
                x2r = r2[k]
                x2i = i2[k]
                x3r = r3[k]
                x3i = i3[k]
                # stage h: (p0, p1) and (p2, p3), twiddle tw[h + k]
                vr = x1r * w1r - x1i * w1i
                vi = x1r * w1i + x1i * w1r
                a0r = x0r + vr
                a0i = x0i + vi
                a1r = x0r - vr
                a1i = x0i - vi
                vr = x3r * w1r - x3i * w1i
                vi = x3r * w1i + x3i * w1r
                a2r = x2r + vr
                a2i = x2i + vi
                a3r = x2r - vr
                a3i = x2i - vi
                # stage 2h: (p0, p2) with tw[2h + k], (p1, p3) with tw[2h + k + h]
                vr = a2r * w2r - a2i * w2i
                vi = a2r * w2i + a2i * w2r
                r0[k] = a0r + vr
                i0[k] = a0i + vi
                r2[k] = a0r - vr
                i2[k] = a0i - vi
                vr = a3r * w3r - a3i * w3i
                vi = a3r * w3i + a3i * w3r
                r1[k] = a1r + vr
                i1[k] = a1i + vi
                r3[k] = a1r - vr
                i3[k] = a1i - vi
        half = 4 * h


@njit
def _fft(re, im, twr, twi, nmax, inverse):
    """In-place FFT of ``re + i·im`` in natural order (power-of-two length ≤ nmax): bit-reversal
    permutation, then :func:`_fft_br`.  Unnormalized (no 1/n in the inverse)."""
    n = re.shape[0]
    j = 0
    for i in range(1, n):
        bit = n >> 1
        while j & bit:
            j ^= bit
            bit >>= 1
        j ^= bit
        if i < j:
            tmp = re[i]
            re[i] = re[j]
            re[j] = tmp
            tmp = im[i]
            im[i] = im[j]
            im[j] = tmp
    _fft_br(re, im, twr, twi, inverse)


@njit
def _prominent(x, p, thr, n):
    """scipy's prominence of the peak at p is ≥ thr (search stops at a strictly higher sample)."""
    lim = x[p] - thr
    ok_left = False
    i = p
    while i >= 0 and x[i] <= x[p]:
        if x[i] <= lim:
            ok_left = True
            break
        i -= 1
    if not ok_left:
        return False
    i = p
    while i < n and x[i] <= x[p]:
        if x[i] <= lim:
            return True
        i += 1
    return False


@njit
def _peaks(x, sign, win, out):
    """Indices of local maxima of sign·x (scipy ``_local_maxima_1d`` plateau rule) whose
    prominence is ≥ 5 % of the local swing (max − min of x over the ``win``-sample window of
    ``scipy.ndimage.maximum_filter1d``); returns the count written to ``out``."""
    n = x.shape[0]
    y = sign * x
    cnt = 0
    i = 1
    i_max = n - 1
    while i < i_max:
        if y[i - 1] < y[i]:
            i_ahead = i + 1
            while i_ahead < i_max and y[i_ahead] == y[i]:
                i_ahead += 1
            if y[i_ahead] < y[i]:
                p = (i + i_ahead - 1) // 2
                lo = max(p - win // 2, 0)
                hi = min(p - win // 2 + win, n)
                mx = x[lo]
                mn = x[lo]
                for r in range(lo, hi):
                    if x[r] > mx:
                        mx = x[r]
                    if x[r] < mn:
                        mn = x[r]
                if _prominent(y, p, 0.05 * (mx - mn), n):
                    out[cnt] = p
                    cnt += 1
                i = i_ahead
        i += 1
    return cnt


@njit
def _spline_env(t, x, idx, cnt, res):
    """res += natural cubic spline through (t[idx], x[idx]) at clip(t) (linear if < 3 points)."""
    n = t.shape[0]
    if cnt < 3:
        t0 = t[idx[0]]
        t1 = t[idx[cnt - 1]]
        for r in range(n):
            tt = min(max(t[r], t0), t1)
            # np.interp on 2 points
            if cnt == 1 or t1 == t0:
                res[r] += x[idx[0]]
            else:
                res[r] += x[idx[0]] + (x[idx[1]] - x[idx[0]]) * (tt - t0) / (t1 - t0)
        return
    tk = np.empty(cnt)
    yk = np.empty(cnt)
    for i in range(cnt):
        tk[i] = t[idx[i]]
        yk[i] = x[idx[i]]
    # second derivatives, natural end conditions (tridiagonal, Thomas algorithm)
    M = np.zeros(cnt)
    cp = np.zeros(cnt)
    dp = np.zeros(cnt)
    for i in range(1, cnt - 1):
        h0 = tk[i] - tk[i - 1]
        h1 = tk[i + 1] - tk[i]
        diag = 2.0 * (h0 + h1)
        rhs = 6.0 * ((yk[i + 1] - yk[i]) / h1 - (yk[i] - yk[i - 1]) / h0)
        den = diag - h0 * cp[i - 1]
        cp[i] = h1 / den
        dp[i] = (rhs - h0 * dp[i - 1]) / den
    for i in range(cnt - 2, 0, -1):
        M[i] = dp[i] - cp[i] * M[i + 1]
    # evaluation interval by interval: the knots are samples (tk[i] = t[idx[i]], t increasing), so
    # interval i holds the samples idx[i] < r ≤ idx[i+1]; before the first and after the last
    # knot the clipped spline is its end value (one division per interval, a branch-free loop)
    for r in range(0, idx[0] + 1):
        res[r] += yk[0]
    for i in range(cnt - 1):
        t0 = tk[i]
        t1 = tk[i + 1]
        h = t1 - t0
        ih = 1.0 / h
        y0 = yk[i]
        y1 = yk[i + 1]
        m0 = M[i] * h * h / 6.0
        m1 = M[i + 1] * h * h / 6.0
        for r in range(idx[i] + 1, idx[i + 1] + 1):
            tt = t[r]
            a = (t1 - tt) * ih
            b = (tt - t0) * ih
            res[r] += a * y0 + b * y1 + (a * a * a - a) * m0 + (b * b * b - b) * m1
    for r in range(idx[cnt - 1] + 1, n):
        res[r] += yk[cnt - 1]


@njit(fastmath=True)
def _dot(a, b):
    """Σ a_i b_i of two equally long vectors (reassociation allowed: vectorized; the sum is the
    same up to rounding)."""
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


@njit
def _ar_extend(seg, n_ext, out):
    """AR(12) least-squares linear prediction of ``seg`` continued by ``n_ext`` samples into
    ``out`` (signal.envelope._ar_extend); False when the fit is not possible."""
    n_fit = seg.shape[0]
    if n_fit < 4 * ORDER:
        return False
    # normal equations M = AᵀA, rhs = Aᵀy with A[r, i] = seg[ORDER − 1 − i + r]: the first row
    # by dot products, the others by the shift relation M[i+1, k+1] = M[i, k] + (entering
    # term) − (leaving term) (sums over s = ORDER−1 … n_fit−2 of seg[s−i]·seg[s−k])
    M = np.zeros((ORDER, ORDER))
    rhs = np.zeros(ORDER)
    s_lo = ORDER - 1
    s_hi = n_fit - 2
    x0 = seg[s_lo:s_hi + 1]
    x1 = seg[s_lo + 1:s_hi + 2]
    for kk in range(ORDER):
        lag = seg[s_lo - kk:s_hi + 1 - kk]
        M[0, kk] = _dot(x0, lag)
        rhs[kk] = _dot(x1, lag)
    for i in range(ORDER - 1):
        for kk in range(i, ORDER - 1):
            M[i + 1, kk + 1] = (M[i, kk] + seg[s_lo - 1 - i] * seg[s_lo - 1 - kk]
                                - seg[s_hi - i] * seg[s_hi - kk])
    tr = 0.0
    for i in range(ORDER):
        tr += M[i, i]
        for kk in range(i):
            M[i, kk] = M[kk, i]
    for i in range(ORDER):
        M[i, i] += 1e-12 * tr / ORDER
    try:
        coef = np.linalg.solve(M, rhs)
    except Exception:
        return False
    if _schur_stable(coef):  # all poles strictly inside the unit circle: nothing to reflect
        return _predict(seg, coef, n_ext, out)
    comp = np.zeros((ORDER, ORDER), dtype=np.complex128)
    for i in range(ORDER):
        comp[0, i] = coef[i]
    for i in range(1, ORDER):
        comp[i, i - 1] = 1.0
    roots = np.linalg.eigvals(comp)
    outside = False
    for i in range(ORDER):
        if abs(roots[i]) > 1.0:
            outside = True
    if outside:
        poly = np.zeros(ORDER + 1, dtype=np.complex128)
        poly[0] = 1.0
        for i in range(ORDER):
            r = roots[i]
            if abs(r) > 1.0:
                r = r / abs(r) ** 2
            for k in range(i + 1, 0, -1):
                poly[k] = poly[k] - r * poly[k - 1]
        for i in range(ORDER):
            coef[i] = -poly[i + 1].real
    return _predict(seg, coef, n_ext, out)


@njit
def _schur_stable(coef):
    """All roots of z^p − Σ c_i z^{p−i} strictly inside the unit circle (Schur–Cohn step-down
    recursion: every reflection coefficient |k| < 1).  Replaces an eigenvalue solve when no
    pole has to be reflected; a 'False' falls back to the eigenvalues, which decide."""
    p = coef.shape[0]
    a = np.empty(p + 1)
    a[0] = 1.0
    for i in range(p):
        a[i + 1] = -coef[i]
    b = np.empty(p + 1)
    for m in range(p, 0, -1):
        kk = a[m]
        if not abs(kk) < 1.0:
            return False
        den = 1.0 - kk * kk
        for i in range(m + 1):
            b[i] = a[i]
        for i in range(1, m):
            a[i] = (b[i] - kk * b[m - i]) / den
    return True


@njit
def _predict(seg, coef, n_ext, out):
    """x_n = Σ c_i x_{n−i} continued from the end of ``seg`` (lfilter on zeros with lfiltic); the
    sum runs from the oldest sample to the newest, so that only the last product waits for the
    previous prediction."""
    n_fit = seg.shape[0]
    buf = np.empty(ORDER + n_ext)
    for i in range(ORDER):
        buf[i] = seg[n_fit - ORDER + i]
    for r in range(n_ext):
        s = 0.0
        base = ORDER + r - 1
        for i in range(ORDER - 1, -1, -1):
            s += coef[i] * buf[base - i]
        buf[ORDER + r] = s
        out[r] = s
    for r in range(n_ext):
        if not math.isfinite(out[r]):
            return False
    return True


@njit
def _hilbert_imag(y, twr, twi, rev, nmax, out):
    """Imaginary part of scipy.signal.hilbert(y) (real y, power-of-two length N) into ``out``:
    H = IFFT(−i·sgn(k)·FFT(y)) with sgn(0) = sgn(N/2) = 0, computed with two half-length complex
    FFTs (real-input packing: even samples + i·odd samples; Press et al., *Numerical Recipes*,
    3rd ed., §12.3.2).  The packings write straight into bit-reversed order (``rev``, the
    bit-reversal table of :func:`_bitrev`), so :func:`_fft_br` needs no permutation pass."""
    N = y.shape[0]
    M = N // 2
    b_tab = 0
    while (1 << b_tab) < rev.shape[0]:
        b_tab += 1
    b_m = 0
    while (1 << b_m) < M:
        b_m += 1
    shift = b_tab - b_m
    zr = np.empty(M)
    zi = np.empty(M)
    for m in range(M):
        r = rev[m] >> shift
        zr[r] = y[2 * m]
        zi[r] = y[2 * m + 1]
    _fft_br(zr, zi, twr, twi, False)
    # one pass over the pairs (k, M−k): X[k] from Z[k] and conj(Z[M−k]); Y[k] = −i X[k] for
    # 0 < k < M, Y[0] = Y[M] = 0; then the packed inverse W[k] = E[k] + i·O[k] with
    # E = Y[k] + Y[k+M], O = (Y[k] − Y[k+M])·exp(+2πik/N), Y[k+M] = conj(Y[M−k]), written in
    # bit-reversed order into (ur, ui)
    ur = np.empty(M)
    ui = np.empty(M)
    ur[0] = 0.0  # W[0] = 0: Y[0] = Y[M] = 0
    ui[0] = 0.0
    for k in range(1, M // 2 + 1):
        kb = M - k
        # Y[k]
        cr, ci = zr[k], zi[k]
        dr, di = zr[kb], -zi[kb]  # conj(Z[M−k])
        er, ei = 0.5 * (cr + dr), 0.5 * (ci + di)
        orr, oi = 0.5 * (ci - di), -0.5 * (cr - dr)  # (Z[k] − conj(Z[M−k])) / (2i)
        wr, wi = twr[M + k], twi[M + k]  # exp(−2πik/N) = exp(−iπk/M)
        xr = er + wr * orr - wi * oi
        xi = ei + wr * oi + wi * orr
        yr_k, yi_k = xi, -xr
        # Y[M−k]
        cr, ci = zr[kb], zi[kb]
        dr, di = zr[k], -zi[k]
        er, ei = 0.5 * (cr + dr), 0.5 * (ci + di)
        orr, oi = 0.5 * (ci - di), -0.5 * (cr - dr)
        wr, wi = twr[M + kb], twi[M + kb]
        xr = er + wr * orr - wi * oi
        xi = ei + wr * oi + wi * orr
        yr_b, yi_b = xi, -xr
        # W[k]: Y[k] and conj(Y[M−k])
        er, ei = yr_k + yr_b, yi_k - yi_b
        fr, fi = yr_k - yr_b, yi_k + yi_b
        wr, wi = twr[M + k], -twi[M + k]  # exp(+2πik/N)
        orr = fr * wr - fi * wi
        oi = fr * wi + fi * wr
        r = rev[k] >> shift
        ur[r] = er - oi
        ui[r] = ei + orr
        if kb != k:  # W[M−k]: Y[M−k] and conj(Y[k])
            er, ei = yr_b + yr_k, yi_b - yi_k
            fr, fi = yr_b - yr_k, yi_b + yi_k
            wr, wi = twr[M + kb], -twi[M + kb]
            orr = fr * wr - fi * wi
            oi = fr * wi + fi * wr
            r = rev[kb] >> shift
            ur[r] = er - oi
            ui[r] = ei + orr
    zr = ur
    zi = ui
    _fft_br(zr, zi, twr, twi, True)
    inv = 1.0 / N
    for m in range(M):
        out[2 * m] = zr[m] * inv
        out[2 * m + 1] = zi[m] * inv


@njit(inline="always")
def _arg(y, x, r):
    """Principal argument of x + i·y with modulus r = |x + i·y| [rad] (math.atan2(y, x)).

    For a small angle (x > 0, |v| ≤ 0.2 with v = tan(θ/2) = y/(r + x), the half-angle formula)
    θ = 2·arctan v by the Maclaurin series of arctan to v²¹ (truncation < 2e-17 relative;
    Abramowitz & Stegun, *Handbook of Mathematical Functions*, 1964, §4.3 and §4.4);
    otherwise math.atan2.  The phase step of a record sampled at ≥ 16 samples per period is
    below 0.4 rad, so the series path is the common one (about three times cheaper)."""
    den = r + x
    if x > 0.0 and abs(y) <= 0.2 * den:
        v = y / den
        w = v * v
        p = 1.0 / 21.0
        p = 1.0 / 19.0 - w * p
        p = 1.0 / 17.0 - w * p
        p = 1.0 / 15.0 - w * p
        p = 1.0 / 13.0 - w * p
        p = 1.0 / 11.0 - w * p
        p = 1.0 / 9.0 - w * p
        p = 1.0 / 7.0 - w * p
        p = 1.0 / 5.0 - w * p
        p = 1.0 / 3.0 - w * p
        p = 1.0 - w * p
        return 2.0 * v * p
    return math.atan2(y, x)


@njit
def envelope_emax(x, dt, w0, rate_signed, twr, twi, rev, nmax):
    """Emax, t_p, Ωp, in_edge of the uniformly sampled record x(i·dt) with excitation frequency
    Ω(t) = w0 + rate_signed·t (``hilbert_envelope(mean='extrema', edge_periods=1)`` +
    ``envelope_peak``); (twr, twi) and rev are the tables of :func:`_twiddles` and
    :func:`_bitrev` for FFT lengths up to nmax."""
    n = x.shape[0]
    t = np.empty(n)
    for i in range(n):
        t[i] = i * dt
    p_first = 2.0 * math.pi / (w0 + rate_signed * t[0])
    p_last = 2.0 * math.pi / (w0 + rate_signed * t[n - 1])
    # median of the (monotonic) reference periods
    if n % 2 == 1:
        P = 2.0 * math.pi / (w0 + rate_signed * t[n // 2])
    else:
        P = 0.5 * (2.0 * math.pi / (w0 + rate_signed * t[n // 2 - 1])
                   + 2.0 * math.pi / (w0 + rate_signed * t[n // 2]))
    win = int(min(max(2.0 * P / dt, 3.0), float(n)))
    imax = np.empty(n // 2 + 1, dtype=np.int64)
    imin = np.empty(n // 2 + 1, dtype=np.int64)
    cmax = _peaks(x, 1.0, win, imax)
    cmin = _peaks(x, -1.0, win, imin)
    xc = np.empty(n)
    if cmax < 2 or cmin < 2:
        mu = 0.0
        for i in range(n):
            mu += x[i]
        mu /= n
        for i in range(n):
            xc[i] = x[i] - mu
    else:
        m = np.zeros(n)
        _spline_env(t, x, imax, cmax, m)
        _spline_env(t, x, imin, cmin, m)
        for i in range(n):
            xc[i] = x[i] - 0.5 * m[i]
    pmax = max(p_first, p_last)
    n_pad = int(4.0 * pmax / dt)
    n_fit = min(int(6.0 * pmax / dt), n)
    ny = n + 2 * n_pad
    n_fft = 1
    while n_fft < ny:
        n_fft <<= 1
    if n_fft > nmax:
        return np.nan, np.nan, np.nan, True
    a = np.zeros(n_fft)
    for i in range(n):
        a[n_pad + i] = xc[i]
    if n_pad > 0:
        ext = np.empty(n_pad)
        kk = min(n_pad, n - 1)
        # right extension
        if not _ar_extend(xc[n - n_fit:], n_pad, ext):
            ext[:] = 0.0
            for r in range(kk):
                ext[r] = xc[n - 2 - r]
        # cosine taper 0.5·(1 + cos(π(r+1)/(n_pad+1))), r < n_pad; symmetric about its middle,
        # cos(π − u) = −cos u, so half the cosines suffice
        ramp = np.empty(n_pad)
        for r in range((n_pad + 1) // 2):
            cr = math.cos(math.pi * (r + 1) / (n_pad + 1))
            ramp[r] = 0.5 * (1.0 + cr)
            ramp[n_pad - 1 - r] = 0.5 * (1.0 - cr)
        for r in range(n_pad):
            a[n_pad + n + r] = ext[r] * ramp[r]
        head = xc[:n_fit][::-1].copy()  # the record's first n_fit samples, time reversed
        if not _ar_extend(head, n_pad, ext):
            ext[:] = 0.0
            for r in range(kk):
                ext[r] = xc[r + 1]
        for r in range(n_pad):
            a[n_pad - 1 - r] = ext[r] * ramp[r]
    # analytic signal (scipy.signal.hilbert with N = n_fft): z = y + i·H[y]
    hy = np.empty(n_fft)
    _hilbert_imag(a, twr, twi, rev, nmax, hy)
    E = np.empty(n)
    # increments of the unwrapped phase (np.unwrap of the angle): the principal argument of
    # z_i·conj(z_{i−1}), then np.gradient → instantaneous frequency
    d = np.empty(n)
    d[0] = 0.0
    pr = a[n_pad]
    pi_ = hy[n_pad]
    E[0] = math.sqrt(pr * pr + pi_ * pi_)
    for i in range(1, n):
        zr = a[n_pad + i]
        zi = hy[n_pad + i]
        E[i] = math.sqrt(zr * zr + zi * zi)
        d[i] = _arg(zi * pr - zr * pi_, zr * pr + zi * pi_, E[i] * E[i - 1])
        pr = zr
        pi_ = zi
    sw = 0.0
    swf = 0.0
    for i in range(n):
        if i == 0:
            f = d[1] / dt
        elif i == n - 1:
            f = d[n - 1] / dt
        else:
            f = (d[i] + d[i + 1]) / (2.0 * dt)
        w2 = E[i] * E[i]
        sw += w2
        swf += w2 * abs(f)
    w_dom = swf / max(sw, 1e-300)
    w_lo = max(w0 + rate_signed * t[0], w_dom)
    w_hi = max(w0 + rate_signed * t[n - 1], w_dom)
    edge_lo = t[0] + 2.0 * math.pi / w_lo
    edge_hi = t[n - 1] - 2.0 * math.pi / w_hi
    ib = -1
    first = -1
    last = -1
    for i in range(n):
        if t[i] >= edge_lo and t[i] <= edge_hi:
            if first < 0:
                first = i
            last = i
            if ib < 0 or E[i] > E[ib]:
                ib = i
    if ib < 0:
        ib = 0
        for i in range(n):
            if E[i] > E[ib]:
                ib = i
        at_border = True
    else:
        at_border = ib == first or ib == last
    tp = t[ib]
    Ep = E[ib]
    if 0 < ib < n - 1:
        y0 = E[ib - 1]
        y1 = E[ib]
        y2 = E[ib + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0:
            dd = 0.5 * (y0 - y2) / den
            tp = t[ib] + dd * dt
            Ep = y1 - 0.25 * (y0 - y2) * dd
    # Ωp = np.interp(tp, t, Ω(t)) of a linear Ω
    tq = min(max(tp, t[0]), t[n - 1])
    Wp = w0 + rate_signed * tq
    return Ep, tp, Wp, at_border


@njit(parallel=True)
def _sweep_kernel(m, c, edges, tk_a, tk_k, h_a, h_k, gm, ga, w0, q, x0, v0, t_end, n_steps, decimation,
                  twr, twi, rev, nmax, out):
    n_cases = gm.shape[0]
    for ic in prange(n_cases):
        status, rec, ev, n_ev = integrate_chirp(
            (m, c[ic], SNAP), (edges[ic], tk_a[ic], tk_k[ic], h_a[ic], h_k[ic]), (gm[ic], ga[ic], w0[ic], q[ic]),
            (x0[ic], v0[ic], t_end[ic]), (n_steps[ic], decimation), MAX_EVENTS, False)
        if status != 0:
            out[ic, 0] = np.nan
            out[ic, 1] = np.nan
            out[ic, 2] = np.nan
            out[ic, 3] = 1.0
            out[ic, 4] = n_ev
            continue
        dt_out = t_end[ic] / n_steps[ic] * decimation
        x = rec[:, 0].copy()
        Ep, tp, Wp, edge = envelope_emax(x, dt_out, w0[ic], 2.0 * q[ic], twr, twi, rev, nmax)
        out[ic, 0] = Ep
        out[ic, 1] = tp
        out[ic, 2] = Wp
        out[ic, 3] = 1.0 if edge else 0.0
        out[ic, 4] = n_ev


_TW_CACHE: dict[int, tuple] = {}


def _twiddles(nmax: int) -> tuple:
    """(cos, sin) tables of length nmax: entry h + k = exp(−iπk/h) for k < h, h = 1, 2, 4, …"""
    if nmax not in _TW_CACHE:
        ang = np.zeros(nmax)
        h = 1
        while h < nmax:
            ang[h:2 * h] = -np.pi * np.arange(h) / h
            h *= 2
        _TW_CACHE[nmax] = (np.cos(ang), np.sin(ang))
    return _TW_CACHE[nmax]


_REV_CACHE: dict[int, np.ndarray] = {}


def _bitrev(nmax: int) -> np.ndarray:
    """Bit-reversal table of length L = max(nmax/2, 1): entry m = m with its log2(L) bits
    reversed (``rev[m] >> (log2 L − log2 M)`` is the reversal for a length M ≤ L)."""
    size = max(nmax // 2, 1)
    if size not in _REV_CACHE:
        bits = size.bit_length() - 1
        idx = np.arange(size, dtype=np.int64)
        rev = np.zeros(size, dtype=np.int64)
        for b in range(bits):
            rev |= ((idx >> b) & 1) << (bits - 1 - b)
        _REV_CACHE[size] = rev
    return _REV_CACHE[size]


def case_arrays(params_list, steps_per_period: int = 32):
    """Per-case input arrays of :func:`sweep_emax` (segments, forcing, start state, grid)."""
    n = len(params_list)
    edges = np.empty((n, 2))
    tables = {name: np.empty((n, 3)) for name in ("tk_a", "tk_k", "h_a", "h_k")}
    cols = np.empty((9, n))
    n_steps = np.empty(n, dtype=np.int64)
    for i, p in enumerate(params_list):
        seg = p.segments
        edges[i] = seg.edges
        for name, arr in tables.items():
            arr[i] = getattr(seg, name)
        x0, v0 = p.initial_state()
        ns, _ = time_grid(p, steps_per_period)
        n_steps[i] = ns
        cols[:, i] = (p.damping, p.mean_torque, p.alternating_torque, p.start_frequency,
                      p.sign * 0.5 * p.sweep_rate, x0, v0, p.duration, 0.0)
    return dict(c=cols[0].copy(), edges=edges, **tables, gm=cols[1].copy(),
                ga=cols[2].copy(), w0=cols[3].copy(), q=cols[4].copy(), x0=cols[5].copy(),
                v0=cols[6].copy(), t_end=cols[7].copy(), n_steps=n_steps)


def sweep_emax(params_list, steps_per_period: int = 32, decimation: int = 1):
    """Emax, t_p, Ωp, in_edge and event count of many run-up cases (fast integrator).

    Parameters
    ----------
    params_list : sequence of RunupParams
    steps_per_period : int
        RK4 steps per shortest period (as :func:`designcalc.runup.simulate.run_runup`).
    decimation : int
        Keep every n-th grid point for the envelope.

    Returns
    -------
    ndarray (n, 5)
        Columns Emax [-], t_p [-], Ωp [-], in_edge (1.0/0.0), n_events; NaN where the
        integrator aborted (more than 5e6 events).
    """
    arr = case_arrays(params_list, steps_per_period)
    return sweep_arrays(arr, decimation)


def sweep_arrays(arr: dict, decimation: int = 1):
    """:func:`sweep_emax` on the arrays of :func:`case_arrays`."""
    n = arr["gm"].shape[0]
    out = np.zeros((n, 5))
    if n == 0:
        return out
    # largest FFT length: record + 2 pads of 4 periods of the slower end frequency
    n_out = arr["n_steps"] // decimation + 1
    dt = arr["t_end"] / arr["n_steps"] * decimation
    w_end = arr["w0"] + 2.0 * arr["q"] * arr["t_end"]
    pmax = 2 * np.pi / np.minimum(arr["w0"], w_end)
    ny = n_out + 2 * (4.0 * pmax / dt).astype(np.int64)
    nmax = 1 << int(math.ceil(math.log2(max(int(ny.max()), 2))))
    # load balance: prange hands each thread one contiguous block of cases, and the cost of a
    # case grows with its length; deal the cases, longest first, round-robin into the blocks
    # (numba.parallel_chunksize(1), one case at a time, measured 25 % slower on 2 threads)
    threads = 1
    if NUMBA:
        import numba

        threads = numba.get_num_threads()
    if threads > 1 and n > threads:
        order = np.argsort(-arr["n_steps"], kind="stable")
        perm = np.concatenate([order[i::threads] for i in range(threads)])
    else:
        perm = np.arange(n)
    a = {key: np.ascontiguousarray(val[perm]) for key, val in arr.items()}
    res = np.zeros((n, 5))
    _sweep_kernel(1.0, a["c"], a["edges"], a["tk_a"], a["tk_k"], a["h_a"], a["h_k"], a["gm"], a["ga"],
                  a["w0"], a["q"], a["x0"], a["v0"], a["t_end"], a["n_steps"], int(decimation),
                  *_twiddles(nmax), _bitrev(nmax), nmax, res)
    out[perm] = res
    return out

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
* analytic signal by FFT (radix-2, own code: numba has no FFT), E = |z|;
* edge regions of one period of max(Ω at the end, E²-weighted instantaneous frequency);
* Emax = maximum over the trusted part with parabolic refinement, Ωp = Ω(t_p).

Agreement with the scalar path is tested in ``tests/test_runup_sweep.py`` (relative 1e-9: the
two differ only by floating-point summation order, FFT algorithm and eigenvalue solver).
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
def _fft(re, im, twr, twi, nmax, inverse):
    """In-place iterative radix-2 FFT of ``re + i·im`` (power-of-two length ≤ nmax) with the
    stage-ordered twiddle table of :func:`_twiddles` (``tw[h + k] = exp(−iπk/h)``, k < h,
    h = 1, 2, 4, …: contiguous access in every stage).  Unnormalized (no 1/n in the inverse)."""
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
    sgn = -1.0 if inverse else 1.0
    # stage of length 2: w = 1
    for p in range(0, n - 1, 2):
        ur = re[p]
        ui = im[p]
        re[p] = ur + re[p + 1]
        im[p] = ui + im[p + 1]
        re[p + 1] = ur - re[p + 1]
        im[p + 1] = ui - im[p + 1]
    half = 2
    while half < n:
        length = half << 1
        for start in range(0, n, length):
            for k in range(half):
                wr = twr[half + k]
                wi = sgn * twi[half + k]
                p = start + k
                q = p + half
                vr = re[q] * wr - im[q] * wi
                vi = re[q] * wi + im[q] * wr
                ur = re[p]
                ui = im[p]
                re[p] = ur + vr
                im[p] = ui + vi
                re[q] = ur - vr
                im[q] = ui - vi
        half = length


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
    seg = 0
    for r in range(n):
        tt = min(max(t[r], tk[0]), tk[cnt - 1])
        while seg < cnt - 2 and tt > tk[seg + 1]:
            seg += 1
        h = tk[seg + 1] - tk[seg]
        a = (tk[seg + 1] - tt) / h
        b = (tt - tk[seg]) / h
        res[r] += (a * yk[seg] + b * yk[seg + 1]
                   + ((a * a * a - a) * M[seg] + (b * b * b - b) * M[seg + 1]) * h * h / 6.0)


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
    for kk in range(ORDER):
        acc = 0.0
        accy = 0.0
        for s in range(s_lo, s_hi + 1):
            acc += seg[s] * seg[s - kk]
            accy += seg[s + 1] * seg[s - kk]
        M[0, kk] = acc
        rhs[kk] = accy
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
    """x_n = Σ c_i x_{n−i} continued from the end of ``seg`` (lfilter on zeros with lfiltic)."""
    n_fit = seg.shape[0]
    hist = np.empty(ORDER)
    for i in range(ORDER):
        hist[i] = seg[n_fit - 1 - i]  # hist[i] = y[n-1-i]
    for r in range(n_ext):
        s = 0.0
        for i in range(ORDER):
            s += coef[i] * hist[i]
        for i in range(ORDER - 1, 0, -1):
            hist[i] = hist[i - 1]
        hist[0] = s
        out[r] = s
    for r in range(n_ext):
        if not math.isfinite(out[r]):
            return False
    return True


@njit
def _hilbert_imag(y, twr, twi, nmax, out):
    """Imaginary part of scipy.signal.hilbert(y) (real y, power-of-two length N) into ``out``:
    H = IFFT(−i·sgn(k)·FFT(y)) with sgn(0) = sgn(N/2) = 0, computed with two half-length complex
    FFTs (real-input packing: even samples + i·odd samples)."""
    N = y.shape[0]
    M = N // 2
    zr = np.empty(M)
    zi = np.empty(M)
    for m in range(M):
        zr[m] = y[2 * m]
        zi[m] = y[2 * m + 1]
    _fft(zr, zi, twr, twi, nmax, False)
    # X[k], k = 0..M, from Z; Y[k] = −i X[k] for 0 < k < M, Y[0] = Y[M] = 0
    yr = np.zeros(M + 1)
    yi = np.zeros(M + 1)
    for k in range(1, M):
        cr, ci = zr[k], zi[k]
        dr, di = zr[M - k], -zi[M - k]  # conj(Z[M−k])
        er, ei = 0.5 * (cr + dr), 0.5 * (ci + di)
        # O = (Z[k] − conj(Z[M−k])) / (2i)
        orr, oi = 0.5 * (ci - di), -0.5 * (cr - dr)
        wr, wi = twr[M + k], twi[M + k]  # exp(−2πik/N) = exp(−iπk/M)
        xr = er + wr * orr - wi * oi
        xi = ei + wr * oi + wi * orr
        yr[k] = xi
        yi[k] = -xr
    # inverse: W[k] = E[k] + i·O[k], E = Y[k] + Y[k+M], O = (Y[k] − Y[k+M])·exp(+2πik/N),
    # Y[k+M] = conj(Y[M−k])
    for k in range(M):
        ar, ai = yr[k], yi[k]
        br, bi = yr[M - k], -yi[M - k]
        er, ei = ar + br, ai + bi
        fr, fi = ar - br, ai - bi
        if k == 0:
            wr, wi = 1.0, 0.0
        else:
            wr, wi = twr[M + k], -twi[M + k]  # exp(+2πik/N)
        orr = fr * wr - fi * wi
        oi = fr * wi + fi * wr
        zr[k] = er - oi
        zi[k] = ei + orr
    _fft(zr, zi, twr, twi, nmax, True)
    for m in range(M):
        out[2 * m] = zr[m] / N
        out[2 * m + 1] = zi[m] / N


@njit
def envelope_emax(x, dt, w0, rate_signed, twr, twi, nmax):
    """Emax, t_p, Ωp, in_edge of the uniformly sampled record x(i·dt) with excitation frequency
    Ω(t) = w0 + rate_signed·t (``hilbert_envelope(mean='extrema', edge_periods=1)`` +
    ``envelope_peak``)."""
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
        ramp = np.empty(n_pad)
        for r in range(n_pad):
            ramp[r] = 0.5 * (1.0 + math.cos(math.pi * (r + 1) / (n_pad + 1)))
        for r in range(n_pad):
            a[n_pad + n + r] = ext[r] * ramp[r]
        rev = xc[::-1].copy()
        if not _ar_extend(rev[n - n_fit:], n_pad, ext):
            ext[:] = 0.0
            for r in range(kk):
                ext[r] = xc[r + 1]
        for r in range(n_pad):
            a[n_pad - 1 - r] = ext[r] * ramp[r]
    # analytic signal (scipy.signal.hilbert with N = n_fft): z = y + i·H[y]
    hy = np.empty(n_fft)
    _hilbert_imag(a, twr, twi, nmax, hy)
    E = np.empty(n)
    ph = np.empty(n)
    for i in range(n):
        zr = a[n_pad + i]
        zi = hy[n_pad + i]
        E[i] = math.hypot(zr, zi)
        ph[i] = math.atan2(zi, zr)
    # unwrapped phase increments (np.unwrap), then np.gradient → instantaneous frequency
    d = np.empty(n)
    d[0] = 0.0
    for i in range(1, n):
        dd = ph[i] - ph[i - 1]
        if abs(dd) >= math.pi:
            dm = ((dd + math.pi) % (2.0 * math.pi)) - math.pi
            if dm == -math.pi and dd > 0:
                dm = math.pi
            dd = dm
        d[i] = dd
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
                  twr, twi, nmax, out):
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
        Ep, tp, Wp, edge = envelope_emax(x, dt_out, w0[ic], 2.0 * q[ic], twr, twi, nmax)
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
                  a["w0"], a["q"], a["x0"], a["v0"], a["t_end"], a["n_steps"],
                  int(decimation), *_twiddles(nmax), nmax, res)
    out[perm] = res
    return out

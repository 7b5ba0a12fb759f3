"""Fit a clutch damper to a measured quasi-static loop: segmented regression of T_K(θ) and H(θ).

A quasi-static torque-angle loop of a clutch damper (slow enough that no rate effect shows:
no inertia, no viscous or stage-proportional damping) follows Krak 2016, Eq. 16 with θ̇ → 0⁺:

    T = T_K(θ) + H(θ) sgn(θ̇)                                              (Krak 2016, Eq. 16)

the loading branch (θ increasing) is T_K + H, the unloading branch T_K − H; the elastic torque
T_K(θ) (Krak 2016, Eq. 17) is the middle of the loop and the hysteresis amplitude H(θ)
(Krak 2016, Eq. 18) half its width. :func:`fit_loop` recovers both from the samples:

* **branches**: the sign of θ̇ of every sample from the reversals of the angle (a reversal counts
  when the angle comes back from its running extreme by more than 1 % of its range, so sensor
  noise on the angle makes no reversal);
* **model** for N stages with N − 1 knots b_1 < ... < b_(N−1) inside the measured range: T_K
  continuous and linear on each stage (stiffness k_s ≥ 0), with a preload (an upward jump
  J_k ≥ 0) allowed at each knot; H ≥ 0 constant on each stage (Eq. 18 with zero slope terms).
  For fixed knots the torque is linear in (T_K(b_1), k_s, J_k, H_s): ordinary least squares;
* **knots**: an exact optimal partition of the angle axis (dynamic programming over bins of 1 % of
  the range, each stage fitted on its own: line plus ±H) gives the starting knots; the partition
  is repeated with these knots, refined locally, as further candidate edges (a preload inside a
  bin would otherwise be cut out as a steep stage of its own); each start is refined by a
  coordinate search down to the gaps between neighbouring samples, from every preload free and
  from none. A stage spans at least :data:`MIN_STAGE_SHARE` of the measured range: a steeper,
  narrower one is a preload;
* **evidence**: the Bayesian information criterion BIC = n ln(RSS/n) + p ln n, p counting the
  linear parameters and the knots. For each N the preloads and stiffnesses that are kept are
  chosen by stepwise selection on the BIC (a preload that does not lower the BIC is no preload, a
  stiffness that does not makes a zero-stiffness stage); the stiffnesses, preloads and amplitudes
  are kept ≥ 0 (T_K non-decreasing, H ≥ 0, as a case file requires). With ``stages=None`` the N of
  the smallest BIC is chosen (the search stops two stages past the best);
* **clearance**: a zero-stiffness stage that holds θ = 0 (Krak 2016, Fig. 1, stage 0).

Standard errors are those of the linear least squares at the chosen knots (σ² (XᵀX)⁻¹ with
σ² = RSS/(n − p)); a knot's standard error adds the linearised one of its slope change to the
resolution of the samples around it (their spacing/√12: a preload or a step of H puts the knot
anywhere in the gap between two samples).

Validity: quasi-static loops (no rate effects; the reversal is sharp: a sample belongs to the
branch it was measured on), T_K piecewise linear and H piecewise constant per stage, at most
:data:`MAX_STAGES` stages, noise independent between samples. Beyond the measured angle range
nothing is known: :meth:`LoopFit.damper` extends the end stages' slopes (the case-file rule).

References
----------
Krak, M. et al. (2016), clutch-damper step-response rig and single-inertia model, Eqs. 16–18.
Schwarz, G. (1978), Estimating the dimension of a model, Ann. Statist. 6(2), 461–464 (BIC).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .damper import ClutchDamper

#: the largest number of stages (linear pieces of T_K) a loop is fitted with
MAX_STAGES = 8
#: the fewest samples a loop must have
MIN_SAMPLES = 20
#: a reversal counts when the angle comes back from its running extreme by this share of its range
REVERSAL_SHARE = 0.01
#: a stage holds at least this many samples, at least MIN_PER_BRANCH on each branch
MIN_STAGE_SAMPLES = 8
MIN_PER_BRANCH = 3
#: a loop in test order holds on average at least this many rows per branch (sweep between reversals)
MIN_ROWS_PER_BRANCH = 5
#: a stage spans at least this share of the measured angle range (a steeper, narrower one is a preload)
MIN_STAGE_SHARE = 0.01


def branch_directions(theta) -> tuple[np.ndarray, np.ndarray]:
    """The branch of every sample of a loop: +1 loading (θ increasing), −1 unloading.

    Parameters
    ----------
    theta : array_like
        The angle in test order [rad].

    Returns
    -------
    (direction, reversals) : (ndarray of int, ndarray of int)
        The sign of θ̇ per sample [-] and the indices of the reversal samples (each belongs to the
        branch that ends there).

    Raises
    ------
    InputError
        When the angle never reverses (a loop needs a loading and an unloading branch), or when the
        rows are not in test order.

    Notes
    -----
    A reversal is the running extreme from which the angle has come back by more than
    :data:`REVERSAL_SHARE` of its range: sensor noise on the angle smaller than that makes none.

    The rows are in test order (the time order of the test) when the angle reverses only at the
    turning points of the sweep: the branches between reversals then hold many rows each. Rows in
    any other order (shuffled, or sorted by torque) reverse at nearly every row, where a branch holds
    one or two rows. The rule: the branches hold on average at least :data:`MIN_ROWS_PER_BRANCH` rows,
    n_rows >= MIN_ROWS_PER_BRANCH (n_reversals + 1); the fewest rows a fit takes
    (:data:`MIN_SAMPLES`, 20) on one cycle (two reversals) hold 6.7 per branch, a random
    permutation about 1.5 (a run up or down of a random sequence is 1.5 rows long on average).
    """
    th = np.asarray(theta, dtype=float)
    span = float(np.max(th) - np.min(th))
    if not span > 0:
        raise InputError("angle", float(th[0]), "the angle never changes: a quasi-static loop needs a sweep "
                         "of the angle up and down")
    thr = REVERSAL_SHARE * span
    reversals: list[int] = []
    direction = 0
    ext = 0  # index of the running extreme
    for i in range(1, len(th)):
        if direction == 0:
            if th[i] - th[0] > thr:
                direction = 1
            elif th[0] - th[i] > thr:
                direction = -1
            if direction:
                ext = int(np.argmax(th[: i + 1]) if direction > 0 else np.argmin(th[: i + 1]))
            continue
        if direction * (th[i] - th[ext]) > 0:
            ext = i
        elif direction * (th[ext] - th[i]) > thr:
            reversals.append(ext)
            direction = -direction
            ext = ext + int(np.argmax(direction * th[ext:i + 1]))
    if direction == 0 or not reversals:
        raise InputError("angle", f"{np.min(th):.6g} to {np.max(th):.6g} rad",
                         "the angle never reverses: a quasi-static loop needs a loading and an unloading branch "
                         f"(a reversal by more than {100 * REVERSAL_SHARE:g} % of the angle range)")
    if len(th) < MIN_ROWS_PER_BRANCH * (len(reversals) + 1):
        raise InputError("angle", f"{len(reversals)} reversals in {len(th)} rows",
                         "the rows are not in test order: a quasi-static loop lists the samples in the order "
                         "the test ran (angle swept up and down), so the angle reverses only at the turning "
                         f"points (at least {MIN_ROWS_PER_BRANCH} rows per branch on average); sort the rows by "
                         "time")
    out = np.empty(len(th), dtype=int)
    first = 1 if th[reversals[0]] > th[0] else -1
    start, d = 0, first
    for r in reversals + [len(th) - 1]:
        out[start:r + 1] = d
        start, d = r + 1, -d
    return out, np.asarray(reversals, dtype=int)


@dataclass(frozen=True)
class Estimate:
    """A fitted value and its standard error, in SI ([rad], [N·m], [N·m/rad])."""

    value: float
    se: float


@dataclass(frozen=True)
class LoopStage:
    """One stage of the fitted damper: a linear piece of T_K with its own H.

    Parameters
    ----------
    lower, upper : Estimate
        The stage's angle range [rad]; the outer ends are the measured range (standard error 0).
    stiffness : Estimate
        dT_K/dθ on the stage [N·m/rad]; exactly 0 when the evidence removed it.
    preload : Estimate or None
        The jump of T_K at the lower edge [N·m] (Krak 2016's preload, a stage of zero width); None
        for the first stage and when the evidence removed it.
    hysteresis : Estimate
        H on the stage [N·m] (half the loop width, Krak 2016, Eq. 16).
    """

    lower: Estimate
    upper: Estimate
    stiffness: Estimate
    preload: Estimate | None
    hysteresis: Estimate

    @property
    def zero_stiffness(self) -> bool:
        return self.stiffness.value == 0.0


@dataclass(frozen=True)
class Evidence:
    """The evidence for one number of stages: BIC [-], residual sum of squares [N²·m²], the
    number of parameters p [-] (linear ones and knots) and the residual RMS [N·m]."""

    stages: int
    bic: float
    rss: float
    parameters: int
    residual_rms: float


@dataclass(frozen=True)
class LoopFit:
    """The fitted elastic curve T_K(θ) and hysteresis H(θ) of a quasi-static loop.

    Parameters
    ----------
    stages : tuple of LoopStage
        Coast to drive.
    residual_rms : float
        RMS of the measured minus the fitted torque T_K ± H [N·m].
    candidates : tuple of Evidence
        The evidence for every number of stages tried.
    requested : int or None
        The number of stages asked for, None for the choice by evidence.
    angle_range : (float, float)
        The measured angle range [rad].
    torque_range : (float, float)
        The measured torque range [N·m].
    n_samples, n_reversals : int
        The samples fitted and the reversals found.
    torque_at_start : float
        T_K at the lower end of the measured range [N·m].
    """

    stages: tuple[LoopStage, ...]
    residual_rms: float
    candidates: tuple[Evidence, ...]
    requested: int | None
    angle_range: tuple[float, float]
    torque_range: tuple[float, float]
    n_samples: int
    n_reversals: int
    torque_at_start: float

    @property
    def n_stages(self) -> int:
        return len(self.stages)

    @property
    def knots(self) -> np.ndarray:
        """The inner stage edges b_1 ... b_(N−1) [rad]."""
        return np.array([s.lower.value for s in self.stages[1:]])

    @property
    def clearance(self) -> tuple[float, float] | None:
        """(lower, upper) [rad] of the zero-stiffness stage that holds θ = 0, or None."""
        for s in self.stages:
            if s.zero_stiffness and s.lower.value <= 0.0 <= s.upper.value:
                return s.lower.value, s.upper.value
        return None

    def elastic_breakpoints(self) -> list[tuple[float, float]]:
        """(angle [rad], T_K [N·m]) from the lower to the upper end of the measured range, a preload
        as two points at one angle (the ``[damper] elastic`` form)."""
        t = self.torque_at_start
        pts = [(self.stages[0].lower.value, t)]
        for n, s in enumerate(self.stages):
            if n and s.preload is not None:
                t += s.preload.value
                pts.append((s.lower.value, t))
            t += s.stiffness.value * (s.upper.value - s.lower.value)
            pts.append((s.upper.value, t))
        return pts

    def hysteresis_breakpoints(self) -> list[tuple[float, float]]:
        """(angle [rad], H [N·m]): H constant on each stage, a step at each knot."""
        pts = []
        for s in self.stages:
            pts += [(s.lower.value, s.hysteresis.value), (s.upper.value, s.hysteresis.value)]
        return pts

    def damper(self) -> ClutchDamper:
        """The fitted curves as a :class:`~designcalc.elements.damper.ClutchDamper` (end slopes
        extended beyond the measured range, H held constant there)."""
        return ClutchDamper.from_breakpoints(self.elastic_breakpoints(), self.hysteresis_breakpoints())

    def elastic_torque(self, theta):
        """Fitted T_K(θ) [N·m] at angles θ [rad] (Krak 2016, Eq. 17)."""
        return self.damper().elastic_torque(theta)

    def hysteresis(self, theta):
        """Fitted H(θ) [N·m] at angles θ [rad] (Krak 2016, Eq. 18, constant per stage)."""
        return self.damper().hysteresis(theta)


# ---------------------------------------------------------------------------------- the model
class _Model:
    """The loop sorted by angle in scaled units (u = (θ − mid)/half [-], y = T/scale [-]) with the
    prefix sums that give the normal equations of the model for any knots without the samples.

    Columns: [T_K(b_1−) (or T_K(mid) without knots), k_0 .. k_(N−1), J_1 .. J_(N−1), H_0 .. H_(N−1)].
    On each stage every column is α + β u + γ d (d = ±1 the branch), so XᵀX and Xᵀy follow from the
    stage sums of 1, u, u², d, d u, y, u y, d y (and y² for the RSS).
    """

    def __init__(self, theta: np.ndarray, direction: np.ndarray, torque: np.ndarray):
        order = np.argsort(theta, kind="stable")
        lo, hi = float(theta.min()), float(theta.max())
        self.mid, self.half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        self.scale = float(np.max(np.abs(torque)))
        self.torque_range = (float(torque.min()), float(torque.max()))
        self.u = (theta[order] - self.mid) / self.half
        d = direction[order].astype(float)
        y = torque[order] / self.scale
        self.n = len(theta)
        q = np.column_stack([np.ones(self.n), self.u, self.u ** 2, d, d * self.u, y, self.u * y, d * y, y * y,
                             (d > 0).astype(float)])
        self.cum = np.vstack([np.zeros((1, q.shape[1])), np.cumsum(q, axis=0)])

    def to_u(self, theta):
        return (np.asarray(theta, dtype=float) - self.mid) / self.half

    def to_theta(self, u):
        return self.mid + self.half * np.asarray(u, dtype=float)

    def stage_sums(self, knots: np.ndarray) -> np.ndarray:
        bounds = np.concatenate([[0], np.searchsorted(self.u, knots, side="left"), [self.n]])
        return self.cum[bounds[1:]] - self.cum[bounds[:-1]]

    @staticmethod
    def layout(m: int) -> dict[str, slice]:
        return {"c": slice(0, 1), "k": slice(1, 1 + m), "J": slice(1 + m, 2 * m), "H": slice(2 * m, 3 * m)}

    @staticmethod
    def columns(knots: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(α, β, γ) of every column on every stage, each of shape (3N, N)."""
        m = len(knots) + 1
        p = 3 * m
        a, b, g = np.zeros((p, m)), np.zeros((p, m)), np.zeros((p, m))
        a[0] = 1.0
        if m == 1:
            b[1, 0] = 1.0
        else:
            a[1, 0], b[1, 0] = -knots[0], 1.0
            for s in range(1, m):
                a[1 + s, s], b[1 + s, s] = -knots[s - 1], 1.0
                if s < m - 1:
                    a[1 + s, s + 1:] = knots[s] - knots[s - 1]
            for q in range(1, m):
                a[m + q, q:] = 1.0
        for s in range(m):
            g[2 * m + s, s] = 1.0
        return a, b, g

    @staticmethod
    def gram(a, b, g, sums):
        """(XᵀX, Xᵀy) from the columns' (α, β, γ) and the stage sums."""
        s1, su, suu, sd, sdu, sy, suy, sdy = (sums[:, i] for i in range(8))
        m = len(s1)
        moments = np.zeros((m, 3, 3))
        moments[:, 0, 0] = moments[:, 2, 2] = s1
        moments[:, 0, 1] = moments[:, 1, 0] = su
        moments[:, 1, 1] = suu
        moments[:, 0, 2] = moments[:, 2, 0] = sd
        moments[:, 1, 2] = moments[:, 2, 1] = sdu
        c = np.stack([a, b, g], axis=-1)  # (p, m, 3)
        xx = np.einsum("pri,rij,qrj->pq", c, moments, c, optimize=True)
        return xx, a @ sy + b @ suy + g @ sdy

    def counts_ok(self, knots: np.ndarray, sums: np.ndarray) -> bool:
        """Every stage holds enough samples, on each branch, and the knots are ordered inside."""
        w = 2.0 * MIN_STAGE_SHARE * (1 - 1e-9)  # u spans 2
        if len(knots) and not (np.all(np.diff(knots) >= w) and knots[0] - self.u[0] >= w
                               and self.u[-1] - knots[-1] >= w):
            return False
        up, total = sums[:, 9], sums[:, 0]
        return bool(total.min() >= MIN_STAGE_SAMPLES and np.minimum(up, total - up).min() >= MIN_PER_BRANCH)

    def solve(self, knots: np.ndarray, free: np.ndarray, nonnegative: bool = False, check: bool = False):
        """(coefficients [scaled], rss [scaled], free) of the least-squares fit with the columns
        ``free``. With ``nonnegative`` the stiffnesses, preloads and hysteresis amplitudes are kept
        ≥ 0: the most negative is fixed at 0 and the fit repeated (an active set). With ``check``
        a knot set that leaves a stage with too few samples gives rss = inf."""
        sums = self.stage_sums(knots)
        if check and not self.counts_ok(knots, sums):
            return None, math.inf, free
        xx, xy = self.gram(*self.columns(knots), sums)
        yy = float(sums[:, 8].sum())
        free = free.copy()
        while True:
            sub = xx[free][:, free]
            coef = np.zeros(len(free))
            try:
                coef[free] = np.linalg.solve(sub, xy[free])
            except np.linalg.LinAlgError:
                coef[free] = np.linalg.lstsq(sub, xy[free], rcond=None)[0]
            neg = [i for i in np.nonzero(free)[0] if i > 0 and coef[i] < 0] if nonnegative else []
            if not neg:
                break
            free[min(neg, key=lambda i: coef[i] * math.sqrt(xx[i, i]))] = False
        rss = max(yy - float(coef @ xy), 0.0)
        return coef, rss, free

    def rss(self, knots: np.ndarray, free: np.ndarray) -> float:
        return self.solve(knots, free)[1]


def _bic(n: int, rss: float, p: int) -> float:
    return n * math.log(max(rss, 1e-300) / n) + p * math.log(n)  # Schwarz 1978


def _partition(model: _Model, max_stages: int, edges: np.ndarray) -> dict[int, np.ndarray]:
    """Optimal partitions of the angle axis into 1..max_stages stages, each stage fitted alone with
    y = a + k u ± H (exact dynamic programming over the candidate ``edges`` [u], −1 and 1 the ends).
    Returns {N: knots [u]}."""
    n_bins = len(edges) - 1
    bounds = np.searchsorted(model.u, edges[1:-1], side="left")
    cum = model.cum[np.concatenate([[0], bounds, [model.n]])]  # prefix sums at the bin edges
    i, j = np.triu_indices(n_bins + 1, k=1)
    wide = edges[j] - edges[i] >= 2.0 * MIN_STAGE_SHARE * (1 - 1e-9)
    i, j = i[wide], j[wide]
    s = cum[j] - cum[i]
    s1, su, suu, sd, sdu, sy, suy, sdy, syy, sup = (s[:, q] for q in range(10))
    sxx = np.stack([np.stack([s1, su, sd], -1), np.stack([su, suu, sdu], -1), np.stack([sd, sdu, s1], -1)], -2)
    sxy = np.stack([sy, suy, sdy], -1)
    ok = (s1 >= MIN_STAGE_SAMPLES) & (np.minimum(sup, s1 - sup) >= MIN_PER_BRANCH)
    ok &= np.abs(np.linalg.det(sxx)) > 1e-12 * np.maximum(s1, 1.0) ** 3
    cost = np.full((n_bins + 1, n_bins + 1), np.inf)
    if np.any(ok):
        beta = np.linalg.solve(sxx[ok], sxy[ok][:, :, None])[:, :, 0]
        cost[i[ok], j[ok]] = np.maximum(syy[ok] - np.einsum("ij,ij->i", beta, sxy[ok]), 0.0)
    best = np.full((max_stages + 1, n_bins + 1), np.inf)
    arg = np.zeros((max_stages + 1, n_bins + 1), dtype=int)
    best[1] = cost[0]
    for m in range(2, max_stages + 1):
        total = best[m - 1][:, None] + cost  # [i, j]: m − 1 stages up to edge i, one stage from i to j
        arg[m] = np.argmin(total, axis=0)
        best[m] = total[arg[m], np.arange(n_bins + 1)]
    out = {}
    for m in range(1, max_stages + 1):
        if not np.isfinite(best[m, n_bins]):
            continue
        cuts, j = [], n_bins
        for k in range(m, 1, -1):
            j = arg[k, j]
            cuts.append(j)
        out[m] = np.sort(edges[np.asarray(cuts, dtype=int)])
    return out


def _refine(model: _Model, knots: np.ndarray, free: np.ndarray, width: float, sweeps: int = 3,
            scan: bool = True) -> np.ndarray:
    """Coordinate search of each knot [u]: (with ``scan``, in the first sweep) every bin edge
    between its neighbours, then a finer grid around the best, then the gaps between neighbouring
    samples there."""
    knots = knots.copy()
    best = model.rss(knots, free)
    grid = np.arange(-1.0 + width, 1.0, width)
    for sweep in range(sweeps):
        moved = False
        for k in range(len(knots)):
            for stage in range(3):
                if stage == 0:
                    if not (scan and sweep == 0):
                        continue
                    lo = knots[k - 1] if k else -1.0
                    hi = knots[k + 1] if k + 1 < len(knots) else 1.0
                    cand = grid[(grid > lo) & (grid < hi)]
                elif stage == 1:
                    cand = knots[k] + np.linspace(-width, width, 21)
                else:
                    a, b = np.searchsorted(model.u, [knots[k] - 0.1 * width, knots[k] + 0.1 * width])
                    s = model.u[max(a - 1, 0):b + 1]
                    cand = (0.5 * (s[:-1] + s[1:]))[np.diff(s) > 0]
                for c in cand:
                    trial = knots.copy()
                    trial[k] = c
                    r = model.solve(trial, free, check=True)[1]
                    if r < best * (1 - 1e-12):
                        best, knots, moved = r, trial, True
        if not moved:
            break
    return knots


def _select(model: _Model, knots: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, float]:
    """Stepwise selection by BIC of the preloads and the stiffnesses that are kept (each step
    removes or adds the one that lowers the BIC most). Returns (free, BIC)."""
    lay = _Model.layout(len(knots) + 1)
    free = free.copy()

    def bic(f):
        return _bic(model.n, model.rss(knots, f), int(f.sum()) + len(knots))

    current = bic(free)
    while True:
        trials = []
        for i in range(lay["k"].start, lay["J"].stop):
            f = free.copy()
            f[i] = not f[i]
            trials.append((bic(f), i))
        value, i = min(trials) if trials else (current, -1)
        if value >= current - 1e-9:
            return free, current
        free[i], current = not free[i], value


def _search(model: _Model, starts: list[np.ndarray], width: float) -> tuple[np.ndarray, np.ndarray]:
    """Knots and kept columns for one number of stages: from each start, with every preload free
    and with none, knots refined and the columns selected twice each; the smallest BIC wins."""
    m = len(starts[0]) + 1
    lay = _Model.layout(m)
    best = None
    for knots in starts:
        for jumps in (True, False):
            free = np.ones(3 * m, dtype=bool)
            free[lay["J"]] = jumps
            k = knots
            for rounds in range(2):
                k = _refine(model, k, free, width, scan=rounds == 0)
                free, value = _select(model, k, free)
            if best is None or value < best[0]:
                best = (value, k, free)
    return best[1], best[2]


def fit_loop(angle, torque, stages: int | None = None, max_stages: int = MAX_STAGES) -> LoopFit:
    """Fit T_K(θ) and H(θ) of a clutch damper to a measured quasi-static loop.

    Parameters
    ----------
    angle : array_like
        Relative angle θ of the damper in test order [rad]: loading and unloading, one or more
        cycles.
    torque : array_like
        The measured torque T at each angle [N·m].
    stages : int, optional
        The number of stages N (linear pieces of T_K) to fit, 1 ≤ N ≤ ``max_stages`` [-]; default:
        chosen by the BIC.
    max_stages : int
        The most stages tried [-] (at most :data:`MAX_STAGES`).

    Returns
    -------
    LoopFit
        The stages (angle range, stiffness, preload, H, each with its standard error), the
        evidence and the residual RMS.

    Raises
    ------
    InputError
        Fewer than :data:`MIN_SAMPLES` samples, non-finite values, a loop that never reverses, a
        torque that never changes, ``stages`` out of range or more stages than the loop can hold.

    Notes
    -----
    The model T = T_K(θ) ± H(θ), the sign that of θ̇, is Krak 2016, Eq. 16 without rate terms; T_K
    piecewise linear with preload jumps is Eq. 17, H constant per stage is Eq. 18 without its slope
    terms. The method (branches, segmented regression, BIC, clearance) is described in the module
    docstring. Validity: quasi-static loops only (no rate effects).

    References
    ----------
    Krak 2016, Eqs. 16–18; Schwarz 1978 (BIC).
    """
    th = np.asarray(angle, dtype=float).ravel()
    tq = np.asarray(torque, dtype=float).ravel()
    if th.shape != tq.shape:
        raise InputError("torque", len(tq), f"needs one torque per angle ({len(th)} angles)")
    if len(th) < MIN_SAMPLES:
        raise InputError("angle", len(th), f"too few samples: a loop needs at least {MIN_SAMPLES}")
    for name, v in (("angle", th), ("torque", tq)):
        bad = np.nonzero(~np.isfinite(v))[0]
        if len(bad):
            raise InputError(f"{name}[{int(bad[0])}]", float(v[bad[0]]), "every sample must be a finite number")
    if not 1 <= max_stages <= MAX_STAGES:
        raise InputError("max_stages", max_stages, f"must be an integer in 1..{MAX_STAGES}")
    if stages is not None and not (isinstance(stages, (int, np.integer)) and 1 <= stages <= max_stages):
        raise InputError("--stages", stages, f"must be 'auto' or an integer in 1..{max_stages}")
    if not np.ptp(tq) > 0:
        raise InputError("torque", float(tq[0]), "the torque never changes: not a damper loop")
    direction, reversals = branch_directions(th)

    n = len(th)
    n_bins = int(min(round(1 / MIN_STAGE_SHARE), max(4, n // 25)))
    width = 2.0 / n_bins
    model = _Model(th, direction, tq)
    top = stages if stages is not None else max_stages
    edges = np.linspace(-1.0, 1.0, n_bins + 1)
    starts = _partition(model, top, edges)
    # a preload inside a bin makes the partition isolate that bin: partition again with the knots,
    # refined locally, as further candidate edges
    extra = [_refine(model, k, np.ones(3 * m, dtype=bool), width, scan=False) for m, k in starts.items() if m > 1]
    if extra:
        edges = np.unique(np.concatenate([edges, *extra]))
        second = _partition(model, top, edges)
    else:
        second = {}
    if stages is not None and stages not in starts:
        most = max(starts) if starts else 0
        raise InputError("--stages", stages, f"this loop holds at most {most} stages ({n} samples; each stage "
                         f"needs {MIN_STAGE_SAMPLES}, {MIN_PER_BRANCH} on each branch)")
    results = {}
    worse = 0
    for m in ([stages] if stages is not None else sorted(starts)):
        knots, free = _search(model, [starts[m]] + ([second[m]] if m in second else []), width)
        coef, rss, free = model.solve(knots, free, nonnegative=True)
        p = int(free.sum()) + len(knots)
        rss_si = rss * model.scale ** 2
        results[m] = (knots, coef, rss, free, Evidence(m, _bic(n, rss_si, p), rss_si, p, math.sqrt(rss_si / n)))
        if stages is None:  # stop once two more stages have not lowered the BIC
            best = min(r[4].bic for r in results.values())
            worse = 0 if results[m][4].bic <= best else worse + 1
            if worse >= 2:
                break
    chosen = stages if stages is not None else min(results, key=lambda k: results[k][4].bic)
    knots, coef, rss, free, _ = results[chosen]
    return _assemble(model, knots, coef, rss, free, tuple(r[4] for r in results.values()), stages,
                     len(reversals))


def _assemble(model: _Model, knots, coef, rss, free, candidates, requested, n_reversals) -> LoopFit:
    """The fit in SI with standard errors (see the module docstring)."""
    m = len(knots) + 1
    lay = _Model.layout(m)
    n = model.n
    idx = np.nonzero(free)[0]
    sigma2 = rss / max(n - len(idx) - len(knots), 1)
    a, b, g = _Model.columns(knots)
    sums = model.stage_sums(knots)
    xx, _ = _Model.gram(a, b, g, sums)
    cov = np.zeros_like(xx)
    cov[np.ix_(idx, idx)] = sigma2 * np.linalg.pinv(xx[np.ix_(idx, idx)])
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    k, jumps, h = coef[lay["k"]], coef[lay["J"]], coef[lay["H"]]
    knot_se = []
    for q, knot in enumerate(knots):
        dk = k[q + 1] - k[q]
        lin = 0.0
        if dk != 0:  # the hinge: dT/db = −Δk on the stages above the knot
            ea, eb, eg = (np.vstack([v[idx], np.zeros((1, m))]) for v in (a, b, g))
            ea[-1, q + 1:] = -dk
            xa, _ = _Model.gram(ea, eb, eg, sums)
            try:
                lin = math.sqrt(max(sigma2 * np.linalg.inv(xa)[-1, -1], 0.0))
            except np.linalg.LinAlgError:
                lin = 0.0
        i = int(np.searchsorted(model.u, knot))
        gap = float(model.u[min(i, n - 1)] - model.u[max(i - 1, 0)])
        knot_se.append(model.half * math.sqrt(lin ** 2 + gap ** 2 / 12.0))
    u_lo = model.u[0]
    bounds = [float(model.to_theta(u_lo)), *model.to_theta(knots).tolist(), float(model.to_theta(model.u[-1]))]
    bse = [0.0, *knot_se, 0.0]
    ts, tk = model.scale, model.scale / model.half  # scaled -> N·m, N·m/rad
    out = []
    for s in range(m):
        pre = None
        if s and free[lay["J"].start + s - 1]:
            pre = Estimate(float(jumps[s - 1] * ts), float(se[lay["J"].start + s - 1] * ts))
        out.append(LoopStage(lower=Estimate(bounds[s], bse[s]), upper=Estimate(bounds[s + 1], bse[s + 1]),
                             stiffness=Estimate(float(k[s] * tk), float(se[lay["k"].start + s] * tk)),
                             preload=pre, hysteresis=Estimate(float(h[s] * ts), float(se[lay["H"].start + s] * ts))))
    t_start = coef[0] + k[0] * (u_lo - (knots[0] if m > 1 else 0.0))
    return LoopFit(stages=tuple(out), residual_rms=math.sqrt(rss / n) * ts, candidates=candidates,
                   requested=requested, angle_range=(bounds[0], bounds[-1]),
                   torque_range=model.torque_range, n_samples=n, n_reversals=n_reversals,
                   torque_at_start=float(t_start * ts))

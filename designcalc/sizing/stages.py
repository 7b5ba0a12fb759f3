"""Stage angles and torques of the rig's design relations, read from a clutch-damper curve.

Krak 2016 names stage transitions Θ_j± and the elastic torques there T_Kj± (Fig. 1); stage II is a
preload (Section 2, objective 1). The sizing relations need the drive-side values below. They are
picked from :attr:`designcalc.elements.damper.ClutchDamper.stages` (stages numbered outward from the
clearance, a preload jump counted as a stage of zero width) as follows:

``Θ_0+``   upper end of the clearance (stage 0); 0 when the curve has no clearance.
``Θ_II+``  upper end of drive-side stage II. When stage II is a preload (the paper's case) it is
           the preload angle.
``Θ_III+`` upper end of drive-side stage III: the last breakpoint of stage III in
           ``elastic_angles`` (beyond the last breakpoint the curve is extended with the same
           slope, which :attr:`ClutchDamper.stages` lists as a further stage).
``T_KII+`` elastic torque at Θ_II+ approached from stage III, i.e. the *top* of the preload jump
           (``elastic_torque`` is right-continuous there).
``T_KIII+`` elastic torque at Θ_III+ approached from stage III (left limit).

With these, K_III+ = (T_KIII+ − T_KII+)/(Θ_III+ − Θ_II+) (Krak 2016, Section 2, objective 2) is
exactly the secant stiffness of stage III. The bottom of the preload jump is reported as
``T_KII_lower`` (informative: a final torque between the two preload torques leaves the arm
resting on the preload angle, which Eq. 1b allows).

Parallel dampers: the curve of the case is either that of one damper (``per-damper``), in which
case the n identical, synchronous dampers (Krak 2016, Section 2) multiply every torque and the
stiffness by n, or already the total of the n dampers (``total``). The values here are always the
totals acting on the inertia J.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..elements.damper import ClutchDamper
from ..errors import InputError


@dataclass(frozen=True)
class StagePoints:
    """Drive-side stage angles [rad] and torques [N·m] of the rig (totals over the dampers)."""

    Theta_0: float
    Theta_II: float
    Theta_III: float
    T_KII: float
    T_KII_lower: float
    T_KIII: float
    parallel_dampers: int
    damper_curve: str
    stage_II_is_preload: bool

    @property
    def K_III(self) -> float:
        """Stage-III stiffness acting on J [N·m/rad] (Krak 2016, Section 2, objective 2)."""
        return (self.T_KIII - self.T_KII) / (self.Theta_III - self.Theta_II)

    @property
    def K_III_per_damper(self) -> float:
        """Stage-III stiffness of one damper [N·m/rad]."""
        return self.K_III / self.parallel_dampers

    @property
    def torque_factor(self) -> float:
        """Factor from the case's curve to the rig's total torque [-]."""
        return float(self.parallel_dampers) if self.damper_curve == "per-damper" else 1.0

    def to_dict(self) -> dict:
        return dict(Theta_0=self.Theta_0, Theta_II=self.Theta_II, Theta_III=self.Theta_III,
                    T_KII=self.T_KII, T_KII_lower=self.T_KII_lower, T_KIII=self.T_KIII, K_III=self.K_III,
                    K_III_per_damper=self.K_III_per_damper, parallel_dampers=self.parallel_dampers,
                    damper_curve=self.damper_curve, stage_II_is_preload=self.stage_II_is_preload)


def stage_points(damper: ClutchDamper, parallel_dampers: int, damper_curve: str,
                 field: str = "damper.elastic") -> StagePoints:
    """Pick Θ_0+, Θ_II+, Θ_III+, T_KII+, T_KIII+ from a damper curve (rules in the module docstring).

    Parameters
    ----------
    damper : ClutchDamper
        The curve of the case's ``[damper]`` table.
    parallel_dampers : int
        Number n ≥ 1 of identical dampers acting in parallel on the shaft [-].
    damper_curve : {"per-damper", "total"}
        Whether ``damper`` is one damper's curve or already the total of the n dampers.

    Raises
    ------
    InputError
        When the drive side has no stage II or no stage III (named ``damper.elastic``).
    """
    if damper_curve not in ("per-damper", "total"):
        raise InputError("rig.damper_curve", damper_curve, "must be 'per-damper' or 'total'")
    if int(parallel_dampers) != parallel_dampers or not 1 <= parallel_dampers <= 100:
        raise InputError("rig.parallel_dampers", parallel_dampers, "must be an integer in 1..100")
    drive = {st.number: st for st in damper.stages if st.side == "+"}
    clearance = damper.clearance
    if 2 not in drive or 3 not in drive or not np.isfinite(drive[3].upper):
        raise InputError(field, damper.elastic_angles.tolist(),
                         "the drive side needs stages I, II (preload) and III with a breakpoint at the end of "
                         "stage III (Krak 2016, Section 2, objective 1); got drive stages "
                         + ", ".join(st.short for st in damper.stages if st.side == "+"))
    st2, st3 = drive[2], drive[3]
    factor = float(parallel_dampers) if damper_curve == "per-damper" else 1.0
    theta_ii = st2.upper
    theta_iii = st3.upper
    lower_ii, _, upper_ii, _ = damper.limits_at(theta_ii)
    t_iii, _, _, _ = damper.limits_at(theta_iii)
    if not t_iii > upper_ii:
        raise InputError(field, damper.elastic_angles.tolist(), "stage III must have a positive stiffness")
    return StagePoints(
        Theta_0=float(clearance[1]) if clearance is not None else 0.0,
        Theta_II=float(theta_ii), Theta_III=float(theta_iii),
        T_KII=factor * float(upper_ii), T_KII_lower=factor * float(lower_ii), T_KIII=factor * float(t_iii),
        parallel_dampers=int(parallel_dampers), damper_curve=damper_curve, stage_II_is_preload=bool(st2.preload))


def static_angle(damper: ClutchDamper, torque: float, factor: float) -> float:
    """Angle [rad] where the rig's elastic torque factor·T_K(θ) equals ``torque`` [N·m].

    Hysteresis is ignored (the arm's rest angle under its weight torque). T_K is non-decreasing;
    on a flat stretch (clearance) the upper end is returned, at a preload the preload angle.
    """
    x = damper.elastic_angles
    y = factor * damper.elastic_torques
    if torque <= y[0]:
        k = (y[1] - y[0]) / (x[1] - x[0])
        return float(x[0] + (torque - y[0]) / k) if k > 0 else float(x[0])
    if torque >= y[-1]:
        k = (y[-1] - y[-2]) / (x[-1] - x[-2])
        return float(x[-1] + (torque - y[-1]) / k) if k > 0 else float(x[-1])
    i = int(np.searchsorted(y, torque, side="right"))  # y[i-1] <= torque < y[i]
    x0, x1, y0, y1 = x[i - 1], x[i], y[i - 1], y[i]
    if x1 == x0:
        return float(x0)
    return float(x0 + (torque - y0) * (x1 - x0) / (y1 - y0))

"""Result objects. Plots and reports take these; they know how to become DataFrames."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .metrics import StepMetrics
from .model import SdofStepModel

TIMESERIES_COLUMNS = ("t", "theta", "omega", "alpha", "excitation", "damper_torque")


@dataclass(frozen=True)
class Event:
    """A located event: time [s], kind ('stage', 'reversal', 'stick', 'release'), angle [rad]
    and the stage the inertia is in afterwards, named after Krak 2016, Fig. 1 (e.g. 'III+') and
    after the datasheet (e.g. '2+': preloads not counted)."""

    time: float
    kind: str
    theta: float
    stage: str
    stage_datasheet: str = ""


@dataclass(frozen=True)
class StepResponse:
    """Step response of the single-inertia rig.

    Attributes
    ----------
    model : SdofStepModel
        The model that produced it.
    method : str
        'exact' (closed-form events), 'located' (the same events, slip segments integrated by
        Dormand–Prince 5(4): friction that depends on velocity), 'reference' (DOP853 at rtol 1e-12) or
        'regularized' (Krak 2016, Eq. 19).
    t, theta, omega, alpha : ndarray
        Time [s], angle [rad], velocity [rad/s], acceleration [rad/s²].
    excitation : ndarray
        T(t) [N·m].
    damper_torque : ndarray
        Torque transmitted by the clutch damper T_D [N·m] (in stick, the static friction share).
    slip : ndarray
        Slip state −1, 0 (stuck), +1 (exact and reference methods; NaN for regularized).
    events : tuple of Event
        Stage transitions, reversals, sticks and releases (empty for 'regularized').
    metrics : StepMetrics
        Metrics of :mod:`designcalc.sdof.metrics`.
    """

    model: SdofStepModel
    method: str
    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    excitation: np.ndarray
    damper_torque: np.ndarray
    slip: np.ndarray
    events: tuple[Event, ...]
    metrics: StepMetrics

    def to_dataframe(self) -> pd.DataFrame:
        """Time series with the columns of ``timeseries.csv`` (SI)."""
        return pd.DataFrame({name: getattr(self, name) for name in TIMESERIES_COLUMNS})

    def events_dataframe(self) -> pd.DataFrame:
        """Events as a DataFrame: time [s], kind, theta [rad], stage (Krak 2016), stage_datasheet."""
        return pd.DataFrame([e.__dict__ for e in self.events],
                            columns=["time", "kind", "theta", "stage", "stage_datasheet"])

    @property
    def n_events(self) -> int:
        return len(self.events)

    @property
    def stick_intervals(self) -> list[tuple[float, float]]:
        """(start, end) [s] of each interval at rest (end = final time if it never releases)."""
        return stick_intervals([(e.time, e.kind) for e in self.events], float(self.t[-1]))


@dataclass(frozen=True)
class StepSummary:
    """What a step response's metrics document and sweep row need, without the time series and
    the event objects (:func:`designcalc.sdof.response.step_summary`): the method, the metrics, the
    event count and the intervals at rest."""

    method: str
    metrics: StepMetrics
    n_events: int
    stick_intervals: list[tuple[float, float]]


def stick_intervals(events, t_end: float) -> list[tuple[float, float]]:
    """(start, end) [s] of each interval at rest from ``(time [s], kind)`` events: from a
    'stick' to the next 'release', the last one to ``t_end`` if it never releases."""
    out, start = [], None
    for time, kind in events:
        if kind == "stick" and start is None:
            start = time
        elif kind == "release" and start is not None:
            out.append((start, time))
            start = None
    if start is not None:
        out.append((start, t_end))
    return out

"""Measured quasi-static damper loops: read and check a torque-angle CSV file.

The file is a CSV with a header row and (at least) the two columns

==========  ============  ==================================================================
column      unit          meaning
==========  ============  ==================================================================
``angle``   required      relative angle θ of the damper, e.g. ``angle [deg]`` or ``angle [rad]``
``torque``  required      transmitted torque T, e.g. ``torque [N*m]``, ``torque (kN*m)``
==========  ============  ==================================================================

in test order (loading and unloading, one or more cycles); names are case-insensitive, other
columns (a time, a cycle counter) are ignored. Each header must carry its unit, in brackets or
parentheses: a bare number could be degrees or radians, so a column without a unit is refused
(unlike a measured step response, no guess is made). Units are converted to SI once, here, by the
project's unit rules (:func:`designcalc.files.unitcsv.read_unit_columns`, shared with the measured
flywheel speed record).

Refused, naming the file, the column (and the row) and what is allowed: an unreadable file, a
missing or repeated column, a header without a unit or with a unit of the wrong kind, a cell that
is empty, not a number or not finite, an angle beyond ±180° (a damper never twists by half a
turn: the unit is probably wrong), fewer than :data:`MIN_SAMPLES` rows. The fit
(:func:`designcalc.elements.loopfit.branch_directions`) refuses, naming the file, rows that are not in
test order: an angle that never reverses, or one that reverses at nearly every row (shuffled rows;
the rule is on that function).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..elements.loopfit import MIN_SAMPLES
from ..errors import InputError
from .unitcsv import UnitColumn, read_unit_columns
from .units import MAX_MAGNITUDE

COLUMNS = [UnitColumn("angle", "angle", "deg"), UnitColumn("torque", "torque", "N*m")]


@dataclass(frozen=True)
class MeasuredLoop:
    """A quasi-static loop as read: angle [rad] and torque [N·m] in test order, the file, and the
    units the file gave (for the outputs)."""

    angle: np.ndarray
    torque: np.ndarray
    source: str
    angle_unit: str
    torque_unit: str


def read_loop(path: str | Path) -> MeasuredLoop:
    """Read and check a quasi-static loop CSV file (see the module docstring).

    Parameters
    ----------
    path : path
        The CSV file; never modified.

    Returns
    -------
    MeasuredLoop
        Angle [rad] and torque [N·m], SI.

    Raises
    ------
    InputError
        Naming the file, the column (and its row) and what is allowed.
    """
    source = str(path)
    data, shown = read_unit_columns(path, COLUMNS, "the loop", "LOOP.csv")
    n = len(data["angle"])
    if n < MIN_SAMPLES:
        raise InputError("angle", n, f"too few samples: a loop needs at least {MIN_SAMPLES} rows", source)
    far = np.nonzero(np.abs(data["angle"]) > math.pi)[0]
    if len(far):
        r = int(far[0])
        raise InputError(f"angle[{r}]", float(data["angle"][r]), f"is beyond ±180° (±{math.pi:.4g} rad): a damper "
                         f"never twists by half a turn; is the unit '{shown['angle']}' right? (row {r + 2})", source)
    big = np.nonzero(np.abs(data["torque"]) > MAX_MAGNITUDE)[0]
    if len(big):
        r = int(big[0])
        raise InputError(f"torque[{r}]", float(data["torque"][r]), f"is beyond ±{MAX_MAGNITUDE:g} N·m: not a "
                         f"measured torque (row {r + 2})", source)
    return MeasuredLoop(angle=data["angle"], torque=data["torque"], source=source, angle_unit=shown["angle"],
                        torque_unit=shown["torque"])

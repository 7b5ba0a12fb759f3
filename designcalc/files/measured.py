"""Measured step responses: read, check, repair and complete a rig record.

A measured record is a CSV file with a header row, an ASAM MDF file (``.mf4``, ``.mdf``) or an
NI TDMS file (``.tdms``), read by :func:`designcalc.files.records.read_record` (the binary formats
need the optional extra ``designcalc[records]``: asammdf, npTDMS). Recognised columns (names are
case-insensitive, surrounding blanks ignored; every other column is ignored):

============  ==========  ==========================================================
column        SI unit     meaning
============  ==========  ==========================================================
``t``         [s]         time, strictly increasing, roughly uniform (required)
``theta``     [rad]       angle of the inertia θ
``omega``     [rad/s]     angular velocity θ̇
``alpha``     [rad/s²]    angular acceleration θ̈
``torque``    [N·m]       applied excitation torque T(t) (optional; ``excitation``, the column
                          ``designcalc simulate`` writes, is read as the torque when there is no
                          ``torque`` column; both present is refused as ambiguous)
``u_dot``     [m/s]       raw laser-vibrometer velocity u̇ (needs the rig geometry)
============  ==========  ==========================================================

``channels`` maps a recognised name to a channel of another name (``{"omega": "ArmVelocity"}``).

Units: a column without a unit is SI. A CSV header may carry the unit, ``omega [deg/s]``,
``t [ms]``, ``torque [kN*m]``, ``omega (rpm)``; MDF and TDMS channels carry theirs in the metadata.
Each is converted to SI once, here, by the project's unit parser
(:func:`designcalc.files.units.parse_quantity`, with its angle rules: a torque per degree, ``Hz`` or
``1/min`` for a speed are refused); a unit of the wrong kind for its column is refused naming the
file, the column, the unit and the expected SI unit.

At least one of ``theta``, ``omega``, ``alpha`` (or ``u_dot`` with a
:class:`VibrometerGeometry`) is required. The time origin is the case's: t = 0 is the start of the
excitation; samples at t < 0 (pre-trigger) are kept.

Checks and repairs, the same for every format (every repair is recorded in
:attr:`Measurement.warnings`):

* a cell that is neither a number nor a missing-value mark (empty, ``NaN``, ``NA``, ``null``...)
  is refused: the file is corrupt;
* NaN or empty cells: isolated gaps (at most 3 consecutive samples, at most 1 % of the record) are
  filled by linear interpolation; leading or trailing gaps are cut off; anything more is refused;
* unsorted time is sorted; repeated time stamps keep their first sample; a non-uniform time base
  (spread of the steps above 1 %) is resampled onto a uniform grid of the median step by linear
  interpolation; a gap longer than 5 median steps is refused;
* fewer than :data:`MIN_SAMPLES` samples, or a record shorter than one natural period
  (when the period is given), is refused;
* a column without a unit that looks like degrees instead of radians is converted with a warning.
  The test is physical: a clutch damper never winds up by more than a quarter turn, so an angle
  swing above π/2 rad (for ``omega``: the swing of its integral) is read as degrees; with both
  ``theta`` and ``omega`` (or ``omega`` and ``alpha``) their consistency decides (a ratio near
  180/π). A column with a unit in the file is never guessed.

Channels on different time bases (MDF channel groups, TDMS waveforms of different rates): the
motion channels are resampled onto the time base of the angular velocity (else θ, else α) by
linear interpolation, with a warning (:mod:`designcalc.files.records`). The torque is never
interpolated: on a time base of its own it stays on it (:attr:`Measurement.torque_time`, with a
warning), which gets the same checks and repairs as the main one (missing values, sorting,
repeated stamps, non-uniform steps, too few samples); neither time base is cut to the other's
span.

A CSV file separated by ``;`` (a spreadsheet with a European locale) is read with the decimal
mark its numbers use (a decimal comma, ``0,00078``), with a warning; mixed decimal marks and
numbers with a thousands separator (``1.234,5``) are refused. A truncated MDF or TDMS file (fewer
samples than its metadata announces) is refused.

Missing signals are derived (and marked as derived in :attr:`Measurement.derived`): θ by
trapezoidal integration of ω from θ(0) (this drifts: the integration accumulates the velocity
noise as a random walk and any velocity offset as a ramp; a constant offset is removed when the
final tenth of the record is at rest, Krak 2016, Section 4: "the latter 2 s provides corrections
for numerical integration"), ω by central differences of θ or by integrating α from rest, α by
central differences of ω (noisy: Krak 2016, Table 1).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Iterable, Mapping

import numpy as np

from ..errors import InputError
from .records import check_mapping, read_record, unit_factor
from .units import MAX_MAGNITUDE
from ..signals.measurement import (Measurement, VibrometerGeometry, cumulative_trapezoid, rest_offset,
                                   vibrometer_to_motion)

MIN_SAMPLES = 64
SIGNALS = ("theta", "omega", "alpha")
KNOWN = ("t", "theta", "omega", "alpha", "torque", "u_dot")
#: recognised name -> its kind of :data:`designcalc.files.units.KINDS` (the unit it is converted from)
COLUMN_KINDS = {"t": "time", "theta": "angle", "omega": "angular_velocity", "alpha": "angular_acceleration",
                "torque": "torque", "u_dot": "velocity"}
#: recognised name -> the names that mean it when it is absent (``excitation``: what ``designcalc
#: simulate`` writes to timeseries.csv)
ALIASES = {"torque": ("excitation",)}
#: the channel whose time base the others are put on, in order of preference (the velocity first)
REFERENCE = ("omega", "u_dot", "theta", "alpha", "torque")
#: the channels kept on their own time base when it is not the reference's (never interpolated)
OWN_TIME = ("torque",)
#: the name of the torque's own time base in messages
TORQUE_TIME = "torque_t"
QUARTER_TURN = 0.5 * math.pi  # [rad] larger swings cannot be a damper twist: the column is in degrees


def _fill_gaps(name: str, y: np.ndarray, source: str, warnings: list[str],
               where: Callable[[int], str]) -> np.ndarray:
    bad = ~np.isfinite(y)
    if not np.any(bad):
        return y
    n = len(y)
    idx = np.nonzero(bad)[0]
    runs = np.split(idx, np.nonzero(np.diff(idx) > 1)[0] + 1)
    longest = max(len(r) for r in runs)
    if longest > 3 or len(idx) > 0.01 * n:
        raise InputError(f"{name}[{int(idx[0])}]", float("nan"),
                         f"has {len(idx)} missing or non-numeric values (longest gap {longest} samples); "
                         "at most 3 consecutive and 1 % in total can be repaired", source)
    good = ~bad
    x = np.arange(n)
    y = y.copy()
    y[bad] = np.interp(x[bad], x[good], y[good])
    warnings.append(f"{name}: {len(idx)} missing values filled by linear interpolation "
                    f"(first at {where(int(idx[0]))})")
    return y


def read_measured(path: str | Path, *, natural_period: float | None = None,
                  initial_angle: float | None = None,
                  geometry: VibrometerGeometry | None = None,
                  channels: Mapping[str, str] | None = None) -> Measurement:
    """Read, check and complete one measured run (see the module docstring).

    Parameters
    ----------
    path : path
        CSV file with a header row (``.csv``, ``.txt``, or any name that is not MDF or TDMS), ASAM
        MDF (``.mf4``, ``.mdf``) or NI TDMS (``.tdms``) file (:mod:`designcalc.files.records`);
        never modified.
    natural_period : float, optional
        τ_n of the case [s]; a record shorter than this is refused.
    initial_angle : float, optional
        θ(0) [rad] used when θ must be derived (no ``theta`` column): the integration constant.
        Without it θ starts at 0 (with a warning).
    geometry : VibrometerGeometry, optional
        Needed to convert a ``u_dot`` column (Krak 2016, Eqs. 11–12).
    channels : mapping, optional
        Recognised name (:data:`KNOWN`) -> the channel's name in the file, e.g.
        ``{"omega": "ArmVelocity"}`` (``designcalc diagnose --channel omega=ArmVelocity``).

    Raises
    ------
    InputError
        Naming the file, the column (and the row, where one is at fault) and what is allowed.
    """
    source = str(path)
    record = read_record(path, KNOWN[1:], time="t", channels=channels, aliases=ALIASES, reference=REFERENCE,
                         own=OWN_TIME)
    found = record.columns
    present = [c for c in SIGNALS if c in found]
    if "u_dot" in found and geometry is None and not present:
        raise InputError("u_dot", source, "a raw vibrometer column needs the rig geometry "
                                          "(--vibrometer L_uo,phi_o,phi_f,theta_f)", source)
    if not present and "u_dot" not in found:
        raise InputError("(columns)", list(record.channels),
                         "at least one of theta [rad], omega [rad/s], alpha [rad/s^2] is required", source)
    warnings: list[str] = list(record.notes)
    own_torque = "torque" in found and "torque" in record.times
    use = ["t"] + present + [c for c in ("torque", "u_dot") if c in found and not (c == "torque" and own_torque)]
    if "u_dot" in use and geometry is None:
        use.remove("u_dot")
        warnings.append("u_dot ignored: no vibrometer geometry was given")
    explicit = set()  # columns with a unit in the file: converted, never guessed
    data = {c: _si(c, record.time if c == "t" else found[c], record, source, explicit) for c in use}
    data = _repair(data, use, source, warnings, record.where)
    t = data["t"]
    torque_time = None
    if own_torque:
        base = {"t": _si("t", record.times["torque"], record, source, field=TORQUE_TIME),
                "torque": _si("torque", found["torque"], record, source)}
        base = _repair(base, ["t", "torque"], source, warnings, record.where, TORQUE_TIME)
        torque_time, data["torque"] = base["t"], base["torque"]
        warnings.append(f"torque kept on its own time base ({len(torque_time)} samples every "
                        f"{float(np.median(np.diff(torque_time))):.6g} s), not interpolated")
    if natural_period is not None and t[-1] - t[0] < natural_period:
        raise InputError("t", float(t[-1] - t[0]),
                         f"the record ({t[-1] - t[0]:.6g} s) is shorter than one natural period "
                         f"({natural_period:.6g} s)", source)

    # --- raw vibrometer signal
    measured = list(present)
    derived: list[str] = []
    if "u_dot" in data and geometry is not None:
        th, om = vibrometer_to_motion(t, data["u_dot"], geometry)
        if "theta" not in data:
            data["theta"] = th
            measured.append("theta")
        if "omega" not in data:
            data["omega"] = om
            measured.append("omega")
        warnings.append("theta and omega converted from the raw vibrometer velocity u_dot with the rig "
                        "geometry (Krak 2016, Eqs. 11-12)")

    # --- degrees instead of radians
    _check_degrees(data, t, source, warnings, explicit)

    # --- derive the missing signals
    if "omega" not in data:
        if "theta" in data:
            data["omega"] = np.gradient(data["theta"], t)
        else:
            data["omega"] = cumulative_trapezoid(data["alpha"], t)
            warnings.append("omega integrated from alpha starting at rest (drifts)")
        derived.append("omega")
    if "theta" not in data:
        omega = data["omega"]
        if "omega" in measured:
            omega = _remove_velocity_offset(omega, warnings)
        theta0 = initial_angle
        if theta0 is None:
            theta0 = 0.0
            warnings.append("theta integrated from omega starting at 0 rad (no initial angle known)")
        data["theta"] = theta0 + cumulative_trapezoid(omega, t)
        derived.append("theta")
    if "alpha" not in data:
        data["alpha"] = np.gradient(data["omega"], t)
        derived.append("alpha")
    from .acquisition import describe, embedded_acquisition

    embedded = embedded_acquisition(record)
    if embedded is not None:
        warnings.append(f"acquisition chain from the file's channel metadata: {describe(embedded)}")
    return Measurement(t=t, theta=data["theta"], omega=data["omega"], alpha=data["alpha"],
                       torque=data.get("torque"), measured=tuple(m for m in SIGNALS if m in measured),
                       derived=tuple(derived), source=source, warnings=tuple(warnings), torque_time=torque_time,
                       acquisition=embedded)


def _si(name: str, column, record, source: str, explicit: set | None = None, field: str | None = None) -> np.ndarray:
    """A column of the record in SI: refuses a garbled cell, a unit of the wrong kind and a value
    beyond :data:`MAX_MAGNITUDE`; adds ``name`` to ``explicit`` when the file gives its unit.
    ``field`` names it in messages (default ``name``)."""
    field = field or name
    if column.garbled is not None:  # text that is neither a number nor a missing-value mark: a corrupt file
        i, text = column.garbled
        raise InputError(f"{field}[{i}]", text, f"is not a number ({record.where(i)}; "
                         "a missing value is an empty cell or NaN)", source)
    factor = unit_factor(column.unit, COLUMN_KINDS[name], field, source, column.channel)
    values = column.values * factor if factor != 1.0 else column.values
    if column.unit is not None and explicit is not None:
        explicit.add(name)
    big = np.nonzero(np.isfinite(values) & (np.abs(values) > MAX_MAGNITUDE))[0]
    if len(big):
        i = int(big[0])
        raise InputError(f"{field}[{i}]", float(values[i]), f"is beyond ±{MAX_MAGNITUDE:g} (SI): not a measured "
                         "value of a rig", source)
    return values


def _repair(data: dict, use: list[str], source: str, warnings: list[str], where: Callable[[int], str],
            time: str = "t") -> dict:
    """Check and repair the columns ``use`` of ``data`` on the time base ``data["t"]`` [s] (see the
    module docstring): missing values, sorting, repeated stamps, non-uniform steps, too few
    samples. ``time`` names the time base in messages (``"t"``, or :data:`TORQUE_TIME` for the
    torque's own); its warnings are appended to ``warnings``."""
    own = "" if time == "t" else f"{time}: "  # the messages of the main time base as they always were
    n0 = len(data["t"])
    if n0 < MIN_SAMPLES:
        raise InputError(time, n0, f"too few samples: at least {MIN_SAMPLES} are needed", source)

    # --- NaN: time first (a row without a time cannot be placed), then the signals
    t = data["t"]
    bad_t = ~np.isfinite(t)
    if np.any(bad_t):
        if np.count_nonzero(bad_t) > 0.01 * n0:
            i = int(np.nonzero(bad_t)[0][0])
            raise InputError(f"{time}[{i}]", float("nan"), f"{np.count_nonzero(bad_t)} missing time values; "
                                                           "at most 1 % of the rows can be dropped", source)
        warnings.append(f"{time}: {np.count_nonzero(bad_t)} rows without a time value dropped")
        data = {c: v[~bad_t] for c, v in data.items()}
    # leading / trailing NaN in any used column: cut
    finite_all = np.all([np.isfinite(v) for v in data.values()], axis=0)
    first = int(np.argmax(finite_all)) if np.any(finite_all) else len(finite_all)
    last = len(finite_all) - int(np.argmax(finite_all[::-1])) if np.any(finite_all) else 0
    if last - first < MIN_SAMPLES:
        raise InputError(time, source, f"fewer than {MIN_SAMPLES} complete rows", source)
    if first > 0 or last < len(finite_all):
        warnings.append(f"{own}{first} leading and {len(finite_all) - last} trailing incomplete rows cut off")
        data = {c: v[first:last] for c, v in data.items()}
    for c in use[1:]:
        data[c] = _fill_gaps(c, data[c], source, warnings, where)

    # --- time base: sorted, unique, uniform
    t = data["t"]
    dt = np.diff(t)
    if np.any(dt < 0):
        order = np.argsort(t, kind="stable")
        data = {c: v[order] for c, v in data.items()}
        warnings.append(f"{time}: time was not increasing ({int(np.count_nonzero(dt < 0))} steps back); "
                        "rows sorted by time")
        t = data["t"]
        dt = np.diff(t)
    if np.any(dt == 0):
        keep = np.concatenate([[True], dt > 0])
        warnings.append(f"{time}: {int(np.count_nonzero(~keep))} repeated time stamps; the first sample of each kept")
        data = {c: v[keep] for c, v in data.items()}
        t = data["t"]
        dt = np.diff(t)
    if len(t) < MIN_SAMPLES:
        raise InputError(time, len(t), f"too few distinct samples: at least {MIN_SAMPLES} are needed", source)
    step = float(np.median(dt))
    if np.max(dt) > 5 * step:
        i = int(np.argmax(dt))
        raise InputError(f"{time}[{i + 1}]", float(t[i + 1]),
                         f"gap of {dt[i]:.6g} s in the time base ({dt[i] / step:.1f} sample periods); "
                         "at most 5 sample periods can be resampled", source)
    if np.max(np.abs(dt - step)) > 0.01 * step:
        n = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
        grid = t[0] + step * np.arange(n)
        data = {c: (grid if c == "t" else np.interp(grid, t, v)) for c, v in data.items()}
        warnings.append(f"{time}: non-uniform time steps ({np.min(dt):.6g} to {np.max(dt):.6g} s); "
                        f"resampled by linear interpolation onto a uniform grid of {step:.6g} s")
    return data


def parse_channel_options(items: Iterable[str] | None) -> dict[str, str]:
    """``["omega=ArmVelocity", "torque=Torque"]`` (the ``--channel`` options) -> ``{"omega":
    "ArmVelocity", "torque": "Torque"}``; refuses an item without ``=``, a name that is not one of
    :data:`KNOWN` (listing them) and a name given twice."""
    pairs: dict[str, str] = {}
    for item in items or ():
        key, sep, name = str(item).partition("=")
        key = key.strip().lower()
        if not sep or not key or not name.strip():
            raise InputError("--channel", item, f"expected NAME=CHANNEL with NAME one of {', '.join(KNOWN)}, "
                                                "e.g. omega=ArmVelocity")
        if key in pairs:
            raise InputError("--channel", item, f"{key} is mapped twice")
        pairs[key] = name.strip()
    return check_mapping(pairs, KNOWN)


def _remove_velocity_offset(omega: np.ndarray, warnings: list[str]) -> np.ndarray:
    """Remove a constant velocity offset when the final tenth of the record is at rest
    (:func:`designcalc.signals.measurement.rest_offset`)."""
    found = rest_offset(omega)
    if found is not None and found[0] != 0.0:
        warnings.append(f"omega: offset of {found[0]:.4g} rad/s in the quiet final tenth removed before "
                        "integrating theta")
        return omega - found[0]
    return omega


def _swing(y: np.ndarray) -> float:
    return float(np.max(y) - np.min(y))


def _check_degrees(data: dict, t: np.ndarray, source: str, warnings: list[str], explicit=frozenset()) -> None:
    """Convert columns that look like degrees (see the module docstring); in place. A column in
    ``explicit`` had its unit in the file: it is never converted here (and serves as the reference
    for the consistency test)."""
    factor = math.pi / 180.0
    theta_deg = "theta" in data and _swing(data["theta"]) > QUARTER_TURN
    omega_deg = "omega" in data and _swing(cumulative_trapezoid(data["omega"], t)) > QUARTER_TURN
    if "theta" in data and "omega" in data and not (theta_deg and omega_deg):
        # consistency: rms(dθ/dt) / rms(ω) ≈ 1 when both are in radians
        d = np.gradient(data["theta"], t)
        ratio = float(np.sqrt(np.mean(d ** 2)) / max(np.sqrt(np.mean(data["omega"] ** 2)), 1e-300))
        if 20.0 < ratio < 200.0:
            theta_deg = True
        elif 1 / 200.0 < ratio < 1 / 20.0:
            omega_deg = True
    theta_deg = theta_deg and "theta" not in explicit
    omega_deg = omega_deg and "omega" not in explicit
    alpha_deg = False
    if "alpha" in data and "omega" in data and "alpha" not in explicit:
        d = np.gradient(data["omega"] * (factor if omega_deg else 1.0), t)
        ratio = float(np.sqrt(np.mean(data["alpha"] ** 2)) / max(np.sqrt(np.mean(d ** 2)), 1e-300))
        alpha_deg = 20.0 < ratio < 200.0
    for name, flag, unit in (("theta", theta_deg, "deg"), ("omega", omega_deg, "deg/s"),
                             ("alpha", alpha_deg, "deg/s^2")):
        if flag:
            data[name] = data[name] * factor
            if name in ("theta", "omega") and _swing(
                    data[name] if name == "theta" else cumulative_trapezoid(data[name], t)) > QUARTER_TURN:
                raise InputError(name, source, "the angle swing exceeds a quarter turn even when read in "
                                               "degrees; give the column in radians", source)
            warnings.append(f"{name}: values look like {unit} (swing or consistency with the other "
                            f"columns); converted to SI by pi/180")

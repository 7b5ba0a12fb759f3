"""The acquisition metadata of measured records: a ``[measurement]`` table, in the case file or in a
record's sidecar ``RUN.meta.toml``, parsed into a :class:`designcalc.signals.acquisition.Acquisition`.

The table (the contract is in ``docs/case-format.md``, "Measurement chain"):

.. code-block:: toml

    [measurement.omega]            # one table per channel: theta, omega, alpha, torque, u_dot
    filter = "butterworth"         # "none" (default) | "butterworth" | "fir"
    order = 4                      # butterworth order 1..8
    cutoff = "500 Hz"              # butterworth -3 dB frequency (a unit in Hz is required)
    taps = [0.1, 0.2, 0.4, 0.2, 0.1]   # fir: coefficients at the channel's sample rate
    delay = "0 ms"                 # pure delay (default 0)
    noise = "0.02 rad/s"           # sensor white-noise std before the filter (unit of the channel)
    resolution = "0.0001 rad"      # quantisation step (unit of the channel)
    gain = 1.0                     # reading = gain x true (default 1)
    gain_uncertainty = 0.01        # relative standard uncertainty of the gain (default 0)
    [measurement.vibrometer]       # geometry of a raw u_dot channel (Krak 2016, Eqs. 11-12)
    laser_radius = "0.45 m"
    initial_arm_angle = "12 deg"
    final_arm_angle = "10 deg"
    final_angle = "3.1 deg"        # optional

The sidecar of a record ``DIR/RUN.csv`` (any suffix) is ``DIR/RUN.meta.toml`` (:func:`sidecar_path`)
holding the same ``[measurement]`` table; its channel tables and geometry take precedence over the
case's (:meth:`Acquisition.merged`). Every bad key or value is an :class:`InputError` naming the
field (``measurement.omega.cutoff``), the value, what is allowed and the file.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Mapping

from ..errors import InputError
from ..signals.acquisition import CHANNELS, FILTERS, MAX_ORDER, Acquisition, ChannelChain, VibrometerSetup
from .measured import COLUMN_KINDS
from .units import _parse_string, parse_quantity

TABLE = "measurement"
SIDECAR_SUFFIX = ".meta.toml"
#: keys of a channel table; the filter keys each filter kind takes
CHANNEL_KEYS = ("filter", "order", "cutoff", "taps", "delay", "noise", "resolution", "gain", "gain_uncertainty")
FILTER_KEYS = {"none": (), "butterworth": ("order", "cutoff"), "fir": ("taps",)}
VIBROMETER = "vibrometer"
VIBROMETER_KEYS = {"laser_radius": "length", "initial_arm_angle": "angle", "final_arm_angle": "angle",
                   "final_angle": "angle"}
VIBROMETER_REQUIRED = ("laser_radius", "initial_arm_angle", "final_arm_angle")


def sidecar_path(record: str | Path) -> Path:
    """The sidecar of a record: ``DIR/RUN.csv`` (or ``.mf4``, ``.tdms``, any suffix) ->
    ``DIR/RUN.meta.toml``; a name without a suffix gets ``.meta.toml`` appended."""
    p = Path(record)
    return p.with_name(p.stem + SIDECAR_SUFFIX) if p.suffix else p.with_name(p.name + SIDECAR_SUFFIX)


def _cutoff(value: Any, field: str) -> float:
    """A cutoff frequency [Hz]: a string with a unit in hertz (Hz, kHz); a bare number, a speed
    (rpm, rad/s) or an angle (pint's dimensionless rad) is refused."""
    allowed = "a cutoff frequency with its unit in Hz, e.g. '500 Hz' or '2 kHz' (a bare number, rad/s or rpm is refused)"
    if isinstance(value, bool) or not isinstance(value, str):
        raise InputError(field, value, allowed)
    try:
        q = _parse_string(value.strip())
    except Exception:  # pint raises many exception types for bad syntax
        raise InputError(field, value, allowed) from None
    items = list(q.unit_items()) if hasattr(q, "unit_items") else []
    # exactly one unit, a hertz (pint would read "5 rad" as dimensionless and "300 rpm" as 5 Hz)
    if len(items) != 1 or not items[0][0].endswith("hertz") or items[0][1] != 1:
        raise InputError(field, value, allowed)
    hz = parse_quantity(value, "frequency", field)  # finiteness, size
    if not hz > 0:
        raise InputError(field, value, "a cutoff frequency > 0 Hz")
    return hz


def _taps(value: Any, field: str) -> tuple[float, ...]:
    allowed = "a list of numbers, the FIR coefficients at the channel's sample rate, e.g. [0.25, 0.5, 0.25]"
    if not isinstance(value, list) or not value:
        raise InputError(field, value, allowed)
    out = []
    for i, x in enumerate(value):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(float(x)):
            raise InputError(f"{field}[{i}]", x, allowed)
        out.append(float(x))
    return tuple(out)


def _channel(name: str, table: Any, prefix: str) -> ChannelChain:
    where = f"{prefix}.{name}"
    if not isinstance(table, dict):
        raise InputError(where, table, f"must be a table of the channel's chain (keys {', '.join(CHANNEL_KEYS)})")
    for key in table:
        if key not in CHANNEL_KEYS:
            raise InputError(f"{where}.{key}", table[key], f"unknown key; allowed keys here: {', '.join(CHANNEL_KEYS)}")
    kind = table.get("filter", "none")
    if not isinstance(kind, str) or kind.strip().lower() not in FILTERS:
        raise InputError(f"{where}.filter", kind, f"must be one of {', '.join(FILTERS)}")
    kind = kind.strip().lower()
    for other, keys in FILTER_KEYS.items():
        for key in keys:
            if key in table and key not in FILTER_KEYS[kind]:
                mine = ", ".join(FILTER_KEYS[kind]) or "none"
                raise InputError(f"{where}.{key}", table[key], f"belongs to a {other} filter, not to filter = "
                                 f"'{kind}' (its filter keys: {mine})")
    for key in FILTER_KEYS[kind]:
        if key not in table:
            raise InputError(f"{where}.{key}", None, f"is required for filter = '{kind}'")
    unit_kind = COLUMN_KINDS[name]
    values: dict[str, Any] = {"filter": kind, "where": where}
    if kind == "butterworth":
        order = table["order"]
        if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= MAX_ORDER:
            raise InputError(f"{where}.order", order, f"a butterworth filter needs an integer order 1..{MAX_ORDER}")
        values["order"] = order
        values["cutoff"] = _cutoff(table["cutoff"], f"{where}.cutoff")
    if kind == "fir":
        values["taps"] = _taps(table["taps"], f"{where}.taps")
    if "delay" in table:
        values["delay"] = parse_quantity(table["delay"], "time", f"{where}.delay")
    for key in ("noise", "resolution"):
        if key in table:
            values[key] = parse_quantity(table[key], unit_kind, f"{where}.{key}")
    for key in ("gain", "gain_uncertainty"):
        if key in table:
            values[key] = parse_quantity(table[key], "dimensionless", f"{where}.{key}")
    try:
        return ChannelChain(**values)
    except InputError as exc:  # show the value as given
        key = exc.field.rsplit(".", 1)[-1]
        raise InputError(exc.field, table.get(key, exc.value), exc.allowed) from None


def _vibrometer(table: Any, prefix: str) -> VibrometerSetup:
    where = f"{prefix}.{VIBROMETER}"
    keys = ", ".join(VIBROMETER_KEYS)
    if not isinstance(table, dict):
        raise InputError(where, table, f"must be a table with the keys {keys}")
    for key in table:
        if key not in VIBROMETER_KEYS:
            raise InputError(f"{where}.{key}", table[key], f"unknown key; allowed keys here: {keys}")
    for key in VIBROMETER_REQUIRED:
        if key not in table:
            raise InputError(f"{where}.{key}", None, "is required in a vibrometer geometry")
    values = {key: parse_quantity(table[key], kind, f"{where}.{key}")
              for key, kind in VIBROMETER_KEYS.items() if key in table}
    try:
        return VibrometerSetup(**values, where=where)
    except InputError as exc:
        key = exc.field.rsplit(".", 1)[-1]
        raise InputError(exc.field, table.get(key, exc.value), exc.allowed) from None


def parse_measurement(table: Any, source: str | None = None, label: str | None = None) -> Acquisition:
    """Parse a ``[measurement]`` table (a dict from TOML) into an :class:`Acquisition`.

    Parameters
    ----------
    table : dict
        The table: one sub-table per channel (:data:`CHANNELS`) and optionally ``vibrometer``.
    source : str, optional
        The file it came from (named in errors).
    label : str, optional
        How :attr:`Acquisition.sources` names it (default: ``source``).

    Raises
    ------
    InputError
        Naming the field (``measurement.omega.cutoff``), the value, what is allowed and the file.
    """
    try:
        if not isinstance(table, dict):
            raise InputError(TABLE, table, f"must be a table with one sub-table per channel "
                                           f"({', '.join(CHANNELS)}) and optionally {VIBROMETER}")
        channels: dict[str, ChannelChain] = {}
        vibrometer = None
        for name, sub in table.items():
            if name == VIBROMETER:
                vibrometer = _vibrometer(sub, TABLE)
            elif name in CHANNELS:
                channels[name] = _channel(name, sub, TABLE)
            else:
                raise InputError(f"{TABLE}.{name}", sub if not isinstance(sub, dict) else name,
                                 f"unknown channel; allowed here: {', '.join(CHANNELS)}, {VIBROMETER}")
    except InputError as exc:
        raise (exc.with_source(source) if source else exc) from None
    return Acquisition(channels=channels, vibrometer=vibrometer, sources=(label or source or TABLE,))


def read_sidecar(record: str | Path) -> Acquisition | None:
    """The acquisition of the sidecar ``RUN.meta.toml`` of a record (:func:`sidecar_path`), or None
    when there is none. The file holds a ``[measurement]`` table and nothing else."""
    path = sidecar_path(record)
    if not path.is_file():
        return None
    source = str(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise InputError("(file)", source, f"cannot be read ({exc.strerror})", source) from None
    except UnicodeDecodeError:
        raise InputError("(file)", source, "must be UTF-8 text", source) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("(file)", source, f"is not valid TOML: {exc}", source) from None
    except RecursionError:
        raise InputError("(file)", source, "values are nested too deeply", source) from None
    for key in doc:
        if key != TABLE:
            raise InputError(key, doc[key] if not isinstance(doc[key], dict) else key,
                             f"unknown table; a record's sidecar holds only a [{TABLE}] table", source)
    return parse_measurement(doc.get(TABLE, {}), source, path.name)


def case_acquisition(case_table: Any, source: str | None = None) -> Acquisition | None:
    """The case's ``[measurement]`` table parsed (a dict, an :class:`Acquisition` already parsed,
    or None)."""
    if case_table is None or isinstance(case_table, Acquisition):
        return case_table
    name = Path(source).name if source else "case"
    return parse_measurement(case_table, source, f"{name} [{TABLE}]")


def record_acquisition(record: str | Path, case_table: Any = None,
                       case_source: str | None = None,
                       embedded: Acquisition | None = None) -> tuple[Acquisition | None, Acquisition | None]:
    """(merged acquisition, the sidecar's alone) of a record: the case's ``[measurement]`` table
    (defaults for every record), then the file's own channel metadata ``embedded``
    (:func:`embedded_acquisition`), then the record's sidecar, each taking precedence over the
    ones before per channel table (the geometry: the sidecar's over the case's). The merged one is
    None when none gives anything."""
    base = case_acquisition(case_table, case_source)
    if embedded is not None and not embedded.empty:
        base = embedded if base is None else base.merged(embedded)
    side = read_sidecar(record)
    if side is None:
        acq = base
    elif base is None:
        acq = side
    else:
        acq = base.merged(side)
    if acq is not None and acq.empty:
        acq = None
    return acq, side


def _stored(key: str, value: Any) -> Any:
    """A metadata value as the file stores it (a TDMS property: str, int, float, numpy scalar; an
    MDF 4 common property: str) in the type of the TOML table: ``order`` an integer, ``taps`` a
    list of numbers (a TDMS property holds no list: "[0.25, 0.5, 0.25]" or "0.25, 0.5, 0.25"),
    ``gain`` and ``gain_uncertainty`` numbers; quantities stay strings with their unit. A value
    that does not convert is passed on as it is, for the table's own refusal."""
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        try:
            value = value.item() if getattr(value, "ndim", 0) == 0 else value.tolist()
        except (ValueError, AttributeError):
            pass
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    text = value.strip() if isinstance(value, str) else None
    if key == "order" and text is not None and text.lstrip("+-").isdigit():
        return int(text)
    if key == "order" and isinstance(value, float) and value.is_integer():
        return int(value)
    if key == "taps" and text is not None:
        parts = [x for x in text.strip("[]").replace(",", " ").split() if x]
        try:
            return [float(x) for x in parts]
        except ValueError:
            return value
    if key in ("gain", "gain_uncertainty") and text is not None:
        try:
            return float(text)
        except ValueError:
            return value
    return value


def embedded_acquisition(record) -> Acquisition | None:
    """The acquisition metadata a record file carries in its channels (an MDF 4 channel comment's
    common properties, TDMS channel properties, named ``measurement.KEY`` with the keys of a
    channel table: :func:`designcalc.files.records.channel_metadata`), for every recognised channel
    of :data:`CHANNELS` read from the file; None when none carries any. Refused like a
    ``[measurement]`` table, naming ``measurement.CHANNEL.KEY`` and the file."""
    table = {}
    for name, column in record.columns.items():
        props = getattr(column, "properties", None)
        if props and name in CHANNELS:
            table[name] = {k: _stored(k, v) for k, v in props.items()}
    if not table:
        return None
    return parse_measurement(table, record.source, f"{Path(record.source).name} channel metadata")


def read_acquisition(record_path: str | Path, case_table: Any = None,
                     case_source: str | None = None) -> Acquisition | None:
    """The acquisition of a record: the case's ``[measurement]`` table merged with the record's
    sidecar ``RUN.meta.toml`` (:func:`record_acquisition`); None without any metadata."""
    return record_acquisition(record_path, case_table, case_source)[0]


def check_rates(acquisition: Acquisition | None, sample_period: float, torque_period: float | None,
                record: str, origins: Mapping[str, str] | None = None) -> None:
    """Refuse a butterworth cutoff at or above the Nyquist frequency of its channel in ``record``
    (the torque against its own sample period ``torque_period``; a torque chain of a record without
    a torque is not checked). ``origins``: channel -> the file its chain came from (named as the
    source of the error; default: the record)."""
    if acquisition is None:
        return
    for name, chain in acquisition.channels.items():
        period = torque_period if name == "torque" else sample_period
        if period is None or not period > 0:
            continue
        source = (origins or {}).get(name, record)
        try:
            chain.check_rate(period, source)
        except InputError as exc:
            raise InputError(exc.field, exc.value, f"{exc.allowed} in {Path(record).name}", source) from None


def _ordinal(n: int) -> str:
    return f"{n}{'th' if 10 <= n % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th')}"


def describe_chain(chain: ChannelChain) -> str:
    """A short description of a channel's chain: ``butterworth 4th order 500 Hz, delay 1 ms``."""
    if chain.filter == "butterworth":
        parts = [f"butterworth {_ordinal(int(chain.order))} order {chain.cutoff:.4g} Hz"]
    elif chain.filter == "fir":
        parts = [f"fir {len(chain.taps)} taps"]
    else:
        parts = ["no filter"]
    if chain.delay > 0:
        parts.append(f"delay {1e3 * chain.delay:.4g} ms")
    if chain.gain != 1.0:
        parts.append(f"gain {chain.gain:.6g}")
    return " ".join(parts[:1]) + "".join(f", {p}" for p in parts[1:])


def describe(acquisition: Acquisition) -> str:
    """``omega butterworth 4th order 500 Hz; torque fir 5 taps; vibrometer geometry``."""
    items = [f"{name} {describe_chain(acquisition.channels[name])}" for name in CHANNELS
             if name in acquisition.channels]
    if acquisition.vibrometer is not None:
        items.append("vibrometer geometry")
    return "; ".join(items)


__all__ = ["parse_measurement", "sidecar_path", "read_sidecar", "read_acquisition", "record_acquisition",
           "embedded_acquisition",
           "case_acquisition", "check_rates", "describe", "describe_chain", "TABLE", "SIDECAR_SUFFIX"]

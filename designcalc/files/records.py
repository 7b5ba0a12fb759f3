"""Measured records as test rigs write them: CSV, ASAM MDF and NI TDMS files read into one structure.

:func:`read_record` reads a file by its extension (any other name by its first bytes):

* ``.csv``, ``.txt``: CSV with a header row (pandas); also any name that does not start like an
  MDF or a TDMS file;
* ``.mf4``, ``.mdf``: ASAM MDF 4 (or 3) via ``asammdf`` (the optional extra ``designcalc[records]``);
* ``.tdms``: NI TDMS via ``npTDMS`` (the optional extra ``designcalc[records]``);

and returns a :class:`Record`: per recognised name (``omega``, ``torque``, ...) the channel's
values **as stored** and its unit string (None when the file gives none), on one time base with
its unit. Nothing is converted to SI here (:func:`unit_factor` gives the factors) and, beyond
putting the channels on one time base, nothing is checked or repaired:
:func:`designcalc.files.measured.read_measured` does that on the record, one code path whatever the
format.

Where the names, the units and the time come from:

* **CSV**: the header row; a column's unit follows its name in brackets, ``omega [deg/s]``, or in
  parentheses, ``omega (deg/s)`` (a parenthesised suffix counts as a unit only when it reads as one,
  so ``omega (filtered)`` stays a name). The time is the column ``t``.
* **MDF**: the channel names; the unit of each channel from its metadata (``MDF.get_channel_unit``:
  the unit of its conversion, else of the channel, as in ``Signal.unit``); the time of a channel is
  the master channel of its channel group (the timestamps) with the master's unit (s when empty);
  a master that is an angle, a distance or an index is refused.
* **TDMS**: the channel names; the unit from the channel property ``unit_string``, else
  ``NI_UnitDescription``; the time of a channel is a channel ``t`` of the same group, else the
  waveform properties: t_i = ``wf_start_offset`` + i ``wf_increment`` (unit ``wf_xunit_string``,
  s when absent).

Names are matched case-insensitively, surrounding blanks ignored. ``channels`` maps a recognised
name to a channel of any name (``{"omega": "ArmVelocity"}``; ``GROUP/NAME`` picks a channel whose
name occurs in several groups, the group being the TDMS group name or the MDF group index); a
mapped channel is not matched by name for anything else. An alias (``excitation`` for ``torque``)
is used when the name itself is absent; both present is ambiguous and refused unless mapped.

Several time bases (MDF channel groups, TDMS waveforms of different rates): the channels are
resampled by linear interpolation onto the time base of the *reference* channel (the first of
``reference`` present: the angular velocity for a measured run), each with a note; a sample of the
reference time outside a channel's own time span is missing (NaN), which the reader of the
measured record cuts off with a warning. Time bases that are equal (to 1e-6 of a step) are shared
without interpolation.
"""

from __future__ import annotations

import gc
import logging
import math
import re
import sys
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from ..errors import InputError
from .units import KINDS, is_unit, parse_quantity

#: extension (lower case) -> format
FORMATS = {".csv": "CSV", ".txt": "CSV", ".mf4": "MDF", ".mdf": "MDF", ".tdms": "TDMS"}
#: format -> (the library that reads it, its import name)
LIBRARIES = {"MDF": ("asammdf", "asammdf"), "TDMS": ("nptdms", "nptdms")}
#: the first bytes of a file of each binary format
MAGIC = {"MDF": b"MDF     ", "TDMS": b"TDSm"}
#: at most this many channel names are listed in a refusal
LISTED = 40
#: examples of units per kind, for refusals
EXAMPLES = {"time": "s or ms", "angle": "rad or deg", "angular_velocity": "rad/s, deg/s or rpm",
            "angular_acceleration": "rad/s^2 or deg/s^2", "torque": "N*m or kN*m", "velocity": "m/s or mm/s"}


@dataclass(frozen=True)
class Column:
    """One channel of a record, as stored in the file.

    Parameters
    ----------
    channel : str
        The channel's name in the file (CSV: the header without its unit).
    values : numpy.ndarray
        The samples as float64 [in ``unit``; on the record's time base].
    unit : str or None
        The unit string of the header or the metadata; None when the file gives none.
    garbled : (int, str) or None
        CSV: the first cell that is neither a number nor a missing-value mark (its index, its text).
    """

    channel: str
    values: np.ndarray
    unit: str | None
    garbled: tuple[int, str] | None = None


@dataclass(frozen=True)
class Record:
    """A measured record as read (see the module docstring).

    Parameters
    ----------
    source : str
        The file.
    format : str
        ``"CSV"``, ``"MDF"`` or ``"TDMS"``.
    time : Column or None
        The time base of every column [in ``time.unit``]; None when no recognised channel was
        found in a binary file.
    columns : dict
        Recognised name -> :class:`Column` of the channels found, on ``time``.
    channels : tuple of str
        The names of every channel of the file (for messages).
    notes : tuple of str
        What reading did to the data (resampling onto the reference time base).
    """

    source: str
    format: str
    time: Column | None
    columns: dict[str, Column]
    channels: tuple[str, ...]
    notes: tuple[str, ...] = ()

    def where(self, index: int) -> str:
        """Where sample ``index`` is in the file, for messages (a CSV row counts the header)."""
        return f"row {index + 2} of the file" if self.format == "CSV" else f"sample {index}"


def unit_factor(unit: str | None, kind: str, field: str, source: str, channel: str | None = None) -> float:
    """The factor [SI per unit] that converts a column in ``unit`` to SI (1 without a unit).

    Parameters
    ----------
    unit : str or None
        The column's unit string (``"deg/s"``, ``"ms"``, ``"kN*m"``); None or blank: SI.
    kind : str
        The column's kind, a key of :data:`designcalc.files.units.KINDS` (``"angular_velocity"``).
    field : str
        The recognised column name for messages (``"omega"``).
    source : str
        The file, for messages.
    channel : str, optional
        The channel's name in the file when it differs from ``field``.

    Raises
    ------
    InputError
        A unit that does not read as ``kind`` (the project's unit rules: an angle needs an angle
        unit, a torque per degree, ``Hz`` or ``1/min`` for a speed are refused), naming the file,
        the column, the unit and the expected SI unit.
    """
    if unit is None or not unit.strip():
        return 1.0
    si = KINDS[kind][0]
    noun = KINDS[kind][1].split(":")[0]
    where = f"channel '{channel}': " if channel and channel.strip().lower() != field else ""
    try:
        factor = parse_quantity(f"1 {unit.strip()}", kind, field)
    except InputError as exc:
        why = exc.allowed.split("; expected")[0].replace(" given as a string", "")
        raise InputError(field, unit, f"{where}the column's unit is not {noun}: {why}; expected {si} or a unit "
                                      f"that converts to it (e.g. {EXAMPLES.get(kind, si)})", source) from None
    if not (math.isfinite(factor) and factor > 0):
        raise InputError(field, unit, f"{where}the column's unit converts to {factor!r} {si}; expected a positive "
                                      f"multiple of {si}", source)
    return factor


def record_format(path: str | Path) -> str:
    """The format of ``path``: by its extension (:data:`FORMATS`), else by its first bytes (MDF,
    TDMS), else CSV."""
    p = Path(path)
    fmt = FORMATS.get(p.suffix.lower())
    if fmt is not None:
        return fmt
    try:
        with open(p, "rb") as fh:
            head = fh.read(8)
    except OSError:
        return "CSV"  # the CSV reader reports the problem
    return next((f for f, magic in MAGIC.items() if head.startswith(magic)), "CSV")


def _norm(text: str) -> str:
    return str(text).strip().lower()


_BRACKET = re.compile(r"^(?P<name>.*?)\s*\[(?P<unit>[^\[\]]*)\]$")
_PAREN = re.compile(r"^(?P<name>.*?)\s*\((?P<unit>[^()]*)\)$")


def split_header(text: str) -> tuple[str, str | None]:
    """(name, unit or None) of a CSV header cell: ``"omega [deg/s]"`` -> ``("omega", "deg/s")``,
    ``"t (ms)"`` -> ``("t", "ms")``, ``"omega (filtered)"`` -> ``("omega (filtered)", None)``."""
    text = str(text).strip()
    m = _BRACKET.match(text)
    if m and m["name"].strip():
        return m["name"].strip(), (m["unit"].strip() or None)
    m = _PAREN.match(text)
    if m and m["name"].strip() and m["unit"].strip() and is_unit(m["unit"]):
        return m["name"].strip(), m["unit"].strip()
    return text, None


@dataclass
class _Channel:
    """A channel of an open file: its name, unit, group and how to load it."""

    name: str
    unit: str | None
    group: object  # CSV: None; MDF: the group index; TDMS: the group name
    keys: tuple[str, ...]  # normalised texts that name it (name, full header, GROUP/NAME)
    load: Callable[[], tuple[np.ndarray, tuple[int, str] | None]]
    master: bool = False  # MDF: the master (time) channel of its group
    waveform: tuple[float, float, str | None] | None = None  # TDMS: (wf_start_offset, wf_increment, x unit)
    label: str = ""
    _data: tuple | None = None

    def __post_init__(self):
        self.label = self.label or self.name

    def data(self) -> tuple[np.ndarray, tuple[int, str] | None]:
        """(samples as stored, first garbled cell or None), loaded once."""
        if self._data is None:
            self._data = self.load()
        return self._data


def _labelled(channels: list[_Channel]) -> list[_Channel]:
    """Label a name that occurs in several groups as GROUP/NAME."""
    count: dict[str, int] = {}
    for c in channels:
        count[_norm(c.name)] = count.get(_norm(c.name), 0) + 1
    for c in channels:
        if c.group is not None:
            qualified = f"{c.group}/{c.name}"
            c.keys = tuple(dict.fromkeys((*c.keys, _norm(qualified))))
            if count[_norm(c.name)] > 1:
                c.label = qualified
    return channels


def _library(fmt: str, path: Path, source: str):
    package, module = LIBRARIES[fmt]
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError("--measured", source, f"reading {path.name} needs {package}: "
                                               "pip install 'designcalc[records]'") from None


def _text(exc: Exception) -> str:
    """An exception of a format library as one short line."""
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    return text if len(text) <= 200 else text[:197] + "..."


@contextmanager
def _quiet_destructors():
    """Silence the errors that destructors raise meanwhile (a library's half-built object)."""
    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    try:
        yield
    finally:
        sys.unraisablehook = hook


@contextmanager
def _library_log(package: str | None):
    """Collect what a format library logs (it would print it on stderr) instead of printing it;
    yields the list of messages (one line each, without repeats)."""
    messages: list[str] = []
    if package is None:
        yield messages
        return

    class Collect(logging.Handler):
        def emit(self, record):
            text = " ".join(record.getMessage().split())
            if text and text not in messages:
                messages.append(text)

    collect = Collect(logging.WARNING)
    names = [package] + [n for n in list(logging.root.manager.loggerDict) if n.startswith(package + ".")]
    saved = [(lg, lg.handlers[:], lg.propagate) for lg in map(logging.getLogger, names)]
    for lg, _, _ in saved:
        lg.handlers, lg.propagate = [collect], False
    try:
        yield messages
    finally:
        for lg, handlers, propagate in saved:
            lg.handlers, lg.propagate = handlers, propagate


def _check_magic(fmt: str, path: Path, source: str) -> None:
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(MAGIC[fmt]))
    except FileNotFoundError:
        raise InputError("--measured", source, "file not found") from None
    except OSError as exc:
        raise InputError("--measured", source, f"cannot be read ({exc})") from None
    if head != MAGIC[fmt]:
        raise InputError("--measured", source, f"is not a valid {fmt} file (it does not start with "
                                               f"'{MAGIC[fmt].decode().strip()}')")


class _CsvSource:
    """A CSV file with a header row: one table, one time base (the column ``t``)."""

    format = "CSV"

    def __init__(self, path: Path, source: str, library=None):
        import pandas as pd

        try:
            frame = pd.read_csv(path, skipinitialspace=True)
        except FileNotFoundError:
            raise InputError("--measured", source, "file not found") from None
        except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
            raise InputError("--measured", source, f"cannot be read as CSV ({exc})") from None
        header = _csv_header(path, len(frame.columns)) or [str(c) for c in frame.columns]
        self.channels = []
        for i, text in enumerate(header):
            name, unit = split_header(text)
            self.channels.append(_Channel(name=name, unit=unit, group=None, keys=(_norm(name), _norm(text)),
                                          load=lambda i=i: _csv_column(frame.iloc[:, i]), label=str(text).strip()))

    def time_for(self, channel: _Channel | None, mapped: _Channel | None, claimed: set[int], source: str):
        t = mapped or _only(self.channels, "t", claimed, source)
        if t is None:
            raise InputError("t", [c.label for c in self.channels], "a time column 't' [s] is required", source)
        return id(t), t

    def close(self) -> None:
        pass


def _csv_header(path: Path, n: int) -> list[str] | None:
    """The header row as written (pandas renames a repeated name, ``omega.1``); None when it cannot
    be read or does not match pandas' columns."""
    import csv

    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            row = next(csv.reader(fh, skipinitialspace=True), None)
    except (OSError, UnicodeDecodeError, csv.Error):
        return None
    return row if row is not None and len(row) == n else None


def _csv_column(series) -> tuple[np.ndarray, tuple[int, str] | None]:
    import pandas as pd

    values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
    garbled = np.nonzero(np.isnan(values) & series.notna().to_numpy())[0]
    first = (int(garbled[0]), str(series.iloc[int(garbled[0])])) if len(garbled) else None
    return values, first


class _MdfSource:
    """An ASAM MDF file (asammdf): channel groups, each with its master channel (the timestamps)."""

    format = "MDF"

    def __init__(self, path: Path, source: str, asammdf):
        failure = None
        with _quiet_destructors():  # asammdf's destructor fails on a half-built object and would print it
            try:
                self.mdf = asammdf.MDF(str(path))
            except Exception as exc:  # asammdf raises many types for a damaged file
                failure = _text(exc)
            gc.collect()
        if failure is not None:
            raise InputError("--measured", source, f"cannot be read as MDF ({failure})")
        masters = self.mdf.masters_db
        self.masters = dict(masters)
        channels = []
        for g, group in enumerate(self.mdf.groups):
            for i, ch in enumerate(group.channels):
                try:
                    unit = str(self.mdf.get_channel_unit(group=g, index=i) or "").strip()  # MDF 3 and 4 alike
                except Exception:  # a damaged conversion block: no unit to read
                    unit = ""
                channels.append(_Channel(name=str(ch.name), unit=unit or None, group=g, keys=(_norm(ch.name),),
                                         load=lambda g=g, i=i: self._samples(g, i), master=masters.get(g) == i))
        self.channels = _labelled(channels)

    def _samples(self, group: int, index: int):
        if self.masters.get(group) == index:
            return np.asarray(self.mdf.get_master(group)), None
        samples, invalid = self.mdf.get(group=group, index=index, samples_only=True)
        samples = np.asarray(samples)
        if invalid is not None and samples.dtype.kind == "f" and samples.ndim == 1:
            samples = np.where(np.asarray(invalid, dtype=bool), np.nan, samples)  # invalid samples are missing
        return samples, None

    def time_for(self, channel: _Channel, mapped: _Channel | None, claimed: set[int], source: str):
        g = channel.group
        if mapped is not None and mapped.group == g:
            return id(mapped), mapped
        if g not in self.masters:
            raise InputError(channel.name, channel.label, f"channel group {g} has no master (time) channel; "
                             "map a time channel of the group with --channel t=NAME", source)
        master = next(c for c in self.channels if c.group == g and c.master)
        ch = self.mdf.groups[g].channels[self.masters[g]]
        sync = int(getattr(ch, "sync_type", 1) or 1)
        if sync != 1:
            what = {2: "an angle", 3: "a distance", 4: "an index"}.get(sync, f"sync type {sync}")
            raise InputError(channel.name, channel.label, f"the master channel '{master.name}' of group {g} is "
                             f"{what}, not a time", source)
        return id(master), master

    def close(self) -> None:
        self.mdf.close()


class _TdmsSource:
    """An NI TDMS file (npTDMS): groups of channels; the time is a channel ``t`` of the group or the
    channel's waveform properties."""

    format = "TDMS"

    def __init__(self, path: Path, source: str, nptdms):
        self.file = None
        try:
            self.file = nptdms.TdmsFile.open(str(path))  # metadata now, data on demand
            groups = list(self.file.groups())
        except Exception as exc:  # npTDMS raises many types for a damaged file
            if self.file is not None:
                self.file.close()
            raise InputError("--measured", source, f"cannot be read as TDMS ({_text(exc)})") from None
        channels = []
        for group in groups:
            for ch in group.channels():
                props = ch.properties
                unit = next((str(props[k]).strip() for k in ("unit_string", "NI_UnitDescription")
                             if str(props.get(k, "") or "").strip()), None)
                waveform = None
                if "wf_increment" in props:
                    xunit = str(props.get("wf_xunit_string", "") or "").strip() or None
                    waveform = (_number(props.get("wf_start_offset", 0.0) or 0.0), _number(props["wf_increment"]),
                                xunit)
                channels.append(_Channel(name=str(ch.name), unit=unit, group=str(group.name), keys=(_norm(ch.name),),
                                         load=lambda ch=ch: (np.asarray(ch[:]), None), waveform=waveform))
        self.channels = _labelled(channels)

    def time_for(self, channel: _Channel, mapped: _Channel | None, claimed: set[int], source: str):
        if mapped is not None and mapped.group == channel.group:
            return id(mapped), mapped
        own = [c for c in self.channels if c.group == channel.group and c is not channel]
        t = _only(own, "t", claimed, source)
        if t is not None:
            return id(t), t
        if channel.waveform is None:
            raise InputError(channel.name, channel.label, "has no time: neither waveform properties (wf_increment, "
                             "wf_start_offset) nor a time channel 't' in its group (or --channel t=NAME)", source)
        offset, increment, xunit = channel.waveform
        if not (math.isfinite(offset) and math.isfinite(increment) and increment > 0):
            raise InputError(channel.name, (offset, increment), f"channel '{channel.label}': wf_increment must be a "
                             "time step > 0 and wf_start_offset finite", source)
        n = len(channel.data()[0])
        label = f"waveform time of {channel.label}"
        time = _Channel(name=label, unit=xunit, group=channel.group, keys=(),
                        load=lambda: (offset + increment * np.arange(n), None))
        return ("wf", offset, increment, n, xunit), time

    def close(self) -> None:
        self.file.close()


def _number(value) -> float:
    """A TDMS property as a float (NaN when it is not a number: refused where it is used)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _only(channels: list[_Channel], name: str, claimed: set[int], source: str) -> _Channel | None:
    """The one unclaimed channel called ``name`` (not a master), None if there is none."""
    hits = [c for c in channels if _norm(c.name) == name and not c.master and id(c) not in claimed]
    if len(hits) > 1:
        if hits[0].group is None:
            raise InputError(name, source, "column appears twice", source)
        raise InputError(name, [c.label for c in hits], f"channel appears {len(hits)} times; name one with "
                         f"--channel {name}=GROUP/NAME", source)
    return hits[0] if hits else None


def _listing(channels: list[_Channel]) -> str:
    names = [c.label for c in channels if not c.master]
    text = ", ".join(names[:LISTED])
    return text + (f", ... ({len(names) - LISTED} more)" if len(names) > LISTED else "") if names else "(none)"


def check_mapping(channels: Mapping[str, str] | None, allowed: Sequence[str], source: str | None = None) -> dict:
    """A channel mapping ``{recognised name: channel name}`` with normalised keys; refuses a key
    that is not one of ``allowed``, a key given twice and an empty channel name."""
    out: dict[str, str] = {}
    for key, name in (channels or {}).items():
        k = _norm(key)
        given = f"{key}={name}"
        if k not in allowed:
            raise InputError("--channel", given, f"{str(key).strip()!r} is not a recognised name; allowed: "
                                                 f"{', '.join(allowed)}", source)
        if k in out:
            raise InputError("--channel", given, f"{k} is mapped twice", source)
        if not str(name).strip():
            raise InputError("--channel", given, "names no channel; expected NAME=CHANNEL", source)
        out[k] = str(name).strip()
    return out


def read_record(path: str | Path, names: Sequence[str], *, time: str = "t",
                channels: Mapping[str, str] | None = None, aliases: Mapping[str, Sequence[str]] | None = None,
                reference: Sequence[str] = ()) -> Record:
    """Read the recognised channels of a measured file onto one time base (see the module docstring).

    Parameters
    ----------
    path : path
        CSV, MDF (``.mf4``, ``.mdf``) or TDMS (``.tdms``) file; never modified.
    names : sequence of str
        The recognised channel names other than the time (lower case).
    time : str
        The recognised name of the time channel (``"t"``).
    channels : mapping, optional
        Recognised name -> channel name in the file (``{"omega": "ArmVelocity"}``).
    aliases : mapping, optional
        Recognised name -> further names that mean it when it is absent
        (``{"torque": ("excitation",)}``).
    reference : sequence of str
        Recognised names in order of preference: the first one found gives the time base.

    Returns
    -------
    Record
        Values and units as stored, on the reference channel's time base.

    Raises
    ------
    InputError
        An unreadable file, a missing library, a mapping that names no channel of the file (listing
        those it has), a name matched twice, a channel without a time, or non-numeric samples.
    """
    source = str(path)
    p = Path(path)
    wanted = check_mapping(channels, (time, *names), source)
    fmt = record_format(p)
    library = None
    if fmt in LIBRARIES:
        _check_magic(fmt, p, source)
        library = _library(fmt, p, source)  # imported before its loggers are captured
    with _library_log(LIBRARIES[fmt][1] if library is not None else None) as messages:
        try:
            src = {"CSV": _CsvSource, "MDF": _MdfSource, "TDMS": _TdmsSource}[fmt](p, source, library)
            try:
                if not src.channels:
                    raise InputError("--measured", source, f"holds no channels (an empty or damaged {fmt} file)")
                record = _read(src, fmt, source, names, time, wanted, dict(aliases or {}), reference)
            finally:
                src.close()
        except InputError as exc:
            if not messages:
                raise
            said = "; ".join(messages)
            said = said if len(said) <= 300 else said[:297] + "..."
            raise InputError(exc.field, exc.value, f"{exc.allowed} (the {fmt} reader reported: {said})",
                             exc.source) from None
    if messages:  # e.g. a truncated file read as far as it goes
        record = replace(record, notes=record.notes + tuple(f"{fmt} reader: {m}" for m in messages))
    return record


def _read(src, fmt, source, names, time, wanted, aliases, reference) -> Record:
    listing = src.channels
    mapped: dict[str, _Channel] = {}
    for key, name in wanted.items():
        hits = [c for c in listing if _norm(name) in c.keys]
        if not hits:
            raise InputError("--channel", f"{key}={name}", f"no channel {name!r} in the file; it has: "
                                                           f"{_listing(listing)}", source)
        if len(hits) > 1:
            raise InputError("--channel", f"{key}={name}", f"names {len(hits)} channels "
                             f"({', '.join(c.label for c in hits)}); give GROUP/NAME", source)
        twice = next((k for k, c in mapped.items() if c is hits[0]), None)
        if twice is not None:
            raise InputError("--channel", f"{key}={name}", f"channel {hits[0].label!r} is already mapped to {twice}",
                             source)
        mapped[key] = hits[0]
    claimed = {id(c) for c in mapped.values()}
    selected: dict[str, _Channel] = {}
    for n in names:
        if n in mapped:
            selected[n] = mapped[n]
            continue
        own = _only(listing, n, claimed, source)
        alias = [(a, c) for a in aliases.get(n, ()) if (c := _only(listing, a, claimed, source)) is not None]
        if own is not None and alias:
            raise InputError(n, [own.label] + [c.label for _, c in alias],
                             f"both a '{n}' and an '{alias[0][0]}' column: ambiguous; name the one to use with "
                             f"--channel {n}=NAME", source)
        if own is None and len(alias) > 1:
            raise InputError(n, [c.label for _, c in alias], f"several columns may be {n}; name one with "
                             f"--channel {n}=NAME", source)
        if own is not None or alias:
            selected[n] = own if own is not None else alias[0][1]
    t_mapped = mapped.get(time)
    if t_mapped is not None and selected and all(c.group != t_mapped.group for c in selected.values()):
        raise InputError("--channel", f"{time}={wanted[time]}", f"channel '{t_mapped.label}' is in group "
                         f"{t_mapped.group}, where none of the channels read is; a channel's time comes from its "
                         "own group", source)

    if not selected:
        tcol = None
        if fmt == "CSV":  # the time column is required first, as before
            _, t = src.time_for(None, t_mapped, claimed, source)
            tcol = _column(t, time, source)
        return Record(source, fmt, tcol, {}, tuple(c.label for c in listing if not c.master))

    bases = {n: src.time_for(c, t_mapped, claimed, source) for n, c in selected.items()}
    ref = next((n for n in reference if n in selected), next(iter(selected)))
    ref_key, ref_t = bases[ref]
    ref_time = _column(ref_t, time, source)
    ref_factor = unit_factor(ref_time.unit, "time", time, source, ref_time.channel)
    notes: list[str] = []
    columns: dict[str, Column] = {}
    loaded: dict = {ref_key: ref_time}
    for n, c in selected.items():
        col = _column(c, n, source)
        key, t = bases[n]
        if key != ref_key:
            if key not in loaded:
                loaded[key] = _column(t, time, source)
            own_time = loaded[key].values * (unit_factor(loaded[key].unit, "time", time, source, t.name) / ref_factor)
            if len(col.values) != len(own_time):
                raise InputError(n, c.label, f"has {len(col.values)} samples but its time base '{t.label}' has "
                                 f"{len(own_time)}", source)
            if not _same_grid(own_time, ref_time.values):
                values = _resample(ref_time.values, own_time, col.values, n, c.label, source)
                notes.append(f"{n}: channel '{c.label}' ({len(col.values)} samples, time '{t.label}') is not on the "
                             f"time base of {ref} ('{selected[ref].label}', {len(ref_time.values)} samples); "
                             "resampled onto it by linear interpolation")
                col = Column(col.channel, values, col.unit, col.garbled)
        elif len(col.values) != len(ref_time.values):
            raise InputError(n, c.label, f"has {len(col.values)} samples but its time base '{ref_t.label}' has "
                             f"{len(ref_time.values)}", source)
        columns[n] = col
    return Record(source, fmt, ref_time, columns, tuple(c.label for c in listing if not c.master), tuple(notes))


def _column(channel: _Channel, field: str, source: str) -> Column:
    """Load a channel as float64 samples, refusing what is not a one-dimensional numeric signal."""
    try:
        raw, garbled = channel.data()
    except InputError:
        raise
    except Exception as exc:  # the format libraries raise many types for damaged data
        raise InputError(field, channel.label, f"cannot be read ({_text(exc)})", source) from None
    a = np.asarray(raw)
    if a.ndim != 1 or a.dtype.kind not in "biuf":
        raise InputError(field, channel.label, f"holds {a.dtype} samples of shape {a.shape}: not a numeric signal",
                         source)
    return Column(channel.name, a.astype(np.float64), channel.unit, garbled)


def _same_grid(a: np.ndarray, b: np.ndarray) -> bool:
    """True when two time bases [same unit] are equal to 1e-6 of their median step."""
    if len(a) != len(b):
        return False
    if np.array_equal(a, b):
        return True
    if len(a) < 2 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return False
    step = float(np.median(np.abs(np.diff(b))))
    return step > 0 and float(np.max(np.abs(a - b))) <= 1e-6 * step


def _resample(grid: np.ndarray, t: np.ndarray, y: np.ndarray, field: str, label: str, source: str) -> np.ndarray:
    """``y(t)`` linearly interpolated at ``grid`` [same time unit]; NaN outside the span of ``t``
    and next to a missing sample of ``y``."""
    ok = np.isfinite(t)
    t, y = t[ok], y[ok]
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    keep = np.concatenate([[True], np.diff(t) > 0]) if len(t) else np.zeros(0, dtype=bool)
    t, y = t[keep], y[keep]
    if len(t) < 2:
        raise InputError(field, label, "has fewer than 2 samples with a distinct time: cannot be resampled", source)
    return np.interp(grid, t, y, left=np.nan, right=np.nan)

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
  so ``omega (filtered)`` stays a name). The time is the column ``t``. A file whose header and first
  data rows are separated by ``;`` (a spreadsheet with a European locale, often with a UTF-8 BOM) is
  read with ``;`` as the separator and the decimal mark of its numbers, ``,`` (``0,00078;12,5;-3,2E-4``)
  or ``.``, with a note; a number with both marks (``1.234,5``: thousands separators are not read)
  or numbers with different decimal marks in one file are refused.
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
measured record cuts off with a warning. A channel of ``own`` (the torque for a measured run)
keeps its own time base instead (:attr:`Record.times`), never interpolated. Time bases that are
equal (to 1e-6 of a step) are shared without interpolation.

Truncated or inconsistent files are refused, never read as far as they go: a TDMS segment whose
lead-in announces more bytes than the file holds (naming the first channel with fewer samples
than its segment metadata announces), an MDF 4 block (header, data group, channel group, channel,
data block) beyond the end of the file, an MDF channel with fewer samples than its channel
group's cycle count, a channel whose length differs from its time base's, and whatever the
library reports as truncated. The libraries' own log output is collected, never printed: a
refusal quotes it, a file that reads adds it to the notes.
"""

from __future__ import annotations

import gc
import logging
import math
import re
import struct
import sys
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, replace
from dataclasses import field as dataclass_field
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
    properties : dict
        MDF and TDMS: the channel's acquisition metadata, key (without its ``measurement.``
        prefix) -> value as stored (:func:`channel_metadata`); empty for a CSV.
    """

    channel: str
    values: np.ndarray
    unit: str | None
    garbled: tuple[int, str] | None = None
    properties: Mapping[str, object] = dataclass_field(default_factory=dict)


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
        What reading did to the data (resampling onto the reference time base, the separator and
        decimal mark of a ``;``-separated CSV).
    times : dict
        Recognised name -> its own time base [in its ``unit``, as stored] for a column of ``own``
        (:func:`read_record`) that is not on ``time``: such a column is kept on its own samples,
        never interpolated.
    """

    source: str
    format: str
    time: Column | None
    columns: dict[str, Column]
    channels: tuple[str, ...]
    notes: tuple[str, ...] = ()
    times: dict[str, Column] = dataclass_field(default_factory=dict)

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
    properties: Mapping[str, object] | None = None  # MDF, TDMS: the acquisition metadata (channel_metadata)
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
        with warnings.catch_warnings(record=True) as caught:  # what the library warns() about, too
            warnings.simplefilter("always")
            yield messages
    finally:
        for lg, handlers, propagate in saved:
            lg.handlers, lg.propagate = handlers, propagate
    for w in caught:
        if f"{package}" not in Path(str(w.filename)).parts:  # not the library's: as it would have been
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            continue
        text = " ".join(str(w.message).split())
        if text and text not in messages:
            messages.append(text)


#: what a format library says about a file that ends before its metadata says it does
TRUNCATION_HINTS = ("truncat", "less data than expected", "incomplete", "not a multiple of the chunk size",
                    "exceeds the file size", "partially written")


def _truncation_said(messages: Sequence[str]) -> str | None:
    """The library's messages that report a truncated file, joined; None when none does."""
    said = [m for m in messages if any(h in m.lower() for h in TRUNCATION_HINTS)]
    return "; ".join(said) if said else None


class _Short(Exception):
    """A channel with fewer samples than the file's metadata announces (raised while loading it)."""

    def __init__(self, present: int, announced: int, where: str):
        super().__init__(present, announced, where)
        self.present, self.announced, self.where = present, announced, where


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
    """A CSV file with a header row: one table, one time base (the column ``t``).

    A file whose header and first data rows are separated by ``;`` (a spreadsheet with a European
    locale) is read with ``;`` as the separator and the decimal mark its numbers use (``0,00078``,
    ``-3,2E-4``: a decimal comma), with a note; every number of such a file must use the same
    decimal mark, and a number with both ``.`` and ``,`` (a thousands separator) is refused.
    """

    format = "CSV"

    def __init__(self, path: Path, source: str, library=None):
        import pandas as pd

        self.notes: tuple[str, ...] = ()
        sep = _csv_separator(path)
        try:
            if sep == ",":
                frame = pd.read_csv(path, skipinitialspace=True)
            else:  # every cell as text: the decimal mark is checked and converted here
                frame = pd.read_csv(path, sep=sep, skipinitialspace=True, dtype=str, encoding="utf-8-sig")
        except FileNotFoundError:
            raise InputError("--measured", source, "file not found") from None
        except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
            raise InputError("--measured", source, f"cannot be read as CSV ({exc})") from None
        header = _csv_header(path, len(frame.columns), sep) or [str(c) for c in frame.columns]
        load = _csv_column
        if sep != ",":
            decimal = _decimal_mark(frame, [split_header(h)[0] for h in header], source)

            def load(series):
                return _csv_text_column(series, decimal)
            self.notes = ("CSV: ';' field separator and decimal comma detected (a spreadsheet with a European "
                          "locale); the numbers were read with ',' as the decimal mark" if decimal == "," else
                          "CSV: ';' field separator detected; the numbers were read with '.' as the decimal mark",)
        self.channels = []
        for i, text in enumerate(header):
            name, unit = split_header(text)
            self.channels.append(_Channel(name=name, unit=unit, group=None, keys=(_norm(name), _norm(text)),
                                          load=lambda i=i: load(frame.iloc[:, i]), label=str(text).strip()))

    def time_for(self, channel: _Channel | None, mapped: _Channel | None, claimed: set[int], source: str):
        t = mapped or _only(self.channels, "t", claimed, source)
        if t is None:
            raise InputError("t", [c.label for c in self.channels], "a time column 't' [s] is required", source)
        return id(t), t

    def close(self) -> None:
        pass


#: data rows looked at to recognise a ``;``-separated CSV
SNIFFED = 5


def _csv_separator(path: Path) -> str:
    """``";"`` when the header and the first data rows of a CSV file are ``;``-separated (the same
    number of ``;`` in each, and the commas are not the separator), else ``","`` (also when the
    file cannot be read: pandas reports that)."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            lines = [line.rstrip("\r\n") for _, line in zip(range(SNIFFED + 1), fh)]
    except (OSError, UnicodeDecodeError):
        return ","
    lines = [line for line in lines if line.strip()]
    if not lines or ";" not in lines[0]:
        return ","
    head, rows = lines[0], lines[1:]
    if any(r.count(";") != head.count(";") for r in rows):
        return ","
    if head.count(",") and rows and all(r.count(",") == head.count(",") for r in rows):
        return ","  # as consistent with commas as with semicolons: the comma CSV, as always
    return ";"


#: a number with a decimal comma, with a decimal point, and anything number-like with both marks
_COMMA_NUMBER = r"[+-]?(?:\d+,\d*|,\d+)(?:[eE][+-]?\d+)?"
_POINT_NUMBER = r"[+-]?(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?"
_MARKED_NUMBER = r"[+-]?[\d.,]*\d[\d.,]*(?:[eE][+-]?\d+)?"


def _decimal_mark(frame, names: list[str], source: str) -> str:
    """The decimal mark (``","`` or ``"."``) of the numbers of a ``;``-separated CSV read as text.

    Raises
    ------
    InputError
        A number with both ``.`` and ``,`` (a thousands separator: ambiguous), or numbers with a
        decimal comma and others with a decimal point in the same file, naming the column and the
        row of the first offending cell.
    """
    first: dict[str, tuple[int, int, str]] = {}  # mark -> (row, column, text) of its first number
    for j in range(frame.shape[1]):
        text = frame.iloc[:, j].dropna().astype(str).str.strip()
        both = text.str.fullmatch(_MARKED_NUMBER) & text.str.contains(".", regex=False) \
            & text.str.contains(",", regex=False)
        if both.any():
            i = int(text.index[both.to_numpy()][0])
            cell = text[i]
            raise InputError(f"{names[j]}[{i}]", cell, f"row {i + 2} of the file: a number with both '.' and ',' "
                             "is ambiguous (a thousands separator is not read); write it with one decimal mark "
                             f"and no thousands separator, e.g. {cell.replace('.', '')}", source)
        for mark, pattern in ((",", _COMMA_NUMBER), (".", _POINT_NUMBER)):
            hit = text.str.fullmatch(pattern).to_numpy()
            if hit.any():
                i = int(text.index[hit][0])
                if mark not in first or i < first[mark][0]:
                    first[mark] = (i, j, text[i])
    if len(first) == 2:
        (i0, j0, c0), (i1, j1, c1) = sorted(first.values())
        other = "point" if "," in c0 else "comma"
        raise InputError(f"{names[j1]}[{i1}]", c1, f"row {i1 + 2} of the file: a number with a decimal {other} in a "
                         f"';'-separated file whose numbers start with the other mark ({c0!r} in column "
                         f"'{names[j0]}', row {i0 + 2}); mixed decimal marks are ambiguous: write every number "
                         "with a decimal comma or every number with a decimal point", source)
    return "," if "," in first else "."


def _csv_header(path: Path, n: int, sep: str = ",") -> list[str] | None:
    """The header row as written (pandas renames a repeated name, ``omega.1``); None when it cannot
    be read or does not match pandas' columns."""
    import csv

    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            row = next(csv.reader(fh, delimiter=sep, skipinitialspace=True), None)
    except (OSError, UnicodeDecodeError, csv.Error):
        return None
    return row if row is not None and len(row) == n else None


def _csv_column(series) -> tuple[np.ndarray, tuple[int, str] | None]:
    import pandas as pd

    values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
    garbled = np.nonzero(np.isnan(values) & series.notna().to_numpy())[0]
    first = (int(garbled[0]), str(series.iloc[int(garbled[0])])) if len(garbled) else None
    return values, first


def _csv_text_column(series, decimal: str) -> tuple[np.ndarray, tuple[int, str] | None]:
    """A column read as text (a ``;``-separated CSV) as numbers with ``decimal`` as the decimal
    mark (:func:`_decimal_mark` has refused the other mark)."""
    import pandas as pd

    text = series.astype(object).str.strip()
    if decimal == ",":
        text = text.str.replace(",", ".", regex=False)
    values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)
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
            cut = _mdf_cut(path)
            if cut is not None:
                raise InputError("--measured", source, cut)
            damaged = ": the file is truncated or damaged" if (
                _truncation_said([failure]) or any(h in failure for h in ("seek out of range", "unpack requires"))
            ) else ""
            raise InputError("--measured", source, f"cannot be read as MDF{damaged} ({failure})")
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
                                         load=lambda g=g, i=i: self._samples(g, i), master=masters.get(g) == i,
                                         properties=mdf_comment_metadata(getattr(ch, "comment", ""))))
        self.channels = _labelled(channels)

    def _samples(self, group: int, index: int):
        if self.masters.get(group) == index:
            samples = np.asarray(self.mdf.get_master(group))
        else:
            samples, invalid = self.mdf.get(group=group, index=index, samples_only=True)
            samples = np.asarray(samples)
            if invalid is not None and samples.dtype.kind == "f" and samples.ndim == 1:
                samples = np.where(np.asarray(invalid, dtype=bool), np.nan, samples)  # invalid samples are missing
        cycles = getattr(getattr(self.mdf.groups[group], "channel_group", None), "cycles_nr", None)
        if cycles is not None and samples.ndim >= 1 and len(samples) < int(cycles):  # a cut data block
            raise _Short(len(samples), int(cycles), f"channel group {group} announces {int(cycles)} cycles")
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
        cut = _tdms_cut(path)
        try:
            self.file = nptdms.TdmsFile.open(str(path))  # metadata now, data on demand
            groups = list(self.file.groups())
        except Exception as exc:  # npTDMS raises many types for a damaged file
            if self.file is not None:
                self.file.close()
            damaged = f": {_tdms_truncated(cut)}" if cut is not None else ""
            raise InputError("--measured", source, f"cannot be read as TDMS{damaged} ({_text(exc)})") from None
        if cut is not None:
            why = _tdms_truncated(cut, self.file)
            self.file.close()
            raise InputError("--measured", source, why)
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
                                         load=lambda ch=ch: (np.asarray(ch[:]), None), waveform=waveform,
                                         properties=channel_metadata(props.items())))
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


def _mdf_cut(path: Path) -> str | None:
    """Why an MDF file is truncated, from its block structure (the identification block, the header
    block, the chain of data groups, their channel groups, channels and first data block, each
    within the file), or None when it is not (or is MDF 3: the library's error is reported as it
    is)."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            if size < 64:
                return f"the file is truncated: {size} bytes, less than its 64-byte identification block"
            ident = fh.read(64)
            if not ident[8:16].strip().startswith(b"4"):
                return None

            def links(pos: int, what: str) -> tuple[int, ...] | str:
                if pos + 24 > size:
                    return f"the file is truncated: {what} at byte {pos} is cut off (the file ends at byte {size})"
                fh.seek(pos)
                _, _, length, count = struct.unpack("<4s4sQQ", fh.read(24))
                if pos + length > size:
                    return (f"the file is truncated: {what} at byte {pos} ({length} bytes) is cut off, "
                            f"{size - pos} bytes of it are in the file")
                return struct.unpack(f"<{count}Q", fh.read(8 * count)) if 24 + 8 * count <= length else ()

            hd = links(64, "the header block")
            if isinstance(hd, str) or not hd:
                return hd or None
            dg, seen = hd[0], set()
            while dg and dg not in seen and len(seen) < 100_000:
                seen.add(dg)
                block = links(dg, f"data group {len(seen) - 1}")
                if isinstance(block, str):
                    return block
                k = len(seen) - 1
                if len(block) > 2 and block[2]:
                    data = links(block[2], f"the data block of data group {k}")
                    if isinstance(data, str):
                        return data
                cg = block[1] if len(block) > 1 else 0
                while cg and cg not in seen:
                    seen.add(cg)
                    group = links(cg, f"a channel group of data group {k}")
                    if isinstance(group, str):
                        return group
                    cn = group[1] if len(group) > 1 else 0
                    while cn and cn not in seen:
                        seen.add(cn)
                        channel = links(cn, f"a channel of data group {k}")
                        if isinstance(channel, str):
                            return channel
                        cn = channel[0] if channel else 0
                    cg = group[0] if group else 0
                dg = block[0] if block else 0
    except (OSError, struct.error):
        return None
    return None


def _tdms_cut(path: Path) -> tuple[int, int | None, int | None, int] | None:
    """Where a TDMS file ends before its segments say it does: (position of the segment [byte],
    its announced length after the 28-byte lead-in or None when it was never written (a writer
    that stopped), its raw data offset or None, the file size [bytes]); None for a complete
    file (or one that does not read as segments: the library reports that)."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            pos = 0
            while pos < size:
                fh.seek(pos)
                lead = fh.read(28)
                if len(lead) < 28:
                    return pos, None, None, size  # cut in the lead-in
                if lead[:4] != b"TDSm":
                    return None
                toc = struct.unpack("<l", lead[4:8])[0]
                endian = ">" if toc & (1 << 6) else "<"  # kTocBigEndian
                _, following, raw = struct.unpack(endian + "lQQ", lead[8:28])
                if following == 0xFFFFFFFFFFFFFFFF:
                    return pos, None, raw, size
                if pos + 28 + following > size:
                    return pos, following, raw, size
                pos += 28 + following
    except OSError:
        return None
    return None


def _tdms_truncated(cut: tuple, tdms_file=None) -> str:
    """A refusal of a truncated TDMS file (:func:`_tdms_cut`): the first channel with fewer samples
    than the segment metadata announces, else the bytes missing."""
    pos, following, raw, size = cut
    if following is None and raw is None:
        return (f"the file is truncated: the segment at byte {pos} is cut off in its lead-in ({size - pos} of 28 "
                "bytes in the file)")
    if following is None:
        return (f"the file is truncated: the segment at byte {pos} was never completed (its length was never "
                "written: the writer stopped)")
    if size < pos + 28 + raw:
        return (f"the file is truncated: the segment at byte {pos} is cut off in its metadata ({size - pos} of "
                f"{following + 28} bytes in the file)")
    where = (f"the segment at byte {pos} announces {following - raw} bytes of data, {size - (pos + 28 + raw)} "
             "are in the file")
    short = _tdms_short(tdms_file, pos, following - raw) if tdms_file is not None else None
    if short is not None:
        label, present, announced = short
        return f"the file is truncated: {present} of {announced} samples of channel '{label}' present ({where})"
    return f"the file is truncated: {where}"


def _tdms_short(tdms_file, pos: int, data_size: int) -> tuple[str, int, int] | None:
    """(GROUP/NAME, samples present, samples announced) of the first channel of the segment at
    ``pos`` whose announced ``data_size`` [bytes] holds more values than were read; None when
    npTDMS's segment structures do not tell (they are not public API)."""
    try:
        from nptdms.reader import _number_of_segment_values

        reader = tdms_file._reader
        segment = next((g for g in reader._segments if g.position == pos), None)
        if segment is None or not segment.ordered_objects:
            return None
        chunk = segment._get_chunk_size()
        chunks = data_size // chunk if chunk > 0 else 0
        paths = {ch.path: (f"{group.name}/{ch.name}", len(ch)) for group in tdms_file.groups()
                 for ch in group.channels()}
        for obj in segment.ordered_objects:
            if not obj.has_data or obj.path not in paths:
                continue
            label, total = paths[obj.path]
            read = _number_of_segment_values(obj, segment)
            announced = total - read + obj.number_values * chunks
            if announced > total:
                return label, total, announced
    except (ImportError, AttributeError, TypeError, ValueError, KeyError):  # other npTDMS internals: the bytes
        return None
    return None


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
                reference: Sequence[str] = (), own: Sequence[str] = ()) -> Record:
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
    own : sequence of str
        Recognised names that keep their own time base (in :attr:`Record.times`) when it is not
        the reference's, instead of being interpolated onto it (``("torque",)``).

    Returns
    -------
    Record
        Values and units as stored, on the reference channel's time base (a column of ``own``:
        on its own).

    Raises
    ------
    InputError
        An unreadable file, a missing library, a mapping that names no channel of the file (listing
        those it has), a name matched twice, a channel without a time, non-numeric samples, a
        truncated file (fewer samples than the metadata announces), a channel whose length differs
        from its time base's, or a ``;``-separated CSV with ambiguous or mixed decimal marks.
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
                record = _read(src, fmt, source, names, time, wanted, dict(aliases or {}), reference, own)
            finally:
                src.close()
        except InputError as exc:
            if not messages or "the file is truncated" in exc.allowed:
                raise
            raise InputError(exc.field, exc.value, f"{exc.allowed} (the {fmt} reader reported: {_said(messages)})",
                             exc.source) from None
    truncated = _truncation_said(messages)
    if truncated is not None:  # read as far as it goes by the library: never a silently shorter record
        raise InputError("--measured", source, f"the file is truncated (the {fmt} reader reported: "
                                               f"{_said([truncated])})")
    notes = tuple(getattr(src, "notes", ())) + record.notes + tuple(f"{fmt} reader: {m}" for m in messages)
    return replace(record, notes=notes) if notes != record.notes else record


def _said(messages: Sequence[str]) -> str:
    said = "; ".join(messages)
    return said if len(said) <= 300 else said[:297] + "..."


def _read(src, fmt, source, names, time, wanted, aliases, reference, keep_own=()) -> Record:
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
    times: dict[str, Column] = {}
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
            if not _same_grid(own_time, ref_time.values) and n in keep_own:
                times[n] = loaded[key]  # kept on its own samples, as stored
            elif not _same_grid(own_time, ref_time.values):
                values = _resample(ref_time.values, own_time, col.values, n, c.label, source)
                notes.append(f"{n}: channel '{c.label}' ({len(col.values)} samples, time '{t.label}') is not on the "
                             f"time base of {ref} ('{selected[ref].label}', {len(ref_time.values)} samples); "
                             "resampled onto it by linear interpolation")
                col = Column(col.channel, values, col.unit, col.garbled)
        elif len(col.values) != len(ref_time.values):
            raise InputError(n, c.label, f"has {len(col.values)} samples but its time base '{ref_t.label}' has "
                             f"{len(ref_time.values)}", source)
        columns[n] = col
    return Record(source, fmt, ref_time, columns, tuple(c.label for c in listing if not c.master), tuple(notes),
                  times)


def _column(channel: _Channel, field: str, source: str) -> Column:
    """Load a channel as float64 samples, refusing what is not a one-dimensional numeric signal."""
    try:
        raw, garbled = channel.data()
    except InputError:
        raise
    except _Short as short:
        raise InputError(field, channel.label, f"the file is truncated: {short.present} of {short.announced} "
                         f"samples of channel '{channel.label}' present ({short.where})", source) from None
    except Exception as exc:  # the format libraries raise many types for damaged data
        raise InputError(field, channel.label, f"cannot be read ({_text(exc)})", source) from None
    a = np.asarray(raw)
    if a.ndim != 1 or a.dtype.kind not in "biuf":
        raise InputError(field, channel.label, f"holds {a.dtype} samples of shape {a.shape}: not a numeric signal",
                         source)
    return Column(channel.name, a.astype(np.float64), channel.unit, garbled, dict(channel.properties or {}))


#: prefix of a channel property (TDMS) or a common property of the channel comment (MDF 4) that
#: holds acquisition metadata: ``measurement.cutoff`` = "500 Hz" (the keys of a [measurement]
#: channel table, designcalc.files.acquisition.CHANNEL_KEYS)
METADATA_PREFIX = "measurement."
#: longest MDF channel comment parsed for metadata [characters]
MAX_COMMENT = 65536


def channel_metadata(items) -> dict:
    """The acquisition metadata among a channel's (key, value) properties: those whose key starts
    with :data:`METADATA_PREFIX` (case-insensitive), the prefix removed, values as stored."""
    out = {}
    for key, value in items:
        k = str(key).strip()
        if k.lower().startswith(METADATA_PREFIX):
            out[k[len(METADATA_PREFIX):].strip().lower()] = value
    return out


def mdf_comment_metadata(comment) -> dict:
    """The acquisition metadata of an MDF 4 channel comment: the ``<e name="measurement.KEY">VALUE</e>``
    elements of its ``<common_properties>`` (ASAM MDF 4.1, the CNcomment XML schema), as strings.
    A plain-text or malformed comment holds none."""
    text = str(comment or "")
    if METADATA_PREFIX not in text or len(text) > MAX_COMMENT or not text.lstrip().startswith("<"):
        return {}
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return {}
    items = []
    for e in root.iter():
        if e.tag.rsplit("}", 1)[-1] == "e" and e.get("name"):
            items.append((e.get("name"), (e.text or "").strip()))
    return channel_metadata(items)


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

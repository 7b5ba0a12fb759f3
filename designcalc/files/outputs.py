"""Output files: atomic writes, JSON and CSV helpers.

Every output is written to a temporary file in the target directory and then renamed over the
target (``os.replace``), so a reader never sees a half-written file and an interrupted run leaves
the previous file intact. Input files are never written: :func:`prepare_output_dir` refuses an
output path that is one of the inputs.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..errors import DesignCalcError, InputError

#: the records of the open :func:`refusal_leaves_out_as_found` guards: directories created meanwhile
_GUARDS: list[list[Path]] = []


@contextmanager
def refusal_leaves_out_as_found():
    """Undo, when a refusal (:class:`~designcalc.errors.DesignCalcError`) ends the block, the output
    directories :func:`prepare_output_dir` created in it: a refused run leaves its ``--out`` as it
    found it (issue 26 item 7). Only directories this process created are removed, and only when
    empty (what a verb writes into a directory it found is the verb's to undo, e.g.
    :func:`designcalc.sweep.locked_run`). The command line runs every verb inside it."""
    created: list[Path] = []
    _GUARDS.append(created)
    try:
        yield
    except DesignCalcError:
        for path in reversed(created):  # the deepest first
            try:
                path.rmdir()
            except OSError:  # not empty (or gone): leave it
                break
        raise
    finally:
        _GUARDS.remove(created)


def prepare_output_dir(out: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (),
                       outputs: Iterable[str] = (), locked: bool = False) -> Path:
    """Create the output directory, check that no output would overwrite an input and remove the
    temporaries an interrupted atomic write of the outputs left there (a rerun is the resume of a
    run killed while writing; :func:`remove_stale_temporaries`).

    Parameters
    ----------
    out : path
        Output directory (created with parents when missing).
    inputs : paths
        Input files that must never be written.
    outputs : str
        File names that will be written inside ``out``.
    locked : bool
        The verb runs under a lock of the directory (sweep, uncertainty): its temporaries are
        removed under that lock (:func:`designcalc.sweep.resume_or_start`), not here, where another
        run may hold it and be writing.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", str(out), "must be a directory (it exists as a file)")
    missing = [p for p in [out, *out.parents] if not p.exists()][::-1]  # the outermost first
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a parent is a file, no permission, read-only file system, ...
        raise InputError("--out", str(out), f"cannot be created as a directory ({exc.strerror or exc})") from None
    for guard in _GUARDS:
        guard.extend(missing)
    resolved = {Path(p).resolve() for p in inputs}
    for name in outputs:
        target = (out / name).resolve()
        if target in resolved:
            raise InputError("--out", str(out), f"would overwrite the input file {target}; choose another directory")
    if not locked:
        remove_stale_temporaries(out, outputs)
    return out


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def temporary_name(name: str) -> re.Pattern:
    """The names of the temporary files an atomic write of the output ``name`` makes:
    ``.NAME.XXXXXXXX.tmp``, the eight characters being :func:`tempfile.mkstemp`'s random part."""
    return re.compile(rf"\.{re.escape(name)}\.[a-z0-9_]{{8}}\.tmp")


def remove_stale_temporaries(out_dir: str | os.PathLike, outputs: Iterable[str]) -> list[Path]:
    """Remove the temporary files an interrupted atomic write (kill -9, a power cut) left in
    ``out_dir``: only the pattern :func:`temporary_name` of the given output names, only in that
    directory. Call it only while no other process writes there (a resumed run holding its lock).
    Returns the files removed."""
    patterns = [temporary_name(name) for name in outputs]
    removed = []
    for entry in os.scandir(out_dir):
        if entry.is_file(follow_symlinks=False) and any(p.fullmatch(entry.name) for p in patterns):
            try:
                os.unlink(entry.path)
            except FileNotFoundError:
                continue
            removed.append(Path(entry.path))
    return removed


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same directory, then rename)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; outputs get the usual mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def jsonable(obj: Any) -> Any:
    """Convert NumPy scalars/arrays to plain Python; NaN and ±inf become None (JSON null)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def json_text(obj: Any, units: str | None = None) -> str:
    """``obj`` as indented JSON text (NaN → null). ``units``: the name of the output
    (:mod:`designcalc.files.output_units`, e.g. ``"metrics-sdof-step"``) whose ``"units"``
    object is added as the last key (raises
    :class:`~designcalc.files.output_units.MissingUnit` for a numeric key without a unit)."""
    doc = jsonable(obj)
    if units is not None:
        from .output_units import with_units

        doc = with_units(units, doc)
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def write_json(path: str | os.PathLike, obj: Any, units: str | None = None) -> Path:
    """Write :func:`json_text` of ``obj`` atomically."""
    return atomic_write_text(path, json_text(obj, units))


#: the UTF-8 byte order mark: a spreadsheet (Excel on Windows) reads a CSV that starts with it as UTF-8
BOM = "\ufeff"


def spreadsheet_text(text: str) -> str:
    """CSV text as spreadsheets read it: as it is when it is ASCII, else with a UTF-8 BOM."""
    return text if text.isascii() else BOM + text


def csv_text(frame, units: str | None = None) -> str:
    """A pandas DataFrame as CSV text (no index, full float precision): ASCII, or UTF-8 with a BOM
    when a cell is not (:func:`spreadsheet_text`). ``units``: the name of the CSV output
    (:func:`designcalc.files.output_units.csv_headers`) whose units go into the header
    (``theta [rad]``)."""
    if units is not None:
        from .output_units import csv_headers

        frame = frame.set_axis(csv_headers(units, frame, strict=False), axis=1)
    return spreadsheet_text(frame.to_csv(index=False, float_format="%.15g", lineterminator="\n"))


def write_csv(path: str | os.PathLike, frame, units: str | None = None) -> Path:
    """Write :func:`csv_text` of ``frame`` atomically."""
    return atomic_write_text(path, csv_text(frame, units))


def write_texts(out_dir: str | os.PathLike, texts: dict) -> None:
    """Write ``{file name: text}`` into ``out_dir`` atomically, one file after the other (the texts
    are built first, so that a failure leaves no mixture of old and new outputs)."""
    for name, text in texts.items():
        atomic_write_text(Path(out_dir) / name, text)


def remove_stale(path: str | os.PathLike) -> None:
    """Remove an output file of an earlier run that the current run does not write (it would
    contradict the new outputs); nothing happens when it does not exist."""
    try:
        Path(path).unlink()
    except FileNotFoundError:
        pass

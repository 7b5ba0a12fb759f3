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
import tempfile
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..errors import InputError


def prepare_output_dir(out: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (),
                       outputs: Iterable[str] = ()) -> Path:
    """Create the output directory and check that no output would overwrite an input.

    Parameters
    ----------
    out : path
        Output directory (created with parents when missing).
    inputs : paths
        Input files that must never be written.
    outputs : str
        File names that will be written inside ``out``.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", str(out), "must be a directory (it exists as a file)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a parent is a file, no permission, read-only file system, ...
        raise InputError("--out", str(out), f"cannot be created as a directory ({exc.strerror or exc})") from None
    resolved = {Path(p).resolve() for p in inputs}
    for name in outputs:
        target = (out / name).resolve()
        if target in resolved:
            raise InputError("--out", str(out), f"would overwrite the input file {target}; choose another directory")
    return out


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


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


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented JSON atomically (NaN → null)."""
    return atomic_write_text(path, json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n")


def write_csv(path: str | os.PathLike, frame) -> Path:
    """Write a pandas DataFrame as CSV (no index, full float precision) atomically."""
    return atomic_write_text(path, frame.to_csv(index=False, float_format="%.15g", lineterminator="\n"))


def remove_stale(path: str | os.PathLike) -> None:
    """Remove an output file of an earlier run that the current run does not write (it would
    contradict the new outputs); nothing happens when it does not exist."""
    try:
        Path(path).unlink()
    except FileNotFoundError:
        pass

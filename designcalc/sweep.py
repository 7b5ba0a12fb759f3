"""Parametric sweeps: a case, some of its values varied over a grid, one row of metrics per point.

A sweep is described by a base case and one or more ``PATH=START:STOP:N`` specifications
(:func:`parse_vary`); several specifications make the full grid (the first varies slowest).
Each point is the base case's TOML document with the values at PATH replaced
(:func:`set_path`), validated exactly like a case file
(:func:`designcalc.app.case_from_document`) and analysed by the application layer
(:func:`designcalc.app.sweep_row`: the model kind's own analysis) into one row of scalar metrics
(the same as :meth:`designcalc.app.results.Result.sweep_row`). Every model kind can be swept.

Execution and files (all in the output directory):

* ``sweep.manifest.json``: what the sweep is (base-case hash, grid); written first.
* ``sweep.points.jsonl``: one JSON line per finished point, appended and flushed as points finish
  (fsync'ed every half second and at the end), in completion order. Memory does not grow with the number of points, and an interrupted sweep
  resumes from this file: finished points are never recomputed. A truncated last line (a kill
  during a write) is discarded.
* ``sweep.csv`` and ``sweep.xlsx``: written atomically at the end, rows in point order, streamed
  from the JSONL file. The xlsx has the sheets ``results`` (inputs then metrics, units in the
  headers), ``base case`` and ``provenance``.

A point that fails (bad value, solver error) records ``status = "error"`` and the message in its
row; the sweep goes on. Points run in local worker processes (``concurrent.futures``), serially
with ``jobs=1``, or on a dask.distributed cluster; each point is deterministic, so all executors
give identical rows.
"""

from __future__ import annotations

import csv
import datetime as _dt
import itertools
import json
import math
import os
import platform
import re
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator

from .app import case_from_document, has_batch, sweep_rows
from .app.analyses import DEFAULT_ANALYSIS, sweep_units
from .app.progress import Progress as _Progress
from .errors import DesignCalcError, InputError
from .files.fields import si_unit, walk_fields
from .files.output_units import ascii_unit, with_units
from .files.outputs import BOM, jsonable
from .files.paths import ParameterPath, resolve, set_value, si_document
from .files.units import parse_quantity

MANIFEST = "sweep.manifest.json"
POINTS = "sweep.points.jsonl"
OUTPUTS = ("sweep.xlsx", "sweep.csv", MANIFEST, POINTS, "sweep.lock")
#: a grid larger than DEFAULT_MAX_POINTS is refused unless the caller raises the limit
#: (``--max-points``); MAX_POINTS is the hard limit (a spreadsheet holds 1,048,576 rows)
DEFAULT_MAX_POINTS = 100_000
MAX_POINTS = 1_000_000
#: the main metric of each model kind, whose range over the points the command line prints
#: (``NAME.*``: the first column of that map, e.g. the first coupling's largest torque)
MAIN_METRIC = {"sdof-step": "t_ss_ni_s", "chain": "torque_max.*", "runup-sdof": "Emax", "rig-sizing": "natural_period"}

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


# ------------------------------------------------------------------------------ specification
@dataclass(frozen=True)
class Vary:
    """One varied value.

    Attributes
    ----------
    path : str
        Dotted path in the case document (``"inertia.J"``).
    values : tuple
        The values written into the document: floats (SI) or strings with the unit of START.
    values_si : tuple of float
        The same values in SI (filled by :func:`check_varies`).
    unit : str
        SI unit of the field (``"kg·m²"``), ``"-"`` for dimensionless, ``""`` for plain numbers.
    spec : str
        The specification as given.
    target : ParameterPath
        Where the value lives in the case document (filled by :func:`check_varies`).
    """

    path: str
    values: tuple
    spec: str
    values_si: tuple = ()
    unit: str = ""
    target: ParameterPath | None = None


def parse_vary(spec: str) -> Vary:
    """Parse ``PATH=START:STOP:N`` (N ≥ 1 evenly spaced values, START and STOP included).

    START and STOP are bare numbers (SI, as in a case file) or quantities with a unit
    (``excitation.initial_torque=800 N*m:1200 N*m:5``); STOP is converted to START's unit.
    """
    if "=" not in spec:
        raise InputError("--vary", spec, "must be PATH=START:STOP:N, e.g. inertia.J=2.5:3.5:5")
    path, _, rng = spec.partition("=")
    path = path.strip()
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*((\.[A-Za-z0-9_-]+)|(\[\d+\]))+", path):
        raise InputError("--vary", spec, "PATH must be a dotted parameter path, e.g. damping.C, "
                                         "damper.elastic[4].torque or couplings.spline.stiffness")
    parts = rng.split(":")
    if len(parts) != 3:
        raise InputError("--vary", spec, "the range must be START:STOP:N")
    start, stop, n_text = (p.strip() for p in parts)
    try:
        n = int(n_text)
    except ValueError:
        raise InputError("--vary", spec, "N must be an integer >= 1") from None
    if not 1 <= n <= MAX_POINTS:
        raise InputError("--vary", spec, f"N must be an integer in 1..{MAX_POINTS}")
    a, unit_a = _split_number(start, spec)
    b, unit_b = _split_number(stop, spec)
    if unit_a or unit_b:
        if not unit_a:
            raise InputError("--vary", spec, "give START with a unit when STOP has one")
        b = _convert(b, unit_b or unit_a, unit_a, spec)
    values = [a] if n == 1 else [a + (b - a) * k / (n - 1) for k in range(n)]
    if unit_a:
        return Vary(path, tuple(f"{v!r} {unit_a}" for v in values), spec)
    return Vary(path, tuple(float(v) for v in values), spec)


def split_number(text: str, spec: str, option: str = "--vary") -> tuple[float, str]:
    """``"800 N*m"`` -> ``(800.0, "N*m")``; ``"3"`` -> ``(3.0, "")``; refuses (naming ``option``
    and ``spec``) what is not a finite number with an optional unit."""
    m = _NUMBER.match(text)
    if not m:
        raise InputError(option, spec, f"'{text}' is not a number (optionally with a unit)")
    value = float(m.group(1))
    if not math.isfinite(value):
        raise InputError(option, spec, "START and STOP must be finite" if option == "--vary"
                         else f"'{text}' is not finite")
    return value, m.group(2)


def convert_unit(value: float, unit_from: str, unit_to: str, spec: str, option: str = "--vary") -> float:
    """``value`` in ``unit_from`` expressed in ``unit_to`` (refused naming ``option`` when the
    units do not convert)."""
    from .files.units import _parse_string

    try:
        return float((value * _parse_string(unit_from)).to(_parse_string(unit_to)).magnitude)
    except Exception:
        raise InputError(option, spec, f"cannot convert '{unit_from}' to '{unit_to}'") from None


_split_number, _convert = split_number, convert_unit


def set_path(doc: dict, path: str, value: Any) -> dict:
    """A deep copy of a case document with ``value`` at the parameter path ``path``
    (:func:`designcalc.files.paths.set_value`; the document is validated to find the path)."""
    return set_value(doc, resolve(case_from_document(doc), path, "--vary"), value)


def check_varies(case, varies: list[Vary]) -> list[Vary]:
    """Check each PATH names a numeric value of the case (:func:`designcalc.files.paths.resolve`);
    fill ``values_si``, ``unit`` and ``target``."""
    seen = set()
    out = []
    for v in varies:
        target = resolve(case, v.path, "--vary")
        if target.text in seen:
            raise InputError("--vary", v.spec, "each PATH may be varied once")
        seen.add(target.text)
        if target.kind is not None:
            si = tuple(parse_quantity(x, target.kind, target.text) for x in v.values)
        else:
            if any(isinstance(x, str) for x in v.values):
                raise InputError("--vary", v.spec, "this value is a plain number: give START and STOP without a unit")
            si = tuple(float(x) for x in v.values)
        checked = Vary(target.text, v.values, v.spec, si, si_unit(target.kind) if target.kind else "", target)
        _preflight(case, checked)
        out.append(checked)
    return out


def _preflight(case, v: Vary, max_checks: int = 200) -> None:
    """Refuse an axis none of whose values gives a valid case (the other values at the base).

    Varying ``damping.C`` in a case that gives ``damping.zeta`` is such an axis: every point would
    fail the same way, so the user is told at once instead of getting a table of errors. Only
    validation and model building run here (no analysis); at most ``max_checks`` values, evenly
    spread, are tried.
    """
    n = len(v.values)
    if n <= max_checks:
        picks = list(range(n))
    else:
        picks = sorted({round(k * (n - 1) / (max_checks - 1)) for k in range(max_checks)})
    first_error = None
    for k in picks:
        try:
            case_from_document(set_value(case.document, v.target, v.values[k]),
                               base_dir=case.path.parent if case.path is not None else None)
            return
        except InputError as exc:
            first_error = first_error or exc
    raise InputError("--vary", v.spec, f"no value of this range gives a valid case; e.g. {first_error}")


def grid_size(varies: list[Vary]) -> int:
    return math.prod(len(v.values) for v in varies)


def grid(varies: list[Vary]) -> Iterator[tuple[int, tuple]]:
    """(index, ((target, value, value_si), ...)) for every grid point, the first PATH slowest."""
    axes = [list(zip(itertools.repeat(v.target), v.values, v.values_si)) for v in varies]
    return enumerate(itertools.product(*axes))


# ------------------------------------------------------------------------------ columns
def column_unit(name: str, units: dict) -> str:
    """SI unit of a result column: its own entry, else that of ``NAME`` for a per-period column
    ``NAME_pK``, else that of the first or the last component of a dotted name
    (``torque_max.spline`` -> ``torque_max``)."""
    if name in units:
        return units[name]
    m = re.fullmatch(r"(.*)_p\d+", name)
    if m and m.group(1) in units:
        return units[m.group(1)]
    parts = name.split(".")
    for part in (parts[0], parts[-1]):
        if part in units:
            return units[part]
    return ""


# ------------------------------------------------------------------------------ points
def _prepare(base_doc: dict, assignment: tuple, index: int):
    """(row with the point's inputs, its case) or (row with the error, None)."""
    row: dict = {"point": index}
    for target, _, value_si in assignment:
        row[target.text] = value_si
    try:
        doc = base_doc
        for target, value, _ in assignment:
            doc = set_value(doc, target, value)
        return row, case_from_document(doc, source=f"sweep point {index}")
    except Exception as exc:  # a failing point is recorded, the sweep goes on
        return _failed(row, exc), None


def _failed(row: dict, exc: BaseException) -> dict:
    row["status"] = "error"
    row["error"] = f"{type(exc).__name__}: {exc}"
    return row


def run_points(base_doc: dict, chunk: list) -> list[dict]:
    """Compute a chunk of grid points, ``[(index, assignment), ...]``; never raises for a bad point
    (the error goes into its row).

    ``assignment`` is ``((target, value, value_si), ...)`` with ``target`` a
    :class:`~designcalc.files.paths.ParameterPath`. Each point's case is built and validated from
    the base document with its values set; the cases that build are computed together by
    :func:`designcalc.app.sweep_rows` (one compiled batch call for a model kind that has one, the
    run-up kernel). A row holds ``point``, the SI input values under their paths, ``status``
    (``"ok"`` or ``"error"``), ``error`` (None or the message) and the metrics.
    """
    prepared = [_prepare(base_doc, assignment, index) for index, assignment in chunk]
    results = iter(sweep_rows([case for _, case in prepared if case is not None]))
    rows = []
    for row, case in prepared:
        if case is not None:
            metrics = next(results)
            if isinstance(metrics, BaseException):
                _failed(row, metrics)
            else:
                row["status"] = "ok"
                row["error"] = None
                row.update(metrics)
        rows.append(row)
    return rows


def run_point(base_doc: dict, assignment: tuple, index: int) -> dict:
    """One grid point (:func:`run_points` of a chunk of one)."""
    return run_points(base_doc, [(index, assignment)])[0]


def _timed_points(base_doc: dict, chunk: list) -> tuple[list[dict], float]:
    """:func:`run_points` and its wall time [s] (where it ran: the chunk size adapts to it)."""
    t0 = time.perf_counter()
    rows = run_points(base_doc, chunk)
    return rows, time.perf_counter() - t0


class Chunker:
    """Cut the points to do into chunks of about :attr:`TARGET` seconds of work each.

    A chunk is one message to a worker (the base document travels with it) and one compiled batch
    call for a model kind with a batch path; the first chunk holds one point, later sizes follow
    the measured cost per point (bounded by :attr:`MAX_POINTS`, and by an even share of the points
    left so that every worker stays busy to the end).
    """

    TARGET = 0.25
    MAX_POINTS = 256

    def __init__(self, todo: Iterable, workers: int = 1, total: int | None = None):
        self._todo = iter(todo)
        self._workers = max(1, workers)
        self._per_point: float | None = None
        self._left = total

    def record(self, n_points: int, seconds: float) -> None:
        """A chunk of ``n_points`` took ``seconds`` [s]."""
        if n_points > 0:
            rate = seconds / n_points
            self._per_point = rate if self._per_point is None else 0.5 * (self._per_point + rate)

    def size(self) -> int:
        if self._per_point is None:
            return 1
        n = min(int(self.TARGET / max(self._per_point, 1e-6)), self.MAX_POINTS)
        if self._workers > 1 and self._left is not None:
            n = min(n, -(-self._left // (2 * self._workers)))
        return max(1, n)

    def next(self) -> list:
        """The next chunk (empty when every point has been handed out)."""
        chunk = list(itertools.islice(self._todo, self.size()))
        if self._left is not None:
            self._left -= len(chunk)
        return chunk


# ------------------------------------------------------------------------------ disk
def manifest_of(case, varies: list[Vary]) -> dict:
    return {
        "format": "designcalc-sweep-1",
        "case_id": case.id,
        "model": case.info.model,
        "base_sha256": case.sha256,
        "vary": [{"path": v.path, "values": list(v.values), "spec": v.spec, "unit": ascii_unit(v.unit)}
                 for v in varies],
        "n_points": grid_size(varies),
    }


def _same_sweep(a: dict, b: dict) -> bool:
    keys = ("format", "model", "base_sha256", "n_points")
    return all(a.get(k) == b.get(k) for k in keys) and \
        [(v["path"], v["values"]) for v in a.get("vary", [])] == [(v["path"], v["values"]) for v in b.get("vary", [])]


def recover_points(path: Path) -> set[int]:
    """Indices of the points already in ``sweep.points.jsonl``; a truncated or corrupt tail (an
    interrupted write) is cut off so that appending continues a valid file."""
    done: set[int] = set()
    if not path.exists():
        return done
    good_end = 0
    with open(path, "rb") as fh:
        offset = 0
        for line in fh:
            end = offset + len(line)
            if not line.endswith(b"\n"):
                break
            try:
                row = json.loads(line)
                done.add(int(row["point"]))
            except (ValueError, KeyError, TypeError):
                break
            good_end = end
            offset = end
    if good_end != path.stat().st_size:
        with open(path, "r+b") as fh:
            fh.truncate(good_end)
            fh.flush()
            os.fsync(fh.fileno())
    return done


class PointWriter:
    """Append rows to the JSONL file, one line each, flushed to the operating system at once (a
    killed process loses no finished point) and fsync'ed at most every :attr:`SYNC_INTERVAL`
    seconds and on close (a power loss loses at most that much work; an fsync per point cost about
    5 % of a step-case point)."""

    SYNC_INTERVAL = 0.5

    def __init__(self, path: Path):
        self._fh = open(path, "a", encoding="utf-8")
        self._synced = time.monotonic()

    def write(self, row: dict) -> None:
        self._fh.write(json.dumps(jsonable(row), allow_nan=False, separators=(",", ":")) + "\n")
        self._fh.flush()
        now = time.monotonic()
        if now - self._synced >= self.SYNC_INTERVAL:
            os.fsync(self._fh.fileno())
            self._synced = now

    def close(self) -> None:
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()


def _index_points(path: Path) -> tuple[list[str], list[tuple[int, int]]]:
    """Pass 1 over the JSONL: column names in first-appearance order, and (point, offset) sorted."""
    names: dict[str, None] = {}
    offsets = []
    with open(path, "rb") as fh:
        offset = 0
        for line in fh:
            row = json.loads(line)
            for k in row:
                names.setdefault(k, None)
            offsets.append((int(row["point"]), offset))
            offset += len(line)
    offsets.sort()
    return list(names), offsets


def _iter_rows(path: Path, offsets: list[tuple[int, int]]) -> Iterator[dict]:
    """Pass 2: rows in point order (one row in memory at a time)."""
    with open(path, "rb") as fh:
        for _, off in offsets:
            fh.seek(off)
            yield json.loads(fh.readline())


def ordered_columns(names: list[str], input_paths: list[str]) -> list[str]:
    """point, inputs, status, error, then metrics in first-appearance order with the per-period
    columns of one metric grouped and sorted by period."""
    head = ["point", *input_paths, "status", "error"]
    rest = [n for n in names if n not in head]
    base_order: dict[str, int] = {}
    keyed = []
    for n in rest:
        m = re.fullmatch(r"(.*)_p(\d+)", n)
        base, k = (m.group(1), int(m.group(2))) if m else (n, 0)
        base_order.setdefault(base, len(base_order))
        keyed.append((base_order[base], k, n))
    return head + [n for _, _, n in sorted(keyed)]


def headers(columns: list[str], input_units: dict, metric_units: dict) -> list[str]:
    """Column names with their units in ASCII: ``"inertia.J [kg*m^2]"``, ``"t_ds_ss [t/tau_n]"``,
    ``"hysteresis_scale [-]"``; ``point``, ``status``, ``error`` and flag columns without a unit."""
    out = []
    for c in columns:
        unit = input_units[c] if c in input_units else column_unit(c, metric_units)
        if c in input_units and not unit:
            unit = "-"  # a plain number of the case (a scale factor): dimensionless
        out.append(f"{c} [{ascii_unit(unit)}]" if unit else c)
    return out


def load_points(out_dir: str | Path):
    """The sweep table as a pandas DataFrame (point order, headers with units), read from the
    JSONL file of ``out_dir``; the xlsx ``results`` sheet and the CSV hold the same table."""
    import pandas as pd

    out_dir = Path(out_dir)
    manifest = json.loads((out_dir / MANIFEST).read_text())
    input_paths = [v["path"] for v in manifest["vary"]]
    names, offsets = _index_points(out_dir / POINTS)
    columns = ordered_columns(names, input_paths)
    rows = [[r.get(c) for c in columns] for r in _iter_rows(out_dir / POINTS, offsets)]
    units = manifest.get("units", {})
    return pd.DataFrame(rows, columns=headers(columns, units.get("inputs", {}), units.get("metrics", {})))


# ------------------------------------------------------------------------------ progress
class Progress:
    """The progress of the points (:class:`designcalc.app.progress.Progress`): a tqdm bar on a
    terminal; otherwise a plain line at the start, every few seconds and at the end, with the
    number of failed points."""

    def __init__(self, total: int, initial: int, stream=None, interactive: bool | None = None,
                 label: str = "sweep", unit: str = "point"):
        self.total, self.done, self.failed = total, initial, 0
        self.display = _Progress(label, unit, stream, interactive, detail=lambda: f"{self.failed} failed")
        if self.display.interactive:
            self.display(initial, total, f"failed={self.failed}")
        else:
            self.display.done, self.display.total = initial, total
            self.display.line()
            self.display.start()

    def update(self, row: dict) -> None:
        self.done += 1
        if row.get("status") != "ok":
            self.failed += 1
        self.display(self.done, self.total, f"failed={self.failed}")

    def close(self) -> None:
        if not self.display.interactive and self.display.written != (self.done, self.total):
            self.display.line()
        self.display.close()


# ------------------------------------------------------------------------------ executors
def _run_serial(base_doc, todo: Iterable, batched: bool) -> Iterator[dict]:
    if not batched:  # one point at a time: an interrupted sweep keeps every finished point
        for index, assignment in todo:
            yield run_point(base_doc, assignment, index)
        return
    chunks = Chunker(todo)
    while chunk := chunks.next():
        rows, seconds = _timed_points(base_doc, chunk)
        chunks.record(len(chunk), seconds)
        yield from rows


def run_tasks(func, tasks: Iterable[tuple], jobs: int | None = None, dask_scheduler: str | None = None,
              shared: tuple = (), window: int | None = None) -> Iterator[tuple[Any, Any]]:
    """``(key, func(*shared, *args))`` for every ``(key, args)`` of ``tasks``, in completion order:
    the one executor of every verb that runs many independent jobs (the sweep and uncertainty
    points of :func:`execute`, the records of a diagnosed test campaign,
    :func:`designcalc.app.diagnose.per_record_findings`).

    ``jobs`` local worker processes (default: the CPU count; spawned, no fork of a possibly
    threaded parent: ``func`` and the arguments must pickle), ``jobs=1`` in this process (lazily,
    in the order of ``tasks``), or the dask.distributed scheduler at ``dask_scheduler``
    (:func:`connect_dask`; each ``shared`` value is scattered to the workers once). At most
    ``window`` tasks are in flight (default ``2 * jobs``; on dask ``max(8, 4 * jobs)``); ``tasks``
    is read lazily, after the consumer has seen the results so far, so that it may adapt what it
    hands out next (the sweep's :class:`Chunker`).
    """
    if dask_scheduler:
        yield from _tasks_dask(func, tasks, dask_scheduler, shared, window or max(8, 4 * (jobs or 2)))
        return
    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise InputError("--jobs", jobs, "must be >= 1")
    if jobs == 1:
        for key, args in tasks:
            yield key, func(*shared, *args)
        return
    yield from _tasks_processes(func, tasks, jobs, shared, window or 2 * jobs)


def _tasks_processes(func, tasks: Iterable[tuple], jobs: int, shared: tuple, window: int) -> Iterator[tuple]:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    tasks = iter(tasks)
    ctx = multiprocessing.get_context("spawn")  # no fork of a possibly threaded parent
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        pending: dict = {}  # a bounded number of tasks in flight: memory independent of their number
        try:
            while True:
                while len(pending) < window and (task := next(tasks, None)) is not None:
                    key, args = task
                    pending[pool.submit(func, *shared, *args)] = key
                if not pending:
                    break
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    yield pending.pop(fut), fut.result()
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise


def _chunk_tasks(chunks: Chunker) -> Iterator[tuple]:
    """``(size, (chunk,))`` tasks of :func:`_timed_points` for :func:`run_tasks`, a chunk at a time
    as the executor asks for one."""
    while chunk := chunks.next():
        yield len(chunk), (chunk,)


def _run_processes(base_doc, todo: Iterable, jobs: int, total: int | None = None) -> Iterator[dict]:
    chunks = Chunker(todo, jobs, total)
    # a bounded number of chunks in flight (2 per worker): memory independent of the grid size
    for n, (rows, seconds) in run_tasks(_timed_points, _chunk_tasks(chunks), jobs, shared=(base_doc,),
                                        window=2 * jobs):
        chunks.record(n, seconds)
        yield from rows


def connect_dask(address: str):
    """A dask.distributed ``Client`` of the scheduler at ``address``; refuses (``--dask-scheduler``
    named) when dask.distributed is not installed or the scheduler cannot be reached. Used by
    sweeps and fits."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--dask-scheduler", address,
                         "needs dask.distributed: pip install 'designcalc[dask]'") from None
    try:
        return Client(address, timeout="20s")
    except (OSError, TimeoutError) as exc:
        raise InputError("--dask-scheduler", address, f"cannot connect to the scheduler ({exc})") from None


def _tasks_dask(func, tasks: Iterable[tuple], address: str, shared: tuple, window: int) -> Iterator[tuple]:
    client = connect_dask(address)
    from distributed import as_completed

    tasks = iter(tasks)
    try:
        # each shared value in a list: one future with a content-hashed key (scattering a dict
        # itself would scatter each table under its own name, "case", "inertia", ..., shared by
        # every client)
        common = [client.scatter([v], broadcast=True)[0] for v in shared]
        keys: dict = {}
        queue = as_completed()

        def submit() -> None:
            if (task := next(tasks, None)) is not None:
                key, args = task
                fut = client.submit(func, *common, *args, pure=False)
                keys[fut.key] = key
                queue.add(fut)

        for _ in range(window):
            submit()
        for fut in queue:
            result = fut.result()
            key = keys.pop(fut.key)
            fut.release()
            yield key, result
            submit()
    finally:
        client.close()


def _run_dask(base_doc, todo: Iterable, address: str, window: int, total: int | None = None) -> Iterator[dict]:
    chunks = Chunker(todo, window, total)
    for n, (rows, seconds) in run_tasks(_timed_points, _chunk_tasks(chunks), dask_scheduler=address,
                                        shared=(base_doc,), window=window):
        chunks.record(n, seconds)
        yield from rows


def execute(base_doc: dict, todo: Iterable, model: str, jobs: int | None = None,
            dask_scheduler: str | None = None, total: int | None = None) -> Iterator[dict]:
    """The rows of the points ``todo`` (``(index, assignment)`` pairs, :func:`run_points`), in
    completion order, on the executor chosen: a dask.distributed scheduler at ``dask_scheduler``,
    else ``jobs`` local worker processes (default: the CPU count), ``jobs=1`` in this process.
    ``total`` is the number of points in ``todo`` (chunk sizes share the work evenly).

    The one executor of every verb that runs many points of one base case: sweeps and
    uncertainty studies (:mod:`designcalc.uncertainty`).
    """
    if dask_scheduler:
        return _run_dask(base_doc, todo, dask_scheduler, window=max(8, 4 * (jobs or 2)), total=total)
    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise InputError("--jobs", jobs, "must be >= 1")
    if jobs == 1:
        return _run_serial(base_doc, todo, has_batch(model))
    return _run_processes(base_doc, todo, jobs, total)


# ------------------------------------------------------------------------------ the sweep
@dataclass(frozen=True)
class SweepSummary:
    """What a call to :func:`run_sweep` did."""

    n_points: int
    n_from_disk: int
    n_computed: int
    n_failed: int
    xlsx: Path
    csv: Path
    #: the main metric of the model over the points that have it (:data:`MAIN_METRIC`):
    #: ``(column, lowest, highest, unit, points with a value)``, None when no point has it
    main_range: tuple | None = None


def run_and_store(base_doc: dict, todo, model: str, jobs, dask_scheduler, total: int, n_from_disk: int,
                  points_path, bar) -> int:
    """Run the points not yet on disk (:func:`execute`) and append each row to the points file
    (:class:`PointWriter`) as it finishes, updating the progress ``bar``; the one loop of every
    verb that runs many points of a base case (sweep, uncertainty). Returns the number computed."""
    rows = iter(()) if n_from_disk >= total else \
        execute(base_doc, todo, model, jobs, dask_scheduler, total - n_from_disk)
    writer = PointWriter(points_path)
    computed = 0
    try:
        for row in rows:
            writer.write(row)
            computed += 1
            bar.update(row)
    finally:
        writer.close()
        bar.close()
    return computed


def run_sweep(case, varies: list[Vary], out_dir: str | Path, jobs: int | None = None,
              dask_scheduler: str | None = None, progress: bool | None = None,
              stream=None, command: str | None = None, max_points: int = DEFAULT_MAX_POINTS) -> SweepSummary:
    """Run (or resume) a sweep and write ``sweep.xlsx`` and ``sweep.csv``.

    Parameters
    ----------
    case : Case
        The base case (:func:`designcalc.files.cases.load_case`).
    varies : list of Vary
        From :func:`parse_vary`.
    out_dir : path
        Output directory; a sweep already there (same base case and grid) is resumed.
    jobs : int, optional
        Local worker processes (default: CPU count); 1 runs in this process.
    dask_scheduler : str, optional
        Address of a dask.distributed scheduler; the points run there instead.
    progress : bool, optional
        Force the tqdm bar on (True) or the log lines (False); default: bar on a terminal.
    max_points : int
        Refuse a larger grid (default :data:`DEFAULT_MAX_POINTS`; at most :data:`MAX_POINTS`).
    """
    out_dir = Path(out_dir)
    units = sweep_units(case.info.model)
    varies = check_varies(case, varies)
    n = grid_size(varies)
    if n > min(max_points, MAX_POINTS):
        raise InputError("--vary", " ".join(v.spec for v in varies),
                         f"the grid has {n:,} points, more than {min(max_points, MAX_POINTS):,}"
                         + (f"; allow it with --max-points {n} (at most {MAX_POINTS:,})" if n <= MAX_POINTS else ""))
    out_dir.mkdir(parents=True, exist_ok=True)  # after the checks: a refused sweep leaves no directory
    manifest = manifest_of(case, varies)
    # the units of the manifest's own numbers (files.output_units) and of the sweep table's
    # columns: "inputs" (the varied paths) and "metrics" (looked up by sweep.column_unit)
    manifest = with_units("sweep-manifest", manifest, extra={
        "inputs": {v.path: ascii_unit(v.unit) for v in varies},
        "metrics": {k: ascii_unit(u) for k, u in units.items()}})
    with locked_run(out_dir, "sweep.lock", "sweep", POINTS):
        return _run_locked(case, varies, out_dir, manifest, n, jobs, dask_scheduler, progress, stream, command)


@contextmanager
def locked_run(out_dir: Path, lock_name: str, what: str, points_name: str):
    """Hold the lock ``lock_name`` of ``out_dir`` (:func:`_lock`) for a run of many points (a sweep,
    an uncertainty study: ``what``), and undo the run's files when a refusal ends it before any
    point was stored: the files that were not in ``out_dir`` before (the lock, the manifest of
    :func:`resume_or_start`, temporaries) are removed, so a refused run leaves its ``--out`` as it
    found it and the corrected run is not taken for a different one (issue 26 item 7). Once points
    are stored (``points_name`` not empty) everything is kept for the resume."""
    out_dir = Path(out_dir)
    before = set(os.listdir(out_dir))
    lock = _lock(out_dir, lock_name, what)  # refused here: another run holds it; nothing is touched
    try:
        yield
    except DesignCalcError:
        points = out_dir / points_name
        if points_name in before or not points.exists() or points.stat().st_size == 0:
            for name in set(os.listdir(out_dir)) - before:
                if (out_dir / name).is_file():
                    (out_dir / name).unlink(missing_ok=True)
        raise
    finally:
        lock.close()


def _lock(out_dir: Path, name: str = "sweep.lock", what: str = "sweep"):
    """An exclusive lock on ``DIR/sweep.lock`` (``name``) so that two sweeps (or two studies of
    another verb that runs points, ``what``) never append to one directory."""
    fh = open(out_dir / name, "a+")
    try:
        import fcntl

        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except ImportError:  # not POSIX: no locking
        pass
    except OSError:
        fh.close()
        raise InputError("--out", str(out_dir), f"another {what} is running in this directory") from None
    return fh


def resume_or_start(out_dir: Path, manifest_path: Path, points_path: Path, manifest: dict, same, different: str,
                    outputs: Iterable[str] = ()) -> None:
    """Resume the run in ``out_dir`` when its manifest describes the same run (``same(old, new)``),
    start it (write the manifest) when the directory holds none, and refuse a different run
    (``different`` says what it is) or points without a manifest: the one rule of every verb that
    runs many points into a directory (sweep, uncertainty). Call it holding the lock
    (:func:`locked_run`): a run resumed or started removes the temporaries an interrupted atomic
    write of its ``outputs`` left (:func:`designcalc.files.outputs.remove_stale_temporaries`)."""
    from .files.outputs import remove_stale_temporaries, write_json

    if manifest_path.exists():
        if not same(json.loads(manifest_path.read_text()), manifest):
            raise InputError("--out", str(out_dir), f"holds {different}; choose another directory or delete it")
    elif points_path.exists():
        raise InputError("--out", str(out_dir), f"holds {points_path.name} without {manifest_path.name}; delete it "
                                                "or choose another directory")
    else:
        write_json(manifest_path, manifest)
    remove_stale_temporaries(out_dir, outputs)


def _run_locked(case, varies, out_dir, manifest, n, jobs, dask_scheduler, progress, stream,
                command) -> SweepSummary:
    mpath, ppath = out_dir / MANIFEST, out_dir / POINTS
    resume_or_start(out_dir, mpath, ppath, manifest, _same_sweep, "a different sweep (other base case or grid)",
                    OUTPUTS)
    done = recover_points(ppath)
    n_from_disk = len(done)
    todo = ((i, a) for i, a in grid(varies) if i not in done)
    base_doc = si_document(case)  # units parsed once per sweep, not once per point
    jobs = jobs or (None if dask_scheduler else os.cpu_count() or 1)
    computed = run_and_store(base_doc, todo, case.info.model, jobs, dask_scheduler, n, n_from_disk, ppath,
                             Progress(n, n_from_disk, stream, progress))
    xlsx, csv_path, failed, main_range = write_outputs(case, varies, out_dir, manifest,
                                           executor=_executor_text(jobs, dask_scheduler, n_from_disk >= n),
                                           n_from_disk=n_from_disk, command=command)
    return SweepSummary(n, n_from_disk, computed, failed, xlsx, csv_path, main_range)


def _executor_text(jobs, dask_scheduler, nothing_to_do) -> str:
    if nothing_to_do:
        return "none (every point was already on disk)"
    if dask_scheduler:
        return f"dask.distributed at {dask_scheduler}"
    return "serial (this process)" if jobs == 1 else f"local processes ({jobs} jobs)"


def _atomic_path(target: Path):
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    return Path(tmp)


def _commit(tmp: Path, target: Path) -> None:
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files; outputs get the usual mode
    os.replace(tmp, target)


def _prepend_bom(path: Path) -> None:
    """Put the UTF-8 byte order mark in front of a file (streamed through a second temporary)."""
    import shutil

    tmp = _atomic_path(path)
    with open(path, "rb") as src, open(tmp, "wb") as dst:
        dst.write(BOM.encode("utf-8"))
        shutil.copyfileobj(src, dst)
    os.replace(tmp, path)


def provenance(case, varies, manifest, executor: str, n_from_disk: int, n_failed: int,
               command: str | None) -> list[tuple[str, str]]:
    """Key/value rows of the provenance sheet."""
    import numpy
    import pandas
    import scipy

    from ._version import __version__

    return [
        ("tool", f"designcalc {__version__}"),
        ("date", _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")),
        ("command", command or " ".join(sys.argv)),
        ("case id", case.id),
        ("model", case.info.model),
        ("case file", str(case.path) if case.path else "(none)"),
        ("case file SHA-256", case.sha256),
        *[(f"vary {k + 1}", f"{v.spec}  ->  {len(v.values)} values") for k, v in enumerate(varies)],
        ("grid points", str(manifest["n_points"])),
        ("points found on disk (resumed)", str(n_from_disk)),
        ("failed points", str(n_failed)),
        ("executor (last run)", executor),
        ("analysis", f"designcalc.run(case): the '{DEFAULT_ANALYSIS[case.info.model]}' analysis of model "
                     f"'{case.info.model}', its scalar metrics"),
        ("python", sys.version.split()[0]),
        ("platform", platform.platform()),
        ("numpy / scipy / pandas", f"{numpy.__version__} / {scipy.__version__} / {pandas.__version__}"),
        ("points file", POINTS),
    ]


def _cell(value):
    """A value for openpyxl/CSV (lists or dicts should not occur; stringify defensively)."""
    if isinstance(value, (list, dict, tuple)):
        return json.dumps(value)
    return value


def main_column(model: str, columns: list[str]) -> str | None:
    """The column of the model's main metric (:data:`MAIN_METRIC`; a pattern ``NAME.*`` takes the
    first such column), None when the sweep has none."""
    pattern = MAIN_METRIC.get(model)
    if pattern is None:
        return None
    if pattern.endswith(".*"):
        return next((c for c in columns if c.startswith(pattern[:-1])), None)
    return pattern if pattern in columns else None


def _header_cells(ws, columns: list[str], head: list[str]) -> list:
    """The header row of the ``results`` sheet: each column's key and unit as the cell's value (the
    same as the CSV) and, where the label table knows the key, its human label as the cell's note
    (:func:`designcalc.labels.key_label`: ``inertia.J`` -> "flywheel inertia J")."""
    from openpyxl.cell import WriteOnlyCell
    from openpyxl.comments import Comment

    from .labels import key_label

    cells = []
    for column, text in zip(columns, head):
        cell = WriteOnlyCell(ws, value=text)
        label = key_label(column)
        if label != column:
            cell.comment = Comment(label, "designcalc")
        cells.append(cell)
    return cells


def write_outputs(case, varies, out_dir: Path, manifest: dict, executor: str,
                  n_from_disk: int, command: str | None = None) -> tuple[Path, Path, int, tuple | None]:
    """Write ``sweep.csv`` and ``sweep.xlsx`` atomically, streaming rows from the JSONL file;
    returns their paths, the number of failed points and the range of the main metric
    (:attr:`SweepSummary.main_range`)."""
    from openpyxl import Workbook

    ppath = out_dir / POINTS
    names, offsets = _index_points(ppath) if ppath.exists() else ([], [])
    columns = ordered_columns(names, [v.path for v in varies])
    main = main_column(case.info.model, columns)
    seen: list[float] = []
    head = headers(columns, manifest["units"]["inputs"], manifest["units"]["metrics"])
    failed = 0
    xlsx_target, csv_target = out_dir / "sweep.xlsx", out_dir / "sweep.csv"
    tmp_csv, tmp_xlsx = _atomic_path(csv_target), _atomic_path(xlsx_target)
    try:
        from openpyxl.utils import get_column_letter

        wb = Workbook(write_only=True)
        ws = wb.create_sheet("results")
        ws.freeze_panes = "B2"  # keep the headers and the point numbers in view
        for k, h in enumerate(head, start=1):
            ws.column_dimensions[get_column_letter(k)].width = max(10, min(40, len(h) + 2))
        ws.append(_header_cells(ws, columns, head))
        ascii_only = True
        with open(tmp_csv, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow(head)
            for row in _iter_rows(ppath, offsets):
                if row.get("status") != "ok":
                    failed += 1
                if main is not None and isinstance(row.get(main), (int, float)) and math.isfinite(row[main]):
                    seen.append(float(row[main]))
                values = [_cell(row.get(c)) for c in columns]
                ws.append(values)
                cells = ["" if v is None else (repr(v) if isinstance(v, float) else v) for v in values]
                ascii_only = ascii_only and all(not isinstance(v, str) or v.isascii() for v in cells)
                writer.writerow(cells)
        if not ascii_only:  # an error message with θ or N·m: UTF-8 with a BOM, so spreadsheets read it as such
            _prepend_bom(tmp_csv)
        base = wb.create_sheet("base case")
        base.append(["path", "as given", "value used (SI)", "unit"])
        for key in ("id", "title", "model", "source", "notes"):
            base.append([f"case.{key}", str(getattr(case.info, key)), None, None])
        for f in walk_fields(case.validated, case.document):
            given = "(default)" if f.given is None else (f.given if isinstance(f.given, (str, int, float)) else json.dumps(f.given))
            used = f.value if isinstance(f.value, (int, float, str)) or f.value is None else json.dumps(jsonable(f.value))
            base.append([f.path, given, used, si_unit(f.kind) if f.kind else (
                ", ".join(si_unit(k) for k in f.element_kinds) if f.element_kinds else None)])
        prov = wb.create_sheet("provenance")
        prov.append(["key", "value"])
        for k, v in provenance(case, varies, manifest, executor, n_from_disk, failed, command):
            prov.append([k, v])
        wb.save(tmp_xlsx)
        _commit(tmp_csv, csv_target)
        _commit(tmp_xlsx, xlsx_target)
    finally:
        for tmp in (tmp_csv, tmp_xlsx):
            if tmp.exists():
                tmp.unlink()
    main_range = None if not seen else (main, min(seen), max(seen), column_unit(main, manifest["units"]["metrics"]),
                                        len(seen))
    return xlsx_target, csv_target, failed, main_range


#: the atomic-file helpers by public names (other verbs that write big outputs row by row)
atomic_path, commit_file = _atomic_path, _commit

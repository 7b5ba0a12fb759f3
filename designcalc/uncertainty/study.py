"""An uncertainty study: a case, its tolerances, a sample of built parts, one row of metrics each.

The sample is a design in the unit hypercube (:mod:`.design`) mapped to the tolerances' values
(:mod:`.distributions`). Sample k is exactly a sweep point: the base case's SI document with the
drawn values written at their parameter paths, validated like a case file and run by the
application layer. The points run on the sweep's one executor (:func:`designcalc.sweep.execute`:
serial, local processes or dask.distributed, the batch paths of the model kinds that have one)
and each row is the sweep's row (:func:`designcalc.sweep.run_points`), so a sample row holds
exactly the metrics of a sweep row.

Files (all in the output directory):

* ``uncertainty.manifest.json``: what the study is (base-case hash, tolerances, N, seed,
  design); written first, a directory holds one study.
* ``samples.points.jsonl``: one JSON line per finished sample in completion order, flushed as
  samples finish (the sweep's :class:`~designcalc.sweep.PointWriter`); an interrupted study
  resumes from it (:func:`designcalc.sweep.recover_points`), finished samples are not recomputed.
* ``samples.csv`` and ``samples.parquet``: written atomically at the end, streamed from the JSONL
  file in sample order (one row in memory at a time; parquet in row groups).
* ``summary.json``: the statistics, probabilities and sensitivities (:mod:`.summary`).
* ``uncertainty.lock``: an exclusive lock while the study runs.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

from .. import sweep as sw
from ..app.analyses import sweep_units
from ..errors import InputError
from ..files.paths import si_document
from .design import SAMPLINGS, SENSITIVITIES, n_rows, saltelli_role, unit_design
from .distributions import Tolerance, check_tolerances

MANIFEST = "uncertainty.manifest.json"
POINTS = "samples.points.jsonl"
LOCK = "uncertainty.lock"
OUTPUTS = ("samples.csv", "samples.parquet", "summary.json", MANIFEST, POINTS, LOCK)
#: rows per parquet row group (memory of the writer: one group)
ROW_GROUP = 10_000


@dataclass(frozen=True)
class StudySummary:
    """What a call to :func:`run_uncertainty` did."""

    n_samples: int
    n_rows: int
    n_from_disk: int
    n_computed: int
    n_failed: int
    csv: Path
    parquet: Path
    summary: Path
    tolerances: tuple


def design_values(tolerances: list[Tolerance], n: int, sampling: str, sensitivity: str, seed: int) -> np.ndarray:
    """The drawn values [SI], shape (rows, D): the unit design through each tolerance's inverse CDF."""
    u = unit_design(n, len(tolerances), sampling, sensitivity, seed)
    return np.column_stack([t.ppf(u[:, j]) for j, t in enumerate(tolerances)])


def manifest_of(case, tolerances: list[Tolerance], n: int, sampling: str, sensitivity: str, seed: int) -> dict:
    return {
        "format": "designcalc-uncertainty-1",
        "case_id": case.id,
        "model": case.info.model,
        "base_sha256": case.sha256,
        "tolerances": [t.describe() for t in tolerances],
        "samples": n,
        "n_rows": n_rows(n, len(tolerances), sensitivity),
        "sampling": "saltelli" if sensitivity == "sobol" else sampling,
        "sensitivity": sensitivity,
        "seed": seed,
    }


_SAME = ("format", "model", "base_sha256", "samples", "n_rows", "sampling", "sensitivity", "seed")


def _same_study(a: dict, b: dict) -> bool:
    return all(a.get(k) == b.get(k) for k in _SAME) and \
        [(t["path"], t["spec"]) for t in a.get("tolerances", [])] == \
        [(t["path"], t["spec"]) for t in b.get("tolerances", [])]


def run_uncertainty(case, tolerances: list[Tolerance], out_dir: str | Path, samples: int, seed: int = 0,
                    sampling: str = "lhs", sensitivity: str = "rank", limits: list | None = None,
                    jobs: int | None = None, dask_scheduler: str | None = None, progress: bool | None = None,
                    stream=None, command: str | None = None,
                    max_points: int = sw.DEFAULT_MAX_POINTS) -> StudySummary:
    """Run (or resume) an uncertainty study and write ``samples.csv``, ``samples.parquet`` and
    ``summary.json``.

    Parameters
    ----------
    case : Case
        The base case.
    tolerances : list of Tolerance
        From :func:`designcalc.uncertainty.distributions.parse_tolerance`.
    out_dir : path
        Output directory; a study already there (same case, tolerances, N, seed, design) is resumed.
    samples : int
        N [-]: the samples of a plain design, the base samples of the Saltelli design
        (``sensitivity="sobol"``: N·(D + 2) runs).
    seed : int
        Seed of the design [-] (and of the bootstrap of the Sobol' intervals).
    sampling : str
        ``lhs`` (default) or ``sobol``.
    sensitivity : str
        ``rank`` (Spearman rank correlations on the plain design) or ``sobol`` (Sobol' indices on
        the Saltelli design).
    limits : list of Limit, optional
        Probabilities to report (:func:`designcalc.uncertainty.summary.parse_limit`).
    jobs, dask_scheduler, progress, stream
        As for :func:`designcalc.sweep.run_sweep`.
    max_points : int
        Refuse a study of more runs (default as sweeps; at most :data:`designcalc.sweep.MAX_POINTS`).
    """
    from .summary import check_limits, write_summary

    if sampling not in SAMPLINGS:
        raise InputError("--sampling", sampling, f"must be one of {', '.join(SAMPLINGS)}")
    if sensitivity not in SENSITIVITIES:
        raise InputError("--sensitivity", sensitivity, f"must be one of {', '.join(SENSITIVITIES)}")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise InputError("--samples", samples, "must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise InputError("--seed", seed, "must be an integer in 0..2^63-1")
    tolerances = check_tolerances(case, tolerances)
    limits = check_limits(case, limits or [])
    rows_total = n_rows(samples, len(tolerances), sensitivity)
    cap = min(max_points, sw.MAX_POINTS)
    if rows_total > cap:
        what = f"{samples} x ({len(tolerances)} + 2) = {rows_total:,} runs" if sensitivity == "sobol" else f"{rows_total:,} runs"
        raise InputError("--samples", samples, f"gives {what}, more than {cap:,}"
                         + (f"; allow it with --max-points {rows_total}" if rows_total <= sw.MAX_POINTS else ""))
    values = design_values(tolerances, samples, sampling, sensitivity, seed)  # refuses a bad N (power of 2)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)  # after the checks: a refused study leaves no directory
    manifest = manifest_of(case, tolerances, samples, sampling, sensitivity, seed)
    manifest["units"] = {"inputs": {t.path: t.unit for t in tolerances}, "metrics": sweep_units(case.info.model)}
    with sw.locked_run(out_dir, LOCK, "uncertainty study", POINTS):
        mpath, ppath = out_dir / MANIFEST, out_dir / POINTS
        sw.resume_or_start(out_dir, mpath, ppath, manifest, _same_study,
                           "a different uncertainty study (other case, tolerances, samples, seed or design)",
                           OUTPUTS)
        done = sw.recover_points(ppath)
        n_from_disk = len(done)
        todo = ((k, tuple((t.target, float(values[k, j]), float(values[k, j])) for j, t in enumerate(tolerances)))
                for k in range(rows_total) if k not in done)
        base_doc = si_document(case)
        jobs = jobs or (None if dask_scheduler else os.cpu_count() or 1)
        computed = sw.run_and_store(base_doc, todo, case.info.model, jobs, dask_scheduler, rows_total, n_from_disk,
                                    ppath, sw.Progress(rows_total, n_from_disk, stream, progress,
                                                       label="uncertainty", unit="sample"))
        roles = [t.path for t in tolerances] if sensitivity == "sobol" else None
        csv_path, parquet_path, failed = write_tables(out_dir, manifest, roles)
        summary_path = write_summary(case, tolerances, out_dir / "summary.json", parquet_path, manifest,
                                     limits, base_doc, command=command)
    return StudySummary(samples, rows_total, n_from_disk, computed, failed, csv_path, parquet_path, summary_path,
                        tuple(tolerances))


# ------------------------------------------------------------------------------ tables
def _index(path: Path) -> tuple[list[str], list[tuple[int, int]], dict[str, set]]:
    """One pass over the JSONL: column names in first-appearance order, (sample, offset) sorted and
    the Python types of each column's non-null values."""
    names: dict[str, None] = {}
    types: dict[str, set] = {}
    offsets = []
    with open(path, "rb") as fh:
        offset = 0
        for line in fh:
            row = json.loads(line)
            for k, v in row.items():
                names.setdefault(k, None)
                if v is not None:
                    types.setdefault(k, set()).add(type(v))
            offsets.append((int(row["point"]), offset))
            offset += len(line)
    offsets.sort()
    return list(names), offsets, types


_TEXT = ("status", "error", "matrix")


def _arrow_type(name: str, types: set):
    import pyarrow as pa

    if name in _TEXT or str in types or list in types or dict in types:
        return pa.string()
    if types == {bool}:
        return pa.bool_()
    if types == {int}:
        return pa.int64()
    return pa.float64()


def table_columns(out_dir: Path, manifest: dict, roles: list[str] | None):
    """(columns, headers with units, row iterator, arrow types) of the samples table: ``sample``
    (the row index), [``matrix`` for a Saltelli design], the drawn values under their paths,
    ``status``, ``error``, the metrics (the sweep's column order and headers)."""
    ppath = out_dir / POINTS
    names, offsets, types = _index(ppath) if ppath.exists() else ([], [], {})
    inputs = [t["path"] for t in manifest["tolerances"]]
    columns = sw.ordered_columns(names, inputs)
    units = manifest["units"]
    head = sw.headers(columns, units["inputs"], units["metrics"])
    head[0] = "sample"
    if roles is not None:
        columns.insert(1, "matrix")
        head.insert(1, "matrix")
        types["matrix"] = {str}

    def rows() -> Iterator[dict]:
        for row in sw._iter_rows(ppath, offsets):
            if roles is not None:
                row["matrix"] = saltelli_role(int(row["point"]), roles)
            yield row

    return columns, head, rows, {c: _arrow_type(c, types.get(c, set())) for c in columns}


def write_tables(out_dir: Path, manifest: dict, roles: list[str] | None) -> tuple[Path, Path, int]:
    """Write ``samples.csv`` and ``samples.parquet`` atomically, rows in sample order streamed from
    the JSONL file (parquet in row groups of :data:`ROW_GROUP`); returns the paths and the number
    of failed samples."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns, head, rows, types = table_columns(out_dir, manifest, roles)
    schema = pa.schema([pa.field(h, types[c]) for c, h in zip(columns, head)])
    csv_target, pq_target = out_dir / "samples.csv", out_dir / "samples.parquet"
    tmp_csv, tmp_pq = sw.atomic_path(csv_target), sw.atomic_path(pq_target)
    failed = 0
    try:
        writer = pq.ParquetWriter(tmp_pq, schema)
        group: list[list] = [[] for _ in columns]

        def flush():
            if group[0]:
                arrays = [pa.array([_arrow_value(v, types[c]) for v in col], type=types[c])
                          for c, col in zip(columns, group)]
                writer.write_table(pa.Table.from_arrays(arrays, schema=schema))
                for col in group:
                    col.clear()

        with open(tmp_csv, "w", newline="", encoding="utf-8") as fh:
            out = csv.writer(fh, lineterminator="\n")
            out.writerow(head)
            for row in rows():
                if row.get("status") != "ok":
                    failed += 1
                values = [sw._cell(row.get(c)) for c in columns]
                out.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in values])
                for col, v in zip(group, values):
                    col.append(v)
                if len(group[0]) >= ROW_GROUP:
                    flush()
        flush()
        writer.close()
        sw.commit_file(tmp_csv, csv_target)
        sw.commit_file(tmp_pq, pq_target)
    finally:
        for tmp in (tmp_csv, tmp_pq):
            if tmp.exists():
                tmp.unlink()
    return csv_target, pq_target, failed


def _arrow_value(v, arrow_type):
    import pyarrow as pa

    if v is None:
        return None
    if arrow_type == pa.string():
        return v if isinstance(v, str) else json.dumps(v)
    if arrow_type == pa.float64():
        return float(v)
    return v


def load_samples(out_dir: str | Path):
    """The samples table as a pandas DataFrame (sample order, headers with units), read from
    ``samples.parquet``."""
    import pandas as pd

    return pd.read_parquet(Path(out_dir) / "samples.parquet")

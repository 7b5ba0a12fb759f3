"""Where a fit evaluates its points: serially, in local worker processes or on a dask cluster.

Each executor is a ``map(f, points) -> list`` that keeps the order of the points, so that a seeded
search gives the same result on every executor (the search is :func:`designcalc.optimize.global_search`,
differential evolution with deferred updating: a whole generation is evaluated at once).
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from typing import Callable, Iterator


@contextmanager
def point_mapper(jobs: int | None = None, dask_scheduler: str | None = None) -> Iterator[tuple[Callable, str]]:
    """``(map, description)``: ``jobs`` local processes (default: the CPU count; 1 = serial in
    this process) or the dask.distributed scheduler at ``dask_scheduler``."""
    if dask_scheduler:
        from ..sweep import connect_dask

        client = connect_dask(dask_scheduler)
        try:
            def dask_map(f, points):
                return client.gather(client.map(f, list(points), pure=False))

            yield dask_map, f"dask.distributed at {dask_scheduler}"
        finally:
            client.close()
        return
    jobs = jobs or os.cpu_count() or 1
    if jobs == 1:
        yield (lambda f, points: list(map(f, points))), "serial"
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn")  # no fork of a possibly threaded parent
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        def process_map(f, points):
            points = list(points)
            return list(pool.map(f, points, chunksize=max(1, len(points) // (4 * jobs))))

        yield process_map, f"{jobs} local processes"

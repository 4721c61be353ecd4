"""Sweeps of independent cases on Dask: an embedded cluster by default, an existing one by
address; every result kept as it arrives, so that an interrupted sweep resumes.

:func:`run_sweep` submits each case not yet in the store as its own task to
``dask.distributed`` (a ``LocalCluster`` of one single-threaded process per core, or the
scheduler at ``scheduler``), shows a progress bar, and appends each result to a JSON-lines
store the moment it arrives (flushed and synced). A case whose result is already stored is
not run again; a worker lost mid-case has that case rerun by Dask elsewhere (its result
arrives once); a result is stored under its case's key once, whatever happens.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from .errors import ProblemError


def read_store(path: Path) -> dict[str, dict]:
    """The results in a store, by case key (a torn last line, from a crash, is ignored)."""
    results: dict[str, dict] = {}
    if not path.exists():
        return results
    with open(path, encoding="utf-8") as lines:
        for line in lines:
            try:
                row = json.loads(line)
            except ValueError:
                continue
            results.setdefault(row["key"], row)
    return results


def append_result(path: Path, row: dict) -> None:
    """Append one result as one line, flushed to disk before returning."""
    with open(path, "a", encoding="utf-8") as out:
        out.write(json.dumps(row) + "\n")
        out.flush()
        os.fsync(out.fileno())


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator:
    """A ``dask.distributed.Client``: of the cluster at ``scheduler`` (an address such as
    ``tcp://host:8786``), else of an embedded ``LocalCluster`` with ``workers`` processes (one
    per available core), each single-threaded, no dashboard; closed at the end."""
    import logging

    from dask.distributed import Client, LocalCluster

    for name in ("distributed", "distributed.worker", "distributed.scheduler",
                 "distributed.nanny", "distributed.core"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as err:
            raise ProblemError(f"no Dask scheduler answers at {scheduler}: {err}") from None
        try:
            yield client
        finally:
            client.close()
        return
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else \
            (os.cpu_count() or 1)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_sweep(cases: Sequence, task: Callable, *, store: Path, key: Callable = lambda c: c.key,
              scheduler: str | None = None, workers: int | None = None,
              progress: bool = True, shared: Sequence = ()) -> list[dict]:
    """Run ``task(*shared, case)`` for every case not in ``store`` on Dask; return every
    case's result, in case order. ``shared`` (e.g. the chain and the controller) is sent to
    the workers once. ``workers=0``: in this process, no Dask (for debugging and tests)."""
    done = read_store(store)
    todo = [c for c in cases if key(c) not in done]
    if todo and workers == 0:
        for case in _bar(todo, progress):
            row = task(*shared, case)
            if row["key"] not in done:
                append_result(store, row)
                done[row["key"]] = row
    elif todo:
        from dask.distributed import as_completed

        with dask_client(scheduler, workers) as client:
            scattered = [client.scatter(s, broadcast=True) for s in shared]
            futures = [client.submit(task, *scattered, case, key=f"case-{key(case)}", pure=False)
                       for case in todo]
            for future in _bar(as_completed(futures), progress, total=len(todo)):
                row = future.result()
                if row["key"] not in done:
                    append_result(store, row)
                    done[row["key"]] = row
    missing = [key(c) for c in cases if key(c) not in done]
    if missing:
        raise ProblemError(f"{len(missing)} cases have no result (first: {missing[0]})")
    return [done[key(c)] for c in cases]


def _bar(items, show: bool, total: int | None = None):
    """``items`` behind a progress bar on stderr (tqdm), or as they are."""
    if not show:
        return items
    from tqdm import tqdm

    return tqdm(items, total=total, unit="case", dynamic_ncols=True, mininterval=1.0)

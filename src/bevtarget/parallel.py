"""One executor for every batch of simulations (database build, sweeps, Sobol samples).

``map_unordered(fn, items, workers=None, scheduler=None)`` yields ``(index, result)``
as jobs finish:

* ``scheduler=None``: local processes (``concurrent.futures.ProcessPoolExecutor``,
  ``workers`` defaults to all cores), or in-process when ``workers == 1``;
* ``scheduler="tcp://host:8786"``: a Dask distributed cluster (``dask-scheduler`` and
  ``dask-worker`` started by the user, see README); ``scheduler="local"`` starts a
  throw-away local Dask cluster (used by the tests).

``fn`` must be a module-level function (picklable). Each worker process compiles the
numba kernels once (they are cached on disk, so this is a load, not a compile).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any


def default_workers() -> int:
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - non-Linux
        return max(os.cpu_count() or 1, 1)


def _chunks(items: list[Any], size: int) -> list[tuple[int, list[Any]]]:
    return [(i, items[i : i + size]) for i in range(0, len(items), size)]


def _run_chunk(fn: Callable[[Any], Any], start: int, chunk: list[Any]) -> list[tuple[int, Any]]:
    return [(start + k, fn(x)) for k, x in enumerate(chunk)]


def map_unordered(
    fn: Callable[[Any], Any],
    items: Iterable[Any],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk_size: int = 4,
) -> Iterator[tuple[int, Any]]:
    """Apply ``fn`` to every item in parallel; yield (index, result) in completion order."""
    items = list(items)
    if not items:
        return
    if scheduler:
        yield from _map_dask(fn, items, scheduler, chunk_size)
        return
    n = workers or default_workers()
    if n <= 1 or len(items) == 1:
        for i, x in enumerate(items):
            yield i, fn(x)
        return
    chunks = _chunks(items, chunk_size)
    ex = ProcessPoolExecutor(max_workers=n)
    finished = False
    try:
        pending = {ex.submit(_run_chunk, fn, s, c) for s, c in chunks}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield from fut.result()
        finished = True
    finally:
        # on an early stop (Ctrl-C, an error, the caller leaving the loop) drop the queued jobs
        ex.shutdown(wait=finished, cancel_futures=not finished)


SCHEDULER_TIMEOUT_S = 5.0  # an unreachable scheduler fails after this, not after Dask's 20-30 s default
_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")


def check_scheduler(address: str) -> str:
    """``address`` if it can name a Dask scheduler ('local' or scheme://host:port), else InputError."""
    from urllib.parse import urlsplit

    from bevtarget.errors import InputError

    a = str(address).strip()
    if a == "local":
        return a
    if not a.startswith(_SCHEMES):
        raise InputError(f"--scheduler '{address}': not a Dask scheduler address; give 'local' or "
                         f"tcp://HOST:PORT (e.g. tcp://10.0.0.5:8786)")
    try:
        u = urlsplit(a)
        port = u.port
    except ValueError as exc:
        raise InputError(f"--scheduler '{address}': {exc}") from None
    if a.startswith(("tcp://", "tls://")) and (not u.hostname or port is None):
        raise InputError(f"--scheduler '{address}': needs a host and a port, e.g. tcp://10.0.0.5:8786")
    return a


def _map_dask(fn: Callable[[Any], Any], items: list[Any], scheduler: str, chunk_size: int) -> Iterator[tuple[int, Any]]:
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=min(2, default_workers()), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        from bevtarget.errors import InputError

        try:
            client = Client(check_scheduler(scheduler), timeout=f"{SCHEDULER_TIMEOUT_S:g}s")
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot reach the Dask scheduler within "
                             f"{SCHEDULER_TIMEOUT_S:g} s ({type(exc).__name__}: {exc})") from None
    try:
        futs = [client.submit(_run_chunk, fn, s, c, pure=False) for s, c in _chunks(items, chunk_size)]
        for fut in as_completed(futs):
            yield from fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

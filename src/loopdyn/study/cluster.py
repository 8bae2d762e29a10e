"""Sweeps on Dask (``dask.distributed``, the optional extra ``loopdyn[distributed]``).

Each chunk of designs is one Dask task running :func:`~loopdyn.study.sweep.run_chunk`, the
function the serial sweep runs, so the rows are the same to the last bit; they are put back
in the designs' order whatever order the chunks finish in.

Faults.  When a worker process dies its running tasks go back to the scheduler and run again
elsewhere (a killed worker costs time, not designs; every chunk's rows are taken exactly
once).  A task that has been on ``distributed.scheduler.allowed-failures`` + 1 dying workers
comes back as ``KilledWorker``: such a chunk is split in two and both halves are submitted
again, down to single designs; a single design that still kills its workers is a row with
status ``'crashed'``, never retried for ever.
"""
from __future__ import annotations

import logging
import os
import uuid

from ..errors import ModelError
from .sweep import CRASHED, failed_rows, failure_kind, run_chunk


def local_cluster(workers=None):
    """A ``Client`` on a new ``LocalCluster`` of ``workers`` processes (default one per core),
    one thread each, no dashboard."""
    from distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=int(workers or os.cpu_count() or 1), threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster)


def _client(client):
    """``(client, owned)``: 'local' starts a cluster (owned: closed after), a string is a
    scheduler address, anything else is taken as a ``distributed.Client``."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ModelError("sweeps on Dask need dask.distributed: pip install 'loopdyn[distributed]'") from None
    if client == "local":
        return local_cluster(), True
    if isinstance(client, str):
        from distributed import Client
        try:
            return Client(client, timeout=30), True
        except (OSError, TimeoutError) as exc:
            raise ModelError(f"no Dask scheduler at {client!r} ({exc})") from None
    return client, False


def run_on_dask(client, shipped, job, names, values, chunks, report) -> list:
    """The rows of every chunk ``(start, stop)`` of ``values``, computed on Dask, in order."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker
    client, owned = _client(client)
    token = uuid.uuid4().hex[:12]
    rows = {}

    def submit(s, e):
        return client.submit(run_chunk, shipped, job, names, values[s:e], key=f"loopdyn-sweep-{token}-{s}-{e}",
                             pure=False)
    try:
        pending = {submit(s, e): (s, e) for s, e in chunks}
        queue = as_completed(list(pending))
        for future in queue:
            s, e = pending.pop(future)
            if future.status == "finished":
                rows[s] = future.result()
            elif isinstance(future.exception(), KilledWorker) and e - s > 1:
                mid = (s + e) // 2                         # split: the designs that do not crash get through
                for part in ((s, mid), (mid, e)):
                    new = submit(*part)
                    pending[new] = part
                    queue.add(new)
                continue
            else:
                exc = future.exception()
                kind = CRASHED if isinstance(exc, KilledWorker) else failure_kind(exc)
                why = (f"the design killed the worker process that ran it, every time it was tried ({exc})"
                       if kind == CRASHED else exc)
                rows[s] = failed_rows(e - s, kind, why)
            future.release()
            report(e - s)
    finally:
        if owned:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    return [row for s in sorted(rows) for row in rows[s]]

"""Sweeps on Dask (``dask.distributed``, the optional extra ``loopdyn[distributed]``).

Each chunk of designs is one Dask task running :func:`~loopdyn.studies.sweep.run_chunk`, the
function the serial sweep runs, so the rows are the same to the last bit; they are put back
in the designs' order whatever order the chunks finish in.

Faults.  When a worker process dies its running tasks go back to the scheduler and run again
elsewhere (a killed worker costs time, not designs; every chunk's rows are taken exactly
once).  A task that has been on ``distributed.scheduler.allowed-failures`` + 1 dying workers
comes back as ``KilledWorker``: such a chunk is split in two and both halves are submitted
again, down to single designs.  A worker's death counts against every task it held, the
innocent ones queued beside the culprit too, so a single design is judged in quarantine: after
the other chunks, alone on the cluster, one at a time; one that still kills its workers there is
a row with status ``'crashed'``, never retried for ever.
"""
from __future__ import annotations

import copy
import logging
import os
import uuid

from ..errors import ModelError
from .sweep import CRASHED, failed_rows, failure_kind, one_line, run_chunk


# The local cluster's workers as lean as the process pool's (measured, same chunks, processor
# time per design: +20 % with Dask's defaults, equal with these):
# * the nanny's MALLOC_TRIM_THRESHOLD_ also fixes glibc's mmap threshold, so every array of
#   128 KB or more a design allocates is a fresh mmap (~75 page faults a design); a sweep frees
#   its few arrays per design at once and needs no trimming;
# * the statistical profiler samples every thread's stack each 10 ms, and the event loop's
#   tick, memory and system monitors wake each 20, 100 and 500 ms: monitoring a long compute.
LOCAL_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                "distributed.worker.profile.enabled": False,
                "distributed.admin.tick.interval": "1s",
                "distributed.worker.memory.monitor-interval": "1s",
                "distributed.admin.system-monitor.interval": "2s"}


def require():
    """The ``distributed`` module, or :class:`ModelError` saying how to install it."""
    try:
        import distributed
    except ImportError:
        raise ModelError("sweeps on Dask need dask.distributed: pip install 'loopdyn[distributed]'") from None
    return distributed


def local_cluster(workers=None):
    """A ``Client`` on a new ``LocalCluster`` of ``workers`` processes (default one per core),
    one thread each, its HTTP server on a free port (the scheduler always starts one; 8787 may be
    taken); :func:`disconnect` (or ``with``) closes both."""
    distributed = require()
    import dask
    with dask.config.set(LOCAL_CONFIG):       # the nannies read their environment now, ...
        cluster = distributed.LocalCluster(n_workers=int(workers or os.cpu_count() or 1), threads_per_worker=1,
                                           processes=True, dashboard_address=":0", silence_logs=logging.ERROR,
                                           config=copy.deepcopy(dask.config.config))   # ... and a restart this
    return distributed.Client(cluster)


def connect(address=None, workers=None) -> tuple:
    """``(client, where)``: the Dask scheduler at ``address``, else a new local cluster of
    ``workers`` processes; ``where`` says which, for a summary line."""
    if address is None:
        client = local_cluster(workers)
        return client, f"on a Dask LocalCluster of {len(client.scheduler_info()['workers'])} worker processes"
    try:
        return require().Client(address, timeout=30), f"on the Dask scheduler at {address}"
    except (OSError, TimeoutError, ValueError) as exc:
        raise ModelError(f"no Dask scheduler at {address!r} ({one_line(exc)})") from None


def disconnect(client) -> None:
    """Close ``client`` and the local cluster it started, if any."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def _client(client) -> tuple:
    """``(client, owned)``: 'local' starts a cluster, a string is a scheduler address (both
    owned: closed after the sweep); anything else is a ``distributed.Client`` of the caller's."""
    if client == "local" or isinstance(client, str):
        return connect(None if client == "local" else client)[0], True
    require()
    return client, False


def run_on_dask(client, shipped, job, prepared, names, values, chunks, report) -> list:
    """The rows of every chunk ``(start, stop)`` of ``values``, computed on Dask, in order."""
    as_completed = require().as_completed
    from distributed.scheduler import KilledWorker
    client, owned = _client(client)
    token = uuid.uuid4().hex[:12]
    rows, suspects = {}, []

    def submit(s, e, tag=""):
        return client.submit(run_chunk, shipped, job, prepared, names, values[s:e], pure=False,
                             key=f"loopdyn-sweep-{token}-{s}-{e}{tag}")

    def settle(future, s, e, queue, pending, alone):
        """Take a finished chunk's rows, or split it, or (a single design) quarantine it."""
        exc = future.exception() if future.status != "finished" else None
        result = future.result() if exc is None else None
        future.release()
        if exc is None:
            rows[s] = result
        elif isinstance(exc, KilledWorker) and e - s > 1:
            mid = (s + e) // 2                             # split: the designs that do not crash get through
            for part in ((s, mid), (mid, e)):
                new = submit(*part)
                pending[new] = part
                queue.add(new)
            return
        elif isinstance(exc, KilledWorker) and not alone:
            suspects.append(s)
            return
        else:
            kind = CRASHED if isinstance(exc, KilledWorker) else failure_kind(exc)
            why = (f"the design killed the worker process that ran it alone, every time it was tried ({exc})"
                   if kind == CRASHED else exc)
            rows[s] = failed_rows(e - s, kind, why)
        report(e - s)

    try:
        pending = {submit(s, e): (s, e) for s, e in chunks}
        queue = as_completed(list(pending))
        for future in queue:
            settle(future, *pending.pop(future), queue, pending, alone=False)
        for s in suspects:                                 # quarantine: one design, nothing else running
            future = submit(s, s + 1, "-alone")
            queue = as_completed([future])
            settle(next(iter(queue)), s, s + 1, queue, {}, alone=True)
    finally:
        if owned:
            disconnect(client)
    return [row for s in sorted(rows) for row in rows[s]]

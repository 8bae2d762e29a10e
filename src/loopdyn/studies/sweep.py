"""``sweep(model, designs, task)``: one task run on many designs, a table of the results.

The task's parameter-free preparation (a trajectory's samples) is done once, here; the designs
are cut into chunks of consecutive rows; a chunk is the unit of work, the same in-process and on
Dask (:mod:`loopdyn.studies.cluster`), so both give the same numbers to the last bit.  Per chunk:
the designs' reference assemblies carried from the nominal one in one batch
(:func:`~loopdyn.assemble_designs`), then the task per design on a model sharing the nominal
one's compiled code (:meth:`~loopdyn.NumericModel.with_params`).  A design that
fails (assembly, a singular configuration, a limit, any exception of the task) is a row with
its ``status`` and ``message``; it never loses the others.
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np

from ..native.threads import one_thread
from ..errors import (AssemblyError, LimitError, LoopdynError, ModelError, SingularConfigurationError,
                      UnderactuatedError)
from .designs import design_table
from .parameters import design_models, parameter_vectors
from .shipped import Shipped
from .tasks import task as make_task

# the failure kinds of the status column, by the exception a design raised (first match)
FAILURES = ((AssemblyError, "assembly"), (SingularConfigurationError, "singular"), (LimitError, "limit"),
            (UnderactuatedError, "underactuated"), (ModelError, "model"), (LoopdynError, "failed"),
            (Exception, "error"))
CRASHED = "crashed"          # the design killed every worker process that ran it
MAX_CHUNK = 64


def failure_kind(exc) -> str:
    return next(kind for cls, kind in FAILURES if isinstance(exc, cls))


def one_line(text) -> str:
    return " | ".join(ln.strip() for ln in str(text).splitlines() if ln.strip())


def default_chunk(designs: int) -> int:
    """Designs per chunk: about 16 chunks, at most ``MAX_CHUNK`` designs each (a function of
    the count alone, so every scheduler cuts the same chunks)."""
    return max(1, min(MAX_CHUNK, math.ceil(designs / 16)))


def _row(metrics, status="ok", message="", wall=0.0) -> tuple:
    return metrics, status, message, wall


def failed_rows(count, status, message) -> list:
    return [_row({}, status, one_line(message)) for _ in range(count)]


def run_chunk(shipped: Shipped, job, prepared, names, values) -> list:
    """Rows ``(metrics, status, message, wall time [s])`` of the designs ``values``
    (c, len(names)): the batched assembly once, then the task per design (``prepared`` what
    ``job.prepare`` gave).  The wall time is the design's own plus its share of the chunk's
    common work.  One thread per batched call: the designs are what a sweep spreads over cores."""
    with one_thread():
        return _run_chunk(shipped, job, prepared, names, values)


def _run_chunk(shipped, job, prepared, names, values) -> list:
    t0 = time.perf_counter()
    model = shipped.model()
    try:
        designs, messages = design_models(model, parameter_vectors(model, names, values))
    except Exception as exc:  # noqa: BLE001 - every design of the chunk is a failing row, the sweep goes on
        return failed_rows(len(values), failure_kind(exc), exc)
    common = (time.perf_counter() - t0) / max(len(values), 1)
    rows = []
    for design, why in zip(designs, messages):
        t1 = time.perf_counter()
        if design is None:
            rows.append(_row({}, "assembly", one_line(why), common))
            continue
        try:
            metrics = dict(job.evaluate(design, prepared))
            status, message = str(metrics.pop("status", "ok")), one_line(metrics.pop("message", ""))
            rows.append(_row(metrics, status, message, common + time.perf_counter() - t1))
        except Exception as exc:  # noqa: BLE001 - a failing design is a row with its reason
            rows.append(_row({}, failure_kind(exc), one_line(exc), common + time.perf_counter() - t1))
    return rows


def _chunks(count, size) -> list:
    return [(s, min(s + size, count)) for s in range(0, count, size)]


PROGRESS_STEPS = 20          # at most this many progress lines per sweep (one per 5 % of the designs)


def _reporter(progress, total):
    """``progress(message)`` after a completed chunk that takes the count of designs done past the
    next 1/PROGRESS_STEPS of ``total``; True writes the lines to stderr."""
    if progress is True:
        progress = lambda msg: print(f"  … {msg}", file=sys.stderr, flush=True)   # noqa: E731
    done = [0, 0, 0]               # chunks, designs, lines

    def report(rows: int):
        done[0] += 1
        done[1] += rows
        if progress and done[1] * PROGRESS_STEPS >= (done[2] + 1) * total:
            done[2] = done[1] * PROGRESS_STEPS // total
            progress(f"sweep: {done[1]}/{total} designs ({done[0]} chunks)")
    return report


def sweep(model, designs, task, client=None, chunk=None, progress=None, **options):
    """Run ``task`` on every design; a ``pandas.DataFrame`` with one row per design, in the
    designs' order: the design's parameters, the task's metrics (NaN where it failed),
    ``status`` ('ok' or the failure kind: 'assembly', 'singular', 'limit', 'model', 'failed',
    'error', 'crashed', or a simulation's 'singular'/'failed'), ``message`` and ``wall_time``
    [s].  ``df.attrs['units']`` maps columns to SI units.

    designs: a DataFrame or a mapping ``{parameter: (D,) values}`` (see :func:`grid`,
    :func:`latin_hypercube`); other parameters keep the model's values.  Unknown names raise
    :class:`ModelError` before any work.
    task: a name (``'inverse_dynamics'``, ``'workspace'``, ``'simulate'``) with ``options``
    (e.g. ``trajectory='circle'``), a task object (:func:`loopdyn.studies.tasks.task`) or a
    function ``f(model) -> {metric: value}``.
    client: None (serial, in this process), ``'local'`` (a Dask ``LocalCluster`` of one worker
    process per core, closed after), a scheduler address, or a ``distributed.Client``.  The
    workers are spawned processes: a script that starts a local cluster needs the usual
    ``if __name__ == "__main__":`` guard.
    chunk: designs per chunk (default :func:`default_chunk`); the table does not depend on the
    scheduler, only on the chunks.
    progress: a callable receiving a line as chunks complete (at most ``PROGRESS_STEPS``), or
    True for stderr.
    """
    names, values = design_table(model, designs)
    job = make_task(task, **options)
    job.check(model)
    size = int(chunk) if chunk is not None else default_chunk(len(values))
    if size < 1:
        raise ModelError(f"sweep: chunk must be at least 1 design, got {chunk!r}")
    chunks = _chunks(len(values), size)
    if client is not None:
        from .cluster import require
        require()                                      # before any work
    prepared = job.prepare(model)
    shipped = Shipped(model)
    report = _reporter(progress, len(values))
    if client is None:
        rows = []
        for s, e in chunks:
            rows += run_chunk(shipped, job, prepared, names, values[s:e])
            report(e - s)
    else:
        from .cluster import run_on_dask
        rows = run_on_dask(client, shipped, job, prepared, names, values, chunks, report)
    return _table(model, job, names, values, rows)


def _table(model, job, names, values, rows):
    import pandas as pd
    metric_names = list(dict.fromkeys(k for metrics, *_ in rows for k in metrics))
    data = {name: values[:, j] for j, name in enumerate(names)}
    for key in metric_names:
        column = [metrics.get(key, np.nan) for metrics, *_ in rows]
        data[key] = np.array(column, dtype=float) if all(isinstance(v, (int, float)) for v in column) else column
    data["status"] = [r[1] for r in rows]
    data["message"] = [r[2] for r in rows]
    data["wall_time"] = np.array([r[3] for r in rows], dtype=float)
    frame = pd.DataFrame(data)
    units = _parameter_units(model)
    metric_units = job.units(model)
    frame.attrs["units"] = ({n: units.get(n, "") for n in names} | {k: metric_units.get(k, "") for k in metric_names}
                            | {"status": "", "message": "", "wall_time": "s"})
    return frame


def _parameter_units(model) -> dict:
    mech = model.symbolic.mechanism
    return {p.name: p.unit or "" for p in getattr(mech, "parameters", ())}

"""How many threads a batched compiled call (inverse kinematics, inverse dynamics, the forward
right-hand side) splits its samples over.

The samples are cut into contiguous chunks, eight a thread, which the threads take in order as
each becomes free, each thread with its own work arrays; the results are bit for bit those of one
thread whatever the count (``runtime.c``, ``in_blocks``).
The count is the ``threads=`` keyword of the algorithms (:func:`takes_threads`), else ``$LOOPDYN_THREADS``, else the
cores this process may run on; below :data:`MIN_SAMPLES` samples per thread the default uses
fewer threads, as starting one costs more than it saves there.
"""
from __future__ import annotations

import contextlib
import contextvars
import functools
import os

from ..errors import ModelError

# a second thread costs 40-80 µs of processor time to start and join and saves half the batch:
# with the 2RSS+PPaP's 0.7-1.7 µs per sample that pays from ~50-120 samples on an idle machine.
# On a busy one the new thread waits for a core, and two threads were slower than one up to
# ~4,000 samples (benchmarks/run.py's thread table, load 1.5-5 on 2 cores): a default thread gets
# this many samples at least
MIN_SAMPLES = 1024


def cores() -> int:
    """Cores available to this process (its affinity mask, not the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):            # not Linux
        return os.cpu_count() or 1


# the ``threads=`` of the algorithm running, for the compiled calls it makes (None: the default)
_ASKED = contextvars.ContextVar("loopdyn_threads", default=None)

_NOTE = """
    ``threads``: how many threads the compiled batch splits its samples over (same results bit
    for bit; default ``$LOOPDYN_THREADS``, else the cores available, fewer for small batches)."""


@contextlib.contextmanager
def _scoped(threads):
    """Batched compiled calls made inside use ``threads`` unless a call says otherwise."""
    token = _ASKED.set(threads)
    try:
        yield
    finally:
        _ASKED.reset(token)


def one_thread():
    """A context in which batched compiled calls use one thread unless told otherwise: for work
    already spread over processes (a sweep's chunks), where more would oversubscribe the cores."""
    return _scoped(1)


def takes_threads(algorithm):
    """``algorithm(model, ...)`` also taking ``threads=``, which every batched compiled call
    made during it uses."""

    @functools.wraps(algorithm)
    def run(*args, threads=None, **kw):
        if threads is None:
            return algorithm(*args, **kw)
        with _scoped(_positive(threads, "threads")):
            return algorithm(*args, **kw)

    run.__doc__ = (algorithm.__doc__ or "").rstrip() + "\n" + _NOTE
    return run


def thread_count(samples: int, threads: int | None = None) -> int:
    """Threads for a batch of ``samples``: ``threads`` (or that of the running algorithm's
    ``threads=``) when given, at most one per sample; else ``$LOOPDYN_THREADS`` or
    :func:`cores`, with at least :data:`MIN_SAMPLES` samples each."""
    threads = _ASKED.get() if threads is None else threads
    if threads is None:
        env = os.environ.get("LOOPDYN_THREADS", "").strip()
        wanted = _positive(env, "LOOPDYN_THREADS") if env else None
        if samples < 2 * MIN_SAMPLES:              # one thread whatever the cores: no system call
            return 1
        return min(wanted or cores(), samples // MIN_SAMPLES)
    return max(1, min(_positive(threads, "threads"), samples))


def _positive(value, name) -> int:
    try:
        n = int(value)
    except (TypeError, ValueError):
        n = 0
    if n < 1 or (isinstance(value, float) and value != n):
        raise ModelError(f"{name} must be a positive whole number of threads, got {value!r}")
    return n

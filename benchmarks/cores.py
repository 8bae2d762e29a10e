"""What the machine's two cores give at the moment: the controls for the thread ratios.

* :func:`kernel`: a compiled kernel of independent floating-point multiply-adds (no memory
  traffic, no locks, no allocation; one thread, or two taking half the work each).
* :func:`twice_at_once`: a call run on two threads at once, each call its own work. For a
  one-thread batch of loopdyn's (whose compiled part releases the GIL) that is what the machine
  gives that very code with nothing shared: the most two threads of it can reach.

On a virtual machine whose vCPUs the host shares with others, two threads of the kernel reach
anywhere from 1.2x to 2x of one, minute to minute: a thread ratio of loopdyn's means something
only beside the controls of the same moment (``targets.py`` runs them in the same rounds).

    python benchmarks/cores.py          # the kernel's ratio, 12 rounds of ~2.5 ms calls
"""
from __future__ import annotations

import ctypes
import sys
import tempfile
import threading
import time
from pathlib import Path

from loopdyn.cache import cache_dir
from loopdyn.native.library import build, compiler

# eight independent chains: the floating-point units' throughput, not one chain's latency, decides,
# as in the generated code's long straight lines
SOURCE = r"""
#include <pthread.h>
typedef struct { long n; double out; } job;
static void *work(void *arg) {
    job *j = arg;
    double x[8] = {1, 2, 3, 4, 5, 6, 7, 8}, s = 0;
    for (long i = 0; i < j->n; i++)
        for (int k = 0; k < 8; k++) x[k] = x[k] * 0.999999 + 1e-9;
    for (int k = 0; k < 8; k++) s += x[k];
    j->out = s;
    return 0;
}
double ld_spin(long n, int threads) {
    job a = {n - (threads > 1 ? n / 2 : 0), 0}, b = {n / 2, 0};
    pthread_t th;
    if (threads < 2) { work(&a); return a.out; }
    if (pthread_create(&th, 0, work, &b)) { work(&b); work(&a); return a.out + b.out; }
    work(&a);
    pthread_join(th, 0);
    return a.out + b.out;
}
"""


def kernel():
    """``spin(n, threads)``: n rounds of eight multiply-adds on 1 or 2 threads (None without a
    compiler)."""
    if compiler() is None:
        return None
    try:
        path = build(SOURCE, cache_dir() / "bench")
    except OSError:
        path = build(SOURCE, Path(tempfile.mkdtemp(prefix="loopdyn-cores-")))
    lib = ctypes.CDLL(str(path))
    lib.ld_spin.restype, lib.ld_spin.argtypes = ctypes.c_double, [ctypes.c_long, ctypes.c_int]
    return lib.ld_spin


def twice_at_once(fn):
    """``fn()`` on two threads at once, each its own call; returns when both have."""
    go = threading.Barrier(2)

    def other():
        go.wait()
        fn()

    th = threading.Thread(target=other)
    th.start()
    go.wait()
    try:
        fn()
    finally:
        th.join()


def sized(spin, seconds) -> int:
    """The ``n`` for which one thread of ``spin`` takes about ``seconds``."""
    n, took = 10_000, 0.0
    while took < 1e-3:
        n *= 4
        t0 = time.perf_counter()
        spin(n, 1)
        took = time.perf_counter() - t0
    return max(1, int(n * seconds / took))


def main(rounds=12, seconds=2.5e-3):
    spin = kernel()
    if spin is None:
        print("no C compiler")
        return 1
    n = sized(spin, seconds)
    took = {1: [], 2: []}
    for r in range(rounds):
        for threads in ((1, 2) if r % 2 else (2, 1)):
            t0 = time.perf_counter()
            spin(n, threads)
            took[threads].append(time.perf_counter() - t0)
    pairs = sorted(a / b for a, b in zip(took[1], took[2]))
    print(f"a C kernel of {seconds * 1e3:.1f} ms, {rounds} rounds: 1 / 2 threads, ratio of least "
          f"{min(took[1]) / min(took[2]):.2f}x, median of pairs {pairs[len(pairs) // 2]:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""What the machine's two cores give at the moment: the controls for the thread ratios.

* :func:`kernel`: a compiled kernel of twelve independent multiply-add chains held in registers
  (no loads or stores in its loop, no locks, no allocation) on one thread, or on two taking half
  the rounds each, as loopdyn's batches split their samples.
* :class:`TwiceAtOnce`: a call run on two threads at once, each call its own work (so twice the
  work of one call), the second thread started once and released at each call. For a one-thread
  batch of loopdyn's (whose compiled part releases the GIL) that is what the machine gives that
  very code with nothing shared between the two; the Python around each call runs in turn (the
  GIL), as it runs once around a batch on two threads.

On a virtual machine whose vCPUs the host shares with others, two threads of the kernel reach
anywhere from 1.2x to 2x of one, minute to minute: a thread ratio of loopdyn's means something
only beside the controls of the same moment (``targets.py`` runs them in the same rounds).

    python benchmarks/machine.py        # the kernel's ratio, 12 rounds of ~2.5 ms calls
"""
from __future__ import annotations

import ctypes
import statistics
import sys
import threading
import time

from loopdyn.native.library import build, compiler

# twelve chains in locals, which -O2 keeps in registers: their sum is read once at the end, so no
# round is left out; -std=c99 keeps the multiply and the add apart (no contraction)
SOURCE = r"""
#include <pthread.h>
typedef struct { long n; double out; } job;
static void *work(void *arg) {
    job *j = arg;
    double a = 1, b = 2, c = 3, d = 4, e = 5, f = 6, g = 7, h = 8, i = 9, k = 10, l = 11, m = 12;
    for (long r = 0; r < j->n; r++) {
        a = a * 0.999999 + 1e-9; b = b * 0.999999 + 1e-9; c = c * 0.999999 + 1e-9; d = d * 0.999999 + 1e-9;
        e = e * 0.999999 + 1e-9; f = f * 0.999999 + 1e-9; g = g * 0.999999 + 1e-9; h = h * 0.999999 + 1e-9;
        i = i * 0.999999 + 1e-9; k = k * 0.999999 + 1e-9; l = l * 0.999999 + 1e-9; m = m * 0.999999 + 1e-9;
    }
    j->out = a + b + c + d + e + f + g + h + i + k + l + m;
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
    """``spin(n, threads)``: n rounds of twelve multiply-adds on 1 or 2 threads (None without a
    C compiler)."""
    if compiler() is None:
        return None
    lib = ctypes.CDLL(str(build(SOURCE)))
    lib.ld_spin.restype, lib.ld_spin.argtypes = ctypes.c_double, [ctypes.c_long, ctypes.c_int]
    return lib.ld_spin


class TwiceAtOnce:
    """``fn()`` on two threads at once at each call, each its own call; returns when both have
    (the second thread's exception, if any, raised here)."""

    def __init__(self, fn):
        self.fn, self.go, self.done, self.error = fn, threading.Barrier(2), threading.Barrier(2), None
        threading.Thread(target=self._other, daemon=True).start()

    def _other(self):
        while True:
            self.go.wait()
            try:
                self.fn()
            except Exception as exc:          # noqa: BLE001 - handed to the caller
                self.error = exc
            finally:
                self.done.wait()

    def __call__(self):
        self.go.wait()
        try:
            self.fn()
        finally:
            self.done.wait()
        if self.error is not None:
            error, self.error = self.error, None
            raise error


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
    pairs = statistics.median(a / b for a, b in zip(took[1], took[2]))
    print(f"a C kernel of {seconds * 1e3:.1f} ms, {rounds} rounds: 1 / 2 threads, ratio of least "
          f"{min(took[1]) / min(took[2]):.2f}x, median of pairs {pairs:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())

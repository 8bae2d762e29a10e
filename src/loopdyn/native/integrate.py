"""Direct dynamics in compiled code: the DOP853 of ``runtime.c`` behind a call shaped like the
reference path's, so the solver layer (:mod:`loopdyn.solve.direct`) drives either alike.

The compiled loop integrates one partition at a time and returns to Python to re-choose a
partition, to empty its output buffer, at progress marks, at the end, and at least every
:data:`PAUSE_CPU` seconds of processor time, so a Ctrl-C (which Python raises only once the C
call has returned) stops a run within that time.  What to do at those returns (which partition,
whether a segment may start) the solver layer decides, through the ``rules`` it passes in:
this module does not import it.
"""
from __future__ import annotations

import ctypes

import numpy as np

_D = ctypes.POINTER(ctypes.c_double)
PAUSE_CPU = 0.2        # [s] of processor time between returns to Python
CAPACITY = 1024       # output samples between returns (a return costs ~20 µs, 1024 steps ~10 ms)
PAUSE_NFEV = 0         # ... or this many evaluations (0: no count; tests set it to check resuming)


def simulate(lib, model, span, q, u, chosen, tau, rec, opts, report, rules, law=None):
    """Integrate from ``span[0]`` to ``span[1]`` [s] with the compiled DOP853.

    lib: the model's :class:`~loopdyn.native.library.Library`.
    q, u: (n,) consistent initial state; chosen: ``(ind_q, ind_u, kappa)`` its partition.
    tau: (k,) constant inputs, unless ``law``: an input law's compiled form (evaluated in C at each
    evaluation; :meth:`~loopdyn.native.library.Library.set_law`).  rec: the recorder (``add(t, q, u)``, ``t_eval``, ``next``).
    opts: ``rtol, atol, max_step, cond_limit, min_step`` [s], ``max_nfev`` (all evaluations of
    the run).
    report: called with the time at each return; ``report.stop`` is where to pause next.
    rules: ``choose(q, t) -> (ind_q, ind_u, kappa)``, ``tolerance(q)`` (Newton's) and
    ``cannot_start(q, u, t, ind_u, kappa)`` -> None or ``(status, message)`` for a segment that may
    not start.  (At a return on conditioning, the current partition's kappa is the loop's own
    ``sim.growth``, the same measure at the same state.)
    Returns ``(status, message, nfev (2,) [all, long double], partitions)``.
    """
    (t, t1), (ind_q, ind_u, kappa) = span, chosen
    out = _Output(lib, rec)
    sim = lib.Sim(t=t, t_end=min(report.stop, t1), rtol=opts["rtol"], atol=opts["atol"],
                  max_step=opts["max_step"], min_step=opts["min_step"], pause=PAUSE_NFEV,
                  pause_cpu=PAUSE_CPU, **out.fields())
    nfev, partitions, ctx = np.zeros(2, int), [], None      # evaluations, and those in long double
    while True:
        if ctx is None:
            stop = rules.cannot_start(q, u, sim.t, ind_u, kappa)
            if stop:
                return (*stop, nfev, partitions)
            partitions.append((sim.t, tuple(model.coordinate_names[i] for i in ind_q)))
            ctx = lib.context(sim.t, q, ind_q, ind_u, tau, rules.tolerance(q), law)
            sim.y[:] = list(np.concatenate([q[ind_q], u[ind_u]]))
            sim.have_f, sim.limit = 0, max(opts["cond_limit"], 4 * kappa)
            sim.max_nfev = max(1, opts["max_nfev"] - int(nfev[0]))     # what the run has left
        code = lib.simulate(ctx, sim)
        out.drain(sim)
        report(sim.t)
        if code == "pause" or (code == "ok" and sim.t < t1):
            sim.t_end = min(report.stop, t1)
            continue
        if code == "condition":
            q, u = np.array(ctx.q_ref), np.array(ctx.u)
            best = rules.choose(q, sim.t)
            if best[2] < sim.growth / 2:        # the partition's own kappa there, as the loop measured it
                nfev += (ctx.nfev, ctx.nfev_x)
                (ind_q, ind_u, kappa), ctx = best, None
            else:
                sim.limit = 4 * sim.growth      # a singular position: step across on this partition
            continue
        if code != "full":
            nfev += (ctx.nfev, ctx.nfev_x)
            return (*_status(code, sim.t, opts), nfev, partitions)


def gave_up(t, max_nfev) -> str:
    """The message of a run stopped by its evaluation budget (the same on both paths)."""
    return (f"gave up at t = {t:.6g} s after {max_nfev} evaluations (max_nfev): the motion is exploding, "
            "or needs a larger max_nfev")


def _status(code, t, opts):
    """``(status, message)`` of the compiled loop's final return code."""
    if code == "ok":
        return "finished", "reached the end of the interval"
    if code == "failed":
        return "failed", (f"integrator failed at t = {t:.6g} s: the step size fell below its minimum "
                          f"({opts['min_step']:.3g} s, or 10 ulp of t)")
    if code == "budget":
        return "failed", gave_up(t, opts["max_nfev"])
    if code == "memory":
        return "failed", f"stopped at t = {t:.6g} s: no memory for the compiled work arrays"
    return "singular", f"stopped at a singular configuration at t = {t:.6g} s (Newton or eq. 20 failed)"


class _Output:
    """Output buffers the compiled loop fills; emptied into the recorder whenever it returns."""

    def __init__(self, lib, rec):
        self.rec, self.n = rec, lib.n
        self.t_eval = None if rec.t_eval is None else np.ascontiguousarray(rec.t_eval, dtype=float)
        cap = CAPACITY if self.t_eval is None else max(1, min(CAPACITY, len(self.t_eval) - rec.next))
        self.t, self.q, self.u = np.empty(cap), np.empty((cap, lib.n)), np.empty((cap, lib.n))

    def fields(self) -> dict:
        d = {name: getattr(self, name).ctypes.data_as(_D) for name in ("t", "q", "u")}
        f = {"t_out": d["t"], "q_out": d["q"], "u_out": d["u"], "cap": len(self.t)}
        if self.t_eval is not None:
            f |= {"t_eval": self.t_eval.ctypes.data_as(_D), "n_eval": len(self.t_eval), "i_eval": self.rec.next}
        return f

    def drain(self, sim):
        k = sim.n_out
        self.rec.extend(self.t[:k], self.q[:k], self.u[:k])
        sim.n_out = 0
        if self.t_eval is not None:
            self.rec.next = sim.i_eval

"""Direct dynamics (eq. 20) by coordinate partitioning.

Only the independent coordinates and speeds are integrated; at every evaluation the
dependent coordinates are recovered by Newton on ``f(q) = 0`` and the dependent speeds
by ``u = B ū + d``, so ``|f(q)|`` stays at Newton's tolerance over the whole run instead
of drifting.  The accelerations solve the stacked system of eq. (20),

    [Bᵀ M]       [Bᵀ (Q τ - h)]
    [  J  ] u̇ =  [  -(J̇u + ẇ)  ].

Two paths run the same method.  The reference path steps one of SciPy's ``solve_ivp``
methods (``DOP853`` by default) one step at a time from Python, which lets the run change
partition when ``Ĵ`` grows ill-conditioned, report progress, and stop cleanly at a singular
configuration keeping every sample computed before it.  The native path (default where a C
compiler is present, the inputs are constant or an input law of :mod:`loopdyn.control` — a
table, a PD or computed-torque controller, evaluated in C too — and the method is DOP853) runs the same DOP853,
Newton and eq. (20) in compiled code (SciPy's coefficients and step control; output times are
hit by shortening a step instead of by dense output; :mod:`loopdyn.native.integrate`) and
returns to Python only to re-choose a partition (when the growth ``max |Ĵ⁻¹ J_I|`` of either
partition passes the limit), to empty its output buffer, at progress marks, every 0.2 s of
processor time (so Ctrl-C stops it) and at the end.

Near a singular position (where ``Ĵ``'s rows vanish together and rounding is amplified by each
of Newton, eq. 12 and eq. 20) both paths repeat an evaluation in long double
(:mod:`loopdyn.solve.extended`), and the compiled one also moves a step whose stage lands within
a hair of it; the README's "How direct dynamics keeps the constraints" tells the whole story.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from types import SimpleNamespace

import numpy as np
import scipy.linalg
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, Radau

from ..errors import LoopdynError, ModelError, SingularConfigurationError
from ..native import integrate
from ..native.library import native
from ..numerics import newton, row_scaled
from . import extended
from .initial import InitialState, initial_state
from .partition import (best_dependent, best_independent, choose_independent, complement, growth, partition,
                        partition_of, resolve_indices)
from .parameters import takes_params
from .tables import Tabular


_METHODS = {"DOP853": DOP853, "RK45": RK45, "RK23": RK23, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}
NEWTON_AIM = 1e-3       # the integrator's Newton aims this far below its tolerance (runtime.h: LD_NEWTON_AIM)
MASS_LIMIT = 1e12       # the row-scaled [BᵀM; J] of eq. (20) beyond this condition number: BᵀMB singular
MIN_STEP = 1e-12        # a step below this fraction of the interval fails the run


@dataclass(frozen=True)
class SimulationResult(Tabular):
    """Samples of a simulated motion: ``t`` (N,), ``q``, ``u`` (N, n), ``tau`` (N, k)."""

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    coordinate_names: tuple
    input_names: tuple
    status: str                 # 'finished' | 'singular' | 'failed'
    message: str
    nfev: int
    partitions: tuple           # (time, independent coordinate names) each time the partition changed
    max_residual: float         # max |f(q)| over the output samples
    nfev_extended: int = 0      # evaluations repeated in long double near singular positions
    initial: InitialState | None = None   # the state the run started from, and any projection
    coordinate_units: tuple = ()        # SI unit of each coordinate ('m', 'rad', …)
    input_units: tuple = ()             # SI unit of each input ('N', 'N m', …)

    @property
    def success(self) -> bool:
        return self.status == "finished"


class _Partitioned:
    """Right-hand side in the independent variables ``y = [q_I, u_I]`` of one partition."""

    def __init__(self, model, tau, q, ind_q, ind_u, tol, t):
        self.model, self.tau, self.tol = model, tau, tol
        self.ind_q, self.ind_u = ind_q, ind_u
        self.dep_q = complement(model.n, ind_q)
        self.nfev = self.nfev_x = 0
        self.spread0 = None
        self.accept(t, np.array(q, dtype=float), np.zeros(model.n))

    def accept(self, t, q, qd, qdd=None):
        """Newton starts from here: trial stages of a step never move the reference, so a stage
        that strays onto another assembly branch cannot drag the solution along.  Its guess is the
        second-order Taylor step of q with q̈ ≈ V u̇ (exact for the default speeds), as the runtime's;
        without ``qdd`` the first-order one."""
        self.t_ref, self.q_ref, self.qd_ref = t, q, qd
        self.qdd_ref = np.zeros_like(qd) if qdd is None else qdd

    def state(self, t, y):
        """Full ``q`` and ``u`` from the independent ones (Newton, then eq. 12)."""
        model = self.model
        nq = len(self.ind_q)
        dt = t - self.t_ref
        q = self.q_ref + dt * (self.qd_ref + 0.5 * dt * self.qdd_ref)
        q[self.ind_q] = y[:nq]
        if model.m_h:
            # aimed below the tolerance, as the runtime's: the leftover is noise in every stage
            q, r, it = newton(model, q, self.dep_q, t, tol=NEWTON_AIM * self.tol, max_iter=20)
            if not r <= 100 * self.tol:
                raise SingularConfigurationError("the position constraints (Newton failed, |f| = "
                                                 f"{r:.2e})", np.inf, q, t=t, names=model.coordinate_names)
        P = partition(model, q, self.ind_u, t, check=False)
        u = P.B @ y[nq:] + P.d
        return q, u, P

    def evaluate(self, t, y):
        """``q, u, q̇, u̇, V u̇`` (n,) at ``(t, y)``; repeated in long double where ``Ĵ``'s rows have
        spread apart (a singular position is near: see :mod:`loopdyn.solve.extended`)."""
        q, u, P = self.state(t, y)
        tau = self.tau(t, q, u)
        qd, ud, J, qdd = _accelerations(self.model, q, u, tau, t, P.B)
        spread = extended.row_spread(J) if self.model.m else 1.0
        self.spread0 = self.spread0 or spread
        if spread > extended.WINDOW * self.spread0:
            try:
                qx, ux, Bx = extended.state(self.model, q, y, self.ind_q, self.ind_u, t, self.tol)
                qdx, udx = _accelerations(self.model, qx, ux, tau, t, Bx, precise=True)[:2]
                q, u, qd, ud = (np.asarray(a, dtype=float) for a in (qx, ux, qdx, udx))
                self.nfev_x += 1
            except (np.linalg.LinAlgError, SingularConfigurationError):
                pass                                # keep the double answer
        return q, u, qd, ud, qdd

    budget = (np.inf, np.inf)       # evaluations allowed (max_nfev less those of earlier segments), max_nfev

    def __call__(self, t, y):
        self.nfev += 1
        if self.nfev > self.budget[0]:
            raise LoopdynError(integrate.gave_up(self.t_ref, self.budget[1]))
        try:
            q, u, qd, ud, qdd = self.evaluate(t, y)
        except SingularConfigurationError:
            # a trial stage off the reachable set: NaN makes the integrator reject the step and
            # shrink it; a real singularity is caught at the accepted states
            return np.full(len(y), np.nan)
        self._last = (t, y.copy(), q, u, qd, qdd)
        return np.concatenate([qd[self.ind_q], ud[self.ind_u]])

    def accepted(self, t, y):
        """Full ``q``, ``u`` at an accepted step, which becomes Newton's new reference.

        The Runge-Kutta methods end each step by evaluating the right-hand side at the new
        state (for the error estimate and the next step), so that evaluation is reused.
        """
        last = getattr(self, "_last", None)
        if last is not None and last[0] == t and np.array_equal(last[1], y):
            q, u, qd, qdd = last[2:]
        else:
            q, u, qd, _, qdd = self.evaluate(t, y)
        self.accept(t, q, qd, qdd)
        return q, u


def _accelerations(model, q, u, tau, t, B, precise=False):
    """``q̇ = V u + w`` and ``u̇`` from the stacked system of eq. (20), for one state, the ``J``
    they used, and ``V u̇`` (q̈ but for V̇u + ẇ: Newton's guess at the next stages); ``precise``:
    in long double (``q``, ``u``, ``B`` long double)."""
    M, h, Q, J, bias, V, wk = model.extended("dynamics", q, u, t) if precise else model.dynamics(q, u, t)
    BT = B.T
    A = np.vstack([BT @ M, J])                                     # eq. (20)
    b = np.concatenate([BT @ (Q @ tau - h), -bias])
    try:
        ud = (extended.solve if precise else np.linalg.solve)(A, b)
    except np.linalg.LinAlgError:
        raise SingularConfigurationError("[BᵀM; J] (eq. 20)", np.inf, q, t=t, names=model.coordinate_names) from None
    return V @ u + wk, ud, J, np.asarray(V @ ud, dtype=float)


def mass_conditioning(model, q, u, ind_u, t=0.0) -> float:
    """Condition number of the stacked matrix ``[BᵀM; J]`` of eq. (20) at one state, its rows
    scaled to unit size: infinite (or past 1e12) where the reduced mass matrix ``BᵀMB`` is
    singular, a motion of the independent speeds without inertia (massless bodies, a point-mass
    platform that can rotate), where ``u̇`` is not determined."""
    M, _, _, J = model.dynamics(q, u, t)[:4]          # B needs no w: the dynamics' J serves
    B = partition_of(J, np.zeros(model.m), list(ind_u), complement(model.n, ind_u), check=False).B
    A = np.vstack([B.T @ M, J])
    if not np.isfinite(A).all():                   # Ĵ exactly singular: B is NaN
        return np.inf
    s, info = scipy.linalg.lapack.dgesdd(row_scaled(A)[0], compute_uv=0)[1::2]
    return float(s[0] / s[-1]) if info == 0 and s[-1] > 0 else np.inf


@takes_params
def forward_dynamics(model, q, u, tau=None, t=0.0, independent=None):
    """``u̇`` (n,) at one consistent state under inputs ``tau`` (k,): eq. (20).

    ``independent``: names of the independent speeds used for ``B`` (the result does not
    depend on the choice); default the best-conditioned set.
    """
    q, u = np.asarray(q, dtype=float), np.asarray(u, dtype=float)
    ind = resolve_indices(model, independent) if independent is not None else choose_independent(model, q, t)
    tau = np.zeros(model.k) if tau is None else np.asarray(tau, dtype=float).reshape(model.k)
    return _accelerations(model, q, u, tau, t, partition(model, q, ind, t).B)[1]


def _input_function(tau, model, t_span=None):
    """``tau`` as a callable ``(t, q, u) -> (k,)``; an input law is checked against ``model`` and
    the run's ``t_span`` [s] whatever the backend and method (a :class:`ModelError` names the mismatch)."""
    k = model.k
    if _law(tau):
        tau.check(model, t_span)
        return tau                 # an input law: callable alike, and with a compiled form
    if callable(tau):
        return lambda t, q, u: np.asarray(tau(t, q, u), dtype=float).reshape(k)
    return _Constant(np.zeros(k) if tau is None else np.asarray(tau, dtype=float).reshape(k))


class _Constant:
    """Constant inputs τ (k,) as a function ``(t, q, u) -> τ``."""

    def __init__(self, tau):
        self.tau = tau

    def __call__(self, t, q, u):
        return self.tau


def _inputs_along(fun_tau, t, q, u, k) -> np.ndarray:
    """The inputs (N, k) at N samples: constant ones at once, any other law sample by sample."""
    if isinstance(fun_tau, _Constant):
        return np.tile(fun_tau.tau, (len(t), 1))
    return np.array([fun_tau(*row) for row in zip(t, q, u)]).reshape(len(t), k)


def _choose(model, q, t, prefer=None):
    """Independent coordinates (from ``∂f/∂q``) and speeds (from ``J``), best conditioned unless
    ``prefer`` names the independent speeds; also the conditioning of the partition.

    With non-holonomic rows (``m_h < m``) the two sets differ in size: ``n - m_h`` coordinates are
    integrated but only ``n - m`` speeds are independent, so a preferred set of speeds is completed
    to a set of coordinates by the best-conditioned dependent block of ``∂f/∂q``."""
    Phi, J = model.position(q, t)[1], model.velocity(q, t)[0]
    if prefer is None:
        ind_u = best_independent(J, model.m)
        ind_q = ind_u if _same(Phi, J) else best_independent(Phi, model.m_h)
    else:
        ind_u = resolve_indices(model, prefer)
        if len(ind_u) != model.n - model.m:
            raise ModelError(f"independent: {len(ind_u)} speeds named ({', '.join(map(str, prefer))}); "
                             f"{model.name!r} has n - m = {model.n - model.m} independent speeds")
        rest = complement(model.n, ind_u)
        dep_q = [rest[i] for i in best_dependent(Phi[:, rest], model.m_h)] if model.m_h < model.m else rest
        ind_q = complement(model.n, dep_q)
    return ind_q, ind_u, _kappa(model, q, t, ind_q, ind_u, Phi, J)


def _kappa(model, q, t, ind_q, ind_u, Phi=None, J=None) -> float:
    """Conditioning of a partition: the worse growth (:func:`~.partition.growth`) of the coordinate
    and the speed partitions, the measure the compiled runtime compares with the same limit
    (``Phi``, ``J``: ``∂f/∂q`` and ``J`` at ``q`` when already evaluated)."""
    if model.m_h and Phi is None:
        Phi = model.position(q, t)[1]
    if model.m and J is None:
        J = model.velocity(q, t)[0]
    kq = float(growth(Phi, ind_q, complement(model.n, ind_q))) if model.m_h else 1.0
    if model.m_h and list(ind_q) == list(ind_u) and _same(Phi, J):
        return kq
    ku = float(growth(J, ind_u, complement(model.n, ind_u))) if model.m else 1.0
    return max(kq, ku)


def _same(Phi, J) -> bool:
    """Whether ``∂f/∂q`` and ``J`` are the same matrix (holonomic rows, speeds ``u = q̇``): then
    one pivoted QR and one growth serve both partitions (a re-choice of the five-bar's partition
    mid-run took 150 µs, half of it the second of each)."""
    return Phi is not None and J is not None and Phi.shape == J.shape and np.array_equal(Phi, J)


class _Recorder:
    """Output samples: every accepted step, or the requested times from the dense output.  They
    are kept as blocks (the compiled loop hands over one block per call), joined once at the end."""

    def __init__(self, t_eval, t0):
        self.t_eval = None if t_eval is None else np.asarray(t_eval, dtype=float)
        self._blocks = []                   # (t (k,), q (k, n), u (k, n)), each its own copy
        self.next = 0 if self.t_eval is None else int(np.searchsorted(self.t_eval, t0))

    def add(self, t, q, u):
        self._blocks.append((np.array([t], dtype=float), np.array(q, dtype=float)[None], np.array(u, dtype=float)[None]))

    def extend(self, t, q, u):
        """Samples t (k,), q and u (k, n), copied."""
        if len(t):
            self._blocks.append((np.array(t, dtype=float), np.array(q, dtype=float), np.array(u, dtype=float)))

    def __len__(self):
        return sum(len(b[0]) for b in self._blocks)

    def last(self) -> tuple:
        """``(t, q, u)`` of the latest sample."""
        t, q, u = self._blocks[-1]
        return float(t[-1]), q[-1].copy(), u[-1].copy()

    def arrays(self, n) -> tuple:
        """``t (N,), q (N, n), u (N, n)`` of every sample."""
        if not self._blocks:
            return np.zeros(0), np.zeros((0, n)), np.zeros((0, n))
        return tuple(np.concatenate(parts) for parts in zip(*self._blocks))

    def step(self, solver, rhs, q, u):
        if self.t_eval is None:
            self.add(solver.t, q, u)
            return
        if self.next >= len(self.t_eval) or self.t_eval[self.next] > solver.t:
            return
        dense = solver.dense_output()          # costs evaluations: only for steps holding outputs
        while self.next < len(self.t_eval) and self.t_eval[self.next] <= solver.t:
            tk = self.t_eval[self.next]
            self.add(tk, *rhs.state(tk, dense(tk))[:2])
            self.next += 1


def _segment(model, rhs, solver, t1, limit, rec, report, min_step=0.0):
    """Step one partition until the end, a conditioning above ``limit[0]`` with a better partition
    at hand ('repartition'), or a failure.  Without a better one — a singular position, where
    every partition is singular (the N four-bar lying flat) — the limit is raised and the
    integrator steps across on the partition it has, its error control choosing the steps."""
    while solver.status == "running":
        msg = solver.step()
        if solver.status == "failed":
            return "failed", f"integrator failed at t = {solver.t:.6g} s: {msg}"
        if not np.isfinite(solver.y).all():
            return "failed", f"the state is not finite at t = {solver.t:.6g} s"
        if solver.t < t1 and solver.step_size < min_step:
            return "failed", (f"integrator failed at t = {solver.t:.6g} s: the step size fell below its minimum "
                              f"({min_step:.3g} s)")
        q, u = rhs.accepted(solver.t, solver.y)
        rec.step(solver, rhs, q, u)
        report(solver.t)
        kappa = _kappa(model, q, solver.t, rhs.ind_q, rhs.ind_u) if solver.t < t1 else 0.0
        if kappa > limit[0]:
            if _choose(model, q, solver.t)[2] < kappa / 2:
                return "repartition", ""
            limit[0] = 4 * kappa      # a singular position: every partition is bad, step across on this one
    return "finished", "reached the end of the interval"


@takes_params
def simulate(model, t_span, q0=None, u0=None, tau=None, t_eval=None, method="DOP853", rtol=1e-10, atol=1e-12,
             independent=None, cond_limit=4.0, max_step=np.inf, progress=None, backend="auto",
             project=False, max_nfev=1_000_000) -> SimulationResult:
    """Integrate the direct dynamics from ``t_span[0]`` to ``t_span[1]`` [s].

    q0: initial coordinates: (n,) values (all given), a mapping ``{name: value}`` (those held, the
    rest assembled from the reference assembly) or None (the reference assembly).
    u0: initial speeds likewise (missing independent speeds at rest; None: at rest).  Given values
    are honoured: inconsistent ones raise :class:`~loopdyn.errors.InconsistentStateError` unless
    ``project`` (then the nearest consistent state is used; ``result.initial`` reports it).
    tau: inputs [the inputs' SI units]: None (zero), a constant (k,), a callable
    ``tau(t, q, u) -> (k,)``, or an input law of :mod:`loopdyn.control` (a table of inputs,
    :func:`~loopdyn.control.tabulated`; a tracking controller, :func:`~loopdyn.control.pd`,
    :func:`~loopdyn.control.computed_torque`), which the compiled integrator evaluates itself; a
    law for another model's inputs (names, units, driven coordinates) or one that does not cover
    ``t_span`` (unless built with ``hold=True``) is a :class:`~loopdyn.errors.ModelError`.
    t_eval: output times (default: every accepted step).
    independent: names of the independent speeds to start with (default: best conditioned); the
    integrated coordinates are the same set, completed when non-holonomic rows make them more.
    cond_limit: the partition is re-chosen when its conditioning, the growth ``max |Ĵ⁻¹ J_I|``
    (:func:`~loopdyn.solve.partition.growth`, about 1 for the best set) of the coordinate or the
    speed partition, exceeds this (or four times its value at the start of the segment, whichever
    is larger) and another partition is at least twice better; at a singular position none is,
    and the run steps across on the partition it has, evaluating in long double near it
    (``result.nfev_extended`` counts those evaluations).  It stops as singular when no partition is better than 1e8 at a restart.
    progress: optional callable receiving a line at every tenth of the interval.
    backend: 'native' (compiled DOP853; constant inputs or an input law), 'python' (SciPy's solver
    classes, the reference) or 'auto' (native where it applies and a compiler is present; if
    the compiled run fails, the reference path goes on from its last output sample).
    max_nfev: evaluations of the right-hand side allowed over the whole run; past them, or when
    a step falls below ``MIN_STEP`` times the interval or the state is not finite (an exploding
    motion), the run stops with status 'failed' naming the time reached, keeping the samples
    before.  A singular reduced mass matrix ``BᵀMB`` at the start of a segment stops it as
    'singular' (see :func:`mass_conditioning`).  The compiled loop returns to Python at least
    every 0.2 s, so Ctrl-C interrupts it.
    """
    t0, t1 = map(float, t_span)
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
        raise ModelError(f"t_span must be two finite times with t_end > t_start, got {tuple(t_span)}")
    if not max_nfev >= 1:
        raise ModelError(f"max_nfev must be a positive number of evaluations, got {max_nfev!r}")
    fun_tau = _input_function(tau, model, (t0, t1))
    law = tau.native_law(model) if _law(tau) and backend != "python" else None    # its compiled form, once
    lib = _backend(model, backend, tau, method, law)
    start = initial_state(model, q0, u0, t0, project)
    q, u = start.q, start.u
    ind_q, ind_u, kappa = _choose(model, q, t0, independent)
    t_eval = _output_times(t_eval, t0, t1)
    rec = _Recorder(t_eval, t0)
    if rec.t_eval is None or (rec.t_eval.size and rec.t_eval[0] <= t0):
        rec.add(t0, q.copy(), u.copy())
        rec.next += rec.t_eval is not None
    marks = list(np.linspace(t0, t1, 11)[1:]) if progress else [t1]
    report = _Progress(progress, marks, t1)
    run = _run_native if lib else _run_python
    opts = dict(method=method, rtol=rtol, atol=atol, max_step=max_step, cond_limit=cond_limit, max_nfev=int(max_nfev),
                min_step=MIN_STEP * abs(t1 - t0), law=law)
    status, message, nfev, partitions = run(lib, model, (t0, t1), q, u, (ind_q, ind_u, kappa), fun_tau, rec,
                                            opts, report)
    if not lib and backend == "auto" and method == "DOP853" and _law(tau) and law is None:
        message += (" (on the reference path: the computed-torque controller is for another model or other "
                    "parameters, whose feed-forward the compiled loop does not evaluate)")
    if lib and backend == "auto" and status == "failed" and len(rec) and nfev[0] < max_nfev:
        # the compiled loop could not get across (a singular position crossed on the edge of the
        # rounding): the reference path carries on from the last output sample
        tk, qk, uk = rec.last()
        more = _run_python(None, model, (tk, t1), qk, uk, _choose(model, qk, tk), fun_tau, rec,
                           opts | {"max_nfev": max_nfev - nfev[0]}, report)
        status, nfev, partitions = more[0], nfev + more[2], partitions + more[3]
        message = f"{more[1]} (the compiled run {message}; the reference path went on from t = {tk:.6g} s)"
    t_arr, q_arr, u_arr = rec.arrays(model.n)
    tau_arr = _inputs_along(fun_tau, t_arr, q_arr, u_arr, model.k)
    res = _residual(lib, model, t_arr, q_arr)
    return SimulationResult(t_arr, q_arr, u_arr, tau_arr, tuple(model.coordinate_names), tuple(model.input_names),
                            status, message, int(nfev[0]), tuple(partitions), res, int(nfev[1]), start,
                            tuple(model.coordinate_units), tuple(model.input_units))


def _residual(lib, model, t, q) -> float:
    """max |f(q)| over the output samples, in compiled code where the run had it (the batched
    Python evaluation took a tenth of a short run's time)."""
    if not (model.m_h and len(t)):
        return 0.0
    return lib.residual(t, q) if lib else float(np.abs(model.position(q, t)[0]).max())


def _output_times(t_eval, t0, t1):
    """``t_eval`` as a float array, checked: finite, increasing, inside the span."""
    if t_eval is None:
        return None
    out = np.atleast_1d(np.asarray(t_eval, dtype=float))
    if out.ndim != 1 or not np.all(np.isfinite(out)):
        raise ModelError("t_eval must be a 1-D sequence of finite times [s]")
    if np.any(np.diff(out) <= 0):
        raise ModelError("t_eval must be strictly increasing")
    if out.size and (out[0] < t0 or out[-1] > t1):
        raise ModelError(f"t_eval spans {out[0]:.6g} … {out[-1]:.6g} s, outside the interval "
                         f"{t0:.6g} … {t1:.6g} s")
    return out


def _backend(model, backend, tau, method, law=None):
    """The native library when the run can use it, else None (``law``: the compiled form of an
    input law ``tau``, None where it has none)."""
    if backend not in ("auto", "native", "python"):
        raise ValueError(f"backend must be 'auto', 'native' or 'python', got {backend!r}")
    if backend == "python":
        return None
    compiled = not callable(tau) or law is not None
    applies = method == "DOP853" and compiled
    lib = native(model) if applies else None
    if backend == "native" and lib is None:
        why = ("the computed-torque controller is for another model or other parameters, whose feed-forward "
               "only the reference path evaluates" if _law(tau) and not compiled
               else "it integrates DOP853 with constant inputs, tables and the controllers of loopdyn.control only"
               if not applies
               else "no C compiler was found (or LOOPDYN_NATIVE=0)")
        raise LoopdynError(f"backend='native' is not available: {why}")
    return lib


class _Progress:
    """Reports a line at each mark passed; ``stop`` is where the native loop pauses next."""

    def __init__(self, progress, marks, t1):
        self.progress, self.marks, self.t1 = progress, marks, t1

    @property
    def stop(self) -> float:
        return self.marks[0] if self.marks else self.t1

    def __call__(self, t):
        while self.marks and t >= self.marks[0]:
            self.marks.pop(0)
            if self.progress:
                self.progress(f"direct dynamics: t = {t:.3g} s of {self.t1:.3g} s")


def _singular(t, kappa):
    return "singular", (f"stopped at t = {t:.6g} s: no independent set of coordinates is "
                        f"well conditioned (best {kappa:.3g})")


def _cannot_start(model, q, u, t, ind_u, kappa):
    """Why a segment may not start from ``(q, u)`` at ``t``, as ``(status, message)``, or None:
    no well-conditioned partition, or a singular ``BᵀMB`` (eq. 20 has no solution there, and the
    integrator would shrink its step for ever)."""
    if kappa > 1e8:
        return _singular(t, kappa)
    c = mass_conditioning(model, q, u, ind_u, t)
    if not c < MASS_LIMIT:
        return "singular", (f"stopped at t = {t:.6g} s: the reduced mass matrix BᵀMB is singular (condition number "
                            f"of the row-scaled [BᵀM; J] of eq. 20: {c:.3g}); some motion has no inertia "
                            "(massless bodies?)")
    return None


def _tolerance(q):
    return 1e-13 * max(1.0, np.abs(q).max())


def _run_python(lib, model, span, q, u, chosen, fun_tau, rec, opts, report):
    """The reference path: SciPy's solver classes stepped from Python, one partition a segment."""
    (t, t1), (ind_q, ind_u, kappa) = span, chosen
    nfev, partitions = np.zeros(2, int), []          # evaluations, and those in long double
    status, message, h = "finished", "reached the end of the interval", None
    while t < t1:
        stop = _cannot_start(model, q, u, t, ind_u, kappa)
        if stop:
            status, message = stop
            break
        partitions.append((t, tuple(model.coordinate_names[i] for i in ind_q)))
        rhs = _Partitioned(model, fun_tau, q, ind_q, ind_u, tol=_tolerance(q), t=t)
        rhs.budget = (opts["max_nfev"] - nfev[0], opts["max_nfev"])
        # a new partition goes on with the step size the last one proposed, as the compiled loop does
        solver = _METHODS[opts["method"]](rhs, t, np.concatenate([q[ind_q], u[ind_u]]), t1, rtol=opts["rtol"],
                                          atol=opts["atol"], max_step=opts["max_step"],
                                          first_step=None if h is None else min(h, t1 - t))
        try:
            status, message = _segment(model, rhs, solver, t1, [max(opts["cond_limit"], 4 * kappa)], rec, report,
                                       opts["min_step"])
        except SingularConfigurationError as exc:
            status, message = "singular", f"stopped at a singular configuration: {exc}"
        except LoopdynError as exc:
            status, message = "failed", str(exc)
        nfev += (rhs.nfev, rhs.nfev_x)
        if status != "repartition":
            break
        t, h = solver.t, getattr(solver, "h_abs", None)
        q, u = rhs.state(t, solver.y)[:2]
        ind_q, ind_u, kappa = _choose(model, q, t)
    return ("finished" if status == "repartition" else status), message, nfev, partitions


def _run_native(lib, model, span, q, u, chosen, fun_tau, rec, opts, report):
    """The compiled path (:mod:`loopdyn.native.integrate`): the same DOP853 in C, this module's
    rules at its returns."""
    rules = SimpleNamespace(choose=partial(_choose, model), cannot_start=partial(_cannot_start, model),
                            tolerance=_tolerance)
    law = opts["law"]
    tau = np.zeros(model.k) if law else fun_tau(span[0], q, u)
    status, message, *rest = integrate.simulate(lib, model, span, q, u, chosen, tau, rec, opts, report, rules, law)
    if status == "singular" and law and law["kind"] == "computed_torque":
        message += "; or the computed-torque law failed: BᵀQ or Ĵ of its controlled coordinates singular"
    return (status, message, *rest)


def _law(tau) -> bool:
    """Whether ``tau`` is an input law with a compiled form (:mod:`loopdyn.control`: a table, PD,
    computed torque): a callable ``tau(t, q, u)`` with ``check(model, t_span)`` and ``native_law(model)``."""
    return callable(tau) and hasattr(tau, "native_law") and hasattr(tau, "check")


# -- public: the right-hand side one partition integrates (for checks and custom integrators) --

def partition_rhs(model, q, independent=None, tau=None, t=0.0):
    """The right-hand side ``ẏ = rhs(t, y)`` that :func:`simulate` integrates for one partition,
    ``y = [q_I, u_I]`` (Newton for the dependent coordinates, eq. 12, eq. 20; repeated in long
    double near a singular position).

    q: an assembled state (n,): Newton's first start and the partition's reference row spread.
    independent: names of the independent speeds (default: best conditioned), completed to the
    integrated coordinates as in :func:`simulate`.  tau: as for :func:`simulate`.
    The object returned is callable and has ``ind_q``, ``ind_u`` (indices), ``accept(t, q, q̇)``
    (Newton's next start, as after an accepted step) and ``nfev``, ``nfev_x`` (evaluations, and
    those repeated in long double).
    """
    q = np.asarray(q, dtype=float)
    ind_q, ind_u = _choose(model, q, t, independent)[:2]
    return _Partitioned(model, _input_function(tau, model), q, ind_q, ind_u, tol=_tolerance(q), t=t)

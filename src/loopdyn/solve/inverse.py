"""Inverse kinematics along a prescribed motion and inverse dynamics (eq. 19)."""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import AssemblyError, LimitError, SingularConfigurationError, UnderactuatedError
from ..native.library import native
from ..native.threads import takes_threads
from ..numerics import newton
from . import singular
from .assembly import assemble
from .reactions import reaction_forces
from .partition import GROWTH_LIMIT, accelerations, complement, default_independent, partition, resolve_indices
from .parameters import takes_params
from .tables import Tabular


@dataclass(frozen=True)
class KinematicsResult(Tabular):
    """Samples of a consistent motion: ``t`` (N,), ``q``, ``u``, ``ud`` (N, n)."""

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    ud: np.ndarray
    coordinate_names: tuple
    independent: tuple          # names of the prescribed coordinates
    residual: np.ndarray        # |f(q)| per sample
    singular: np.ndarray | None = None   # (N,) samples at or just past a singular configuration
    outside_limits: np.ndarray | None = None   # (N,) samples where a coordinate leaves its limits
    coordinate_units: tuple = ()        # SI unit of each coordinate ('m', 'rad', …)


@dataclass(frozen=True)
class InverseDynamicsResult(Tabular):
    """Inputs ``tau`` (N, k) along a motion, with the motion itself."""

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    ud: np.ndarray
    tau: np.ndarray
    coordinate_names: tuple
    input_names: tuple
    independent: tuple          # names of the independent speeds used for B
    cond: np.ndarray            # 1-norm condition number of BᵀQ per sample (2-norm with more inputs than dof)
    singular: np.ndarray | None = None   # (N,) samples at or just past a singular configuration
    over_limit: np.ndarray | None = None       # (N,) samples where an input exceeds its limit
    reactions: object | None = None            # a Reactions (loopdyn.solve.reactions) when asked for
    coordinate_units: tuple = ()        # SI unit of each coordinate ('m', 'rad', …)
    input_units: tuple = ()             # SI unit of each input ('N', 'N m', …)

    def input_function(self):
        """``tau(t, q=None, u=None) -> (k,)``: a cubic spline through the samples, to drive
        :func:`~loopdyn.simulate` with the computed inputs."""
        spline = CubicSpline(self.t, self.tau, axis=0)
        return lambda t, q=None, u=None: spline(t)

    def extremes(self) -> dict:
        """``{input: (min, t_min, max, t_max)}``."""
        out = {}
        for j, name in enumerate(self.input_names):
            i, k = int(np.argmin(self.tau[:, j])), int(np.argmax(self.tau[:, j]))
            out[name] = (self.tau[i, j], self.t[i], self.tau[k, j], self.t[k])
        return out


@takes_params
@takes_threads
def inverse_kinematics(model, trajectory, times, q_guess=None, progress=None, allow_singular=False,
                       cond_limit=GROWTH_LIMIT, allow_limits=False) -> KinematicsResult:
    """Solve all coordinates, speeds and accelerations along ``trajectory`` sampled at ``times``.

    The branch is the one reached from ``q_guess`` (default: the reference assembly) at the
    first sample and kept by continuation: each sample starts from a second-order Taylor
    step of the previous one.  With native code (:mod:`loopdyn.native`) and holonomic
    constraints the continuation runs in one compiled call; where it stops, the NumPy path
    runs instead and reports the sample.

    The prescribed partition is checked at every sample and between samples
    (:mod:`loopdyn.solve.singular`): with the end-effector prescribed its singularities are the
    workspace boundary (type I).  A singular sample raises :class:`SingularConfigurationError`
    naming the time, unless ``allow_singular`` (then ``result.singular`` flags the samples).

    A coordinate outside its ``limits`` (declared in the description) raises :class:`LimitError`
    naming it, its value and the time, unless ``allow_limits`` (``result.outside_limits`` flags).
    """
    times = np.asarray(times, dtype=float)
    ind = resolve_indices(model, trajectory.names)
    free = complement(model.n, ind)
    qi, ui, udi = trajectory.sample(times)
    N = len(times)
    q = np.zeros((N, model.n))
    res = np.zeros(N)
    guess = np.array(model.guess if q_guess is None else q_guess, dtype=float)
    guess[ind] = qi[0]
    q[0] = assemble(model, guess, fixed=ind, t=times[0])
    lib = native(model)
    if lib and model.m == model.m_h and len(ind) == lib.p:
        code, q_n, u_n, ud_n, res_n, _, growth, sign = lib.inverse_kinematics(times, qi, ui, udi, ind, free, q[0],
                                                                             cond_limit=cond_limit)
        if code == "ok":
            flags = singular.check(model, q_n, times, ind, "the prescribed partition", cond_limit, allow_singular,
                                   (growth, sign))
            return _kinematics(model, times, q_n, u_n, ud_n, ind, flags, allow_limits, res_n)
    u, ud = np.zeros((N, model.n)), np.zeros((N, model.n))
    for k in range(N):
        if k:
            dt = times[k] - times[k - 1]
            guess = q[k - 1] + dt * u[k - 1] + 0.5 * dt * dt * ud[k - 1]  # continuation keeps the branch
            guess[ind] = qi[k]
            q[k], res[k], it = newton(model, guess, free, times[k])
            if not res[k] <= 1e-10:
                raise AssemblyError(res[k], q[k], it, model.coordinate_names, f" at sample {k}, t = {times[k]:.6g} s")
        P = partition(model, q[k], ind, times[k], check=False)
        u[k] = P.B @ ui[k] + P.d
        ud[k] = accelerations(model, q[k], u[k], udi[k], ind, times[k], check=False)
        if progress and (k % max(1, N // 10) == 0 or k == N - 1):
            progress(f"inverse kinematics: sample {k + 1}/{N}")
    flags = singular.check(model, q, times, ind, "the prescribed partition", cond_limit, allow_singular)
    return _kinematics(model, times, q, u, ud, ind, flags, allow_limits)


def _kinematics(model, times, q, u, ud, ind, flags, allow_limits, res=None) -> KinematicsResult:
    """``res``: |f| per sample where the compiled continuation measured it (its Newton's last)."""
    if res is None:
        res = np.linalg.norm(model.position(q, times)[0], axis=-1) if model.m_h else np.zeros(len(times))
    lo, hi = model.limits[:, 0], model.limits[:, 1]
    outside = _first_violation("coordinate", model.coordinate_names, model.coordinate_units, q, lo, hi, times,
                               allow_limits)
    return KinematicsResult(times, q, u, ud, tuple(model.coordinate_names),
                            tuple(model.coordinate_names[i] for i in ind), res, flags, outside,
                            tuple(model.coordinate_units))


def _first_violation(kind, names, units, x, lo, hi, times, allow) -> np.ndarray:
    """(N,) samples where a column of ``x`` (N, c) leaves [lo, hi]; the first one raises
    :class:`LimitError` unless ``allow``."""
    bounded = np.flatnonzero(np.isfinite(lo) | np.isfinite(hi))
    bad = (x[:, bounded] < lo[bounded]) | (x[:, bounded] > hi[bounded])
    if not bad.any():           # the common case first: a row-wise any over a few columns costs more
        return np.zeros(len(x), bool)         # than the comparisons (10,000 x 3: 0.2 ms)
    if not allow:
        i, j = np.argwhere(bad)[0]
        j = bounded[j]
        raise LimitError(kind, names[j], x[i, j], (lo[j], hi[j]), int(i), float(times[i]), units[j])
    return bad.any(axis=-1)


@takes_params
@takes_threads
def inverse_dynamics(model, t, q=None, u=None, ud=None, independent=None, cond_limit=GROWTH_LIMIT,
                     allow_singular=False, growth_limit=GROWTH_LIMIT, allow_limits=False,
                     reactions=False) -> InverseDynamicsResult:
    """Inputs ``τ`` from ``BᵀQ τ = Bᵀ(M u̇ + h)`` (eq. 19), batched over samples.

    Give a :class:`KinematicsResult` as ``t`` or arrays ``t`` (N,), ``q``, ``u``, ``ud`` (N, n).
    ``independent``: names of the independent speeds for ``B`` (the result does not depend on
    it); default the actuator coordinates when they are independent.  With more inputs than
    degrees of freedom the minimum-norm ``τ`` is returned.

    Where the inputs cannot move the mechanism (type II: the end-effector moves with the
    actuators locked) they blow up.  Whatever the partition, a sample where ``BᵀQ`` is
    conditioned beyond ``cond_limit`` (1-norm) or the partition grows beyond ``growth_limit``,
    or a sign change of ``det Ĵ · det BᵀQ`` between consecutive samples (a singular
    configuration crossed between them), raises :class:`SingularConfigurationError` naming the
    time, unless ``allow_singular`` (``result.singular`` then flags those samples).

    An input beyond its ``limit`` (``|τ| > limit``, declared on the actuator) raises
    :class:`LimitError` naming it and the time, unless ``allow_limits`` (``result.over_limit``
    flags the samples).  ``reactions``: also the constraint forces (``result.reactions``, a
    :class:`~loopdyn.solve.reactions.Reactions`).
    """
    result = _inverse_dynamics(model, t, q, u, ud, independent, cond_limit, allow_singular, growth_limit)
    bound = model.input_limits
    over = _first_violation("input", model.input_names, model.input_units, result.tau, -bound, bound,
                            result.t, allow_limits)
    extra = {"over_limit": over, "coordinate_units": tuple(model.coordinate_units),
             "input_units": tuple(model.input_units)}
    if reactions:
        extra["reactions"] = reaction_forces(model, result.t, result.q, result.u, result.ud, result.tau)
    return replace(result, **extra)


def _inverse_dynamics(model, t, q, u, ud, independent, cond_limit, allow_singular, growth_limit):
    if isinstance(t, KinematicsResult):
        t, q, u, ud = t.t, t.q, t.u, t.ud
    t, q, u, ud = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (t, q, u, ud))
    q, u, ud = (np.atleast_2d(x) for x in (q, u, ud))
    p, k = model.n - model.m, model.k
    if k < p:
        raise UnderactuatedError(p, k, f" in {model.name!r} (inputs: {', '.join(model.input_names) or 'none'})")
    ind = resolve_indices(model, independent) if independent is not None else default_independent(model, q[0], t[0])
    names = (tuple(model.coordinate_names), tuple(model.input_names), tuple(model.coordinate_names[i] for i in ind))
    t = np.array(np.broadcast_to(t, len(q)))
    what = "the inputs' partition"
    lib = native(model)
    if lib and k == p:
        code, tau, cond, _, growth, sign = lib.inverse_dynamics(t, q, u, ud, ind, complement(model.n, ind), cond_limit,
                                                                growth_limit)
        if code == "ok":        # every sample regular; a sign change between two is left to check
            flags = singular.check(model, q, t, ind, what, growth_limit, allow_singular, (growth, sign))
            if not flags.any():
                return InverseDynamicsResult(t, q, u, ud, tau, *names, cond, flags)
    M, h, Q = model.dynamics(q, u, t)[:3]
    P = partition(model, q, ind, t, check=False)
    BT = np.swapaxes(P.B, -1, -2)
    A = BT @ Q                                                             # (N, p, k)
    b = np.einsum("...ij,...j->...i", BT, np.einsum("...ij,...j->...i", M, ud) + h)
    growth, sign = singular.scan(model, q, t, ind)
    if k == p:
        with np.errstate(all="ignore"):
            sign = sign * np.linalg.slogdet(A)[0]
    flags = singular.check(model, q, t, ind, what, growth_limit, allow_singular, (growth, sign))
    cond = _condition(A, p, k)
    bad = ~(cond < cond_limit)
    if bad.any() and not allow_singular:
        i = int(np.flatnonzero(bad)[0])
        raise SingularConfigurationError("BᵀQ (inputs against independent motions)", cond[i], q[i],
                                         sample=i, t=float(t[i]), names=model.coordinate_names)
    with np.errstate(all="ignore"):
        A_safe = np.where(bad[:, None, None], np.eye(p, k), A) if k == p else A
        tau = np.linalg.solve(A_safe, b[..., None])[..., 0] if k == p else np.einsum("...ij,...j->...i",
                                                                                       np.linalg.pinv(A), b)
    tau[bad] = np.nan                          # no finite input moves a singular BᵀQ
    return InverseDynamicsResult(t, q, u, ud, tau, *names, cond, flags | bad)


def _condition(A, p, k) -> np.ndarray:
    """Condition number of each ``BᵀQ`` (N, p, k): the 1-norm one when square (as the native
    path computes it), else σ_max/σ_p."""
    if not p:
        return np.ones(len(A))
    with np.errstate(divide="ignore", invalid="ignore"):
        if k == p:
            try:
                return np.linalg.norm(A, 1, axis=(-2, -1)) * np.linalg.norm(np.linalg.inv(A), 1, axis=(-2, -1))
            except np.linalg.LinAlgError:
                pass                                   # some sample singular: the SVD says which
        s = np.linalg.svd(A, compute_uv=False)
        return np.where(s[..., p - 1] > 0, s[..., 0] / s[..., p - 1], np.inf)

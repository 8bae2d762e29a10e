"""Initial states for the direct dynamics: the values a user gives are honoured.

A simulation starts from coordinates ``q0`` and speeds ``u0`` that must satisfy the
constraints ``f(q) = 0`` and ``J u + w = 0`` (eq. 10).  Each may be given whole (an (n,) array:
every value is given), in part (a mapping ``{name: value}``: those are held and the rest are
completed, coordinates by Newton from the reference assembly, speeds with the missing
independent ones at rest), or not at all (the reference assembly, at rest).

Given values are never dropped: consistent ones are kept (to the tolerance), inconsistent
ones are refused with :class:`~loopdyn.errors.InconsistentStateError` naming the coordinate
furthest off, unless ``project=True``, which moves them to the nearest consistent state
(minimum-norm corrections) and reports by how much.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import AssemblyError, InconsistentStateError, ModelError
from ..numerics import newton, rank
from ..numerics import scale as size_of
from .partition import best_dependent, complement
from .parameters import takes_params

TOL = 1e-9          # given values within this (relative to their size) of the constraints are consistent


@dataclass(frozen=True)
class InitialState:
    """The state a run starts from: ``q``, ``u`` (n,), which entries were given, and the
    corrections applied to the given values (zero unless projected)."""

    q: np.ndarray
    u: np.ndarray
    given_q: tuple               # names of the coordinates given
    given_u: tuple               # names of the speeds given
    dq: np.ndarray               # q - given value on the given coordinates (0 elsewhere)
    du: np.ndarray
    projected: bool

    def summary(self, names) -> str:
        """One line per vector: the values by name, and the projection when there was one."""
        q = ", ".join(f"{n}={v + 0.0:.6g}" for n, v in zip(names, self.q))
        u = ", ".join(f"{n}={v + 0.0:.6g}" for n, v in zip(names, self.u))
        out = f"q0: {q}\nu0: {u}"
        if self.projected:
            out += f"\nprojected onto the constraints: max |Δq| = {np.abs(self.dq).max():.3g}, " \
                   f"max |Δu| = {np.abs(self.du).max():.3g}"
        return out


def _given(model, value, what):
    """``{index: value}`` of a full (n,) vector, a mapping by name, or None."""
    if value is None:
        return {}
    if isinstance(value, Mapping):
        out = {}
        for name, v in value.items():
            idx = model.index([name])[0]
            out[idx] = _finite(v, f"{what}[{name!r}]")
        return out
    arr = np.asarray(value, dtype=float)
    if arr.shape != (model.n,):
        raise ModelError(f"{what} has shape {arr.shape}; give ({model.n},) values (coordinates "
                         f"{', '.join(model.coordinate_names)}) or a mapping by name")
    for i in np.flatnonzero(~np.isfinite(arr))[:1]:        # the first one not finite raises
        _finite(arr[i], f"{what}[{model.coordinate_names[i]!r}]")
    return dict(enumerate(arr.tolist()))


def _finite(v, what) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be a number, got {v!r}") from None
    if not np.isfinite(v):
        raise ModelError(f"{what} must be finite, got {v}")
    return v


def _refuse(model, kind, given, target, residual):
    """The error for given values ``given`` ({index: value}) that the constraints move to ``target``."""
    idx = max(given, key=lambda i: abs(target[i] - given[i]))
    name = model.coordinate_names[idx]
    label = name if kind == "coordinate" else f"u_{name}"
    raise InconsistentStateError(
        label, residual,
        f"the given {kind}s do not satisfy the constraints (residual {residual:.3g}); the nearest consistent "
        f"state moves {label} from {given[idx]:.9g} to {target[idx]:.9g}; give fewer values, or pass "
        "project=True to start from the nearest consistent state")


def _coordinates(model, given, t, project):
    q = model.guess.copy()
    for i, v in given.items():
        q[i] = v
    if not model.m_h:
        return q, False
    free = complement(model.n, given)
    scale = max(1.0, float(np.abs(q).max()))
    if free:
        held, r, _ = newton(model, q, free, t)
        if r <= 1e-12 * scale:
            return held, False
    nearest, r, _ = newton(model, q, list(range(model.n)), t)     # minimum-norm steps: the projection
    if not r <= 1e-12 * scale:
        raise AssemblyError(r, nearest, 50, model.coordinate_names, " projecting the initial coordinates")
    off = max((abs(nearest[i] - v) for i, v in given.items()), default=0.0)
    if off <= TOL * scale or project:
        return nearest, off > TOL * scale
    _refuse(model, "coordinate", given, nearest, float(np.linalg.norm(model.position(q, t)[0])))


def _speeds(model, q, given, t, project):
    u = np.zeros(model.n)
    for i, v in given.items():
        u[i] = v
    if not model.m:
        return u, False
    J, w = model.velocity(q, t)[:2]
    scale = max(1.0, float(np.abs(u).max()))
    limit = 1e-12 * scale * max(1.0, np.abs(J).max())      # consistent: as Newton's rule for the coordinates
    free = complement(model.n, given)
    if not free and np.abs(J @ u + w).max() <= limit:
        return u, False            # all given and consistent: kept as given (no pseudo-inverse to move them)
    if len(free) >= model.m:
        # the dependent speeds: the best-conditioned block among those not given; the other
        # speeds not given stay at rest
        dep = [free[i] for i in best_dependent(J[:, free], model.m)]
        A = J[:, dep]
        if rank(A, of=size_of(J)) == model.m:
            rhs = -(w + J @ u)
            u[dep] = np.linalg.solve(A, rhs)
            if np.abs(J @ u + w).max() <= limit:
                return u, False
            u[dep] = 0.0
    nearest = u - np.linalg.pinv(J) @ (J @ u + w)                 # minimum-norm correction
    off = max((abs(nearest[i] - v) for i, v in given.items()), default=0.0)
    if off <= TOL * scale or project:
        return nearest, off > TOL * scale
    _refuse(model, "speed", given, nearest, float(np.linalg.norm(J @ u + w)))


@takes_params
def initial_state(model, q0=None, u0=None, t=0.0, project=False) -> InitialState:
    """The consistent state ``(q, u)`` at ``t`` [s] from the values given (see the module).

    ``q0``, ``u0``: (n,) arrays, mappings ``{coordinate name: value}`` or None.  Raises
    :class:`InconsistentStateError` when given values violate the constraints beyond the
    tolerance (relative 1e-9) and ``project`` is False.
    """
    gq, gu = _given(model, q0, "q0"), _given(model, u0, "u0")
    q, pq = _coordinates(model, gq, t, project)
    u, pu = _speeds(model, q, gu, t, project)
    dq, du = np.zeros(model.n), np.zeros(model.n)
    for i, v in gq.items():
        dq[i] = q[i] - v
    for i, v in gu.items():
        du[i] = u[i] - v
    names = model.coordinate_names
    return InitialState(q, u, tuple(names[i] for i in sorted(gq)), tuple(names[i] for i in sorted(gu)), dq, du,
                        pq or pu)

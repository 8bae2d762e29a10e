"""Velocity and acceleration analysis: the partition ``u = B ū + d`` (eq. 12), done numerically.

``Ĵ`` is the m×m block of ``J`` on the dependent speeds; ``B`` comes from one LU solve
of it per sample (batched over a leading axis), never from a symbolic inverse.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import ModelError, SingularConfigurationError
from ..numerics import row_scaled, solve_regular
from .parameters import takes_params

# a dependent speed a million times an independent one (1e6 rad/s for 1 m/s, or for 1 rad/s) is no
# real motion: past it a partition counts as singular (the five-bar's legs stretched on the
# workspace boundary measure 1e6 … 1e8, depending on how near Newton lands to the fold)
GROWTH_LIMIT = 1e6


@dataclass(frozen=True)
class Partition:
    """``u = B ū + d``: ``B`` (…, n, p), ``d`` (…, n), ``growth`` (…,) the partition's conditioning
    ``max |Ĵ⁻¹ J_I|`` (see :func:`growth`; None when not measured)."""

    independent: tuple
    dependent: tuple
    B: np.ndarray
    d: np.ndarray
    growth: np.ndarray | None


def resolve_indices(model, independent) -> list:
    """Indices from names (or indices), checked against the model."""
    if independent is None:
        return None
    out = []
    for x in independent:
        out.append(int(x) if isinstance(x, (int, np.integer)) else model.index([x])[0])
    if len(set(out)) != len(out):
        raise ModelError(f"independent set {list(independent)} repeats a coordinate")
    return out


def complement(n: int, indices) -> list:
    """The indices of ``range(n)`` not in ``indices``, in order (dependent from independent)."""
    chosen = set(indices)
    return [i for i in range(n) if i not in chosen]


def growth(J: np.ndarray, ind, dep) -> np.ndarray:
    """``max |Ĵ⁻¹ J_I|``, the largest entry of ``B`` (eq. 12) from the row-scaled ``J`` (…, m, n):
    how much a partition amplifies its independent speeds, growing like ``1/σ_min(Ĵ)``, batched
    over leading axes (inf where ``Ĵ`` is singular).  The partition measure of direct dynamics on
    both paths: the compiled runtime's ``eliminate`` computes the same from the same rows."""
    return growth_and_sign(J, ind, dep)[0]


LOGDET_FLOOR = -700      # log |det Ĵ| below which Ĵ counts as singular (e^-700: near the smallest double)


def growth_and_sign(J: np.ndarray, ind, dep):
    """:func:`growth` and the sign of ``det Ĵ`` of the row-scaled ``J`` (0 where singular), each
    (…,): along a continuous motion the sign changes only through a singular configuration."""
    J = np.asarray(J, dtype=float)
    shape = J.shape[:-2]
    if not len(dep):
        return np.ones(shape), np.ones(shape)
    if J.ndim == 2:
        return _growth_and_sign_one(row_scaled(J)[0], list(ind), list(dep))
    A = row_scaled(J.reshape((-1,) + J.shape[-2:]))[0]
    Jhat = A[..., dep]
    sign, logdet = np.linalg.slogdet(Jhat)
    ok = np.isfinite(logdet) & (logdet > LOGDET_FLOOR)
    g = np.full(len(A), np.inf)
    if len(ind) and ok.any():
        with np.errstate(all="ignore"):
            X = np.abs(np.linalg.solve(Jhat[ok], A[ok][..., ind])).max(axis=(-2, -1))
        g[ok] = np.where(np.isfinite(X), X, np.inf)
    elif ok.any():
        g[ok] = 1.0
    return g.reshape(shape), np.where(ok, sign, 0.0).reshape(shape)


def _growth_and_sign_one(A, ind, dep):
    """:func:`growth_and_sign` of one row-scaled ``A`` (m, n), as 0-d arrays, by one LU of ``Ĵ``
    through LAPACK directly (what ``slogdet`` and ``solve`` each did again; a third of the time of
    a partition re-chosen mid-run went to their Python)."""
    lu, piv, info = scipy.linalg.lapack.dgetrf(A[:, dep])
    d = lu.diagonal().tolist()          # a few numbers: Python's math is quicker than NumPy's calls here
    logdet = sum(math.log(abs(x)) for x in d) if all(d) else -math.inf
    if info > 0 or not (math.isfinite(logdet) and logdet > LOGDET_FLOOR):
        return np.array(np.inf), np.array(0.0)
    swaps = sum(p != i for i, p in enumerate(piv.tolist()))
    sign = -1.0 if (swaps + sum(x < 0 for x in d)) % 2 else 1.0
    if not ind:
        return np.array(1.0), np.array(sign)
    X = scipy.linalg.lapack.dgetrs(lu, piv, A[:, ind])[0]
    g = float(np.abs(X).max())
    return np.array(g if np.isfinite(g) else np.inf), np.array(sign)


def best_dependent(J: np.ndarray, m: int) -> list:
    """The m columns of ``J`` that make the best-conditioned ``Ĵ`` (QR with column pivoting,
    LAPACK's geqp3 called directly: through ``scipy.linalg.qr`` it took ten times as long)."""
    if m == 0:
        return []
    A = np.asarray_chkfinite(J, dtype=float)
    jpvt = scipy.linalg.lapack.dgeqp3(A, lwork=_qp3_work(*A.shape))[1]
    return sorted(int(i) - 1 for i in jpvt[:m])


@functools.lru_cache(maxsize=64)
def _qp3_work(rows: int, cols: int) -> int:
    """The workspace that ``scipy.linalg.qr`` asks geqp3 for (with less, LAPACK pivots unblocked),
    which depends on the shape alone."""
    return int(scipy.linalg.lapack.dgeqp3(np.zeros((rows, cols)), lwork=-1)[3][0])


def best_independent(J: np.ndarray, m: int) -> list:
    """The independent columns of ``J`` (m, n) left by :func:`best_dependent`."""
    return complement(J.shape[-1], best_dependent(J, m))


@takes_params
def choose_independent(model, q, t=0.0, prefer=None) -> list:
    """An independent set of speeds at ``q``: ``prefer`` (names) when ``Ĵ`` is well conditioned there,
    otherwise the best-conditioned set found by pivoted QR."""
    J = model.velocity(q, t)[0]
    n, m = model.n, model.m
    if prefer is not None:
        ind = resolve_indices(model, prefer)
        dep = complement(n, ind)
        if len(dep) == m and growth(J, ind, dep) < 1e8:
            return ind
    return best_independent(J, m)


def default_independent(model, q, t=0.0) -> list:
    """Actuator coordinates if they form an independent set, else end-effector ones, else the best set."""
    for role in ("actuator", "end_effector"):
        names = [nm for nm, r in zip(model.coordinate_names, model.roles) if r == role]
        if len(names) == model.n - model.m:
            ind = choose_independent(model, q, t, names)
            if [model.coordinate_names[i] for i in ind] == names:
                return ind
    return choose_independent(model, q, t)


def _split(model, independent):
    ind = resolve_indices(model, independent)
    dep = complement(model.n, ind)
    if len(dep) != model.m:
        raise ModelError(f"{len(ind)} independent speeds given ({[model.coordinate_names[i] for i in ind]}); "
                         f"the model has n - m = {model.n - model.m}")
    return ind, dep


def _solve_dependent(J, dep, rhs, q, what="Ĵ (dependent-speed block of J)", names=None, check=True):
    """``Ĵ⁻¹ rhs`` and the growth of the partition (None unchecked); with ``check``, a growth
    beyond :data:`GROWTH_LIMIT` raises :class:`SingularConfigurationError` naming the sample."""
    Jhat = J[..., :, dep]
    if not check:
        try:
            return np.linalg.solve(Jhat, rhs), None
        except np.linalg.LinAlgError:              # some sample exactly singular: NaN there only
            return solve_regular(Jhat, rhs), None
    g = growth(J, complement(J.shape[-1], dep), dep)
    bad = np.flatnonzero(~(np.atleast_1d(g) <= GROWTH_LIMIT))
    if bad.size:
        i = int(bad[0])
        qs = np.atleast_2d(q)[i]
        raise SingularConfigurationError(what, np.atleast_1d(g)[i], qs, sample=i if np.ndim(g) else None, names=names,
                                         hint=f" (growth max|Ĵ⁻¹J_I| beyond {GROWTH_LIMIT:.3g})")
    return np.linalg.solve(Jhat, rhs), g


@takes_params
def partition(model, q, independent, t=0.0, check=True) -> Partition:
    """``B`` and ``d`` of eq. (12) at ``q`` (n,) or (N, n) for the named independent speeds.

    ``check``: measure the partition's :func:`growth` and raise
    :class:`SingularConfigurationError` beyond :data:`GROWTH_LIMIT` (an integrator that monitors
    conditioning itself passes False).
    """
    ind, dep = _split(model, independent)
    J, w = model.velocity(q, t)[:2]
    return partition_of(J, w, ind, dep, q, model.coordinate_names, check)


def partition_of(J, w, ind, dep, q=None, names=None, check=True) -> Partition:
    """:func:`partition` from ``J`` (…, m, n) and ``w`` (…, m) already evaluated at ``q`` (named in
    an error) for the independent speeds ``ind`` and the dependent ``dep``."""
    rhs = np.concatenate([-J[..., :, ind], -w[..., :, None]], axis=-1)
    X, g = _solve_dependent(J, dep, rhs, q, names=names, check=check)
    shape, n = J.shape[:-2], J.shape[-1]
    B = np.zeros(shape + (n, len(ind)))
    d = np.zeros(shape + (n,))
    B[..., ind, range(len(ind))] = 1.0
    B[..., dep, :] = X[..., :, :-1]
    d[..., dep] = X[..., :, -1]
    return Partition(tuple(ind), tuple(dep), B, d, g)


@takes_params
def velocities(model, q, u_ind, independent, t=0.0) -> np.ndarray:
    """All speeds ``u`` (…, n) from the independent ones ``ū`` (…, p): eq. (12)."""
    P = partition(model, q, independent, t)
    return np.einsum("...ij,...j->...i", P.B, np.asarray(u_ind, dtype=float)) + P.d


@takes_params
def accelerations(model, q, u, ud_ind, independent, t=0.0, check=True) -> np.ndarray:
    """All ``u̇`` (…, n) from the independent ones: ``J u̇ + (J̇u + ẇ) = 0``; ``check`` as in
    :func:`partition`."""
    ind, dep = _split(model, independent)
    J = model.velocity(q, t)[0]
    bias = model.bias(q, u, t)
    ud_ind = np.asarray(ud_ind, dtype=float)
    rhs = -bias - np.einsum("...ij,...j->...i", J[..., :, ind], ud_ind)
    X, _ = _solve_dependent(J, dep, rhs[..., None], q, names=model.coordinate_names, check=check)
    ud = np.zeros(np.shape(bias)[:-1] + (model.n,))
    ud[..., ind] = ud_ind
    ud[..., dep] = X[..., 0]
    return ud

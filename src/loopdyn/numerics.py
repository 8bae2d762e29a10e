"""Numeric kernels shared by the layers (no model objects here, only arrays and callables):
the rank rule, Newton's method on ``f(q) = 0``, and small dense linear algebra in any dtype.

**Rank.** The one rule deciding how many rows of a Jacobian are independent.

A singular value counts when it exceeds ``RANK_RTOL`` times the *scale* of the matrix it
comes from: by default its own largest singular value, and for a subset of rows (or a
projection) the largest singular value of the whole, so that rows whose gradient is rounding
noise (1e-14 where the others are 1) never count, however few of them are measured alone.
Rows are never scaled to unit length first: that turns noise into a unit vector.

**Newton** and the **dense kernels** (row scaling, Gaussian elimination; LAPACK has no long
double) in double or long double.  The compiled runtime's ``newton`` (``native/chain.c``) has
the same convergence and stopping rules, without the damping (it starts next to the solution).
"""
from __future__ import annotations

import numpy as np

RANK_RTOL = 1e-9   # relative to the matrix's scale; rounding noise sits near 1e-15, real rows near 1


def scale(A) -> float:
    """The largest singular value of ``A`` (0 for an empty matrix): the size against which
    ranks of ``A``, of its rows and of its projections are judged."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    return float(np.linalg.norm(A, 2)) if A.size else 0.0


def rank(A, of: float | None = None, rtol: float = RANK_RTOL) -> int:
    """Numerical rank of ``A`` (r, n): singular values above ``rtol * of``.

    ``of``: the scale the decision is relative to (default ``scale(A)``); pass ``scale(J)``
    of the whole Jacobian when ``A`` holds some of its rows or ``A = J N``.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    ref = s[0] if of is None else float(of)
    if not ref > 0:
        return 0
    return int(np.sum(s > rtol * ref))


def newton(model, q, free, t=0.0, tol=1e-12, max_iter=50, dtype=float):
    """``model``: anything with ``position(q, t) -> (f (m,), ∂f/∂q (m, n))`` (and, for long
    double, ``extended("position", q, t=t)``), such as a NumericModel.

    Damped Newton (row-scaled, minimum-norm steps when not square, backtracking) on the
    ``free`` coordinates, until ``|f|`` and every residual over its row's size (the distance it
    measures in q) are below ``tol``.

    Near a singular position the rows of ``∂f/∂q`` vanish together and ``|f|`` is small long
    before ``q`` is, hence the row sizes; there the last steps are at rounding, so Newton also
    stops when its steps stop shrinking.  ``dtype`` ``np.longdouble`` runs the same iteration in
    extended precision (:mod:`loopdyn.solve.extended`; square systems only).  The compiled
    runtime's ``newton`` (``native/chain.c``) follows the same convergence rule.  Returns
    ``(q, |f|, iterations)``; never raises in double (a long double solve may raise
    ``np.linalg.LinAlgError`` on a singular block): the caller decides.
    """
    if dtype is float:
        position, linsolve = model.position, _solve
    else:
        position, linsolve = (lambda q, t: model.extended("position", q, t=t)), solve
    q = np.array(q, dtype=dtype)
    f, Phi = position(q, t)
    r = _norm(f)
    it, last = 0, np.inf
    while len(free) and not converged(f, Phi, tol) and it < max_iter:
        it += 1
        # row scaling leaves a square step unchanged but helps its LU where rows vanish together;
        # a least-squares step it would distort (rows whose gradient vanishes at the solution
        # would dominate it)
        A, sc = row_scaled(Phi) if len(free) == len(f) else (Phi, 1.0)
        step = linsolve(A[:, free], -f * sc)
        size, lam = float(np.abs(step).max()), 1.0
        while True:
            trial = q.copy()
            trial[free] += lam * step
            f_t, Phi_t = position(trial, t)
            r_t = _norm(f_t)
            # within rounding of the solution |f| need not fall: take the full step
            if (np.isfinite(r_t) and (r_t < r or size <= 100 * tol)) or lam < 1e-4:
                break
            lam *= 0.5
        if not np.isfinite(r_t) or r_t >= r and lam < 1e-4:
            break
        q, f, Phi, r = trial, f_t, Phi_t, r_t
        if at_rounding(size, last, tol):
            break
        last = size
    return q, r, it


def newton_batch(model, q, free, t=0.0, tol=1e-12, max_iter=30, params=None):
    """Newton on many configurations at once: ``q`` (N, n) from their own starts, the ``free``
    coordinates moved (row-scaled steps; minimum-norm ones when not square), each sample
    stopping by :func:`converged`'s rule.  For grids of nearby starts, where :func:`newton`'s
    damping is not needed.  ``params`` (N, npar): each sample's own parameters (designs), else
    the model's.  Returns ``(q (N, n), |f| (N,))``; a sample that diverges ends with a
    non-finite or large residual, never an exception."""
    q = np.array(q, dtype=float)
    res = np.full(len(q), np.inf)
    active = np.arange(len(q))
    for it in range(max_iter + 1):
        if not active.size:
            break
        with np.errstate(all="ignore"):
            f, Phi = (model.position(q[active], t) if params is None else
                      model.position(q[active], t, params=params[active]))
            res[active] = np.sqrt(np.sum(f * f, axis=-1))
            done, bad = converged(f, Phi, tol), ~np.isfinite(res[active])
        keep = ~(done | bad)
        active, f, Phi = active[keep], f[keep], Phi[keep]
        if not active.size or it == max_iter:       # the residual returned is that of the q returned
            break
        A, sc = row_scaled(Phi)
        A = A[..., free]
        with np.errstate(all="ignore"):
            if A.shape[-1] == A.shape[-2]:
                step = solve_regular(A, -(f * sc)[..., None])[..., 0]
            else:
                step = -np.einsum("...ij,...j->...i", np.linalg.pinv(Phi[..., free]), f)
        q[active[:, None], free] += step
    return q, res


def _norm(f) -> float:
    return float(np.sqrt(np.sum(f * f))) if f.size else 0.0


def _solve(A, b):
    """A Newton step in double: LU when square, else the minimum-norm least-squares step."""
    if A.shape[0] == A.shape[1]:
        try:
            return np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            pass
    return np.linalg.lstsq(A, b, rcond=None)[0]


def converged(f, Phi, tol):
    """``|f|`` and every residual over its row's size (``max_j |∂f_i/∂q_j|``) at most ``tol``:
    a bool for one configuration (f (m,), Phi (m, n)), (N,) for a batch; in any dtype.

    The same test as the compiled runtime's newton()."""
    if np.ndim(f) == 1 and not np.sqrt(np.sum(f * f)) <= tol:
        return False            # one configuration, and |f| decides: the row sizes are not needed
    size = np.abs(Phi).max(axis=-1, initial=0)
    ok = (np.sqrt(np.sum(f * f, axis=-1)) <= tol) & ((np.abs(f) / np.where(size > 0, size, 1)).max(axis=-1, initial=0) <= tol)
    return bool(ok) if np.ndim(ok) == 0 else ok


def at_rounding(size, last, tol) -> bool:
    """A Newton step of ``size`` after one of ``last``: near the solution and no longer
    shrinking, so what is left is rounding."""
    return size <= 1e3 * tol and size > 0.9 * last


def row_scaled(A):
    """``A`` (…, m, n) with each row divided by its largest entry, and the factors (…, m).

    Near a singular position whole rows shrink together (the flat N four-bar); scaled, the
    block stays well conditioned and the solve keeps its accuracy."""
    size = np.abs(A).max(axis=-1) if A.size else np.ones(A.shape[:-1], A.dtype)
    sc = 1 / np.where(size > 0, size, 1)
    return A * sc[..., None], sc


def solve_regular(A, b):
    """``A⁻¹ b`` per sample for ``A`` (…, m, m), ``b`` (…, m, k), NaN where ``A`` is exactly
    singular (the caller flags those); never raises."""
    shape = np.broadcast_shapes(A.shape[:-2], b.shape[:-2])
    A2 = np.broadcast_to(A, shape + A.shape[-2:]).reshape((-1,) + A.shape[-2:])
    b2 = np.broadcast_to(b, shape + b.shape[-2:]).reshape((-1,) + b.shape[-2:])
    out = np.full(b2.shape, np.nan)
    ok = np.linalg.slogdet(A2)[0] != 0
    if ok.any():
        with np.errstate(all="ignore"):
            out[ok] = np.linalg.solve(A2[ok], b2[ok])
    return out.reshape(shape + b.shape[-2:])


def solve(A, b):
    """``A⁻¹ b`` by Gaussian elimination with partial pivoting in ``A``'s dtype.  A (n, n),
    b (n,) or (n, k); raises ``np.linalg.LinAlgError`` when singular."""
    A, b = np.array(A), np.array(b)
    n = len(A)
    for k in range(n):
        p = k + int(np.argmax(np.abs(A[k:, k])))
        if not A[p, k]:
            raise np.linalg.LinAlgError("singular matrix")
        A[[k, p]], b[[k, p]] = A[[p, k]], b[[p, k]]
        lower = A[k + 1:, k] / A[k, k]
        A[k + 1:, k:] -= np.outer(lower, A[k, k:])
        b[k + 1:] -= np.multiply.outer(lower, b[k])
    for k in range(n - 1, -1, -1):
        b[k] = (b[k] - A[k, k + 1:] @ b[k + 1:]) / A[k, k]
    return b

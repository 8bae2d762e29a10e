"""Evaluations near a singular position, repeated in extended precision.

Where the rows of ``Ĵ`` vanish together (the N four-bar lying flat), the row-scaled ``Ĵ`` stays
well conditioned but Newton's leftover, eq. (12) and eq. (20) each amplify rounding by about
1 / distance: ``u̇`` of the A02 four-bar is wrong by 1e-5 (relative) 3e-4 rad from the flat
position in double precision, and a stage landing there spoils a step without the error
estimate noticing.  Both paths therefore repeat such an evaluation in ``np.longdouble`` (a 64-bit
mantissa on x86, 2000 times finer than double; where it is no wider than double nothing is
gained and nothing breaks).  The compiled runtime does the same in C (``chain.c``).
"""
from __future__ import annotations

import numpy as np

from .assembly import at_rounding, converged
from .partition import complement

X = np.longdouble
WINDOW = 30.0        # row-size spread, relative to the partition's start, beyond which to repeat


def row_spread(J) -> float:
    """Largest over smallest row size (max |entry|) of ``J`` (m, n); 1 without rows."""
    size = np.abs(J).max(axis=1) if np.size(J) else np.ones(1)
    size = size[size > 0]
    return float(size.max() / size.min()) if size.size else 1.0


def solve(A, b):
    """``A⁻¹ b`` by Gaussian elimination with partial pivoting in ``A``'s dtype (LAPACK has no
    long double).  A (n, n), b (n,) or (n, k); raises ``np.linalg.LinAlgError`` when singular."""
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


def _scaled(A):
    """``A`` with each row divided by its largest entry, and the factors (as in the runtime)."""
    size = np.abs(A).max(axis=1)
    sc = 1 / np.where(size > 0, size, 1)
    return A * sc[:, None], sc


def state(model, q, y, ind_q, ind_u, t, tol):
    """``q`` (n,) completed by Newton from ``q``, ``u`` by eq. (12) and ``B`` (n, p), in long
    double, for ``y = [q_ind, u_ind]``; ``tol`` is the double tolerance on ``|f|``."""
    q = np.asarray(q, dtype=X).copy()
    nq, dep_q = len(ind_q), complement(model.n, ind_q)
    q[ind_q] = np.asarray(y[:nq], dtype=X)
    tol_x, last = tol * float(np.finfo(X).eps / np.finfo(float).eps), np.inf
    for _ in range(20 if model.m_h else 0):             # the rule of assembly.newton, undamped
        f, Phi = model.extended("position", q, t=t)
        if converged(f, Phi, tol_x):
            break
        A, sc = _scaled(Phi)
        step = solve(A[:, dep_q], f * sc)
        q[dep_q] -= step
        size = float(np.abs(step).max())
        if at_rounding(size, last, tol_x):
            break
        last = size
    dep_u = complement(model.n, ind_u)
    B, d = np.zeros((model.n, len(ind_u)), X), np.zeros(model.n, X)
    B[ind_u, np.arange(len(ind_u))] = 1
    if model.m:
        J, w = model.extended("velocity", q, t=t)[:2]
        A, sc = _scaled(J)
        Xd = solve(A[:, dep_u], np.column_stack([-A[:, ind_u], -w * sc]))      # eq. (12)
        B[dep_u], d[dep_u] = Xd[:, :-1], Xd[:, -1]
    return q, B @ np.asarray(y[nq:], dtype=X) + d, B

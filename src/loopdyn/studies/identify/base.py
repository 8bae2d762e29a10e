"""Base parameters: the combinations of ``π`` the inputs can tell apart.

Over a rich sample of consistent states the stacked regressor ``W`` (N k, n_π) has rank ``r``; a
rank-revealing QR (in the order the parameters are named, columns scaled to unit norm) keeps ``r``
independent columns and writes the others through them, ``W_dep = W_ind K``, so ``W π = W_ind (π_ind + K π_dep)``:
the base parameters are ``π_b = π_ind + K π_dep`` (e.g. ``m_L1 + 2*m_bar + m_L3``).  A parameter
whose column vanishes does not act on the inputs at all: unidentifiable.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import sympy as sp

from ...errors import ModelError
from ...numerics import newton_batch
from ...solve.assembly import assemble
from ...solve.kinetostatics import characteristic_length
from ...solve.partition import accelerations, default_independent, growth, partition

RANK_TOL = 1e-8        # |R_ii| / |R_00| below this: the column depends on the ones before it


@dataclass(frozen=True)
class BaseParameters:
    """``π_b = T π`` (r,) of the parameters ``names`` (n_π,)."""

    names: list                 # the regressor's parameters π
    expressions: list           # (r,) SymPy expressions of the base parameters in π
    T: np.ndarray               # (r, n_π); W π = W[:, columns] T π
    columns: list               # (r,) the columns of W kept (indices into names)
    unidentifiable: list        # names whose column vanishes
    rank: int
    samples: int                # states the rank was measured on

    @property
    def labels(self) -> list:
        return [str(e) for e in self.expressions]

    def summary(self) -> str:
        lines = [f"base parameters ({self.rank} of {len(self.names)}, from {self.samples} random states):"]
        lines += [f"  {e}" for e in self.labels]
        regrouped = [self.names[j] for j in range(len(self.names))
                     if j not in self.columns and self.names[j] not in self.unidentifiable]
        if regrouped:
            lines.append(f"identifiable only in combination: {', '.join(regrouped)}")
        if self.unidentifiable:
            lines.append(f"unidentifiable (no effect on the inputs): {', '.join(self.unidentifiable)}")
        return "\n".join(lines)


def random_states(model, samples: int = 200, seed: int = 0, spread: float = 0.3, q0=None):
    """``q, u, u̇`` (N, n), consistent, around the reference assembly ``q0``: the independent
    coordinates moved by up to ``spread`` (rad, or characteristic lengths for lengths), their speeds
    and accelerations normal with scales 1/s and 1/s²; samples that do not assemble are dropped."""
    rng = np.random.default_rng(seed)
    q0 = assemble(model) if q0 is None else np.asarray(q0, dtype=float)
    ind = default_independent(model, q0)
    free = [i for i in range(model.n) if i not in ind]
    L = characteristic_length(model)
    scale = np.array([1.0 if model.coordinate_units[i] != "m" else L for i in ind])
    q = np.tile(q0, (samples, 1))
    q[:, ind] += spread * scale * rng.uniform(-1, 1, (samples, len(ind)))
    q, res = newton_batch(model, q, free)
    q = q[res < 1e-9]
    names = [model.coordinate_names[i] for i in ind]
    J = model.velocity(q)[0]
    q = q[growth(J, ind, free) < 1e4]                          # away from singular configurations
    P = partition(model, q, names, check=False)
    B, d = P.B, P.d
    u = np.einsum("...ij,...j->...i", B, scale * rng.normal(size=(len(q), len(ind)))) + d
    ud = accelerations(model, q, u, scale * rng.normal(size=(len(q), len(ind))), names, check=False)
    return q, u, ud


def _coefficient(x: float) -> sp.Expr:
    """A number as printed in a combination: small rationals exact (2, 1/2), else 6 digits."""
    r = sp.nsimplify(x, rational=True, tolerance=1e-9 * max(1.0, abs(x)))
    return r if r.q <= 100 else sp.Float(x, 6)


def base_parameters(regressor, q=None, u=None, ud=None, t=0.0, samples: int = 200, seed: int = 0,
                    rtol: float = RANK_TOL) -> BaseParameters:
    """The base parameters of ``regressor`` from the states ``q, u, u̇`` (N, n) (default
    :func:`random_states`)."""
    if q is None:
        q, u, ud = random_states(regressor.model, samples, seed)
    Y, _ = regressor(q, u, ud, t)
    W = Y[np.isfinite(Y).all(axis=(-2, -1))].reshape(-1, Y.shape[-1])     # a singular BᵀQ: no information
    norms = np.linalg.norm(W, axis=0)
    live = norms > rtol * max(norms.max(), np.finfo(float).tiny)
    names = regressor.names
    dead = [names[j] for j in np.flatnonzero(~live)]
    cols = np.flatnonzero(live)
    if not cols.size:
        raise ModelError(f"none of the parameters {', '.join(names)} acts on the inputs")
    Ws = W[:, cols] / norms[cols]
    # QR in the order of π (no pivoting): a column that adds nothing to those before it is regrouped into
    # them, so the parameters named first are the ones kept (m_L1 + 2*m_bar + m_L3, not m_bar + …)
    R = scipy.linalg.qr(Ws, mode="r")[0][: len(cols)]
    diag = np.abs(np.diag(R))
    kept = diag > rtol * diag.max()
    ind, dep = cols[kept], cols[~kept]
    K = np.linalg.lstsq(Ws[:, kept], Ws[:, ~kept], rcond=None)[0] * norms[dep][None, :] / norms[ind][:, None]
    r = len(ind)
    T = np.zeros((r, len(names)))
    symbols = [sp.Symbol(nm) for nm in names]
    exprs = []
    for row, i in enumerate(ind):
        T[row, i] = 1.0
        T[row, dep] = np.where(np.abs(K[row]) > 1e-9, K[row], 0.0)
        exprs.append(sum((_coefficient(c) * symbols[j] for j, c in enumerate(T[row]) if c), sp.Integer(0)))
    return BaseParameters(list(names), exprs, T, [int(i) for i in ind], dead, r, len(q))

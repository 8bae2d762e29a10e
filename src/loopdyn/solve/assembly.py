"""Assembly (position analysis): damped Newton on ``f(q) = 0`` with chosen coordinates held."""
from __future__ import annotations

import numpy as np

from ..errors import AssemblyError, ModelError
from ..numerics import newton
from .partition import complement, resolve_indices
from .parameters import takes_params


@takes_params
def assemble(model, q_guess=None, fixed=(), t=0.0, tol=1e-12, max_iter=50) -> np.ndarray:
    """A configuration ``q`` (n,) with ``f(q, t) = 0``, keeping the ``fixed`` coordinates at their
    guessed values.  The branch is the one Newton reaches from ``q_guess`` (default: the model's
    reference assembly).  Raises :class:`AssemblyError` with the residual when it fails.
    """
    q0 = model.guess if q_guess is None else np.asarray(q_guess, dtype=float)
    if q0.shape != (model.n,):
        raise ModelError(f"q_guess has shape {q0.shape}, expected ({model.n},)")
    fixed = resolve_indices(model, fixed) or []
    free = complement(model.n, fixed)
    q, r, it = newton(model, q0, free, t, tol, max_iter)
    if not r <= tol:
        raise AssemblyError(r, q, it, model.coordinate_names,
                            f" with {[model.coordinate_names[i] for i in fixed]} held fixed")
    return q

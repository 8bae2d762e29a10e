"""Other designs of one model: its reference assembly carried to new parameter values.

When lengths change, Newton from the nominal guess may land on another branch (the five-bar's
elbows flip inwards).  The assembly of the nominal design is instead carried to each new design
by continuation in the parameters, ``p(s) = p₀ + s (p₁ - p₀)`` for ``s`` in ``STEPS`` steps from
0 to 1, holding the independent coordinates of a partition chosen at the nominal assembly (the
actuators where they are one); a
change of sign of ``det Ĵ`` (that partition's dependent block of ``∂f/∂q``, rows scaled) on the
way means a singular configuration was crossed, so the branch is not the nominal one: refused.
A design the held coordinates cannot reach is retried with every coordinate free (minimum-norm
steps).  All designs of a batch move together (:func:`loopdyn.numerics.newton_batch`).
"""
from __future__ import annotations

import numpy as np

from ..errors import AssemblyError
from ..numerics import newton, newton_batch, row_scaled
from .assembly import assemble
from .partition import best_dependent, complement, default_independent

STEPS = 8
TOL = 1e-10                 # |f| accepted at each step of the continuation


def carry(model, p1, t=0.0) -> np.ndarray:
    """The reference assembly (n,) of ``model`` with parameters ``p1`` (npar,), on the nominal
    branch; :class:`AssemblyError` (naming why) when the continuation fails."""
    q, ok, messages = assemble_designs(model, np.asarray(p1, dtype=float)[None], t)
    if not ok[0]:
        raise AssemblyError(np.inf, model.guess, STEPS, model.coordinate_names,
                            f" for the parameters {dict(zip(model.parameter_names, np.round(p1, 12).tolist()))}: "
                            f"{messages[0]}")
    return q[0]


def assemble_designs(model, P, t=0.0):
    """Reference assemblies of D designs at once: ``P`` (D, npar) parameter vectors (see
    :meth:`~loopdyn.NumericModel.parameter_vector`).  Returns ``(q (D, n), ok (D,), messages)``:
    NaN rows, False and the reason where a design cannot be carried from the nominal one."""
    P = np.atleast_2d(np.asarray(P, dtype=float))
    D = len(P)
    q0, dep = _nominal(model, t)
    if not model.m_h:
        return np.tile(q0, (D, 1)), np.ones(D, bool), [""] * D
    q, why = _continue(model, q0, P, dep, dep, t)
    retry = np.flatnonzero(why == "unreachable")
    if retry.size:                             # the held coordinates out of reach: let them move
        q[retry], why[retry] = _continue(model, q0, P[retry], list(range(model.n)), dep, t)
    ok = why == ""
    messages = [_MESSAGES[w] for w in why]
    return np.where(ok[:, None], q, np.nan), ok, messages


_MESSAGES = {"": "", "unreachable": "no assembly near the nominal one (Newton did not converge on the way)",
             "branch": "the nominal branch ends on the way (det Ĵ changes sign: a singular configuration "
                       "between the nominal design and this one)"}


def _nominal(model, t):
    """The nominal assembly and the dependent coordinates held free on the way, kept on the model
    for as long as its parameters, guess and ``t`` are the same (a sweep asks for every chunk)."""
    key = (model._p.tobytes(), np.asarray(model.guess, dtype=float).tobytes(), float(t))
    memo = model.__dict__.get("_nominal_assembly")
    if memo is None or memo[0] != key:
        q0 = assemble(model, t=t)
        dep = _dependent(model, q0, t)
        model._nominal_assembly = memo = (key, q0, dep)
    return memo[1], memo[2]


def _dependent(model, q0, t) -> list:
    """The coordinates left free on the way: all but the actuators where they are a partition (a
    parallel robot's configuration follows from them), else the best-conditioned block of ``∂f/∂q``."""
    if not model.m_h:
        return []
    if model.m == model.m_h:
        return complement(model.n, default_independent(model, q0, t))
    return best_dependent(model.position(q0, t)[1], model.m_h)


def _continue(model, q0, P, free, dep, t):
    """Continuation of ``q0`` to each row of ``P`` moving the ``free`` coordinates; ``(q, why)``
    with why '' (carried), 'unreachable' or 'branch' per design."""
    p0 = model._p
    D = len(P)
    q = np.tile(q0, (D, 1))
    why = np.full(D, "", dtype=object)
    sign0 = _sign(model.position(q0, t)[1], dep)
    for s in np.linspace(0, 1, STEPS + 1)[1:]:
        live = np.flatnonzero(why == "")
        if not live.size:
            break
        Ps = p0 + s * (P[live] - p0)
        q[live], res, Phi = _newton(model, q[live], free, t, Ps)
        why[live[~(res <= TOL)]] = "unreachable"
        why[live[(res <= TOL) & (_sign(Phi, dep) != sign0)]] = "branch"
    return q, why


def _newton(model, q, free, t, Ps):
    """``(q, |f|, ∂f/∂q)`` after Newton for each design (rows of ``Ps``); one design goes through
    the scalar path (a single with_params carry: 20 ms batched, 2 ms so)."""
    if len(Ps) == 1:
        view = model.with_params(Ps[0], guess=model.guess)
        q1, r, _ = newton(view, q[0], free, t, max_iter=30)
        return q1[None], np.array([r]), view.position(q1, t)[1][None]
    q, res = newton_batch(model, q, free, t, params=Ps)
    return q, res, model.position(q, t, params=Ps)[1]


def _sign(Phi, dep):
    """Sign of det of the row-scaled dependent block of ``∂f/∂q`` (…, m_h, n) (0 where singular)."""
    return np.linalg.slogdet(row_scaled(Phi)[0][..., dep])[0]

"""Reaction forces: the constraint forces the reduced equations (19)-(20) leave out.

Kane's equations over all n speeds, with the constraint forces written out, read

    M u̇ + h = Q τ + Jᵀ λ                                   (eq. 13-17 unreduced, J of eq. 10)

(``h = g* + g``, see :mod:`loopdyn.derive.kane`: ``Jᵀλ`` sits on the side of the active
forces).  Premultiplying by ``Bᵀ`` (``J B = 0``) gives back eq. (19); the part it discards is
``λ = (J Jᵀ)⁻¹ J (M u̇ + h − Q τ)`` (m,), one multiplier per selected constraint row, exact when
the sample satisfies eq. (19)/(20) (``residual`` reports how far it is from that).

What a multiplier means at a loop closure ``N_T_a = N_T_b`` (eq. 5): its row is the base
component of ``T_a − T_b``, so ``Jᵀλ`` is the generalised force of

* position rows ``x, y, z`` (``p_a − p_b``): a **force** ``F`` = the multipliers of those rows,
  acting at the origin of ``frame_a`` on ``frame_a``'s body and ``−F`` on ``frame_b``'s body;
* rotation rows ``Rij`` (``R_a − R_b``): with ``Λ`` the 3×3 matrix of their multipliers (zero
  where a row is not constrained), ``∂R/∂u_k = [ω_k]× R`` makes ``Σ λ_ij ∂R_ij/∂u_k = ω_k·Σ_j
  r_j × Λ_j`` (``r_j``, ``Λ_j``: the j-th columns of ``R_a`` and ``Λ``): a **moment**
  ``T = Σ_j r_j × Λ_j`` on ``frame_a``'s body and ``−T`` on ``frame_b``'s.

``force`` and ``moment`` are those on ``frame_a`` in base components.  A component the loop does
not constrain (not requested, or identically zero: the tree's own joints carry that load, as a
prismatic guide carries its normal force) contributes nothing (zero).  Rows dropped as
redundant carry no multiplier: the loads of an over-constrained loop are statically indeterminate
and the kept rows carry them all.  Rows eliminated with a trivial coordinate have no multiplier:
their components are NaN.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .direct import forward_dynamics
from .parameters import takes_params

_POSITION = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Reactions:
    """Constraint forces along samples: ``t`` (N,), ``lam`` (N, m) over ``labels`` (the selected
    rows, ``model.symbolic.constraints.selected``), and per loop name ``force`` [N] and ``moment``
    [N m] (N, 3), in base components, exerted on the loop's ``frame_a`` at its origin (minus them on
    ``frame_b``).  ``residual`` (N,): ``|M u̇ + h − Q τ − Jᵀλ|``, zero to rounding on a sample
    that satisfies eq. (19)."""

    t: np.ndarray
    lam: np.ndarray
    labels: tuple
    force: dict
    moment: dict
    residual: np.ndarray


def multipliers(model, t, q, u, ud, tau) -> tuple:
    """``λ`` (N, m) by least squares from ``M u̇ + h − Q τ = Jᵀ λ``, and the residual (N,)."""
    M, h, Q, J = model.dynamics(q, u, t)[:4]
    r = np.einsum("...ij,...j->...i", M, ud) + h - np.einsum("...ij,...j->...i", Q, tau)
    Jr = np.einsum("...ij,...j->...i", J, r)
    try:                      # the selected rows are independent: J Jᵀ is invertible
        lam = np.linalg.solve(J @ np.swapaxes(J, -1, -2), Jr[..., None])[..., 0]
    except np.linalg.LinAlgError:   # a constraint singularity: the minimum-norm λ (not unique there)
        lam = np.einsum("...ij,...j->...i", np.linalg.pinv(np.swapaxes(J, -1, -2)), r)
    residual = np.linalg.norm(r - np.einsum("...ji,...j->...i", J, lam), axis=-1)
    return lam, residual


@takes_params
def reaction_forces(model, t, q, u, ud, tau) -> Reactions:
    """:class:`Reactions` at samples ``t`` (N,), ``q``, ``u``, ``ud`` (N, n), ``tau`` (N, k)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    q, u, ud = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, u, ud))
    tau = np.asarray(tau, dtype=float).reshape(len(q), model.k)
    t = np.array(np.broadcast_to(t, len(q)))
    lam, residual = multipliers(model, t, q, u, ud, tau)
    report = model.symbolic.constraints
    labels = tuple(report.selected)
    column = {label: i for i, label in enumerate(labels)}
    eliminated = {e[2] for e in report.eliminated}
    force, moment = {}, {}
    for loop in model.symbolic.mechanism.loops:
        F, Lam = np.zeros((len(q), 3)), np.zeros((len(q), 3, 3))
        for comp in loop.components:
            label = f"{loop.name}:{comp}"
            value = lam[:, column[label]] if label in column else (np.nan if label in eliminated else 0.0)
            if comp in _POSITION:
                F[:, _POSITION[comp]] = value
            else:
                Lam[:, int(comp[1]), int(comp[2])] = value
        force[loop.name] = F
        moment[loop.name] = np.zeros((len(q), 3))
        if np.any(Lam != 0):            # NaN too
            R = _rotation(model, loop.frame_a, q, t)
            moment[loop.name] = np.cross(np.swapaxes(R, -1, -2), np.swapaxes(Lam, -1, -2)).sum(axis=1)
    return Reactions(t, lam, labels, force, moment, residual)


def _rotation(model, frame, q, t) -> np.ndarray:
    """``N_R_frame`` (N, 3, 3) at the samples (a compiled group of the model)."""
    return model.rotations(q, t)[..., model.rotation_frames.index(frame), :, :]


@takes_params
def reactions(model, result, independent=None) -> Reactions:
    """The constraint forces along a :class:`~loopdyn.SimulationResult` (``u̇`` from eq. (20) at
    each sample, :func:`~loopdyn.forward_dynamics`) or an inverse-dynamics result (its ``ud``)."""
    if getattr(result, "ud", None) is not None:
        ud = result.ud
    else:
        ud = np.array([forward_dynamics(model, qk, uk, tk, tt, independent)
                       for qk, uk, tk, tt in zip(result.q, result.u, result.tau, result.t)])
    return reaction_forces(model, result.t, result.q, result.u, ud, result.tau)

"""Kinetostatics: the input–output Jacobians, singularity closeness and dexterity.

The coordinates split by role into ``q = (x, z, a)``: end-effector ``x``, actuator ``z`` and
auxiliary ``a``.  The velocity constraints ``J u + w = 0`` (eq. 10) read
``J_X ẋ + J_Z ż + J_A ȧ + w = 0``, and eliminating the auxiliary speeds gives the two-Jacobian
form ``J_x ẋ = J_z ż`` of parallel robots.  In the paper's terms (partitions of eq. 12):

* locking the end-effector leaves ``(z, a)``: where ``Ĵ = J[:, (z, a)]`` (independent =
  end-effector) is singular the actuators move while the end-effector stands: **type I**
  (serial, inverse-kinematic) singularity, on the workspace boundary; ``J_z`` is singular there;
* locking the actuators leaves ``(x, a)``: where ``Ĵ = J[:, (x, a)]`` (independent = actuators)
  is singular the end-effector moves with the actuators locked: **type II** (parallel, direct)
  singularity, where the inputs of eq. (19) blow up; ``J_x`` is singular there;
* a loss of rank of ``J`` itself is a **constraint (type III)** singularity.

The elimination is numeric: with ``N`` (p, m) an orthonormal basis of the left null space of
``J_A`` (from its SVD), ``J_x = N J_X`` and ``J_z = -N J_Z`` (each p×p), and the rheonomic term
``c = N w`` (``J_x ẋ = J_z ż - c``; zero for a scleronomic model).  ``J_x`` and ``J_z`` are
defined up to a common invertible left factor; ``J_inv = J_z⁻¹ J_x`` (``ż = J_inv ẋ``) and
``J_fwd = J_x⁻¹ J_z`` (``ẋ = J_fwd ż``) are not.  Where ``J_A`` itself loses rank, ``N`` is no
null basis; both ``Ĵ`` blocks are singular there and both flags of :class:`Jacobians` are set.

**Scope.** The two-Jacobian form is square: it needs as many end-effector and as many actuator
coordinates as degrees of freedom ``p = n - m``.  A mechanism whose end-effector coordinates
are not all independent (a pendulum's bob ``(x, y)`` on one degree of freedom; the
rigid slider-crank's single piston coordinate is fine, the elastic one's 2 dof are not) or that is redundantly actuated raises
:class:`ModelError` naming the counts, rather than a least-squares form whose "Jacobian" would
depend on an arbitrary metric: give ``p`` end-effector coordinates the role ``end_effector``
and the others ``auxiliary``.

**Units.** Mixed metres and radians are homogenised by a characteristic length ``L`` [m]
(default :func:`characteristic_length`): a length coordinate's speed counts as ``ẋ / L``
(dimensionless), an angle's as it is.  For the closeness indices that means the columns of ``J``
of non-length coordinates (unit other than ``'m'``) are divided by ``L`` and then every row is
scaled to unit Euclidean norm; for dexterity ``J_inv`` becomes ``D_z⁻¹ J_inv D_x`` with
``D = diag(L for 'm' coordinates, 1 otherwise)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import LoopdynError, ModelError
from ..numerics import solve_regular
from .assembly import assemble
from .partition import GROWTH_LIMIT, growth_and_sign, partition
from .singular import crossed
from .parameters import takes_params

KINDS = ("type I", "type II", "constraint")


@dataclass(frozen=True)
class Jacobians:
    """The two-Jacobian form ``J_x ẋ = J_z ż - c`` at ``N`` samples (leading axes as ``q``'s).

    ``J_x`` (…, p, p) on the end-effector speeds, ``J_z`` (…, p, p) on the actuator speeds,
    ``c`` (…, p) the rheonomic term; ``J_inv`` (…, p, p) with ``ż = J_inv ẋ`` and ``J_fwd``
    (…, p, p) with ``ẋ = J_fwd ż`` (NaN at samples where the block is exactly singular, huge
    near them).  ``type1`` / ``type2`` (…,) flag samples where the end-effector / actuator
    partition's growth ``max |Ĵ⁻¹ J_I|`` exceeds ``GROWTH_LIMIT`` (J_inv / J_fwd meaningless)."""

    end_effector: tuple
    actuators: tuple
    J_x: np.ndarray
    J_z: np.ndarray
    c: np.ndarray
    J_inv: np.ndarray
    J_fwd: np.ndarray
    type1: np.ndarray
    type2: np.ndarray


@dataclass(frozen=True)
class SingularityReport:
    """Closeness to each singularity type per sample, each (…,) in [0, 1], 0 at the singularity:
    ``type1``, ``type2``, ``constraint`` (see :func:`singularity`); ``kind`` (…,) the closest
    type's name (one of :data:`KINDS`); ``length`` [m] the characteristic length used."""

    type1: np.ndarray
    type2: np.ndarray
    constraint: np.ndarray
    kind: np.ndarray
    length: float


@dataclass(frozen=True)
class Approach:
    """One singularity type along a motion: the smallest closeness ``closest`` at sample
    ``sample``, time ``t`` [s]; ``crossings`` the intervals ``(t0, t1)`` [s] between consecutive
    samples over which the block's determinant changes sign (a singularity crossed)."""

    kind: str
    closest: float
    sample: int
    t: float
    crossings: tuple


@dataclass(frozen=True)
class Singularities:
    """Singularities along a motion: ``report`` the per-sample closeness, ``t`` (N,) [s], and one
    :class:`Approach` per type (``constraint.crossings`` is always empty: a rank loss of the
    rectangular ``J`` has no determinant whose sign could change)."""

    report: SingularityReport
    t: np.ndarray
    type1: Approach
    type2: Approach
    constraint: Approach


@dataclass(frozen=True)
class Dexterity:
    """Dexterity per sample (leading axes as ``q``'s).

    ``kappa`` the 2-norm condition number of the homogenised ``J_inv`` (≥ 1, inf at a
    singularity), ``lci`` = 1/κ the local conditioning index, ``manipulability``
    ``sqrt(det(J_fwd J_fwdᵀ)) = |det J_z| / |det J_x|`` (SI units of ``J_fwd``; 0 at type I, inf
    at type II), and per actuator (…, p): ``velocity_ratio`` ``‖D_x⁻¹ J_fwd D_z e_j‖``, the
    homogenised end-effector speed per unit speed of actuator j with the others locked, and
    ``force_ratio`` ``‖(D_z⁻¹ J_inv D_x)ᵀ e_j‖``, the homogenised end-effector wrench balanced by a
    unit homogenised effort of actuator j alone (statics by power balance ``τᵀż = Fᵀẋ``, so
    ``F = J_invᵀ τ``).  ``length`` [m] the characteristic length used."""

    kappa: np.ndarray
    lci: np.ndarray
    manipulability: np.ndarray
    velocity_ratio: np.ndarray
    force_ratio: np.ndarray
    length: float


def _driven(model):
    """The coordinates the inputs drive directly (a joint actuator on one coordinate: its column
    of ``Q`` a unit vector), in input order; None unless every input drives its own.  Read from
    the symbolic ``Q`` once per model (every design of it shares the answer)."""
    memo = model._shared.memo
    if "driven" not in memo:
        memo["driven"] = _driven_by(model.symbolic.Q)
    return memo["driven"]


def _driven_by(Q):
    out = []
    for j in range(Q.shape[1]):
        nonzero = [i for i in range(Q.shape[0]) if Q[i, j] != 0]
        if len(nonzero) != 1 or Q[nonzero[0], j] != 1 or nonzero[0] in out:
            return None
        out.append(nonzero[0])
    return out


def roles(model):
    """Indices ``(x, z, a)`` of the end-effector, actuator and auxiliary coordinates; raises
    :class:`ModelError` unless there are ``p = n - m`` of each of the first two.

    The actuated coordinates ``z`` are those of role actuator, or, where those are not ``p``,
    the coordinates the inputs drive directly (the 2RSS+PPaP's prismatic input drives its
    end-effector coordinate q3, which is then in ``x`` and ``z`` alike); ``a`` is the rest."""
    split = {r: [i for i, role in enumerate(model.roles) if role == r] for r in ("end_effector", "actuator")}
    x, z = split["end_effector"], split["actuator"]
    driven = _driven(model)
    if len(z) != model.n - model.m and driven is not None and len(driven) == model.n - model.m:
        z = driven
    a = [i for i in range(model.n) if i not in x and i not in z]
    p = model.n - model.m
    for what, idx in (("end-effector", x), ("actuator", z)):
        if len(idx) != p:
            names = [model.coordinate_names[i] for i in idx]
            raise ModelError(f"mechanism {model.name!r}: the two-Jacobian form needs {p} {what} coordinates "
                             f"(one per degree of freedom), the model has {len(idx)} {names}; give the role "
                             f"{what.replace('-', '_')} to {p} independent ones and 'auxiliary' to the others")
    return x, z, a


def _others(model, ind) -> list:
    """The dependent coordinates when ``ind`` are independent (``x`` and ``z`` may share some)."""
    return [i for i in range(model.n) if i not in ind]


@takes_params
def characteristic_length(model) -> float:
    """The default characteristic length [m]: the largest distance of the model's points (frame
    origins and centres of mass) from their centroid at the reference assembly (the guess where
    it does not assemble); 1 m if that is zero."""
    try:
        q0 = assemble(model)
    except LoopdynError:
        q0 = model.guess
    P = np.asarray(model.points(q0), dtype=float).reshape(-1, 3)
    L = float(np.linalg.norm(P - P.mean(axis=0), axis=1).max()) if len(P) else 0.0
    return L if L > 0 and np.isfinite(L) else 1.0


def _length(model, length):
    L = characteristic_length(model) if length is None else float(length)
    if not (L > 0 and np.isfinite(L)):
        raise ModelError(f"characteristic length must be a positive number of metres, got {length!r}")
    return L


def _scale(model, L):
    """``D`` (n,): L for length coordinates ('m'), 1 for the others."""
    return np.array([L if u == "m" else 1.0 for u in model.coordinate_units])


def _velocity(model, q, t):
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (model.n,) or q.ndim > 2:
        raise ModelError(f"q has shape {q.shape}, expected ({model.n},) or (N, {model.n})")
    return model.velocity(q, t)[:2]


@takes_params
def jacobians(model, q, t=0.0) -> Jacobians:
    """The two-Jacobian form, ``J_inv`` and ``J_fwd`` at ``q`` (n,) or (N, n), time ``t`` [s]
    (see the module docstring for the elimination and the type I/II mapping)."""
    x, z, a = roles(model)
    J, w = _velocity(model, q, t)
    m, p = model.m, len(x)
    if set(x) & set(z):
        return _shared_jacobians(model, np.asarray(q, dtype=float), t, J, x, z)
    if a:
        U = np.linalg.svd(J[..., a], full_matrices=True)[0]          # (…, m, m)
        Nl = np.swapaxes(U[..., :, m - p:], -1, -2)                   # left null space of J_A
    else:
        Nl = np.broadcast_to(np.eye(m), J.shape[:-2] + (m, m))
    J_x, J_z, c = Nl @ J[..., x], -(Nl @ J[..., z]), np.einsum("...ij,...j->...i", Nl, w)
    one = J_x.ndim == 2
    Jx2, Jz2 = (J_x[None], J_z[None]) if one else (J_x, J_z)
    J_inv, J_fwd = solve_regular(Jz2, Jx2), solve_regular(Jx2, Jz2)
    g1 = growth_and_sign(J, x, z + a)[0]
    g2 = growth_and_sign(J, z, x + a)[0]
    if one:
        J_inv, J_fwd = J_inv[0], J_fwd[0]
    names = model.coordinate_names
    return Jacobians(tuple(names[i] for i in x), tuple(names[i] for i in z), J_x, J_z, c, J_inv, J_fwd,
                     ~(g1 <= GROWTH_LIMIT), ~(g2 <= GROWTH_LIMIT))


def _shared_jacobians(model, q, t, J, x, z):
    """The Jacobians when an input drives an end-effector coordinate itself (``x`` and ``z``
    share it): ``J_inv`` from the partition with ``x`` independent (``ż = B_x[z] ẋ``, eq. 12),
    ``J_fwd`` from the one with ``z`` independent; the two-Jacobian form is then ``J_x = J_inv``,
    ``J_z = I``, ``c`` the speeds' rheonomic part (NaN where a partition is singular)."""
    Px, Pz = partition(model, q, x, t, check=False), partition(model, q, z, t, check=False)
    J_inv, J_fwd = Px.B[..., z, :], Pz.B[..., x, :]
    eye = np.array(np.broadcast_to(np.eye(len(z)), J_inv.shape))
    g1 = growth_and_sign(J, x, _others(model, x))[0]
    g2 = growth_and_sign(J, z, _others(model, z))[0]
    names = model.coordinate_names
    return Jacobians(tuple(names[i] for i in x), tuple(names[i] for i in z), J_inv, eye, Px.d[..., z],
                     J_inv, J_fwd, ~(g1 <= GROWTH_LIMIT), ~(g2 <= GROWTH_LIMIT))


def _closeness(A):
    """σ_min / σ_max of ``A`` (…, r, c) with rows scaled to unit norm (0 for a zero matrix)."""
    norms = np.linalg.norm(A, axis=-1, keepdims=True)
    A = A / np.where(norms > 0, norms, 1.0)
    s = np.linalg.svd(A, compute_uv=False)
    return np.where(s[..., 0] > 0, s[..., -1] / np.where(s[..., 0] > 0, s[..., 0], 1.0), 0.0)


@takes_params
def singularity(model, q, t=0.0, length=None) -> SingularityReport:
    """Closeness to type I, type II and constraint singularities at ``q`` (n,) or (N, n).

    Each index is the inverse condition number ``σ_min/σ_max`` of a block of the homogenised
    ``J`` (columns of non-length coordinates divided by ``length`` [m], then rows scaled to unit
    norm): ``type1`` of ``Ĵ = J[:, (z, a)]`` (end-effector independent), ``type2`` of
    ``Ĵ = J[:, (x, a)]`` (actuators independent), ``constraint`` of the whole m×n ``J``.
    1 is ideally conditioned, 0 singular; ``kind`` names the smallest."""
    x, z, a = roles(model)
    L = _length(model, length)
    J = _velocity(model, q, t)[0] * (_scale(model, L) / L)           # angle columns ÷ L, length ones as they are
    type1, type2, constraint = _closeness(J[..., _others(model, x)]), _closeness(J[..., _others(model, z)]), _closeness(J)
    kind = np.asarray(KINDS)[np.argmin(np.stack([type1, type2, constraint]), axis=0)]
    return SingularityReport(type1, type2, constraint, kind, L)


@takes_params
def singularities(model, kinematics, length=None) -> Singularities:
    """Singularities along a :class:`KinematicsResult`: per type the closest approach (value,
    sample, time) and the crossings between samples, detected by a sign change of the block's
    determinant (the same sign test that refuses crossings in inverse dynamics)."""
    x, z, a = roles(model)
    q, t = np.atleast_2d(kinematics.q), np.broadcast_to(np.asarray(kinematics.t, dtype=float), len(kinematics.q))
    report = singularity(model, q, t, length)
    J = _velocity(model, q, t)[0]
    signs = {"type I": growth_and_sign(J, x, _others(model, x))[1], "type II": growth_and_sign(J, z, _others(model, z))[1],
             "constraint": None}
    out = []
    for kind, value in zip(KINDS, (report.type1, report.type2, report.constraint)):
        k = int(np.argmin(value))
        cross = () if signs[kind] is None else tuple(
            (float(t[i - 1]), float(t[i])) for i in np.flatnonzero(crossed(signs[kind], t)))
        out.append(Approach(kind, float(value[k]), k, float(t[k]), cross))
    return Singularities(report, np.asarray(t), *out)


@takes_params
def dexterity(model, q, t=0.0, length=None) -> Dexterity:
    """κ, local conditioning index, manipulability and per-actuator transmission ratios at ``q``
    (n,) or (N, n) (see :class:`Dexterity`; ``length`` [m] homogenises as in the module docstring)."""
    jac = jacobians(model, q, t)
    x, z, _ = roles(model)
    L = _length(model, length)
    D = _scale(model, L)
    Dx, Dz = D[x], D[z]
    J_inv_h = jac.J_inv * Dx[None, :] / Dz[:, None]          # D_z⁻¹ J_inv D_x
    J_fwd_h = jac.J_fwd * Dz[None, :] / Dx[:, None]          # D_x⁻¹ J_fwd D_z
    finite = np.isfinite(J_inv_h).all(axis=(-2, -1))
    s = np.linalg.svd(np.where(finite[..., None, None], J_inv_h, 0.0), compute_uv=False)
    with np.errstate(all="ignore"):
        kappa = np.where(finite & (s[..., -1] > 0), s[..., 0] / s[..., -1], np.inf)
        manip = np.abs(np.linalg.det(jac.J_z)) / np.abs(np.linalg.det(jac.J_x))
    return Dexterity(kappa, 1.0 / kappa, manip, np.linalg.norm(J_fwd_h, axis=-2),
                     np.linalg.norm(J_inv_h, axis=-1), L)


@takes_params
def global_conditioning_index(model, qs, t=0.0, length=None) -> float:
    """The global conditioning index: the mean of 1/κ over configurations ``qs`` (N, n) that
    sample the workspace uniformly (the discrete form of ``∫ 1/κ dW / ∫ dW``); in [0, 1]."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    if not len(qs):
        raise ModelError("global_conditioning_index needs at least one workspace sample")
    return float(np.mean(dexterity(model, qs, t, length).lci))

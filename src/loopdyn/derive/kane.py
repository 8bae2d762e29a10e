"""Kane's method over all n speeds: the unreduced ``M(q)``, ``h(q, u, t)`` and ``Q(q)``.

With ``F_k`` the generalised active forces (eq. 14) and ``F*_k`` the inertia forces
(eq. 15-17), ``F*_k = -Σ_l M_kl u̇_l - g*_k`` and ``F_k = -g_k + Σ_a Q_ka τ_a``; loopdyn
keeps ``h = g* + g`` so that the unreduced balance reads ``M u̇ + h = Q τ`` + constraint
forces, and eq. (19) is ``Bᵀ (M u̇ + h - Q τ) = 0``.  No elimination happens here.
Vectors are dotted in the components of the body they belong to.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .graphs import product
from .kinematics import Kinematics, _cross


@dataclass
class KaneTerms:
    M: sp.Matrix          # (n, n) symmetric
    h: sp.Matrix          # (n, 1)
    Q: sp.Matrix          # (n, k)
    U: sp.Expr            # potential energy of gravity and springs [J]
    dissipation: sp.Expr  # power dissipated by the dampers [W], >= 0


def pythagoras(expr: sp.Expr) -> sp.Expr:
    """Fold ``sin(x)² + cos(x)²`` where an expression holds both squares (cheap, exact)."""
    # in a fixed order: each fold changes what the next one sees, and a set's order follows the hash seed
    if expr.has(sp.Float):      # imported numbers: expanding products of floats costs minutes, folds little
        return expr
    squares = [a for a in expr.atoms(sp.Pow) if a.exp == 2 and isinstance(a.base, sp.sin)]
    for p in sorted(squares, key=sp.default_sort_key):
        if sp.cos(p.base.args[0]) ** 2 in expr.atoms(sp.Pow):
            expr = sp.expand(expr.subs(p, 1 - sp.cos(p.base.args[0]) ** 2))
    return expr


def inertia_terms(kin: Kinematics):
    """``M`` and ``g*`` (eq. 15-17) of every body."""
    n = len(kin.u)
    M, gstar = sp.zeros(n, n), sp.zeros(n, 1)
    for body in kin.mech.bodies:
        mass, I = kin.sub(body.mass), kin.sub(body.inertia)
        w = kin.omega(body.frame)
        if mass != 0:
            v = kin.point_velocity(body.frame, body.com)
            vk = kin.point_partials(body.frame, body.com)
            mvk = mass * vk.T
            M += product(mvk, vk)                                    # R* = -m a, u̇ part (eq. 16)
            gstar += product(mvk, kin.acceleration_bias(v, w))
        if I != sp.zeros(3, 3):
            wk = kin.partials(w)
            wkI = product(wk.T, I)
            M += product(wkI, wk)                                    # T* = -α·I - ω×I·ω (eq. 16-17)
            gstar += product(wk.T, product(I, kin.rate_vector(w)) + _cross(w, product(I, w)))
    for load in kin.mech.loads:                                      # rotor inertias (armature)
        if hasattr(load, "inertia"):
            dM, dg = load.inertia(kin)
            M, gstar = M + dM, gstar + dg
    return M.applyfunc(pythagoras), gstar


def active_terms(kin: Kinematics):
    """``g = -F`` of every load (eq. 14, gravity included), with potential energy and dissipated power."""
    n = len(kin.u)
    g, U, P = sp.zeros(n, 1), sp.Integer(0), sp.Integer(0)
    for load in kin.mech.loads:
        dg, dU, dP = load.generalised(kin)
        g, U, P = g + dg, U + dU, P + dP
    return g, U, P


def actuator_map(kin: Kinematics) -> sp.Matrix:
    """``Q`` (n×k): column a is how input ``τ_a`` enters the generalised active forces (eq. 14)."""
    cols = []
    for act in kin.mech.actuators:
        if act.kind == "joint":
            x = kin.sub(act.variable)
            cols.append(kin.gradient_in_u(x).T)
        else:
            point = act.point if act.kind == "force" else None
            cols.append(kin.generalised_force(act.direction, act.frame, point, act.reaction, act.reaction_point))
    return sp.Matrix.hstack(*cols) if cols else sp.zeros(len(kin.u), 0)


def kane(kin: Kinematics) -> KaneTerms:
    M, gstar = inertia_terms(kin)
    g, U, P = active_terms(kin)
    return KaneTerms(M=M, h=gstar + g, Q=actuator_map(kin), U=U, dissipation=P)

"""Velocities, angular velocities and their partials over all n generalised speeds (eq. 7, 13).

Everything is written in the speeds ``u`` through ``q̇ = V u + w`` (eq. 9), so a
velocity is linear in ``u`` and its partial velocities are the coefficients (eq. 13).
Accelerations are never formed whole: Kane's equations need only the part that does
not multiply ``u̇`` (the *bias*), obtained as ``∂v/∂q · q̇ + ∂v/∂t`` with ``u`` held fixed.
"""
from __future__ import annotations

import sympy as sp

from ..mechanism import BASE, Mechanism
from ..transforms import Transform
from .graphs import Differentiator, product


def _cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class Kinematics:
    """Symbolic kinematics of a mechanism in coordinates ``q`` and speeds ``u``.

    ``subs`` eliminates trivial coordinates; ``V`` (n×n) and ``wk`` (n×1) give ``q̇ = V u + wk``.
    """

    def __init__(self, mech: Mechanism, q, u, V: sp.Matrix, wk: sp.Matrix, subs: dict):
        self.mech, self.q, self.u, self.t = mech, sp.Matrix(q), sp.Matrix(u), mech.t
        self.V, self.wk, self.subs = V, wk, subs
        self.qdot = V * self.u + wk
        self._identity_speeds = V == sp.eye(len(q)) and wk == sp.zeros(len(q), 1)
        self._pose: dict[str, Transform] = {BASE: Transform()}
        self._twist: dict[str, tuple] = {}
        self._point_partials: dict[tuple, sp.Matrix] = {}
        self.graph = Differentiator()          # the chain's expressions share sub-expressions: each once

    def sub(self, expr):
        """``expr`` (expression, matrix or transform) with the eliminated coordinates replaced."""
        if not self.subs:
            return expr
        return expr.subs(self.subs) if isinstance(expr, Transform) else expr.xreplace(self.subs)

    def local_transform(self, frame: str) -> Transform:
        return self.sub(self.mech.frames[frame].transform)

    # -- differentiation along motions ---------------------------------------------------
    def rate(self, expr) -> sp.Expr:
        """``d/dt`` of a function of ``(q, t)`` (or of ``(q, u, t)`` with ``u`` held fixed)."""
        expr, d = sp.sympify(expr), self.graph.d
        free = self.graph.free_symbols(expr)
        return sum((d(expr, qj) * qdj for qj, qdj in zip(self.q, self.qdot) if qj in free),
                   sp.Integer(0)) + d(expr, self.t)

    def rate_vector(self, vec: sp.Matrix) -> sp.Matrix:
        return vec.applyfunc(self.rate)

    @staticmethod
    def product(A: sp.Matrix, B: sp.Matrix) -> sp.Matrix:
        """``A B`` of expression matrices (:func:`loopdyn.derive.graphs.product`, for the loads)."""
        return product(A, B)

    def partials(self, vec: sp.Matrix) -> sp.Matrix:
        """Columns are the partial velocities ``∂v/∂u_k`` (eq. 13): shape (len(vec), n)."""
        return self.graph.jacobian(vec, self.u)

    def gradient_in_u(self, expr) -> sp.Matrix:
        """``(∂g/∂q) V`` as a row: how a joint variable's rate depends on each speed."""
        return self.product(sp.Matrix([[self.graph.d(expr, qj) for qj in self.q]]), self.V)

    # -- frames ---------------------------------------------------------------------------
    def pose(self, frame: str) -> Transform:
        """``N_T_frame`` with trivial coordinates eliminated."""
        if frame not in self._pose:
            f = self.mech.frames[frame]
            self._pose[frame] = self.pose(f.parent) * self.local_transform(frame)
        return self._pose[frame]

    def point(self, frame: str, local) -> sp.Matrix:
        """Base-frame position [m] of a point with coordinates ``local`` in ``frame``."""
        return self.pose(frame).point(self.sub(sp.Matrix(local)))

    def _factor_rate(self, f) -> sp.Matrix:
        """Angular velocity contributed by one rotation factor, in the factor's rotated components."""
        if f.matrix is None:
            return sp.Matrix(f.axis) * self.rate(f.angle)
        W = sp.simplify(f.matrix.T * f.matrix.applyfunc(self.rate))
        return sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])

    def twist(self, frame: str):
        """Velocity of the frame's origin and its angular velocity, both in the frame's own components.

        Recursive down the chain (``v ← R_iᵀ (v_parent + ω_parent × p + ṗ)``, ``ω ← R_iᵀ ω + a_i θ̇_i``,
        an equivalent of eq. 7): body components keep products like ``vᵀv`` free of ``sin² + cos²``.
        """
        if frame == BASE:
            return sp.zeros(3, 1), sp.zeros(3, 1)
        if frame not in self._twist:
            f = self.mech.frames[frame]
            local = self.local_transform(frame)
            v, w = self.twist(f.parent)
            v = v + _cross(w, local.p) + self.rate_vector(local.p)
            for r in local.rotations:
                inv = r.inverse()
                v = inv.apply(v)
                w = inv.apply(w) + self._factor_rate(r)
            self._twist[frame] = (v, w)
        return self._twist[frame]

    def relative_omega(self, frame: str) -> sp.Matrix:
        """Angular velocity of ``frame`` relative to its parent, in the frame's components."""
        w = sp.zeros(3, 1)
        for r in self.local_transform(frame).rotations:
            w = r.inverse().apply(w) + self._factor_rate(r)
        return w

    def omega(self, frame: str) -> sp.Matrix:
        """Angular velocity of ``frame`` in the base, body components."""
        return self.twist(frame)[1]

    def to_body(self, frame: str, vec: sp.Matrix) -> sp.Matrix:
        """Base components -> ``frame`` components (``Rᵀ vec``)."""
        for r in self.pose(frame).rotations:
            vec = r.inverse().apply(vec)
        return vec

    def point_velocity(self, frame: str, local) -> sp.Matrix:
        """Velocity of a point of ``frame``, in ``frame`` components: ``v_O + ω × c + ċ``.

        ``c`` may depend on coordinates (a point sliding in the frame, an elastic rod's centre).
        """
        local = self.sub(sp.Matrix(local))
        v, w = self.twist(frame)
        return v + _cross(w, local) + self.rate_vector(local)

    def point_partials(self, frame: str, local) -> sp.Matrix:
        """Partial velocities (eq. 13) of a point of ``frame``, (3, n) in frame components; remembered, as
        the inertia forces and gravity both need those of every centre of mass."""
        key = (frame, tuple(sp.Matrix(local)))
        if key not in self._point_partials:
            self._point_partials[key] = self.partials(self.point_velocity(frame, local))
        return self._point_partials[key]

    def generalised_force(self, vector_base: sp.Matrix, frame: str, point=None, reaction: str | None = None,
                          reaction_point=None) -> sp.Matrix:
        """``vector · ∂v/∂u_k`` (a force at a point, eq. 14) or ``vector · ∂ω/∂u_k`` (a torque, point None).

        The same vector acts with opposite sign on ``reaction``.  Returns an (n, 1) column.
        """
        def one(fr, pt):
            partial = self.partials(self.point_velocity(fr, pt) if pt is not None else self.omega(fr))
            return self.product(self.to_body(fr, vector_base).T, partial).T
        col = one(frame, point)
        if reaction is not None:
            col -= one(reaction, reaction_point if point is not None else None)
        return col

    def acceleration_bias(self, velocity_body: sp.Matrix, omega_body: sp.Matrix) -> sp.Matrix:
        """The ``u̇``-free part of the acceleration of a body-component velocity: ``v̇_b|u fixed + ω × v_b``."""
        return self.rate_vector(velocity_body) + _cross(omega_body, velocity_body)

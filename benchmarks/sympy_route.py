"""The alternative loopdyn is measured against: SymPy's ``KanesMethod`` on the same mechanism.

A SymPy user writes the same bodies and frames: one ``ReferenceFrame`` per body oriented by its
rotation matrix from the base, its centre of mass located from the base origin and its velocity
by differentiation, gravity on every centre of mass, ``q̇ = u``, and the same independent loop
constraints ``f(q) = 0`` (with ``ḟ = 0`` as velocity constraints).  Then ``KanesMethod`` +
``kanes_equations`` + ``lambdify(cse=True)`` of ``mass_matrix_full`` and ``forcing_full``.
Parameters are numbers from the start, which favours SymPy (smaller expressions).
"""
from __future__ import annotations

import time

import numpy as np
import sympy as sp
from sympy.physics import mechanics as me

from loopdyn.mechanism import Gravity
from loopdyn.solve.partition import best_dependent


class SympyModel:
    """``rhs(x)`` of the full state ``x = [q, u]`` (loopdyn's coordinate order) and timings."""

    def __init__(self, mech, sym, model, solver="LU", torques=None):
        """``torques``: constant inputs {actuator name: value [N m]} for joint actuators on the angle
        of a frame's last rotation, its parent the base (the Delta's arms)."""
        t0 = time.perf_counter()
        values = {symbol: sp.Float(v) for symbol, v in mech.parameter_values().items()}
        names = list(sym.coordinate_names)
        q = me.dynamicsymbols(" ".join(f"q_{n}" for n in names), seq=True)
        u = me.dynamicsymbols(" ".join(f"u_{n}" for n in names), seq=True)
        to_q = dict(zip(sym.coordinates, q)) | values
        by_name = {c.name: c.symbol for c in mech.coordinates}
        for name, repl, _ in sym.constraints.eliminated:                 # the trivial rows loopdyn eliminated
            to_q[by_name[name]] = sp.sympify(repl).xreplace(to_q)
        N, O = me.ReferenceFrame("N"), me.Point("O")
        O.set_vel(N, 0)
        g = sum((load.vector for load in mech.loads if isinstance(load, Gravity)), sp.zeros(3, 1)).xreplace(values)
        if any(not isinstance(load, Gravity) for load in mech.loads):
            raise ValueError(f"{mech.name}: the SymPy route here models gravity only")
        bodies, loads = [], []
        for body in mech.bodies:
            T = mech.pose(body.frame)
            R, p = T.R.xreplace(to_q), T.p.xreplace(to_q)
            com = p + R * sp.Matrix(body.com).xreplace(values)
            P = O.locatenew(f"P_{body.name}", com[0] * N.x + com[1] * N.y + com[2] * N.z)
            P.set_vel(N, P.pos_from(O).dt(N))
            mass = sp.sympify(body.mass).xreplace(values)
            inertia = sp.Matrix(body.inertia).xreplace(values)
            if inertia.is_zero_matrix:
                bodies.append(me.Particle(body.name, P, mass))
            else:
                F = me.ReferenceFrame(f"F_{body.name}")
                F.orient_explicit(N, R)
                axes = (F.x, F.y, F.z)
                dyadic = sum((inertia[i, j] * (axes[i] | axes[j]) for i in range(3) for j in range(3)
                              if inertia[i, j] != 0), me.Dyadic(0))
                bodies.append(me.RigidBody(body.name, P, F, mass, (dyadic, P)))
            loads.append((P, mass * (g[0] * N.x + g[1] * N.y + g[2] * N.z)))
            frame = mech.frames[body.frame]
            for act in mech.actuators if torques and frame.parent == "N" and frame.transform.rotations else ():
                rot = frame.transform.rotations[-1]
                if act.name in torques and act.kind == "joint" and rot.angle == act.variable \
                        and isinstance(bodies[-1], me.RigidBody):
                    axis = sum((float(c) * e for c, e in zip(rot.axis, (F.x, F.y, F.z))), me.Vector(0))
                    loads.append((F, float(torques[act.name]) * axis))
        f = sym.f.xreplace(to_q)
        qd_to_u = dict(zip([qi.diff(me.dynamicsymbols._t) for qi in q], u))
        vel = f.diff(me.dynamicsymbols._t).xreplace(qd_to_u)
        home = model.guess
        dep_q = best_dependent(model.position(home)[1], model.m_h)
        dep_u = best_dependent(model.velocity(home)[0], model.m)
        ind_q = [i for i in range(len(q)) if i not in dep_q]
        ind_u = [i for i in range(len(u)) if i not in dep_u]
        km = me.KanesMethod(N, [q[i] for i in ind_q], [u[i] for i in ind_u],
                            kd_eqs=[qi.diff(me.dynamicsymbols._t) - ui for qi, ui in zip(q, u)],
                            q_dependent=[q[i] for i in dep_q], configuration_constraints=list(f),
                            u_dependent=[u[i] for i in dep_u], velocity_constraints=list(vel),
                            constraint_solver=solver)
        km.kanes_equations(bodies, loads)
        MM, FF = km.mass_matrix_full, km.forcing_full
        t1 = time.perf_counter()
        # SymPy orders the state as its q (independent, dependent) and u; map to loopdyn's order
        self.q_order = [*ind_q, *dep_q]
        self.u_order = [*ind_u, *dep_u]
        qs, us = [q[i] for i in self.q_order], [u[i] for i in self.u_order]
        self._M = sp.lambdify([qs, us], MM, "numpy", cse=True)
        self._F = sp.lambdify([qs, us], FF, "numpy", cse=True)
        t2 = time.perf_counter()
        self.derive_time, self.lambdify_time = t1 - t0, t2 - t1
        repl, red = sp.cse([MM, FF])
        self.ops = sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in red)
        self.n = len(q)

    def rhs(self, x):
        """``ẋ`` (2n,) for ``x = [q, u]`` in loopdyn's order."""
        n = self.n
        q, u = x[:n][self.q_order], x[n:][self.u_order]
        sol = np.linalg.solve(self._M(q, u), self._F(q, u).ravel())
        out = np.empty(2 * n)
        out[:n][self.q_order] = sol[:n]
        out[n:][self.u_order] = sol[n:]
        return out

"""A planar 3-RPR parallel robot in a vertical plane, built from joints.

The platform is a planar joint on the base (``x, y, phi``: end-effector coordinates).  Leg ``i``
is a revolute joint ``R<i>`` at the base point ``A_i`` (angle ``theta<i>``), a prismatic joint
``P<i>`` along the leg (length ``rho<i>``, actuated by the force ``f<i>``) and a revolute joint
closing the loop on the platform point ``B_i``: n = 9, m = 6, p = 3.  Each leg is a cylinder on
``R<i>`` (centre ``c1`` from ``A_i``) and a piston on ``P<i>`` (centre ``c2`` behind ``B_i``);
gravity along -y, in the plane of motion.
"""
from __future__ import annotations

import math

import sympy as sp

from ..mechanism import Mechanism
from ..transforms import rot_z, trans

RA, RP = 1.0, 0.3          # radii of the base and platform attachment circles [m]
BASE_ANGLES = (90, 210, 330)
OFFSET = 50                # platform points are turned by this from the base points [degrees]


def home(i: int) -> tuple:
    """(theta, rho) of leg i (1..3) with the platform at the origin, phi = 0."""
    a, b = (math.radians(BASE_ANGLES[i - 1] + s) for s in (0, OFFSET))
    dx, dy = RP * math.cos(b) - RA * math.cos(a), RP * math.sin(b) - RA * math.sin(a)
    return math.atan2(dy, dx), math.hypot(dx, dy)


def rpr3() -> Mechanism:
    m = Mechanism("rpr3", description="planar 3-RPR parallel robot built from joints, vertical plane, 3 dof")
    Ra, Rp = m.parameter("Ra", RA, "m"), m.parameter("Rp", RP, "m")
    m_p, I_p = m.parameter("m_p", 2.0, "kg"), m.parameter("I_p", 0.05, "kg m^2")
    m1, c1, I1 = m.parameter("m1", 1.0, "kg"), m.parameter("c1", 0.25, "m"), m.parameter("I1", 0.02, "kg m^2")
    m2, c2, I2 = m.parameter("m2", 0.5, "kg"), m.parameter("c2", 0.2, "m"), m.parameter("I2", 0.01, "kg m^2")
    g = m.parameter("g", 9.81, "m/s^2")
    m.planar("platform", "N", coordinates=["x", "y", "phi"], role="end_effector")
    m.body("platform", "platform", m_p, inertia=(I_p / 2, I_p / 2, I_p))
    for i in (1, 2, 3):
        a, b = (sp.pi * (BASE_ANGLES[i - 1] + s) / 180 for s in (0, OFFSET))
        theta0, rho0 = home(i)
        m.revolute(f"R{i}", "N", "z", rot_z(a) * trans(Ra, 0, 0) * rot_z(-a), coordinates=[f"theta{i}"],
                   guess=round(theta0, 4))
        rho = m.prismatic(f"P{i}", f"R{i}", "x", coordinates=[f"rho{i}"], role="actuator", guess=round(rho0, 4))
        m.frame(f"B{i}", "platform", rot_z(b) * trans(Rp, 0, 0) * rot_z(-b))
        m.loop(f"P{i}", f"B{i}", joint="revolute", name=f"leg{i}")
        m.body(f"cylinder{i}", f"R{i}", m1, com=(c1, 0, 0), inertia=(0, I1, I1))
        m.body(f"piston{i}", f"P{i}", m2, com=(-c2, 0, 0), inertia=(0, I2, I2))
        m.actuator(f"f{i}", joint=rho)
    m.gravity((0, -g, 0))
    m.end_effector = "platform"
    t = m.t
    m.trajectory("wobble", {"x": 0.05 * sp.sin(2 * sp.pi * t), "y": 0.03 * (1 - sp.cos(2 * sp.pi * t)),
                            "phi": 0.2 * sp.sin(2 * sp.pi * t)}, duration=1.0)
    return m

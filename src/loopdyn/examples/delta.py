"""A 3-RSS Delta robot (rotary actuators, spherical rods), a benchmark mechanism.

Arm i sits at azimuth ``gamma_i = 0, 120, 240°`` on the base circle of radius R and turns by
``theta_i`` about the tangent (positive downwards); its rod leaves the elbow with azimuth
``a_i`` and elevation ``b_i`` in the arm's vertical plane and is closed on the platform
attachment ``rot_z(gamma_i) trans(r, 0, 0)`` of the translating platform ``(x, y, z)``
(three position rows per leg): n = 12, m = 9, p = 3; gravity along -z.  Rods are slender
bars (no axial inertia) and the platform a point mass.
"""
from __future__ import annotations

import math

import sympy as sp

from ..mechanism import Mechanism
from ..transforms import rot_y, rot_z, trans

_THETA0 = 0.3                                            # arm angle at the home pose
_B0 = 0.8657                                             # rod elevation at the home pose


def delta() -> Mechanism:
    m = Mechanism("delta", description="3-RSS Delta robot (benchmark mechanism)")
    x = m.coordinate("x", "end_effector", guess=0.0, unit="m")
    y = m.coordinate("y", "end_effector", guess=0.0, unit="m")
    z = m.coordinate("z", "end_effector", guess=-0.531, unit="m")
    theta = [m.coordinate(f"theta{i}", "actuator", guess=_THETA0, unit="rad") for i in (1, 2, 3)]
    a = [m.coordinate(f"a{i}", "auxiliary", guess=math.pi, unit="rad") for i in (1, 2, 3)]
    b = [m.coordinate(f"b{i}", "auxiliary", guess=_B0, unit="rad") for i in (1, 2, 3)]
    R, r = m.parameter("R", 0.2, "m"), m.parameter("r", 0.05, "m")
    La, Lr = m.parameter("La", 0.25, "m"), m.parameter("Lr", 0.6, "m")
    ma, mr, mp = m.parameter("m_arm", 0.3, "kg"), m.parameter("m_rod", 0.1, "kg"), m.parameter("m_p", 0.2, "kg")
    g = m.parameter("g", 9.81, "m/s^2")
    m.frame("platform", "N", trans(x, y, z))
    m.point_mass("platform", "platform", mp)
    for i in (1, 2, 3):
        gamma = 2 * sp.pi * (i - 1) / 3
        th = theta[i - 1]
        m.frame(f"arm{i}", "N", rot_z(gamma) * trans(R, 0, 0) * rot_y(th))
        m.frame(f"rod{i}", f"arm{i}", trans(La, 0, 0) * rot_y(-th) * rot_z(a[i - 1]) * rot_y(b[i - 1]))
        m.frame(f"rod{i}_end", f"rod{i}", trans(Lr, 0, 0))
        m.frame(f"attach{i}", "platform", rot_z(gamma) * trans(r, 0, 0))
        m.body(f"arm{i}", f"arm{i}", ma, com=(La / 2, 0, 0), inertia=sp.diag(0, 1, 1) * ma * La**2 / 12)
        m.body(f"rod{i}", f"rod{i}", mr, com=(Lr / 2, 0, 0), inertia=sp.diag(0, 1, 1) * mr * Lr**2 / 12)
        m.loop(f"rod{i}_end", f"attach{i}", ["x", "y", "z"], name=f"leg{i}")
        m.actuator(f"tau{i}", joint=th)
    m.gravity((0, 0, -g))
    m.end_effector = "platform"
    t = m.t
    m.trajectory("circle", {"x": 0.05 * sp.sin(2 * sp.pi * t), "y": 0.05 * (1 - sp.cos(2 * sp.pi * t)),
                            "z": -0.531 + 0.02 * sp.sin(4 * sp.pi * t)}, duration=1.0)
    return m

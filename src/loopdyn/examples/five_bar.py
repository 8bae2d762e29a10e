"""A planar five-bar (5R) parallel robot in a vertical plane, a benchmark mechanism.

Two proximal links actuated at ``A_i = (∓d/2, 0)`` (absolute angles ``theta_i``) carry two
distal links (absolute angles ``beta_i``) whose ends meet at the end-effector ``P = (x, y)``,
which carries a point mass; gravity along -y.  Each distal end is closed on ``P`` (two
position rows per chain): n = 6, m = 4, p = 2.  Elbows point outwards.
"""
from __future__ import annotations

import sympy as sp

from ..mechanism import Mechanism
from ..transforms import rot_z, trans


def five_bar() -> Mechanism:
    m = Mechanism("five_bar", description="planar 5R parallel robot (benchmark mechanism)")
    x = m.coordinate("x", "end_effector", guess=0.0, unit="m")
    y = m.coordinate("y", "end_effector", guess=0.3, unit="m")
    theta = [m.coordinate("theta1", "actuator", guess=2.053, unit="rad"),
             m.coordinate("theta2", "actuator", guess=1.089, unit="rad")]
    beta = [m.coordinate("beta1", "auxiliary", guess=0.514, unit="rad"),
            m.coordinate("beta2", "auxiliary", guess=2.628, unit="rad")]
    d, L1, L2 = m.parameter("d", 0.25, "m"), m.parameter("L1", 0.2, "m"), m.parameter("L2", 0.25, "m")
    m1, m2, mP = m.parameter("m1", 0.3, "kg"), m.parameter("m2", 0.2, "kg"), m.parameter("mP", 0.1, "kg")
    g = m.parameter("g", 9.81, "m/s^2")
    m.frame("P", "N", trans(x, y, 0))
    m.point_mass("P", "P", mP)
    for i, side in ((1, -1), (2, 1)):
        th, be = theta[i - 1], beta[i - 1]
        m.frame(f"proximal{i}", "N", trans(side * d / 2, 0, 0) * rot_z(th))
        m.frame(f"distal{i}", f"proximal{i}", trans(L1, 0, 0) * rot_z(be - th))
        m.frame(f"distal{i}_end", f"distal{i}", trans(L2, 0, 0))
        m.body(f"proximal{i}", f"proximal{i}", m1, com=(L1 / 2, 0, 0), inertia=sp.diag(0, 1, 1) * m1 * L1**2 / 12)
        m.body(f"distal{i}", f"distal{i}", m2, com=(L2 / 2, 0, 0), inertia=sp.diag(0, 1, 1) * m2 * L2**2 / 12)
        m.loop(f"distal{i}_end", "P", ["x", "y"], name=f"chain{i}")
        m.actuator(f"tau{i}", joint=th)
    m.gravity((0, -g, 0))
    m.end_effector = "P"
    t = m.t
    m.trajectory("circle", {"x": 0.05 * sp.sin(2 * sp.pi * t), "y": 0.3 + 0.05 * (1 - sp.cos(2 * sp.pi * t))},
                 duration=1.0)
    return m

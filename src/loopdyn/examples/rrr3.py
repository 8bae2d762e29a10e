"""The planar 3-RRR parallel robot of Orsino's thesis (USP 2016, Fig. 6.2.4).

Horizontal plane, no gravity.  Each leg is a proximal link actuated at its base joint
``A_i`` (angle ``theta_i``) and a distal link at absolute angle ``beta_i``; the platform is
``trans(x, y, 0) * rot_z(phi)`` from the base, and each distal link's end is closed on its
platform attachment point ``c_i`` (two position rows per leg): n = 9, m = 6, p = 3.
"""
from __future__ import annotations

import math

import sympy as sp

from ..mechanism import Mechanism
from ..transforms import rot_z, trans

_R3 = sp.sqrt(3)
BASE_JOINTS = [(3, 0), (-sp.Rational(3, 2), 3 * _R3 / 2), (-sp.Rational(3, 2), -3 * _R3 / 2)]
PLATFORM_POINTS = [(1, 0), (-sp.Rational(1, 2), _R3 / 2), (-sp.Rational(1, 2), -_R3 / 2)]


def rrr3() -> Mechanism:
    m = Mechanism("rrr3", description="planar 3-RRR parallel robot (Orsino 2016, Fig. 6.2.4)")
    x = m.coordinate("x", "end_effector", guess=0.0, unit="m")
    y = m.coordinate("y", "end_effector", guess=0.0, unit="m")
    phi = m.coordinate("phi", "end_effector", guess=0.0, unit="rad")
    start = [2 * math.pi / 3, -2 * math.pi / 3, 0.0]          # proximal angles at t = 0
    elbow_to_platform = [-2 * math.pi / 3, 0.0, 2 * math.pi / 3]
    theta = [m.coordinate(f"theta{i}", "actuator", guess=start[i - 1], unit="rad") for i in (1, 2, 3)]
    beta = [m.coordinate(f"beta{i}", "auxiliary", guess=elbow_to_platform[i - 1], unit="rad") for i in (1, 2, 3)]
    L = m.parameter("L", 2.0, "m")
    m_link, m_P = m.parameter("m_link", 0.5, "kg"), m.parameter("m_P", 1.0, "kg")
    I_prox, I_dist = m.parameter("I_prox", 2 / 3, "kg m^2"), m.parameter("I_dist", 1 / 6, "kg m^2")
    I_P = m.parameter("I_P", 0.25, "kg m^2")
    m.frame("platform", "N", trans(x, y, 0) * rot_z(phi))
    m.body("platform", "platform", m_P, inertia=sp.diag(I_P / 2, I_P / 2, I_P))
    for i in (1, 2, 3):
        (ax, ay), (cx, cy) = BASE_JOINTS[i - 1], PLATFORM_POINTS[i - 1]
        th, be = theta[i - 1], beta[i - 1]
        m.frame(f"proximal{i}", "N", trans(ax, ay, 0) * rot_z(th))
        m.frame(f"distal{i}", f"proximal{i}", trans(L, 0, 0) * rot_z(be - th))
        m.frame(f"distal{i}_end", f"distal{i}", trans(L, 0, 0))
        m.frame(f"c{i}", "platform", trans(cx, cy, 0))
        m.loop(f"distal{i}_end", f"c{i}", ["x", "y"], name=f"leg{i}")
        m.body(f"proximal{i}", f"proximal{i}", m_link, inertia=sp.diag(0, I_prox, I_prox))   # centre at A_i
        m.body(f"distal{i}", f"distal{i}", m_link, com=(L / 2, 0, 0), inertia=sp.diag(0, I_dist, I_dist))
        m.actuator(f"tau{i}", joint=th)
    m.end_effector = "platform"
    t = m.t
    m.trajectory("thesis", {"x": -sp.sin(sp.pi * t / 2), "y": sp.sin(sp.pi * t / 4),
                            "phi": sp.pi / 6 * sp.sin(sp.pi * t / 4) ** 4}, duration=16.0)
    return m

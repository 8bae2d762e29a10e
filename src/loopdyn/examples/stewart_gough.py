"""A 6-UPS Stewart–Gough platform, built from joints.

The platform's pose is a free joint on the base: ``x, y, z`` and the Z-Y-X angles ``alpha, beta,
gamma`` (end-effector coordinates, 6 dof).  Leg ``k`` is a universal joint ``U<k>`` at the base
point at azimuth ``phi_b`` on the circle of radius ``Rb`` (angles ``U<k>_1, U<k>_2``), a prismatic
joint ``P<k>`` along the leg (length ``d<k>``, actuated by the force ``f<k>``), and a spherical
joint closing the loop on the platform point at azimuth ``phi_p`` on the circle of radius ``Rp``:
n = 24, m = 18, p = 6.  Each leg is a cylinder on the universal joint and a rod on the prismatic
one; gravity along -z.  The same model is a screen of YAML with ``joints:`` and ``repeat:``
(see the README).
"""
from __future__ import annotations

import sympy as sp

from ..mechanism import Mechanism
from ..transforms import rot_z, trans

# azimuths of the base and platform attachment points [degrees], legs in V pairs
BASE_ANGLES = (15, 105, 135, 225, 255, 345)
PLATFORM_ANGLES = (45, 75, 165, 195, 285, 315)
HOME = 0.6    # platform height at the reference assembly [m]


def stewart_gough() -> Mechanism:
    m = Mechanism("stewart_gough", description="6-UPS Stewart-Gough platform built from joints, 6 dof")
    Rb, Rp = m.parameter("Rb", 0.5, "m"), m.parameter("Rp", 0.3, "m")
    m_p, I_p = m.parameter("m_p", 10.0, "kg"), m.parameter("I_p", 0.3, "kg m^2")
    m_c, l_c = m.parameter("m_c", 1.5, "kg"), m.parameter("l_c", 0.2, "m")
    m_r, l_r = m.parameter("m_r", 0.8, "kg"), m.parameter("l_r", 0.2, "m")
    g = m.parameter("g", 9.81, "m/s^2")
    m.free("platform", "N", coordinates=["x", "y", "z", "alpha", "beta", "gamma"], role="end_effector",
           guess=[0, 0, HOME, 0, 0, 0])
    m.body("platform", "platform", m_p, inertia=(I_p / 2, I_p / 2, I_p))
    for k in range(1, 7):
        phi_b, phi_p = (sp.pi * a / 180 for a in (BASE_ANGLES[k - 1], PLATFORM_ANGLES[k - 1]))
        m.universal(f"U{k}", "N", placement=rot_z(phi_b) * trans(Rb, 0, 0))
        d = m.prismatic(f"P{k}", f"U{k}", "z", coordinates=[f"d{k}"], role="actuator", guess=0.6636)
        m.frame(f"S{k}", "platform", rot_z(phi_p) * trans(Rp, 0, 0))
        m.loop(f"P{k}", f"S{k}", joint="spherical", name=f"leg{k}")
        m.body(f"cylinder{k}", f"U{k}", m_c, com=(0, 0, l_c), inertia=(m_c * l_c**2 / 3, m_c * l_c**2 / 3, 0))
        m.body(f"rod{k}", f"P{k}", m_r, com=(0, 0, -l_r), inertia=(m_r * l_r**2 / 3, m_r * l_r**2 / 3, 0))
        m.actuator(f"f{k}", joint=d)
    m.gravity((0, 0, -g))
    m.end_effector = "platform"
    t = m.t
    m.trajectory("heave_roll", {"x": 0.05 * sp.sin(2 * sp.pi * t), "y": 0, "z": HOME + 0.05 * sp.sin(4 * sp.pi * t),
                                "alpha": 0, "beta": 0, "gamma": 0.1 * sp.sin(2 * sp.pi * t)}, duration=1.0)
    return m

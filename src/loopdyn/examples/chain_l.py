"""Chain L of the 2RSS+PPaP taken off the end-effector, as in the paper's friction experiments (§4).

* ``chain_l("pendulum")``: the slider L1 clamped, the parallelogram (bars 1 and 2, coupler L3)
  swings about z0 under gravity along +x0.  Both bars have their own angle ``phi1``, ``phi2``
  and the parallelogram is closed at L3 (a loop: 2 coordinates, 1 constraint, 1 dof); each of
  the four hinges has the viscous coefficient ``c_rev``.
* ``chain_l("slider")``: the parallelogram hanging at rest, the whole chain driven along the
  prismatic joint A-L1 (z0) by the force ``F``; viscous ``c_pri`` and Coulomb ``F_c``
  friction (``F_c`` = 0 in the paper's model).

Masses and lengths are those of :func:`~loopdyn.examples.rss_ppap`.
"""
from __future__ import annotations

import sympy as sp

from ..mechanism import Mechanism
from ..transforms import rot_z, trans
from .rss_ppap import _bar


def chain_l(experiment: str = "pendulum") -> Mechanism:
    """Chain L for the ``'pendulum'`` (free decay, c_rev) or the ``'slider'`` (c_pri, F_c) experiment."""
    if experiment not in ("pendulum", "slider"):
        raise ValueError(f"chain_l: experiment is 'pendulum' or 'slider', got {experiment!r}")
    m = Mechanism(f"chain_l_{experiment}", description=f"chain L of the 2RSS+PPaP, the {experiment} experiment (§4)")
    h, delta = m.parameter("h", 0.25, "m"), m.parameter("delta", 0.05, "m")
    m_L1, m_bar, m_L3 = (m.parameter(n, v, "kg") for n, v in (("m_L1", 0.80), ("m_bar", 0.15), ("m_L3", 0.30)))
    if experiment == "pendulum":
        phi1 = m.coordinate("phi1", "actuator", guess=0.0, unit="rad")      # the angle measured (encoder)
        phi2 = m.coordinate("phi2", "auxiliary", guess=0.0, unit="rad")
        base, a1, a2 = "N", rot_z(phi1), rot_z(phi2)
    else:
        zL1 = m.coordinate("zL1", "actuator", guess=0.0, unit="m")           # the displacement measured (LVDT)
        m.frame("L1", "N", trans(0, 0, zL1))
        m.point_mass("L1", "L1", m_L1)
        base, a1, a2 = "L1", None, None
    m.frame("bar1", base, a1)
    m.frame("bar2", base, trans(0, delta, 0) * a2 if a2 is not None else trans(0, delta, 0))
    m.frame("L3", "bar1", trans(h, 0, 0) * rot_z(-phi1) if a1 is not None else trans(h, 0, 0))
    m.body("bar1", "bar1", m_bar, com=(h / 2, 0, 0), inertia=_bar(m_bar, h))
    m.body("bar2", "bar2", m_bar, com=(h / 2, 0, 0), inertia=_bar(m_bar, h))
    m.point_mass("L3", "L3", m_L3)
    m.gravity((m.parameter("g", 9.81, "m/s^2"), 0, 0))
    if experiment == "pendulum":
        m.frame("bar2_end", "bar2", trans(h, 0, 0))
        m.frame("L3_top", "L3", trans(0, delta, 0))
        # the parallelogram closes at L3; its y row (the x row is singular where the bars hang, phi = 0)
        m.loop("bar2_end", "L3_top", ["y"], name="parallelogram")
        c_rev = m.parameter("c_rev", 0.001, "N m s/rad")
        for name, angle in (("L1-bar1", phi1), ("L1-bar2", phi2), ("bar1-L3", phi1), ("bar2-L3", phi2)):
            m.joint_damper(angle, c_rev, name=f"hinge {name}")              # L3 turns by -phi relative to a bar
    else:
        c_pri, F_c = m.parameter("c_pri", 15.0, "N s/m"), m.parameter("F_c", 0.0, "N")
        m.joint_damper(zL1, c_pri, name="prismatic A-L1")
        m.force("L1", (0, 0, -F_c * sp.sign(m.speed_symbol("zL1"))), name="Coulomb A-L1")
        m.actuator("F", joint=zL1)
    return m

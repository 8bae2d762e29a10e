"""The paper's §4 example: the 2RSS+PPaP asymmetric parallel mechanism (3 translations).

Two R-S-S chains (K, K') and one P-Pa-P chain (L) carry the end-effector B.  Each chain
is a sequence of homogeneous transformations from the base O0 x0 y0 z0 (x0 downward,
gravity along +x0), written in eleven coordinates plus the slider travel ``zL1``, which
the library finds equal to ``q3`` (the paper's trivial constraint) and eliminates:

* end-effector ``q1, q2, q3``: the midpoint P between the two spherical joints on B;
* actuators ``theta1, theta2`` (active revolutes about z0) and, through ``zL1 = q3``, the
  active prismatic joint;
* auxiliary ``alpha_i, beta_i`` (rod directions ``n_i``), ``phi`` (parallelogram), ``s``
  (prismatic L3-B).

The loops close at the spherical joints D1, D2 (positions) and at the end of chain L
(the full pose of B).  Masses, lengths and friction are loopdyn's reference set.
"""
from __future__ import annotations

import math

import sympy as sp

from ..mechanism import Mechanism
from ..trajectory import Trajectory, quintic
from ..transforms import rot_y, rot_z, trans


def _bar(mass, length):
    """Slender bar along its frame's x axis: no axial inertia, m L²/12 transverse."""
    return sp.diag(0, mass * length**2 / 12, mass * length**2 / 12)


def rss_ppap(gravity: bool = True, friction: bool = True) -> Mechanism:
    """The 2RSS+PPaP with loopdyn's reference set (SI units) and its 'reference' trajectory."""
    m = Mechanism("rss_ppap", description="the paper's 2RSS+PPaP 3-dof parallel mechanism (§4)")
    q1 = m.coordinate("q1", "end_effector", guess=0.35, unit="m")
    q2 = m.coordinate("q2", "end_effector", guess=0.0, unit="m")
    q3 = m.coordinate("q3", "end_effector", guess=0.0, unit="m")
    theta = [m.coordinate("theta1", "actuator", guess=-math.pi / 4, unit="rad"),
             m.coordinate("theta2", "actuator", guess=math.pi / 4, unit="rad")]
    alpha, beta = [], []
    for i, sign in ((1, 1), (2, -1)):
        alpha.append(m.coordinate(f"alpha{i}", "auxiliary", guess=sign * 0.5, unit="rad"))
        beta.append(m.coordinate(f"beta{i}", "auxiliary", guess=0.0, unit="rad"))
    phi = m.coordinate("phi", "auxiliary", guess=0.0, unit="rad")
    s = m.coordinate("s", "auxiliary", guess=0.10, unit="m")
    zL1 = m.coordinate("zL1", "auxiliary", guess=0.0, unit="m")   # slider travel: = q3, eliminated

    b, r, l, e = (m.parameter(n, v, "m") for n, v in (("b", 0.10), ("r", 0.12), ("l", 0.30), ("e", 0.04)))
    h, delta = m.parameter("h", 0.25, "m"), m.parameter("delta", 0.05, "m")
    m_crank, m_rod = m.parameter("m_crank", 0.20, "kg"), m.parameter("m_rod", 0.10, "kg")
    m_L1, m_bar, m_L3 = (m.parameter(n, v, "kg") for n, v in (("m_L1", 0.80), ("m_bar", 0.15), ("m_L3", 0.30)))
    m_B = m.parameter("m_B", 0.50, "kg")

    # end-effector B: a translation from the base
    m.frame("B", "N", trans(q1, q2, q3))
    m.point_mass("B", "B", m_B)
    # chains K (i = 1) and K' (i = 2): revolute about z0 at A_i, crank, rod n_i = rot_z(alpha) rot_y(-beta) x
    for i, side in ((1, -1), (2, 1)):
        th, al, be = theta[i - 1], alpha[i - 1], beta[i - 1]
        m.frame(f"crank{i}", "N", trans(0, side * b, 0) * rot_z(th))
        m.frame(f"rod{i}", f"crank{i}", trans(r, 0, 0) * rot_z(-th) * rot_z(al) * rot_y(-be))
        m.frame(f"D{i}_rod", f"rod{i}", trans(l, 0, 0))
        m.frame(f"D{i}_B", "B", trans(0, side * e, 0))
        m.loop(f"D{i}_rod", f"D{i}_B", "position", name=f"S{i}")      # spherical joint: eq. (5)
        m.body(f"crank{i}", f"crank{i}", m_crank, com=(r / 2, 0, 0), inertia=_bar(m_crank, r))
        m.body(f"rod{i}", f"rod{i}", m_rod, com=(l / 2, 0, 0), inertia=_bar(m_rod, l))
    # chain L: prismatic along z0, parallelogram about z0, prismatic along x0 to B
    m.frame("L1", "N", trans(0, 0, zL1))
    m.frame("bar1", "L1", rot_z(phi))
    m.frame("bar2", "L1", trans(0, delta, 0) * rot_z(phi))
    m.frame("L3", "bar1", trans(h, 0, 0) * rot_z(-phi))
    m.frame("B_L", "L3", trans(s, 0, 0))
    m.loop("B", "B_L", "pose", name="L")                                # eq. (5): full pose of B
    m.point_mass("L1", "L1", m_L1)
    m.body("bar1", "bar1", m_bar, com=(h / 2, 0, 0), inertia=_bar(m_bar, h))
    m.body("bar2", "bar2", m_bar, com=(h / 2, 0, 0), inertia=_bar(m_bar, h))
    m.point_mass("L3", "L3", m_L3)

    if gravity:
        m.gravity((m.parameter("g", 9.81, "m/s^2"), 0, 0))
    if friction:
        c_rev, c_pri = m.parameter("c_rev", 0.001, "N m s/rad"), m.parameter("c_pri", 15.0, "N s/m")
        for i in (1, 2):
            m.joint_damper(theta[i - 1], c_rev, name=f"revolute A{i}")
        for hinge in ("L1-bar1", "L1-bar2", "bar1-L3", "bar2-L3"):
            m.joint_damper(phi, c_rev, name=f"hinge {hinge}")           # each turns at ±phi dot
        m.joint_damper(zL1, c_pri, name="prismatic A-L1")
        m.joint_damper(s, c_pri, name="prismatic L3-B")
    m.actuator("tau1", joint=theta[0])
    m.actuator("tau2", joint=theta[1])
    m.actuator("tau3", joint=zL1)
    m.end_effector = "B"
    m.trajectory("reference", _reference_motion(m.t, 1.0), duration=1.0)
    return m


def _reference_motion(t, T):
    """P(t) = (0.35 - 0.03 (1 - cos ψ), 0.08 sin ψ, 0.05 (1 - cos ψ)), ψ = 2π s(t/T)."""
    psi = 2 * sp.pi * quintic(t / sp.nsimplify(T))
    c = sp.Rational
    return {"q1": c(35, 100) - c(3, 100) * (1 - sp.cos(psi)),
            "q2": c(8, 100) * sp.sin(psi),
            "q3": c(5, 100) * (1 - sp.cos(psi))}


def rss_ppap_trajectory(T: float = 1.0) -> Trajectory:
    """The reference motion of P over 0 <= t <= T: starts and ends at rest at (0.35, 0, 0)."""
    t = sp.Symbol("t", real=True)
    return Trajectory.from_expressions(_reference_motion(t, T), t, duration=T)

"""The quick-return mechanism of Orsino's thesis (Fig. 6.2.3), no gravity.

A crank turning about O2 = (0, 0.3) carries a pin that slides in the slot of a rocker
pivoted at O1 = (0, 0); a coupler joins the rocker's tip to a slider on the line y = 0.8.
Coordinates: crank angle ``theta`` (actuator), rocker angle ``alpha``, pin travel ``r``
along the slot, coupler angle ``gamma`` and slider position ``xs`` (end-effector).  The
loops close the pin (crank side = slot side) and the coupler's end on the slider:
n = 5, m = 4, p = 1.
"""
from __future__ import annotations

import math

import sympy as sp

from ..mechanism import Mechanism
from ..transforms import rot_z, trans


def quick_return() -> Mechanism:
    m = Mechanism("quick_return", description="quick-return mechanism (Orsino 2016, Fig. 6.2.3)")
    theta = m.coordinate("theta", "actuator", guess=math.pi / 4, unit="rad")
    alpha = m.coordinate("alpha", "auxiliary", guess=math.atan2(0.6, 0.15), unit="rad")
    r = m.coordinate("r", "auxiliary", guess=math.hypot(0.1, 0.4), unit="m")
    gamma = m.coordinate("gamma", "auxiliary", guess=math.atan2(0.2, 0.65), unit="rad")
    xs = m.coordinate("xs", "end_effector", guess=0.8, unit="m")
    c = sp.Rational
    crank, rocker = c(1, 10) * sp.sqrt(2), sp.sqrt(c(15, 100) ** 2 + c(6, 10) ** 2)
    coupler = sp.sqrt(c(65, 100) ** 2 + c(2, 10) ** 2)
    m.frame("crank", "N", trans(0, c(3, 10), 0) * rot_z(theta))
    m.frame("pin", "crank", trans(crank, 0, 0))
    m.frame("rocker", "N", rot_z(alpha))
    m.frame("slot", "rocker", trans(r, 0, 0))
    m.frame("rocker_tip", "rocker", trans(rocker, 0, 0))
    m.frame("coupler", "rocker_tip", rot_z(gamma - alpha))
    m.frame("coupler_end", "coupler", trans(coupler, 0, 0))
    m.frame("slider", "N", trans(xs, c(8, 10), 0))
    m.loop("pin", "slot", ["x", "y"], name="pin in slot")
    m.loop("coupler_end", "slider", ["x", "y"], name="slider")
    bar = lambda mass, inertia: sp.diag(0, inertia, inertia)  # noqa: E731  (planar: Izz is what counts)
    m.body("crank", "crank", c(2, 10), inertia=bar(c(2, 10), c(2, 10) * c(1, 100) / 3))
    m.body("rocker", "rocker", c(4, 10), com=(rocker / 2, 0, 0), inertia=bar(c(4, 10), c(2, 10) * c(25, 100) / 12))
    m.body("coupler", "coupler", c(2, 10), com=(coupler / 2, 0, 0),
           inertia=bar(c(2, 10), c(2, 10) * c(1, 100) / 12))
    m.point_mass("slider", "slider", 1)
    m.actuator("tau", joint=theta)
    m.end_effector = "slider"
    m.trajectory("thesis", {"theta": sp.pi / 4 + sp.pi / 2 * m.t}, duration=16.0)
    return m

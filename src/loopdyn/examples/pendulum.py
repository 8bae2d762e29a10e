"""IFToMM multibody benchmark A01: a simple pendulum in Cartesian coordinates.

A point mass on a massless rigid link pinned at the origin, gravity along -y.  The mass's
position ``(x, y)`` are the coordinates (its frame is ``trans(x, y, 0)`` from the base) and
the link is the constraint ``x² + y² - L² = 0`` — redundant coordinates, not one angle.
"""
from __future__ import annotations

from ..mechanism import Mechanism
from ..transforms import trans


def pendulum(length: float = 1.0, mass: float = 1.0, g: float = 9.81) -> Mechanism:
    m = Mechanism("pendulum", description="IFToMM A01 simple pendulum, Cartesian coordinates and a link constraint")
    x = m.coordinate("x", "end_effector", guess=1.0, unit="m")
    y = m.coordinate("y", "end_effector", guess=0.0, unit="m")
    L = m.parameter("L", length, "m")
    m.frame("bob", "N", trans(x, y, 0))
    m.point_mass("bob", "bob", m.parameter("m", mass, "kg"))
    m.constraint(x**2 + y**2 - L**2, name="link")
    m.gravity((0, -m.parameter("g", g, "m/s^2"), 0))
    m.end_effector = "bob"
    m.simulation("release", 10.0, initial={"x": 1.0, "y": 0.0})
    return m

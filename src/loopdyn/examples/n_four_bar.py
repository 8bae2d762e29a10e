"""IFToMM multibody benchmark A02 (Bayo & Avello): the N four-bar mechanism.

N+1 vertical cranks pinned at ``(i, 0)`` and N horizontal couplers joining their tips;
every link is a uniform slender bar of 1 m and 1 kg, gravity along -y.  Each crank is
``trans(i, 0, 0) * rot_z(phi_i)`` from the base; coupler j hangs from the tip of crank
j-1 at absolute angle ``psi_j``; each coupler's free end is closed on the tip of crank j
(two position rows per loop).  n = 2N+1 coordinates, m = 2N constraints, p = 1.  In the
horizontal position every loop is flat and the mobility jumps from 1 to N+1.
"""
from __future__ import annotations

import math

import sympy as sp

from ..mechanism import Mechanism
from ..transforms import rot_z, trans


def n_four_bar(N: int = 2, actuated: bool = False) -> Mechanism:
    """``actuated``: a torque ``tau`` on the first crank (the benchmark itself is free)."""
    suffix = ("" if N == 2 else f"_{N}") + ("_actuated" if actuated else "")
    m = Mechanism(f"n_four_bar{suffix}",
                  description=f"IFToMM A02 N four-bar, N = {N}: {2 * N + 1} bars through a singular position")
    L, mass, g = m.parameter("L", 1.0, "m"), m.parameter("m", 1.0, "kg"), m.parameter("g", 9.81, "m/s^2")
    inertia = sp.diag(0, mass * L**2 / 12, mass * L**2 / 12)
    phi = [m.coordinate(f"phi{i}", "end_effector" if i == 0 else "auxiliary", guess=math.pi / 2, unit="rad")
           for i in range(N + 1)]
    psi = [m.coordinate(f"psi{j}", "auxiliary", guess=0.0, unit="rad") for j in range(1, N + 1)]
    for i in range(N + 1):
        m.frame(f"crank{i}", "N", trans(i * L, 0, 0) * rot_z(phi[i]))
        m.frame(f"tip{i}", f"crank{i}", trans(L, 0, 0))
        m.body(f"crank{i}", f"crank{i}", mass, com=(L / 2, 0, 0), inertia=inertia)
    for j in range(1, N + 1):
        m.frame(f"coupler{j}", f"tip{j - 1}", rot_z(psi[j - 1] - phi[j - 1]))
        m.frame(f"coupler{j}_end", f"coupler{j}", trans(L, 0, 0))
        m.body(f"coupler{j}", f"coupler{j}", mass, com=(L / 2, 0, 0), inertia=inertia)
        m.loop(f"coupler{j}_end", f"tip{j}", ["x", "y"], name=f"loop{j}")
    m.gravity((0, -g, 0))
    if actuated:
        m.actuator("tau", joint=phi[0])
    m.end_effector = "tip0"
    m.simulation("benchmark", 10.0, initial={c.name: c.guess for c in m.coordinates},
                 speeds={f"phi{i}": -1.0 for i in range(N + 1)})
    return m

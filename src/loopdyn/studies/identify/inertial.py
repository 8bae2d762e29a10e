"""The standard inertial parameters: each body's own ``m``, first moments ``m·c`` and inertia about
its frame's origin, in which Kane's equations are linear.

:func:`inertial_mechanism` gives every body independent description parameters ``m__<body>``,
``cx__<body>`` … (centre of mass) and ``Icxx__<body>`` … (central inertia), valued as the original
body.  The equations are not linear in those, but they are in the standard set

    ``m``, ``mx, my, mz = m c``, ``I_O = I_c + m (|c|² 1 - c cᵀ)``  (``Ixx__<body>`` … ``Izz__<body>``),

so the regressor's column of a standard parameter ``φ`` is ``Σ_θ ∂(M u̇ + h)/∂θ · ∂θ/∂φ`` (chain
rule through ``c = h/m``, ``I_c = I_O - (|h|² 1 - h hᵀ)/m``), which no longer depends on ``θ``.
"""
from __future__ import annotations

import sympy as sp

from ...errors import ModelError

STANDARD = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")
DESCRIPTION = ("m", "cx", "cy", "cz", "Icxx", "Icxy", "Icxz", "Icyy", "Icyz", "Iczz")
_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))       # xx, xy, xz, yy, yz, zz
_UNITS = ("kg", "m", "m", "m") + ("kg m^2",) * 6


def standard_names(body: str) -> list:
    """The ten standard inertial parameters of ``body``."""
    return [f"{q}__{body}" for q in STANDARD]


def inertial_mechanism(mech, bodies=None):
    """A copy of ``mech`` whose ``bodies`` (default all) have independent inertial parameters
    (valued as the original's: the copy's motion is the same)."""
    new = mech.copy()
    values = {p.symbol: sp.Float(p.value) for p in mech.parameters}
    chosen = [b.name for b in mech.bodies] if bodies is None else list(bodies)
    unknown = sorted(set(chosen) - {b.name for b in mech.bodies})
    if unknown:
        raise ModelError(f"no bodies {', '.join(unknown)} in {mech.name!r} (bodies: "
                         f"{', '.join(b.name for b in mech.bodies)})")
    old, new.bodies = list(new.bodies), []
    for b in old:
        if b.name not in chosen:
            new.bodies.append(b)
            continue
        mass = float(sp.sympify(b.mass).xreplace(values))
        c = [float(x.xreplace(values)) for x in b.com]
        Ic = b.inertia.xreplace(values)
        nums = [mass] + c + [float(Ic[i, j]) for i, j in _PAIRS]
        s = [new.parameter(f"{q}__{b.name}", v, u) for q, v, u in zip(DESCRIPTION, nums, _UNITS)]
        I = sp.Matrix(3, 3, lambda i, j: s[4 + _PAIRS.index((min(i, j), max(i, j)))])
        new.body(b.name, b.frame, s[0], com=s[1:4], inertia=I)
    return new


def _theta_of_phi(phi):
    """θ = (m, c, I_c entries) from φ = (m, h, I_O entries), symbolically."""
    m, h = phi[0], sp.Matrix(phi[1:4])
    IO = sp.Matrix(3, 3, lambda i, j: phi[4 + _PAIRS.index((min(i, j), max(i, j)))])
    Ic = IO - ((h.T * h)[0] * sp.eye(3) - h * h.T) / m
    return [m] + list(h / m) + [Ic[i, j] for i, j in _PAIRS]


def _phi_of_theta(theta):
    m, c = theta[0], sp.Matrix(theta[1:4])
    Ic = sp.Matrix(3, 3, lambda i, j: theta[4 + _PAIRS.index((min(i, j), max(i, j)))])
    IO = Ic + m * ((c.T * c)[0] * sp.eye(3) - c * c.T)
    return [m] + list(m * c) + [IO[i, j] for i, j in _PAIRS]


def standard_columns(sym, E, names):
    """For the standard names among ``names``: ``{name: (column (n, 1), value in θ)}`` with
    ``E = M u̇ + h`` (n, 1); names of other kinds are left out."""
    table = {str(s): s for s in sym.parameters}
    out = {}
    for name in names:
        quantity, _, body = name.partition("__")
        if quantity not in STANDARD or not body:
            continue
        theta = [table.get(f"{q}__{body}") for q in DESCRIPTION]
        if None in theta and name in table:
            continue                          # a parameter of that name, not a body's standard set
        if None in theta:
            raise ModelError(f"{name!r}: body {body!r} of {sym.name!r} has no independent inertial parameters "
                             "(derive loopdyn.studies.identify.inertial_mechanism(mech) for the standard set)")
        phi = sp.symbols(f"_phi0:{len(STANDARD)}")
        back = dict(zip(phi, _phi_of_theta(theta)))
        j = STANDARD.index(quantity)
        dtheta = [sp.diff(t, phi[j]).xreplace(back) for t in _theta_of_phi(phi)]
        column = sp.zeros(E.shape[0], 1)
        for t_sym, d in zip(theta, dtheta):
            d = sp.cancel(d)
            if d != 0:
                column += E.diff(t_sym) * d
        out[name] = (column, _phi_of_theta(theta)[j])
    return out

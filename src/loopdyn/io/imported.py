"""What every importer writes into a :class:`~loopdyn.Mechanism`: names, numbers, placements,
Euler angles and loop closures, whichever parser (Pinocchio's, MuJoCo's) read the file.

Conventions shared by :mod:`loopdyn.io.pinocchio_model` and :mod:`loopdyn.io.mujoco_model`, so a
file read by either gives the same coordinates: a joint's frame and coordinates are named after
the joint (``left-knee`` → ``left_knee``), a ball joint takes the angles z, y, x
(``R = R_z R_y R_x``, coordinates ``name_1 … name_3``) and a free joint the base-frame
translation and the same angles (``name_1 … name_6``), the speeds their rates (``u = q̇``).
"""
from __future__ import annotations

import re

import numpy as np
import sympy as sp

from ..errors import ModelError
from ..mechanism import Mechanism
from ..transforms import Transform, trans

# loop closures by the joint the two frames make; 'spherical' is written as the position of b's
# origin in a's components, so a planar loop's out-of-plane row vanishes identically
CLOSURES = ("spherical", "revolute", "universal", "cylindrical", "prismatic", "planar", "fixed")


def identifier(name: str) -> str:
    """A model name (``left-hip-roll``) as a loopdyn identifier (``left_hip_roll``)."""
    out = re.sub(r"\W", "_", name)
    return out if out and not out[0].isdigit() else f"j_{out}"


def number(x: float):
    """A float as an exact integer when it is one (shorter expressions), else a SymPy Float of its
    53 bits (the value itself, as a model file writes and reads it back)."""
    return sp.Integer(int(x)) if float(x).is_integer() else sp.Float(float(x))


def placement(p, R=None) -> Transform:
    """``T = trans(p) R`` from a translation (3,) and a rotation matrix (3, 3) [numbers]; the
    rotation is omitted when it is the identity to rounding (1e-15)."""
    T = trans(*(number(c) for c in np.asarray(p, dtype=float)))
    R = np.eye(3) if R is None else np.asarray(R, dtype=float)
    if np.allclose(R, np.eye(3), atol=1e-15, rtol=0):
        return T
    return T * Transform.from_matrix(sp.Matrix(3, 3, [number(c) for c in R.ravel()]))


def quaternion_matrix(w, x, y, z) -> np.ndarray:
    """The rotation matrix of a unit quaternion ``w + x i + y j + z k``."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def zyx_angles(R) -> list:
    """Angles ``(a, b, c)`` with ``R = R_z(a) R_y(b) R_x(c)`` (a ball joint's coordinates)."""
    R = np.asarray(R, dtype=float)
    return [float(np.arctan2(R[1, 0], R[0, 0])), float(np.arcsin(np.clip(-R[2, 0], -1, 1))),
            float(np.arctan2(R[2, 1], R[2, 2]))]


def inertia_matrix(I) -> sp.Matrix:
    """A (3, 3) inertia [kg m²] as numbers, symmetrised (parsers leave rounding in the off-diagonal)."""
    I = np.asarray(I, dtype=float)
    return sp.Matrix(3, 3, [number(c) for c in ((I + I.T) / 2).ravel()])


def add_body(m: Mechanism, name: str, frame: str, mass: float, com, inertia) -> None:
    """A body on ``frame`` unless it has neither mass nor inertia (a frame only)."""
    if mass == 0 and not np.any(inertia):
        return
    m.body(name, frame, number(mass), [number(c) for c in np.asarray(com, dtype=float)], inertia_matrix(inertia))


def closure_label(m: Mechanism, name: str, k: int) -> str:
    """A new name for closure ``k`` (its own name when it has one), free for its two frames."""
    label = identifier(name or f"closure{k}")
    return label if f"{label}_a" not in m.frames and f"{label}_b" not in m.frames else f"{label}{k}"


def add_closure(m: Mechanism, label: str, a: tuple, b: tuple, kind: str = "spherical", axis=None) -> None:
    """Frames ``label_a``, ``label_b`` at ``a = (frame, Transform)`` and ``b``, closed by a joint
    ``kind`` (:data:`CLOSURES`, the vocabulary of :meth:`~loopdyn.Mechanism.loop`)."""
    if kind not in CLOSURES:
        raise ModelError(f"closure {label!r}: joint {kind!r} is not one of {', '.join(CLOSURES)}")
    fa = m.frame(f"{label}_a", a[0], a[1])
    fb = m.frame(f"{label}_b", b[0], b[1])
    if kind == "spherical":       # b's origin in a's components: rows that vanish identically in a plane
        m.loop(fa, fb, ["a.x", "a.y", "a.z"], name=label)      # are dropped, not chosen at random
    else:
        m.loop(fa, fb, name=label, joint=kind, axis=axis)

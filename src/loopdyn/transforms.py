"""Homogeneous transformations (paper eq. 3-5), kept as a product of factors.

A :class:`Transform` is ``T = [[R, p], [0, 1]]`` with ``R`` stored as a list of
elementary rotations ``R = R_1(θ_1) R_2(θ_2) … R_k(θ_k)`` rather than as a
3×3 matrix.  Two things follow and both keep expressions short:

* consecutive rotations about the same axis merge (``rot_z(q2) * rot_z(-q2 - q3)``
  becomes ``rot_z(-q3)``), so no trigonometric simplification is ever needed;
* the angular velocity is read off the factors (``ω = Σ R_{i+1..k}ᵀ a_i θ̇_i`` in
  body components, an equivalent of eq. 7) instead of differentiating ``R``.

A general 3×3 rotation matrix is accepted as a factor too (``Transform.from_matrix``).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

_AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


def _axis_key(axis) -> tuple:
    """Normalise an axis given as 'x'/'y'/'z' or a 3-vector to a tuple of SymPy numbers."""
    if isinstance(axis, str):
        if axis not in _AXES:
            raise ValueError(f"axis must be 'x', 'y', 'z' or a 3-vector, not {axis!r}")
        return tuple(sp.Integer(c) for c in _AXES[axis])
    vec = sp.Matrix(list(axis))
    if vec.shape != (3, 1):
        raise ValueError(f"a rotation axis has three components, got {list(axis)!r}")
    norm = sp.sqrt(sum(c**2 for c in vec))
    return tuple(sp.nsimplify(c / norm) for c in vec)


def _elementary_matrix(axis: tuple, angle) -> sp.Matrix:
    """Rotation matrix about a unit axis (Rodrigues' formula, exact for the base axes)."""
    c, s = sp.cos(angle), sp.sin(angle)
    if axis == (1, 0, 0):
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == (0, 1, 0):
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    if axis == (0, 0, 1):
        return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    a = sp.Matrix(axis)
    K = sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return sp.eye(3) + s * K + (1 - c) * K * K


@dataclass(frozen=True)
class Rotation:
    """One factor of ``R``: about ``axis`` by ``angle``, or a general matrix when ``matrix`` is set."""

    axis: tuple | None
    angle: sp.Expr | None = None
    matrix: sp.Matrix | None = None

    @property
    def R(self) -> sp.Matrix:
        return self.matrix if self.matrix is not None else _elementary_matrix(self.axis, self.angle)

    def apply(self, v: sp.Matrix) -> sp.Matrix:
        """``R v`` for a 3-vector, written out per component: the sums of SymPy's product without its
        test ``0·a == 0`` of every entry (which asks ``a.is_finite`` of a whole chain's expression)."""
        R = self.matrix if self.matrix is not None else _elementary_matrix(self.axis, self.angle)
        return sp.Matrix([sp.Add(*[R[i, k] * v[k] for k in range(3) if R[i, k] != 0 and v[k] != 0]) for i in range(3)])

    def inverse(self) -> "Rotation":
        if self.matrix is not None:
            return Rotation(None, matrix=self.matrix.T)
        return Rotation(self.axis, -self.angle)


def _merge(factors) -> tuple:
    """Merge neighbouring rotations about the same axis and drop zero angles."""
    out: list[Rotation] = []
    for f in factors:
        if out and f.matrix is None and out[-1].matrix is None and out[-1].axis == f.axis:
            f = Rotation(f.axis, out.pop().angle + f.angle)
        if f.matrix is None and f.angle == 0:
            continue
        out.append(f)
    return tuple(out)


class Transform:
    """A homogeneous transformation ``T = [[R, p], [0, 1]]`` (eq. 4) as factors.

    Compose with ``*`` (``A_T_C = A_T_B * B_T_C``), invert with :meth:`inv`.
    Entries may contain coordinates, parameters and time.
    """

    __slots__ = ("rotations", "p")

    def __init__(self, rotations=(), p=(0, 0, 0)):
        self.rotations: tuple[Rotation, ...] = _merge(rotations)
        self.p: sp.Matrix = sp.Matrix([sp.sympify(c) for c in p]) if not isinstance(p, sp.Matrix) else p
        if self.p.shape != (3, 1):
            raise ValueError(f"a translation has three components, got shape {self.p.shape}")

    @classmethod
    def from_matrix(cls, T) -> "Transform":
        """Build from a 4×4 (or 3×3 rotation) SymPy matrix."""
        T = sp.Matrix(T)
        if T.shape == (3, 3):
            return cls((Rotation(None, matrix=T),))
        if T.shape != (4, 4):
            raise ValueError(f"a homogeneous transformation is 4x4, got {T.shape}")
        return cls((Rotation(None, matrix=T[:3, :3]),), T[:3, 3])

    def rotate(self, v) -> sp.Matrix:
        """``R v`` for a 3-vector ``v``."""
        v = sp.Matrix(v)
        for f in reversed(self.rotations):
            v = f.apply(v)
        return v

    def point(self, local) -> sp.Matrix:
        """Position in the parent frame of a point with coordinates ``local`` in this frame (eq. 3)."""
        return self.p + self.rotate(local)

    @property
    def R(self) -> sp.Matrix:
        R = sp.eye(3)
        for f in self.rotations:
            R = R * f.R
        return R

    @property
    def matrix(self) -> sp.Matrix:
        T = sp.eye(4)
        T[:3, :3] = self.R
        T[:3, 3] = self.p
        return T

    def __mul__(self, other: "Transform") -> "Transform":
        if not isinstance(other, Transform):
            return NotImplemented
        return Transform(self.rotations + other.rotations, self.p + self.rotate(other.p))

    def inv(self) -> "Transform":
        rots = tuple(f.inverse() for f in reversed(self.rotations))
        inverse_rotation = Transform(rots)
        return Transform(rots, -inverse_rotation.rotate(self.p))

    def subs(self, mapping) -> "Transform":
        """Substitute symbols in every factor (used to eliminate trivial constraints)."""
        rots = tuple(
            Rotation(f.axis, f.angle.xreplace(mapping)) if f.matrix is None
            else Rotation(None, matrix=f.matrix.xreplace(mapping))
            for f in self.rotations
        )
        return Transform(rots, self.p.xreplace(mapping))

    @property
    def free_symbols(self) -> set:
        syms = set(self.p.free_symbols)
        for f in self.rotations:
            syms |= (f.matrix.free_symbols if f.matrix is not None else sp.sympify(f.angle).free_symbols)
        return syms

    def __repr__(self) -> str:
        parts = [f"rot({f.axis}, {f.angle})" if f.matrix is None else "rot(matrix)" for f in self.rotations]
        return "Transform(" + " * ".join(parts + [f"trans{tuple(self.p)}"]) + ")"


def rot(axis, angle) -> Transform:
    """Rotation about ``axis`` ('x', 'y', 'z' or a 3-vector) by ``angle`` [rad]."""
    return Transform((Rotation(_axis_key(axis), sp.sympify(angle)),))


def rot_x(angle) -> Transform:
    return rot("x", angle)


def rot_y(angle) -> Transform:
    return rot("y", angle)


def rot_z(angle) -> Transform:
    return rot("z", angle)


def trans(x=0, y=0, z=0) -> Transform:
    """Translation by ``(x, y, z)`` [m] in the parent frame."""
    return Transform((), (x, y, z))


def identity() -> Transform:
    return Transform()

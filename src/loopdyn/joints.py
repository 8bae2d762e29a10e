"""Joints: a vocabulary on top of frames, which stay the source of truth.

A joint **in a chain** is a frame placed on its parent by ``placement * motion(q)``, the motion
a product of elementary motions, one per coordinate it creates: a rotation ``R`` about an axis
(``rot``) or a translation ``P`` along one (``trans``).  The frame it makes is an ordinary frame,
so a model built from joints is written, derived and compiled like any other.

A joint **closing a loop** between frames ``a`` and ``b`` is a set of rows of eq. (5), named as
the loop components are: ``x y z`` and ``R00 … R22`` compare ``N_T_a`` and ``N_T_b`` in base
components; ``a.x a.y a.z`` and ``a.R00 … a.R22`` are entries of the relative pose
``a_T_b = (N_T_a)⁻¹ N_T_b`` (the position of ``b``'s origin in ``a``'s components, and
``e_i^a · e_j^b``), which say "perpendicular to the axis" and "axes aligned" with exactly the
rows needed and no direction in which they degenerate.  The loop's axes are axes of its frames.
"""
from __future__ import annotations

import sympy as sp

from .errors import ModelError
from .transforms import Transform, rot, trans

_NAMES = ("x", "y", "z")
_UNITS = {"R": "rad", "P": "m"}

# chain joints: the default axes and the elementary motions made from the axes (one per coordinate)
CHAIN = {
    "revolute": (("z",), lambda a: [("R", a[0])]),
    "prismatic": (("z",), lambda a: [("P", a[0])]),
    "cylindrical": (("z",), lambda a: [("P", a[0]), ("R", a[0])]),
    "planar": (("z",), lambda a: [("P", _in_plane(a[0])[0]), ("P", _in_plane(a[0])[1]), ("R", a[0])]),
    "universal": (("x", "y"), lambda a: [("R", a[0]), ("R", a[1])]),
    "spherical": (("z", "y", "x"), lambda a: [("R", a[0]), ("R", a[1]), ("R", a[2])]),
    "free": (("z", "y", "x"), lambda a: [("P", "x"), ("P", "y"), ("P", "z"), ("R", a[0]), ("R", a[1]), ("R", a[2])]),
}
# joints closing a loop: the default axes and the rows they keep (axes index 0..2 = x, y, z)
LOOP = {
    "spherical": ((), lambda a: ["x", "y", "z"]),
    "universal": (("x", "y"), lambda a: ["x", "y", "z", f"a.R{a[0]}{a[1]}"]),
    "revolute": (("z",), lambda a: ["x", "y", "z", *_aligned(a[0])]),
    "cylindrical": (("z",), lambda a: [*_aligned(a[0]), *(f"a.{_NAMES[i]}" for i in _others(a[0]))]),
    "prismatic": (("z",), lambda a: ["a.R01", "a.R02", "a.R12", *(f"a.{_NAMES[i]}" for i in _others(a[0]))]),
    "planar": (("z",), lambda a: [*_aligned(a[0]), f"a.{_NAMES[a[0]]}"]),
    "fixed": ((), lambda a: ["x", "y", "z", "a.R01", "a.R02", "a.R12"]),
}


def _others(k: int) -> list:
    return [i for i in range(3) if i != k]


def _aligned(k: int) -> list:
    """The two rows ``e_i^a · e_k^b = 0`` (i ≠ k) that keep the k-th axes of a and b aligned."""
    return [f"a.R{i}{k}" for i in _others(k)]


def _in_plane(normal) -> tuple:
    """Two unit axes spanning the plane normal to ``normal`` (right-handed with it)."""
    if isinstance(normal, str):
        k = _NAMES.index(normal)
        return _NAMES[(k + 1) % 3], _NAMES[(k + 2) % 3]
    n = sp.Matrix(normal) / sp.sqrt(sum(c**2 for c in normal))
    ref = sp.Matrix([1, 0, 0]) if abs(float(n[0])) < 0.9 else sp.Matrix([0, 1, 0])
    e1 = n.cross(ref)
    e1 = e1 / sp.sqrt(sum(c**2 for c in e1))
    return tuple(sp.nsimplify(c) for c in e1), tuple(sp.nsimplify(c) for c in n.cross(e1))


def _axis(value, what: str):
    """An axis: 'x', 'y', 'z' or a non-zero 3-vector of numbers."""
    if isinstance(value, str):
        if value not in _NAMES:
            raise ModelError(f"{what}: axis must be 'x', 'y', 'z' or a 3-vector, got {value!r}")
        return value
    try:
        vec = tuple(sp.nsimplify(sp.sympify(c)) for c in value)
    except (TypeError, sp.SympifyError):
        raise ModelError(f"{what}: axis must be 'x', 'y', 'z' or a 3-vector, got {value!r}") from None
    if len(vec) != 3 or any(c.free_symbols for c in vec) or all(c == 0 for c in vec):
        raise ModelError(f"{what}: axis must be three numbers, not all zero, got {value!r}")
    return vec


def _axes(kind: str, table: dict, axis, axes, what: str) -> tuple:
    """The joint's axes from ``axis`` (one) or ``axes`` (several), defaults from the table."""
    if kind not in table:
        raise ModelError(f"{what}: joint type {kind!r} is not one of {', '.join(table)}")
    default = table[kind][0]
    if axis is not None and axes is not None:
        raise ModelError(f"{what}: give axis= or axes=, not both")
    given = axes if axes is not None else (None if axis is None else [axis])
    if given is None:
        return default
    if isinstance(given, str) or len(given) != len(default):
        raise ModelError(f"{what}: a {kind} joint takes {len(default)} ax{'is' if len(default) == 1 else 'es'}"
                         f" ({', '.join(default) or 'none'}), got {given!r}")
    return tuple(_axis(a, what) for a in given)


def motions(kind: str, axis=None, axes=None, what: str = "joint") -> list:
    """``[(R | P, axis), …]``, one elementary motion per coordinate of a chain joint."""
    given = _axes(kind, CHAIN, axis, axes, what)
    return CHAIN[kind][1](given)


def units(kind: str, axis=None, axes=None) -> list:
    """The unit of each coordinate of a chain joint (rad for a rotation, m for a translation)."""
    return [_UNITS[m] for m, _ in motions(kind, axis, axes)]


def coordinate_names(name: str, count: int) -> list:
    """Default coordinate names: the joint's name for one, ``name_1 … name_k`` for several."""
    return [name] if count == 1 else [f"{name}_{k}" for k in range(1, count + 1)]


def motion_transform(moves: list, coords) -> Transform:
    """``Π motion_k(q_k)``: ``rot(axis, q)`` or ``trans(q * axis)``, in the joint's order."""
    T = Transform()
    for (kind, axis), q in zip(moves, coords):
        if kind == "R":
            T = T * rot(axis, q)
        else:
            vec = sp.Matrix([1 if a == axis else 0 for a in _NAMES]) if isinstance(axis, str) else \
                sp.Matrix(axis) / sp.sqrt(sum(c**2 for c in axis))
            T = T * trans(*(q * vec))
    return T


def loop_components(kind: str, axis=None, axes=None, what: str = "loop") -> tuple:
    """The loop rows a joint of type ``kind`` keeps (see the module's docstring for the names)."""
    given = _axes(kind, LOOP, axis, axes, what)
    if any(not isinstance(a, str) for a in given):
        raise ModelError(f"{what}: the axes of a joint closing a loop are axes of its frames: 'x', 'y' or 'z'")
    return tuple(LOOP[kind][1]([_NAMES.index(a) for a in given]))


def loop_axes(kind: str, axis=None, axes=None) -> tuple:
    """The axes a loop joint uses (its defaults filled in), as written back to a model file."""
    return _axes(kind, LOOP, axis, axes, "loop")

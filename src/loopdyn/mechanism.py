"""The description layer: a :class:`Mechanism` is plain data, nothing is derived here.

It holds what the paper uses to describe a mechanism (§2): coordinates with
roles (§2.2), parameters, frames by homogeneous transformations (eq. 3-5),
bodies, loop closures (eq. 5) and other constraints (eq. 1-2), generalised speed
definitions (eq. 8-9), loads and actuators.  Joints (:meth:`Mechanism.joint`, ``revolute`` …,
``loop(..., joint=)``) are a way of writing frames, coordinates and loop rows
(:mod:`loopdyn.joints`); the frames stay the source of truth.  Every method validates what it is
given and raises :class:`~loopdyn.errors.ModelError` naming the culprit.
"""
from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass, field, fields
from typing import ClassVar

import sympy as sp

from . import joints as _joints
from .errors import ModelError
from .transforms import Transform

ROLES = ("end_effector", "actuator", "auxiliary")
BASE = "N"
_LOOP_COMPONENTS = {
    "position": ("x", "y", "z"),
    "pose": ("x", "y", "z", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22"),
}
_RELATIVE = ("a.x", "a.y", "a.z", *(f"a.R{i}{j}" for i in range(3) for j in range(3)))   # entries of a_T_b
_COMPONENT_NAMES = _LOOP_COMPONENTS["pose"] + _RELATIVE


@dataclass(frozen=True)
class Coordinate:
    name: str
    symbol: sp.Symbol
    role: str
    guess: float = 0.0     # reference assembly: picks the branch
    unit: str = ""
    limits: tuple | None = None   # (lo, hi) in the coordinate's unit, checked by inverse kinematics


@dataclass(frozen=True)
class Parameter:
    name: str
    symbol: sp.Symbol
    value: float
    unit: str = ""


@dataclass(frozen=True)
class Frame:
    name: str
    parent: str
    transform: Transform   # parent_T_frame


@dataclass(frozen=True)
class Body:
    """A rigid body attached to ``frame``; ``com`` [m] and central ``inertia`` [kg m²] in that frame."""

    name: str
    frame: str
    mass: sp.Expr
    com: sp.Matrix
    inertia: sp.Matrix


@dataclass(frozen=True)
class Loop:
    """Closure ``N_T_a = N_T_b`` (eq. 5) restricted to ``components``: 'x'..'R22' in base components,
    'a.x'..'a.R22' entries of the relative pose ``a_T_b`` (:mod:`loopdyn.joints`); ``joint`` and
    ``axes`` name the joint that chose them, if one did."""

    name: str
    frame_a: str
    frame_b: str
    components: tuple
    joint: str | None = None
    axes: tuple = ()


@dataclass(frozen=True)
class HolonomicConstraint:
    name: str
    expr: sp.Expr          # f(q, t) = 0


@dataclass(frozen=True)
class NonholonomicConstraint:
    """``Σ_j a_j(q, t) q̇_j + b(q, t) = 0`` (eq. 2 with an optional rheonomic term)."""

    name: str
    coefficients: dict     # coordinate symbol -> a_j
    rhs: sp.Expr = sp.Integer(0)


@dataclass(frozen=True)
class Speeds:
    """Generalised speeds: ``u = X q̇ + y`` (eq. 8) or directly ``q̇ = V u + w`` (eq. 9)."""

    X: sp.Matrix | None = None
    y: sp.Matrix | None = None
    V: sp.Matrix | None = None
    w: sp.Matrix | None = None


class Load:
    """Base of the load types.  A load knows its part of the generalised forces and its model-file form.

    * ``generalised(kin)`` -> ``(g, U, P)``: its part of ``g = -F`` (eq. 14, an (n, 1) column), of the
      potential energy ``U`` [J] and of the dissipated power ``P`` [W].  ``kin`` is the derivation's
      kinematics (poses, point velocities, partials in the speeds ``u``), passed in so that this layer
      imports nothing below it.
    * ``KIND``, ``REQUIRED`` and ``OPTIONAL``: its ``type`` in a model file and the keys besides ``type``.
    * ``to_data(text)``: the keys of its model-file entry (``text`` prints an expression);
      ``from_data(spec, read)``: the load from an entry, ``read`` parsing names, expressions and vectors.
    * ``check(mech)``: the frames and symbols it uses exist in ``mech`` (a :class:`ModelError` if not).

    Every subclass with a ``KIND`` registers itself in :data:`LOAD_TYPES`: adding a load type is one class.
    """

    KIND: ClassVar[str] = ""
    REQUIRED: ClassVar[tuple] = ()
    OPTIONAL: ClassVar[tuple] = ()

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if cls.KIND:
            LOAD_TYPES[cls.KIND] = cls

    def generalised(self, kin) -> tuple:
        raise NotImplementedError

    def to_data(self, text) -> dict:
        raise NotImplementedError

    @classmethod
    def from_data(cls, spec: dict, read) -> "Load":
        raise NotImplementedError

    def check(self, mech: "Mechanism") -> None:
        raise NotImplementedError

    @staticmethod
    def _zero(kin) -> tuple:
        return sp.zeros(len(kin.u), 1), sp.Integer(0), sp.Integer(0)


LOAD_TYPES: dict = {}   # model-file ``type`` -> Load subclass, filled by Load.__init_subclass__


def _texts(text, vec) -> list:
    return [text(c) for c in vec]


@dataclass(frozen=True)
class Gravity(Load):
    """Uniform gravity ``vector`` [m/s²] in the base frame: ``m g`` at the centre of mass of every body."""

    vector: sp.Matrix
    KIND: ClassVar[str] = "gravity"
    REQUIRED: ClassVar[tuple] = ("vector",)

    def generalised(self, kin) -> tuple:
        g, U, _ = self._zero(kin)
        for body in kin.mech.bodies:
            mass = kin.sub(body.mass)
            if mass != 0:
                vk = kin.point_partials(body.frame, body.com)
                g -= kin.product(mass * vk.T, kin.to_body(body.frame, self.vector))   # F_k = m g·v_k (eq. 14)
                U -= mass * kin.product(self.vector.T, kin.point(body.frame, body.com))[0]
        return g, U, sp.Integer(0)

    def to_data(self, text) -> dict:
        return {"vector": _texts(text, self.vector)}

    @classmethod
    def from_data(cls, spec, read):
        return cls(_vec3(read.vector("vector"), "gravity"))

    def check(self, mech):
        mech._check_symbols([self.vector], "gravity")


@dataclass(frozen=True)
class PointForce(Load):
    """Force ``vector(q, u, t)`` [N] (base components) at ``point`` of ``frame``, minus on ``reaction``."""

    name: str
    frame: str
    point: sp.Matrix
    vector: sp.Matrix
    reaction: str | None = None
    reaction_point: sp.Matrix | None = None
    KIND: ClassVar[str] = "force"
    REQUIRED: ClassVar[tuple] = ("frame", "vector")
    OPTIONAL: ClassVar[tuple] = ("name", "point", "reaction", "reaction_point")

    def generalised(self, kin) -> tuple:
        _, U, P = self._zero(kin)
        g = -kin.generalised_force(kin.sub(self.vector), self.frame, self.point, self.reaction, self.reaction_point)
        return g, U, P

    def to_data(self, text) -> dict:
        out = {"name": self.name, "frame": self.frame, "vector": _texts(text, self.vector),
               "point": _texts(text, self.point)}
        if self.reaction:
            out.update(reaction=self.reaction, reaction_point=_texts(text, self.reaction_point))
        return out

    @classmethod
    def from_data(cls, spec, read):
        frame = read.name("frame")
        return cls(read.name("name", f"force_{frame}"), frame, _vec3(read.vector("point"), "force point"),
                   _vec3(read.vector("vector", speeds=True), f"force on {frame}"), read.name("reaction", None),
                   _vec3(read.vector("reaction_point"), "force reaction point"))

    def check(self, mech):
        mech._need_frame(self.frame, "force: frame")
        if self.reaction is not None:
            mech._need_frame(self.reaction, "force: reaction frame")
        mech._check_symbols([self.vector], f"force on {self.frame}", allow_speeds=True)
        mech._check_symbols([p for p in (self.point, self.reaction_point) if p is not None],
                            f"force on {self.frame}: point")


@dataclass(frozen=True)
class BodyTorque(Load):
    """Torque ``vector(q, u, t)`` [N m] (base components) on ``frame``, minus on ``reaction``."""

    name: str
    frame: str
    vector: sp.Matrix
    reaction: str | None = None
    KIND: ClassVar[str] = "torque"
    REQUIRED: ClassVar[tuple] = ("frame", "vector")
    OPTIONAL: ClassVar[tuple] = ("name", "reaction")

    def generalised(self, kin) -> tuple:
        _, U, P = self._zero(kin)
        return -kin.generalised_force(kin.sub(self.vector), self.frame, None, self.reaction), U, P

    def to_data(self, text) -> dict:
        out = {"name": self.name, "frame": self.frame, "vector": _texts(text, self.vector)}
        return {**out, "reaction": self.reaction} if self.reaction else out

    @classmethod
    def from_data(cls, spec, read):
        frame = read.name("frame")
        return cls(read.name("name", f"torque_{frame}"), frame,
                   _vec3(read.vector("vector", speeds=True), f"torque on {frame}"), read.name("reaction", None))

    def check(self, mech):
        mech._need_frame(self.frame, "torque: frame")
        if self.reaction is not None:
            mech._need_frame(self.reaction, "torque: reaction frame")
        mech._check_symbols([self.vector], f"torque on {self.frame}", allow_speeds=True)


@dataclass(frozen=True)
class Spring(Load):
    """Linear spring between two points: stiffness [N/m], free length [m]."""

    name: str
    frame_a: str
    point_a: sp.Matrix
    frame_b: str
    point_b: sp.Matrix
    stiffness: sp.Expr
    free_length: sp.Expr
    KIND: ClassVar[str] = "spring"
    REQUIRED: ClassVar[tuple] = ("a", "b", "stiffness", "free_length")
    OPTIONAL: ClassVar[tuple] = ("name", "point_a", "point_b")

    def generalised(self, kin) -> tuple:
        d = kin.point(self.frame_a, self.point_a) - kin.point(self.frame_b, self.point_b)
        L = sp.sqrt((d.T * d)[0])
        k, l0 = kin.sub(self.stiffness), kin.sub(self.free_length)
        return k * (L - l0) * kin.gradient_in_u(L).T, k * (L - l0) ** 2 / 2, sp.Integer(0)

    def to_data(self, text) -> dict:
        return {"name": self.name, "a": self.frame_a, "point_a": _texts(text, self.point_a), "b": self.frame_b,
                "point_b": _texts(text, self.point_b), "stiffness": text(self.stiffness),
                "free_length": text(self.free_length)}

    @classmethod
    def from_data(cls, spec, read):
        a, b = read.name("a"), read.name("b")
        return cls(read.name("name", f"spring_{a}_{b}"), a, _vec3(read.vector("point_a"), "spring point"), b,
                   _vec3(read.vector("point_b"), "spring point"), read.expr("stiffness"), read.expr("free_length"))

    def check(self, mech):
        mech._need_frame(self.frame_a, "spring: frame")
        mech._need_frame(self.frame_b, "spring: frame")
        mech._check_symbols([self.stiffness, self.free_length, self.point_a, self.point_b], "spring")


@dataclass(frozen=True)
class JointSpring(Load):
    """Spring on a joint variable ``g(q, t)``: force ``-k (g - rest)`` along ``∂g/∂q``."""

    name: str
    variable: sp.Expr
    stiffness: sp.Expr
    rest: sp.Expr = sp.Integer(0)
    KIND: ClassVar[str] = "joint_spring"
    REQUIRED: ClassVar[tuple] = ("variable", "stiffness")
    OPTIONAL: ClassVar[tuple] = ("name", "rest")

    def generalised(self, kin) -> tuple:
        x, k, rest = kin.sub(self.variable), kin.sub(self.stiffness), kin.sub(self.rest)
        return k * (x - rest) * kin.gradient_in_u(x).T, k * (x - rest) ** 2 / 2, sp.Integer(0)

    def to_data(self, text) -> dict:
        return {"name": self.name, "variable": text(self.variable), "stiffness": text(self.stiffness),
                "rest": text(self.rest)}

    @classmethod
    def from_data(cls, spec, read):
        g = read.expr("variable")
        return cls(read.name("name", f"spring_{g}"), g, read.expr("stiffness"), read.expr("rest", 0))

    def check(self, mech):
        mech._check_symbols([self.variable, self.stiffness, self.rest], f"joint spring {self.name}")


@dataclass(frozen=True)
class JointDamper(Load):
    """Viscous friction on a (relative) joint rate ``ġ``: force ``-c ġ`` along ``∂g/∂q``."""

    name: str
    variable: sp.Expr
    damping: sp.Expr
    KIND: ClassVar[str] = "joint_damper"
    REQUIRED: ClassVar[tuple] = ("variable", "damping")
    OPTIONAL: ClassVar[tuple] = ("name",)

    def generalised(self, kin) -> tuple:
        x, c = kin.sub(self.variable), kin.sub(self.damping)
        rate = kin.rate(x)
        return c * rate * kin.gradient_in_u(x).T, sp.Integer(0), c * rate**2

    def to_data(self, text) -> dict:
        return {"name": self.name, "variable": text(self.variable), "damping": text(self.damping)}

    @classmethod
    def from_data(cls, spec, read):
        g = read.expr("variable")
        return cls(read.name("name", f"damper_{g}"), g, read.expr("damping"))

    def check(self, mech):
        mech._check_symbols([self.variable, self.damping], f"joint damper {self.name}")


@dataclass(frozen=True)
class RotaryDamper(Load):
    """Viscous friction on the rotation of ``frame`` relative to its parent (a ball joint's):
    torque ``-c ω_rel`` [N m] on the frame and its reaction on the parent, ``c`` [N m s/rad]."""

    name: str
    frame: str
    damping: sp.Expr
    KIND: ClassVar[str] = "rotary_damper"
    REQUIRED: ClassVar[tuple] = ("frame", "damping")
    OPTIONAL: ClassVar[tuple] = ("name",)

    def generalised(self, kin) -> tuple:
        w, c = kin.relative_omega(self.frame), kin.sub(self.damping)
        return c * kin.product(kin.partials(w).T, w), sp.Integer(0), c * kin.product(w.T, w)[0]

    def to_data(self, text) -> dict:
        return {"name": self.name, "frame": self.frame, "damping": text(self.damping)}

    @classmethod
    def from_data(cls, spec, read):
        frame = read.name("frame")
        return cls(read.name("name", f"damper_{frame}"), frame, read.expr("damping"))

    def check(self, mech):
        mech._need_frame(self.frame, "rotary damper: frame")
        mech._check_symbols([self.damping], f"rotary damper {self.name}")


@dataclass(frozen=True)
class Armature(Load):
    """Rotor inertia on a joint variable ``g(q, t)`` [kg m² or kg]: kinetic energy ``½ a ġ²``.

    An inertia term, not a force: :meth:`inertia` gives its part of ``M`` and ``g*`` (eq. 15-17),
    ``-F*_k = a g̈ ∂ġ/∂u_k`` with ``g̈ = (∂ġ/∂u) u̇ + (dġ/dt at fixed u)``.
    """

    name: str
    variable: sp.Expr
    inertia_value: sp.Expr
    KIND: ClassVar[str] = "armature"
    REQUIRED: ClassVar[tuple] = ("variable", "inertia")
    OPTIONAL: ClassVar[tuple] = ("name",)

    def generalised(self, kin) -> tuple:
        return self._zero(kin)

    def inertia(self, kin) -> tuple:
        """``(M, g*)``: (n, n) and (n, 1), this rotor's part of the inertia forces."""
        x, a = kin.sub(self.variable), kin.sub(self.inertia_value)
        gk = kin.gradient_in_u(x)                       # ∂ġ/∂u, a (1, n) row
        return a * gk.T * gk, a * gk.T * kin.rate(kin.rate(x))   # kin.rate holds u fixed

    def to_data(self, text) -> dict:
        return {"name": self.name, "variable": text(self.variable), "inertia": text(self.inertia_value)}

    @classmethod
    def from_data(cls, spec, read):
        g = read.expr("variable")
        return cls(read.name("name", f"armature_{g}"), g, read.expr("inertia"))

    def check(self, mech):
        mech._check_symbols([self.variable, self.inertia_value], f"armature {self.name}")


@dataclass(frozen=True)
class Actuator:
    """An input ``τ``: along a joint variable, as a force at a point, or as a torque on a frame."""

    name: str
    symbol: sp.Symbol
    kind: str                          # 'joint' | 'force' | 'torque'
    variable: sp.Expr | None = None    # kind 'joint'
    frame: str | None = None
    point: sp.Matrix | None = None
    direction: sp.Matrix | None = None  # unit direction / axis in base components
    reaction: str | None = None
    reaction_point: sp.Matrix | None = None
    unit: str = ""
    limit: float | None = None         # |τ| ≤ limit in the input's unit, checked by inverse dynamics


_DUAL_UNIT = {"m": "N", "rad": "N m"}


def _limits(value, what: str) -> tuple | None:
    """``(lo, hi)`` as floats, finite with ``lo < hi``; a ModelError otherwise."""
    if value is None:
        return None
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ModelError(f"{what}: limits must be two numbers [lo, hi], got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ModelError(f"{what}: limits must be finite with lo < hi, got [{lo}, {hi}]")
    return lo, hi


def _limit(value, what: str) -> float | None:
    """A finite positive bound on an input's magnitude; a ModelError otherwise."""
    if value is None:
        return None
    try:
        F = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{what}: limit must be a positive number, got {value!r}") from None
    if not (math.isfinite(F) and F > 0):
        raise ModelError(f"{what}: limit must be finite and positive, got {F}")
    return F


def _real_value(expr, what: str) -> float:
    """The float value of a numeric expression at the parameters' values; a ModelError if not real."""
    try:
        value = complex(sp.sympify(expr).evalf(17))
    except (TypeError, ValueError, OverflowError) as exc:
        raise ModelError(f"{what}: {expr} has no numeric value") from exc
    if value.imag != 0:
        raise ModelError(f"{what}: {expr} is not real (it evaluates to {value})")
    return value.real


def _scalar(value, what: str) -> sp.Expr:
    try:
        return sp.sympify(value)
    except (TypeError, sp.SympifyError) as exc:
        raise ModelError(f"{what}: expected an expression, got {value!r}") from exc


def _vec3(value, what: str) -> sp.Matrix:
    try:
        v = sp.Matrix([sp.sympify(c) for c in value])
    except (TypeError, sp.SympifyError) as exc:
        raise ModelError(f"{what}: expected three components, got {value!r}") from exc
    if v.shape != (3, 1):
        raise ModelError(f"{what}: expected three components, got {len(v)}")
    return v


def _one_limit(value) -> bool:
    return value is None or not isinstance(value[0], (list, tuple, type(None)))


_ONE = {"role": lambda v: not isinstance(v, (list, tuple)), "guess": lambda v: not isinstance(v, (list, tuple)),
        "limits": _one_limit}


def _per_coordinate(key: str, value, count: int, what: str) -> list:
    """One value per coordinate of a joint: one value for all (None: unset) or a list of ``count``."""
    try:
        if _ONE[key](value):
            return [value] * count
    except (TypeError, IndexError, KeyError):
        raise ModelError(f"{what}: {key}: expected one value or a list of {count}, got {value!r}") from None
    if len(value) != count:
        raise ModelError(f"{what}: {key}: expected one value or a list of {count}, got {len(value)}")
    return list(value)


@dataclass(frozen=True)
class TrajectorySpec:
    """A named prescribed motion: coordinate name -> expression in ``t`` over ``duration`` [s]."""

    name: str
    motion: dict
    duration: float = 1.0


@dataclass(frozen=True)
class SimulationSpec:
    """A named direct-dynamics run: initial coordinates and speeds (missing ones: the guess / 0),
    and inputs as expressions in ``t``, the coordinates and the speeds ``u_<name>``."""

    name: str
    duration: float
    initial: dict
    speeds: dict
    inputs: dict


def _derived_error(name: str | None, what: str) -> ModelError:
    which = f"mechanism {name!r}" if name is not None else "this mechanism"
    return ModelError(f"{which} was derived: this is the snapshot its SymbolicModel keeps, and it "
                      f"cannot change ({what}); edit your own Mechanism, or take an editable copy with "
                      "model.mechanism.copy(), and derive again")


class _SealedDict(dict):
    """The dicts of a derived (frozen) Mechanism: read-only."""

    def _refuse(self, *args, **kw):
        raise _derived_error(None, "its frames, trajectories and simulations are read-only")

    __setitem__ = __delitem__ = __ior__ = clear = pop = popitem = setdefault = update = _refuse

    def __reduce__(self):
        return type(self), (dict(self),)


def _edits(method):
    """Mark a method that changes the Mechanism: refused on a derived (frozen) one."""
    @functools.wraps(method)
    def checked(self, *args, **kw):
        if self._frozen:
            raise _derived_error(self.name, f"{method.__name__}() was called")
        return method(self, *args, **kw)
    return checked


def _joint_method(kind: str):
    """``m.<kind>(name, parent, axis | axes, placement, …)``: :meth:`Mechanism.joint` of that kind."""
    several = len(_joints.CHAIN[kind][0]) > 1

    def method(self, name: str, parent: str = BASE, axes=None, placement: Transform | None = None, **kw):
        return self.joint(kind, name, parent, None if several else axes, placement,
                          axes=axes if several else None, **kw)
    method.__name__ = method.__qualname__ = kind
    method.__doc__ = (f"A {kind} joint in a chain: frame ``name`` on ``parent`` by ``placement * motion(q)``, with "
                      f"its coordinates; the third argument is its ax{'es' if several else 'is'}. See :meth:`joint`.")
    return method


@dataclass
class Mechanism:
    """Description of a closed-loop mechanism; build it with the methods, then :func:`loopdyn.derive`."""

    name: str = "mechanism"
    coordinates: list = field(default_factory=list)
    parameters: list = field(default_factory=list)
    frames: dict = field(default_factory=dict)
    bodies: list = field(default_factory=list)
    loops: list = field(default_factory=list)
    constraints: list = field(default_factory=list)
    nonholonomic: list = field(default_factory=list)
    loads: list = field(default_factory=list)
    actuators: list = field(default_factory=list)
    speeds: Speeds = field(default_factory=Speeds)
    end_effector: str | None = None
    description: str = ""
    trajectories: dict = field(default_factory=dict)
    simulations: dict = field(default_factory=dict)
    t: sp.Symbol = field(default_factory=lambda: sp.Symbol("t", real=True))

    _frozen = False        # a class attribute, not a field: True on the snapshot derive() keeps

    # -- snapshots ------------------------------------------------------------------------
    def __setattr__(self, key, value):
        if self._frozen:
            raise _derived_error(self.name, f"setting {key!r}")
        object.__setattr__(self, key, value)

    def _convert(self, frozen: bool) -> "Mechanism":
        """Lists to tuples and dicts to sealed dicts (``frozen``), or back: here and one level down,
        in the entries (a constraint's coefficients, a simulation's initial values …)."""
        def convert(value):
            if isinstance(value, (list, tuple)):
                return tuple(value) if frozen else list(value)
            if isinstance(value, dict):
                return _SealedDict(value) if frozen else dict(value)
            return value
        for f in fields(self):
            value = convert(getattr(self, f.name))
            object.__setattr__(self, f.name, value)
            for entry in (value.values() if isinstance(value, dict) else value if isinstance(value, tuple | list)
                          else ()):
                for g in fields(entry) if hasattr(entry, "__dataclass_fields__") else ():
                    if isinstance(getattr(entry, g.name), dict):
                        object.__setattr__(entry, g.name, convert(getattr(entry, g.name)))
        object.__setattr__(self, "_frozen", frozen)
        return self

    def frozen(self) -> "Mechanism":
        """A deep copy that cannot be changed (what :func:`loopdyn.derive` keeps with the model)."""
        return copy.deepcopy(self)._convert(frozen=True)

    def copy(self) -> "Mechanism":
        """An editable deep copy (of a derived snapshot too)."""
        return copy.deepcopy(self)._convert(frozen=False)

    # -- symbols --------------------------------------------------------------------------
    def _check_new_name(self, name: str) -> None:
        if not isinstance(name, str) or not name.isidentifier():
            raise ModelError(f"name {name!r} must be an identifier (letters, digits, '_')")
        if name == "t" or name in self._symbol_table():
            raise ModelError(f"name {name!r} is already used in mechanism {self.name!r}")

    def _symbol_table(self) -> dict:
        table = {c.name: c.symbol for c in self.coordinates}
        table.update({p.name: p.symbol for p in self.parameters})
        table.update({a.name: a.symbol for a in self.actuators})
        return table

    @_edits
    def coordinate(self, name: str, role: str | None = None, guess: float = 0.0, unit: str = "",
                   limits=None) -> sp.Symbol:
        """Declare a coordinate ``q_i`` with its role (§2.2) and a guess for the reference assembly;
        ``limits=(lo, hi)`` (its unit) bounds it along inverse kinematics."""
        self._check_new_name(name)
        if role not in ROLES:
            raise ModelError(f"coordinate {name!r} needs a role, one of {', '.join(ROLES)} (got {role!r})")
        if not math.isfinite(float(guess)):
            raise ModelError(f"coordinate {name!r}: guess must be finite, got {guess!r}")
        lims = _limits(limits, f"coordinate {name!r}")
        sym = sp.Symbol(name, real=True)
        self.coordinates.append(Coordinate(name, sym, role, float(guess), unit, lims))
        return sym

    @_edits
    def parameter(self, name: str, value: float, unit: str = "") -> sp.Symbol:
        """Declare a parameter with its numeric default value (SI units), overridable at compile time."""
        self._check_new_name(name)
        try:
            value = float(value)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"parameter {name!r}: value must be a number, got {value!r}") from exc
        if not math.isfinite(value):
            raise ModelError(f"parameter {name!r}: value must be finite, got {value!r}")
        sym = sp.Symbol(name, real=True)
        self.parameters.append(Parameter(name, sym, value, unit))
        return sym

    def symbol(self, name: str) -> sp.Symbol:
        """The symbol of a declared coordinate, parameter or input, or ``t``."""
        if name == "t":
            return self.t
        try:
            return self._symbol_table()[name]
        except KeyError:
            raise ModelError(f"{name!r} is not declared in mechanism {self.name!r}") from None

    def _check_symbols(self, exprs, what: str, allow_speeds: bool = False) -> None:
        allowed = {c.symbol for c in self.coordinates} | {p.symbol for p in self.parameters} | {self.t}
        for e in exprs:
            free = sp.sympify(e).free_symbols
            if allow_speeds:
                allowed = allowed | {sp.Symbol(f"u_{c.name}", real=True) for c in self.coordinates}
            unknown = {s for s in free if s not in allowed}
            if unknown:
                names = ", ".join(sorted(str(s) for s in unknown))
                raise ModelError(f"{what}: undeclared symbol(s) {names} (declare them as coordinates or parameters)")

    def speed_symbol(self, coordinate: str) -> sp.Symbol:
        """The generalised speed ``u`` paired with a coordinate, for loads that depend on speeds."""
        self.symbol(coordinate)
        return sp.Symbol(f"u_{coordinate}", real=True)

    # -- geometry -------------------------------------------------------------------------
    @_edits
    def frame(self, name: str, parent: str = BASE, transform: Transform | None = None) -> str:
        """Frame ``name`` placed by ``parent_T_name`` (eq. 4); returns the name."""
        self._check_new_frame(name, parent)
        transform = transform if transform is not None else Transform()
        if not isinstance(transform, Transform):
            raise ModelError(f"frame {name!r}: transform must be built from rot_*/trans, got {type(transform).__name__}")
        self._check_symbols([sp.Matrix(list(transform.free_symbols))], f"frame {name!r} transform")
        self.frames[name] = Frame(name, parent, transform)
        return name

    def _check_new_frame(self, name: str, parent: str) -> None:
        if not isinstance(name, str) or not name.isidentifier() or name == BASE or name in self.frames:
            raise ModelError(f"frame name {name!r} must be a new identifier other than {BASE!r}")
        self._need_frame(parent, f"frame {name!r}: parent")

    def _need_frame(self, name: str, what: str) -> None:
        if name != BASE and name not in self.frames:
            raise ModelError(f"{what} {name!r} does not exist (known: {', '.join([BASE, *self.frames])})")

    @_edits
    def body(self, name: str, frame: str, mass, com=(0, 0, 0), inertia=None) -> None:
        """Rigid body on ``frame``: mass [kg], centre of mass [m] and central inertia [kg m²] in the frame."""
        self._need_frame(frame, f"body {name!r}: frame")
        mass = sp.sympify(mass)
        com = _vec3(com, f"body {name!r}: com")
        inertia = sp.zeros(3, 3) if inertia is None else sp.Matrix(inertia)
        if inertia.shape == (3, 1):
            inertia = sp.diag(*inertia)
        if inertia.shape != (3, 3):
            raise ModelError(f"body {name!r}: inertia must be 3x3 or three principal moments")
        self._check_symbols([mass, com, inertia], f"body {name!r}")
        self._validate_inertial(name, mass, inertia)
        self.bodies.append(Body(name, frame, mass, com, inertia))

    @_edits
    def point_mass(self, name: str, frame: str, mass, position=(0, 0, 0)) -> None:
        """A particle of ``mass`` [kg] at ``position`` [m] in ``frame``."""
        self.body(name, frame, mass, position, sp.zeros(3, 3))

    def _validate_inertial(self, name: str, mass, inertia: sp.Matrix) -> None:
        values = {s: sp.Float(v) for s, v in self.parameter_values().items()}
        m = _real_value(mass.xreplace(values), f"body {name!r}: mass") if mass.free_symbols <= set(values) else None
        if m is not None and not (math.isfinite(m) and m >= 0):
            raise ModelError(f"body {name!r}: mass must be finite and non-negative, got {m}")
        if inertia.free_symbols <= set(values):
            import numpy as np
            I = np.array([_real_value(x, f"body {name!r}: inertia") for x in inertia.xreplace(values)]).reshape(3, 3)
            if not np.isfinite(I).all() or abs(I).max() > 1e150:   # eigvalsh fails on inf, overflows near it
                raise ModelError(f"body {name!r}: inertia must be finite (and below 1e150), got {I.tolist()}")
            if not np.allclose(I, I.T, atol=1e-12 * max(1.0, abs(I).max())):
                raise ModelError(f"body {name!r}: inertia must be symmetric, got {I.tolist()}")
            eig = np.linalg.eigvalsh(I)
            if eig.min() < -1e-12 * max(1.0, abs(eig).max()):
                raise ModelError(f"body {name!r}: inertia must be positive semi-definite (eigenvalues {eig})")
            a, b, c = sorted(eig)
            if c > a + b + 1e-12 * max(1.0, c):
                raise ModelError(f"body {name!r}: inertia: principal moments {eig} violate the triangle inequality")

    # -- joints -------------------------------------------------------------------------
    def joint_coordinates(self, kind: str, name: str, axis=None, axes=None, coordinates=None, role=None,
                          guess=None, limits=None) -> list:
        """The coordinates of a chain joint (see :meth:`joint`): those already declared are used as
        they are, the others declared here; returns their symbols in the joint's order."""
        what = f"joint {name!r}"
        moves = _joints.motions(kind, axis, axes, what)
        names = list(coordinates) if coordinates is not None else _joints.coordinate_names(name, len(moves))
        if len(names) != len(moves):
            raise ModelError(f"{what}: a {kind} joint has {len(moves)} coordinate(s), got {len(names)} names")
        per = {key: _per_coordinate(key, value, len(moves), what)
               for key, value in (("role", role), ("guess", guess), ("limits", limits))}
        declared = {c.name: c.symbol for c in self.coordinates}
        units = _joints.units(kind, axis, axes)
        out = []
        for k, q in enumerate(names):
            if q in declared:
                given = [key for key in per if per[key][k] is not None]
                if given:
                    raise ModelError(f"{what}: coordinate {q!r} is already declared; its {given[0]} is set "
                                     "where it is declared")
                out.append(declared[q])
            else:
                out.append(self.coordinate(q, per["role"][k] or "auxiliary", per["guess"][k] or 0.0, units[k],
                                           per["limits"][k]))
        return out

    @_edits
    def joint(self, kind: str, name: str, parent: str = BASE, axis=None, placement: Transform | None = None, *,
              axes=None, coordinates=None, role=None, guess=None, limits=None):
        """A joint in a chain: frame ``name`` placed on ``parent`` by ``placement * motion(q)``.

        ``kind``: 'revolute' (a rotation about ``axis``, default z), 'prismatic' (a translation
        along it), 'cylindrical' (translation then rotation, same axis), 'planar' (two translations
        in the plane normal to ``axis``, then the rotation about it), 'universal' (rotations about
        ``axes``, default x then the new y), 'spherical' (``axes`` z, y, x: Euler angles) and 'free'
        (translations along the parent's x, y, z, then the spherical rotations).  Axes are 'x', 'y',
        'z' or 3-vectors, in the frame after ``placement``.  The coordinates are named
        ``coordinates`` (default: ``name`` for one, ``name_1 … name_k``) with ``role`` (default
        auxiliary), ``guess`` and ``limits``, each one value or one per coordinate; units rad or m.
        Returns the coordinate's symbol (one-coordinate joints) or a tuple of them.
        """
        self._check_new_frame(name, parent)          # before any coordinate is declared
        placement = Transform() if placement is None else placement
        if not isinstance(placement, Transform):
            raise ModelError(f"joint {name!r}: placement must be built from rot_*/trans, got "
                             f"{type(placement).__name__}")
        syms = self.joint_coordinates(kind, name, axis, axes, coordinates, role, guess, limits)
        self.frame(name, parent, placement * _joints.motion_transform(_joints.motions(kind, axis, axes), syms))
        return syms[0] if len(syms) == 1 else tuple(syms)

    revolute, prismatic, cylindrical, planar, universal, spherical, free = (
        _joint_method(k) for k in ("revolute", "prismatic", "cylindrical", "planar", "universal", "spherical", "free"))

    # -- constraints ----------------------------------------------------------------------
    @_edits
    def loop(self, frame_a: str, frame_b: str, components=None, name: str | None = None, joint: str | None = None,
             axis=None, axes=None) -> None:
        """Close a loop: ``frame_a`` and ``frame_b`` (reached by two chains) coincide (eq. 5).

        ``components``: 'pose' (all 12 entries of the 3×4 part of T), 'position' (the default), or a
        list such as ``['x', 'y']`` or ``['x', 'R01']`` (the base-frame components that must agree) or
        entries ``'a.x'``, ``'a.R02'`` of the relative pose ``a_T_b``.  Or ``joint``, the joint the two
        frames make, which picks the rows: 'spherical' (3 position rows), 'universal' (position and
        ``e_i^a ⊥ e_j^b`` for ``axes=(i, j)``, default x of a and y of b), 'revolute' (position and the
        two rows that keep the ``axis`` of a and b aligned, default z), 'cylindrical', 'prismatic',
        'planar' (``axis`` its normal) and 'fixed' (the pose, six rows).
        """
        self._need_frame(frame_a, "loop: frame")
        self._need_frame(frame_b, "loop: frame")
        if frame_a == frame_b:
            raise ModelError(f"loop closure between frame {frame_a!r} and itself closes nothing")
        what = f"loop {frame_a!r}-{frame_b!r}"
        if joint is not None:
            if components is not None:
                raise ModelError(f"{what}: give components= or joint=, not both")
            comps = _joints.loop_components(joint, axis, axes, what)
            used = _joints.loop_axes(joint, axis, axes)
        elif axis is not None or axes is not None:
            raise ModelError(f"{what}: axis= and axes= belong to a joint= closing the loop")
        else:
            comps, used = self._components(components if components is not None else "position", what), ()
        self.loops.append(Loop(name or f"{frame_a}={frame_b}", frame_a, frame_b, tuple(comps), joint, tuple(used)))

    @staticmethod
    def _components(components, what: str) -> tuple:
        if isinstance(components, str):
            comps = _LOOP_COMPONENTS.get(components, (components,))
        elif isinstance(components, (list, tuple)):
            comps = tuple(components)
        else:
            raise ModelError(f"{what}: components must be 'pose', 'position' or a list, got {components!r}")
        bad = [c for c in comps if c not in _COMPONENT_NAMES]
        if bad or not comps:
            raise ModelError(f"{what}: unknown components {bad}; use 'pose', 'position' or a list from "
                             f"{', '.join(_COMPONENT_NAMES)}")
        return comps

    @_edits
    def constraint(self, expr, name: str | None = None) -> None:
        """A holonomic constraint ``f(q, t) = 0`` (eq. 1)."""
        expr = sp.sympify(expr)
        self._check_symbols([expr], f"constraint {name or expr}")
        self.constraints.append(HolonomicConstraint(name or str(expr), expr))

    @_edits
    def nonholonomic_constraint(self, coefficients: dict, rhs=0, name: str | None = None) -> None:
        """A simple non-holonomic constraint ``Σ_j a_j(q) q̇_j + b = 0`` (eq. 2); keys are coordinate names."""
        coeffs = {self.symbol(k): sp.sympify(v) for k, v in coefficients.items()}
        self._check_symbols([*coeffs.values(), rhs], f"non-holonomic constraint {name}")
        self.nonholonomic.append(NonholonomicConstraint(name or f"nh{len(self.nonholonomic)}", coeffs, sp.sympify(rhs)))

    @_edits
    def set_speeds(self, X=None, y=None, V=None, w=None) -> None:
        """Define ``u = X q̇ + y`` (eq. 8) or ``q̇ = V u + w`` (eq. 9); default ``u = q̇``."""
        n = len(self.coordinates)
        if (X is None) == (V is None):
            raise ModelError("set_speeds: give exactly one of X (u = X q̇ + y) or V (q̇ = V u + w)")
        try:
            mats = {k: (None if v is None else sp.Matrix(v)) for k, v in dict(X=X, y=y, V=V, w=w).items()}
        except (TypeError, ValueError, sp.SympifyError) as exc:
            raise ModelError(f"set_speeds: not a matrix: {exc}") from None
        for k, v in mats.items():
            shape = (n, n) if k in "XV" else (n, 1)
            if v is not None and v.shape != shape:
                raise ModelError(f"set_speeds: {k} has shape {v.shape}, expected {shape}")
            if v is not None:
                self._check_symbols([v], f"set_speeds {k}")
        square = "X" if X is not None else "V"
        if sp.simplify(mats[square].det()) == 0:     # X is inverted for V; a singular V loses speeds
            raise ModelError(f"set_speeds: {square} is singular (its determinant is identically zero)")
        self.speeds = Speeds(**mats)

    # -- loads ----------------------------------------------------------------------------
    @_edits
    def add_load(self, load: Load) -> None:
        """Add a load of any type (a :class:`Load`), checked against the frames and symbols declared."""
        if not isinstance(load, Load):
            raise ModelError(f"add_load: expected a Load ({', '.join(LOAD_TYPES)}), got {type(load).__name__}")
        load.check(self)
        self.loads.append(load)

    @_edits
    def gravity(self, vector) -> None:
        """Uniform gravity [m/s²] in base components, acting on every body."""
        self.add_load(Gravity(_vec3(vector, "gravity")))

    @_edits
    def force(self, frame: str, vector, point=(0, 0, 0), reaction: str | None = None,
              reaction_point=(0, 0, 0), name: str | None = None) -> None:
        """Force [N] (base components, may depend on q, u, t) at ``point`` of ``frame``."""
        self._need_frame(frame, "force: frame")
        self.add_load(PointForce(name or f"force_{frame}", frame, _vec3(point, "force point"),
                                 _vec3(vector, f"force on {frame}"), reaction,
                                 _vec3(reaction_point, "force reaction point")))

    @_edits
    def torque(self, frame: str, vector, reaction: str | None = None, name: str | None = None) -> None:
        """Torque [N m] (base components, may depend on q, u, t) on ``frame``, opposite on ``reaction``."""
        self._need_frame(frame, "torque: frame")
        self.add_load(BodyTorque(name or f"torque_{frame}", frame, _vec3(vector, f"torque on {frame}"), reaction))

    @_edits
    def spring(self, frame_a: str, point_a, frame_b: str, point_b, stiffness, free_length,
               name: str | None = None) -> None:
        """Linear spring [N/m] with free length [m] between a point of ``frame_a`` and one of ``frame_b``."""
        self.add_load(Spring(name or f"spring_{frame_a}_{frame_b}", frame_a, _vec3(point_a, "spring point"),
                             frame_b, _vec3(point_b, "spring point"), _scalar(stiffness, "spring stiffness"),
                             _scalar(free_length, "spring free length")))

    @_edits
    def joint_spring(self, variable, stiffness, rest=0, name: str | None = None) -> None:
        """Spring on a joint variable ``g(q)`` (a coordinate or relative angle): ``-k (g - rest)``."""
        g, k, r = (_scalar(x, "joint spring") for x in (variable, stiffness, rest))
        self.add_load(JointSpring(name or f"spring_{g}", g, k, r))

    @_edits
    def joint_damper(self, variable, damping, name: str | None = None) -> None:
        """Viscous friction [N s/m or N m s/rad] on the rate of a joint variable ``g(q)``."""
        g, c = _scalar(variable, "joint damper"), _scalar(damping, "joint damper")
        self.add_load(JointDamper(name or f"damper_{g}", g, c))

    @_edits
    def rotary_damper(self, frame: str, damping, name: str | None = None) -> None:
        """Viscous friction [N m s/rad] on the rotation of ``frame`` relative to its parent (a ball
        joint's): torque ``-c ω_rel`` on the frame, its reaction on the parent."""
        self._need_frame(frame, "rotary damper: frame")
        self.add_load(RotaryDamper(name or f"damper_{frame}", frame, _scalar(damping, "rotary damper")))

    @_edits
    def armature(self, variable, inertia, name: str | None = None) -> None:
        """Rotor inertia [kg m² or kg] on a joint variable ``g(q)``: adds ``½ a ġ²`` to the kinetic energy."""
        g, a = _scalar(variable, "armature"), _scalar(inertia, "armature")
        self.add_load(Armature(name or f"armature_{g}", g, a))

    @_edits
    def actuator(self, name: str, joint=None, frame: str | None = None, direction=None, point=(0, 0, 0),
                 torque: bool = False, reaction: str | None = None, reaction_point=(0, 0, 0),
                 unit: str | None = None, limit=None) -> sp.Symbol:
        """Declare an input ``τ``: along a joint variable (``joint=``), or as a force along ``direction``
        at ``point`` of ``frame`` (a torque about ``direction`` when ``torque=True``).
        ``limit``: the largest ``|τ|`` it can give (its unit), checked by inverse dynamics.

        ``unit`` defaults to N or N m: dual to the joint coordinate's unit, or by kind.
        """
        self._check_new_name(name)
        bound = _limit(limit, f"actuator {name!r}")
        sym = sp.Symbol(name, real=True)
        if joint is not None:
            g = sp.sympify(joint)
            self._check_symbols([g], f"actuator {name!r}")
            if unit is None:
                units = {c.unit for c in self.coordinates if c.symbol in g.free_symbols}
                unit = _DUAL_UNIT.get(units.pop(), "") if len(units) == 1 else ""
            act = Actuator(name, sym, "joint", variable=g, unit=unit, limit=bound)
        else:
            if frame is None or direction is None:
                raise ModelError(f"actuator {name!r}: give joint=, or frame= and direction=")
            self._need_frame(frame, f"actuator {name!r}: frame")
            if reaction is not None:
                self._need_frame(reaction, f"actuator {name!r}: reaction frame")
            d = _vec3(direction, f"actuator {name!r} direction")
            self._check_symbols([d], f"actuator {name!r}")
            act = Actuator(name, sym, "torque" if torque else "force", frame=frame,
                           point=_vec3(point, "actuator point"), direction=d, reaction=reaction,
                           reaction_point=_vec3(reaction_point, "actuator reaction point"),
                           unit=unit if unit is not None else ("N m" if torque else "N"), limit=bound)
        self.actuators.append(act)
        return sym

    # -- studies --------------------------------------------------------------------------
    @_edits
    def trajectory(self, name: str, motion: dict, duration: float = 1.0) -> None:
        """A named motion of independent coordinates: ``{coordinate name: expression in t}``."""
        coords = set(self.coordinate_names())
        for key, expr in motion.items():
            if key not in coords:
                raise ModelError(f"trajectory {name!r}: {key!r} is not a coordinate "
                                 f"(coordinates: {', '.join(self.coordinate_names())})")
            self._check_symbols([expr], f"trajectory {name!r} of {key}")
        if not (math.isfinite(float(duration)) and float(duration) > 0):
            raise ModelError(f"trajectory {name!r}: duration must be a positive number of seconds")
        self.trajectories[name] = TrajectorySpec(name, {k: sp.sympify(v) for k, v in motion.items()},
                                                 float(duration))

    @_edits
    def simulation(self, name: str, duration: float, initial: dict | None = None, speeds: dict | None = None,
                   inputs: dict | None = None) -> None:
        """A named direct-dynamics run (initial values by coordinate name, inputs by input name)."""
        coords, acts = set(self.coordinate_names()), {a.name for a in self.actuators}
        for key in list(initial or {}) + list(speeds or {}):
            if key not in coords:
                raise ModelError(f"simulation {name!r}: {key!r} is not a coordinate")
        for key, expr in (inputs or {}).items():
            if key not in acts:
                raise ModelError(f"simulation {name!r}: {key!r} is not an input (inputs: {', '.join(sorted(acts))})")
            self._check_symbols([expr], f"simulation {name!r} input {key}", allow_speeds=True)
        if not (math.isfinite(float(duration)) and float(duration) > 0):
            raise ModelError(f"simulation {name!r}: duration must be a positive number of seconds")
        values = {**(initial or {}), **(speeds or {})}
        bad = [k for k, v in values.items() if not math.isfinite(float(v))]
        if bad:
            raise ModelError(f"simulation {name!r}: values of {bad} must be finite")
        self.simulations[name] = SimulationSpec(name, float(duration), {k: float(v) for k, v in (initial or {}).items()},
                                                {k: float(v) for k, v in (speeds or {}).items()},
                                                {k: sp.sympify(v) for k, v in (inputs or {}).items()})

    # -- queries --------------------------------------------------------------------------
    def parameter_values(self) -> dict:
        return {p.symbol: p.value for p in self.parameters}

    def coordinate_names(self) -> list:
        return [c.name for c in self.coordinates]

    def chain(self, frame: str) -> list:
        """Frames from the base down to ``frame`` (base excluded)."""
        out = []
        while frame != BASE:
            out.append(frame)
            frame = self.frames[frame].parent
        return out[::-1]

    def pose(self, frame: str, start: str = BASE) -> Transform:
        """``N_T_frame`` as a product of the local transformations along the chain (eq. 5), or
        ``start_T_frame`` from a frame ``start`` on that chain."""
        chain = self.chain(frame)
        T = Transform()
        for f in chain[chain.index(start) + 1:] if start != BASE else chain:
            T = T * self.frames[f].transform
        return T

    def relative_pose(self, frame_a: str, frame_b: str) -> Transform:
        """``a_T_b = (K_T_a)⁻¹ K_T_b`` through the last frame ``K`` the two chains share: what the
        chains have in common cancels before it is written (numeric placements do not cancel in
        ``(N_T_a)⁻¹ N_T_b``)."""
        a, b = self.chain(frame_a), self.chain(frame_b)
        shared = [fa for fa, fb in zip(a, b) if fa == fb]
        start = shared[-1] if shared else BASE
        return self.pose(frame_a, start).inv() * self.pose(frame_b, start)

"""The description layer: a :class:`Mechanism` is plain data, nothing is derived here.

It holds what the paper uses to describe a mechanism (§2): coordinates with
roles (§2.2), parameters, frames by homogeneous transformations (eq. 3-5),
bodies, loop closures (eq. 5) and other constraints (eq. 1-2), generalised speed
definitions (eq. 8-9), loads and actuators.  Every method validates what it is
given and raises :class:`~loopdyn.errors.ModelError` naming the culprit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import sympy as sp

from .errors import ModelError
from .transforms import Transform

ROLES = ("end_effector", "actuator", "auxiliary")
BASE = "N"
_LOOP_COMPONENTS = {
    "position": ("x", "y", "z"),
    "pose": ("x", "y", "z", "R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22"),
}
_COMPONENT_NAMES = _LOOP_COMPONENTS["pose"]


@dataclass(frozen=True)
class Coordinate:
    name: str
    symbol: sp.Symbol
    role: str
    guess: float = 0.0     # reference assembly: picks the branch
    unit: str = ""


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
    """Closure ``N_T_a = N_T_b`` (eq. 5) restricted to ``components`` (names from 'x'..'R22')."""

    name: str
    frame_a: str
    frame_b: str
    components: tuple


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


@dataclass(frozen=True)
class Gravity:
    vector: sp.Matrix      # [m/s²] in the base frame


@dataclass(frozen=True)
class PointForce:
    """Force ``vector(q, u, t)`` [N] (base components) at ``point`` of ``frame``, minus on ``reaction``."""

    name: str
    frame: str
    point: sp.Matrix
    vector: sp.Matrix
    reaction: str | None = None
    reaction_point: sp.Matrix | None = None


@dataclass(frozen=True)
class BodyTorque:
    """Torque ``vector(q, u, t)`` [N m] (base components) on ``frame``, minus on ``reaction``."""

    name: str
    frame: str
    vector: sp.Matrix
    reaction: str | None = None


@dataclass(frozen=True)
class Spring:
    """Linear spring between two points: stiffness [N/m], free length [m]."""

    name: str
    frame_a: str
    point_a: sp.Matrix
    frame_b: str
    point_b: sp.Matrix
    stiffness: sp.Expr
    free_length: sp.Expr


@dataclass(frozen=True)
class JointSpring:
    """Spring on a joint variable ``g(q, t)``: force ``-k (g - rest)`` along ``∂g/∂q``."""

    name: str
    variable: sp.Expr
    stiffness: sp.Expr
    rest: sp.Expr = sp.Integer(0)


@dataclass(frozen=True)
class JointDamper:
    """Viscous friction on a (relative) joint rate ``ġ``: force ``-c ġ`` along ``∂g/∂q``."""

    name: str
    variable: sp.Expr
    damping: sp.Expr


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


_DUAL_UNIT = {"m": "N", "rad": "N m"}


def _vec3(value, what: str) -> sp.Matrix:
    try:
        v = sp.Matrix([sp.sympify(c) for c in value])
    except (TypeError, sp.SympifyError) as exc:
        raise ModelError(f"{what}: expected three components, got {value!r}") from exc
    if v.shape != (3, 1):
        raise ModelError(f"{what}: expected three components, got {len(v)}")
    return v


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

    def coordinate(self, name: str, role: str | None = None, guess: float = 0.0, unit: str = "") -> sp.Symbol:
        """Declare a coordinate ``q_i`` with its role (§2.2) and a guess for the reference assembly."""
        self._check_new_name(name)
        if role not in ROLES:
            raise ModelError(f"coordinate {name!r} needs a role, one of {', '.join(ROLES)} (got {role!r})")
        if not math.isfinite(float(guess)):
            raise ModelError(f"coordinate {name!r}: guess must be finite, got {guess!r}")
        sym = sp.Symbol(name, real=True)
        self.coordinates.append(Coordinate(name, sym, role, float(guess), unit))
        return sym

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
    def frame(self, name: str, parent: str = BASE, transform: Transform | None = None) -> str:
        """Frame ``name`` placed by ``parent_T_name`` (eq. 4); returns the name."""
        if not isinstance(name, str) or not name.isidentifier() or name == BASE or name in self.frames:
            raise ModelError(f"frame name {name!r} must be a new identifier other than {BASE!r}")
        self._need_frame(parent, f"frame {name!r}: parent")
        transform = transform if transform is not None else Transform()
        if not isinstance(transform, Transform):
            raise ModelError(f"frame {name!r}: transform must be built from rot_*/trans, got {type(transform).__name__}")
        self._check_symbols([sp.Matrix(list(transform.free_symbols))], f"frame {name!r} transform")
        self.frames[name] = Frame(name, parent, transform)
        return name

    def _need_frame(self, name: str, what: str) -> None:
        if name != BASE and name not in self.frames:
            raise ModelError(f"{what} {name!r} does not exist (known: {', '.join([BASE, *self.frames])})")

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

    def point_mass(self, name: str, frame: str, mass, position=(0, 0, 0)) -> None:
        """A particle of ``mass`` [kg] at ``position`` [m] in ``frame``."""
        self.body(name, frame, mass, position, sp.zeros(3, 3))

    def _validate_inertial(self, name: str, mass, inertia: sp.Matrix) -> None:
        values = self.parameter_values()
        m = float(mass.subs(values)) if mass.free_symbols <= set(values) else None
        if m is not None and not (math.isfinite(m) and m >= 0):
            raise ModelError(f"body {name!r}: mass must be finite and non-negative, got {m}")
        if inertia.free_symbols <= set(values):
            import numpy as np
            I = np.array(inertia.subs(values), dtype=float)
            if not np.allclose(I, I.T, atol=1e-12 * max(1.0, abs(I).max())):
                raise ModelError(f"body {name!r}: inertia must be symmetric, got {I.tolist()}")
            eig = np.linalg.eigvalsh(I)
            if eig.min() < -1e-12 * max(1.0, abs(eig).max()):
                raise ModelError(f"body {name!r}: inertia must be positive semi-definite (eigenvalues {eig})")
            a, b, c = sorted(eig)
            if c > a + b + 1e-12 * max(1.0, c):
                raise ModelError(f"body {name!r}: inertia: principal moments {eig} violate the triangle inequality")

    # -- constraints ----------------------------------------------------------------------
    def loop(self, frame_a: str, frame_b: str, components="position", name: str | None = None) -> None:
        """Close a loop: ``frame_a`` and ``frame_b`` (reached by two chains) coincide (eq. 5).

        ``components``: 'pose' (all 12 entries of the 3×4 part of T), 'position', or a list
        such as ``['x', 'y']`` or ``['x', 'R01']`` (the base-frame components that must agree).
        """
        self._need_frame(frame_a, "loop: frame")
        self._need_frame(frame_b, "loop: frame")
        if frame_a == frame_b:
            raise ModelError(f"loop closure between frame {frame_a!r} and itself closes nothing")
        comps = _LOOP_COMPONENTS.get(components, components) if isinstance(components, str) else tuple(components)
        bad = [c for c in comps if c not in _COMPONENT_NAMES]
        if bad or not comps:
            raise ModelError(f"loop {frame_a!r}-{frame_b!r}: unknown components {bad}; use 'pose', 'position' "
                             f"or a list from {', '.join(_COMPONENT_NAMES)}")
        self.loops.append(Loop(name or f"{frame_a}={frame_b}", frame_a, frame_b, tuple(comps)))

    def constraint(self, expr, name: str | None = None) -> None:
        """A holonomic constraint ``f(q, t) = 0`` (eq. 1)."""
        expr = sp.sympify(expr)
        self._check_symbols([expr], f"constraint {name or expr}")
        self.constraints.append(HolonomicConstraint(name or str(expr), expr))

    def nonholonomic_constraint(self, coefficients: dict, rhs=0, name: str | None = None) -> None:
        """A simple non-holonomic constraint ``Σ_j a_j(q) q̇_j + b = 0`` (eq. 2); keys are coordinate names."""
        coeffs = {self.symbol(k): sp.sympify(v) for k, v in coefficients.items()}
        self._check_symbols([*coeffs.values(), rhs], f"non-holonomic constraint {name}")
        self.nonholonomic.append(NonholonomicConstraint(name or f"nh{len(self.nonholonomic)}", coeffs, sp.sympify(rhs)))

    def set_speeds(self, X=None, y=None, V=None, w=None) -> None:
        """Define ``u = X q̇ + y`` (eq. 8) or ``q̇ = V u + w`` (eq. 9); default ``u = q̇``."""
        n = len(self.coordinates)
        if (X is None) == (V is None):
            raise ModelError("set_speeds: give exactly one of X (u = X q̇ + y) or V (q̇ = V u + w)")
        mats = {k: (None if v is None else sp.Matrix(v)) for k, v in dict(X=X, y=y, V=V, w=w).items()}
        for k, v in mats.items():
            if v is not None and v.shape not in ((n, n), (n, 1)):
                raise ModelError(f"set_speeds: {k} has shape {v.shape}, expected ({n}, {n}) or ({n}, 1)")
            if v is not None:
                self._check_symbols([v], f"set_speeds {k}")
        self.speeds = Speeds(**mats)

    # -- loads ----------------------------------------------------------------------------
    def gravity(self, vector) -> None:
        """Uniform gravity [m/s²] in base components, acting on every body."""
        v = _vec3(vector, "gravity")
        self._check_symbols([v], "gravity")
        self.loads.append(Gravity(v))

    def force(self, frame: str, vector, point=(0, 0, 0), reaction: str | None = None,
              reaction_point=(0, 0, 0), name: str | None = None) -> None:
        """Force [N] (base components, may depend on q, u, t) at ``point`` of ``frame``."""
        self._need_frame(frame, "force: frame")
        if reaction is not None:
            self._need_frame(reaction, "force: reaction frame")
        v = _vec3(vector, f"force on {frame}")
        self._check_symbols([v], f"force on {frame}", allow_speeds=True)
        self.loads.append(PointForce(name or f"force_{frame}", frame, _vec3(point, "force point"), v,
                                     reaction, _vec3(reaction_point, "force reaction point")))

    def torque(self, frame: str, vector, reaction: str | None = None, name: str | None = None) -> None:
        """Torque [N m] (base components, may depend on q, u, t) on ``frame``, opposite on ``reaction``."""
        self._need_frame(frame, "torque: frame")
        if reaction is not None:
            self._need_frame(reaction, "torque: reaction frame")
        v = _vec3(vector, f"torque on {frame}")
        self._check_symbols([v], f"torque on {frame}", allow_speeds=True)
        self.loads.append(BodyTorque(name or f"torque_{frame}", frame, v, reaction))

    def spring(self, frame_a: str, point_a, frame_b: str, point_b, stiffness, free_length,
               name: str | None = None) -> None:
        """Linear spring [N/m] with free length [m] between a point of ``frame_a`` and one of ``frame_b``."""
        self._need_frame(frame_a, "spring: frame")
        self._need_frame(frame_b, "spring: frame")
        k, l0 = sp.sympify(stiffness), sp.sympify(free_length)
        self._check_symbols([k, l0], "spring")
        self.loads.append(Spring(name or f"spring_{frame_a}_{frame_b}", frame_a, _vec3(point_a, "spring point"),
                                 frame_b, _vec3(point_b, "spring point"), k, l0))

    def joint_spring(self, variable, stiffness, rest=0, name: str | None = None) -> None:
        """Spring on a joint variable ``g(q)`` (a coordinate or relative angle): ``-k (g - rest)``."""
        g, k, r = (sp.sympify(x) for x in (variable, stiffness, rest))
        self._check_symbols([g, k, r], f"joint spring {name or g}")
        self.loads.append(JointSpring(name or f"spring_{g}", g, k, r))

    def joint_damper(self, variable, damping, name: str | None = None) -> None:
        """Viscous friction [N s/m or N m s/rad] on the rate of a joint variable ``g(q)``."""
        g, c = sp.sympify(variable), sp.sympify(damping)
        self._check_symbols([g, c], f"joint damper {name or g}")
        self.loads.append(JointDamper(name or f"damper_{g}", g, c))

    def actuator(self, name: str, joint=None, frame: str | None = None, direction=None, point=(0, 0, 0),
                 torque: bool = False, reaction: str | None = None, reaction_point=(0, 0, 0),
                 unit: str | None = None) -> sp.Symbol:
        """Declare an input ``τ``: along a joint variable (``joint=``), or as a force along ``direction``
        at ``point`` of ``frame`` (a torque about ``direction`` when ``torque=True``).

        ``unit`` defaults to N or N m: dual to the joint coordinate's unit, or by kind.
        """
        self._check_new_name(name)
        sym = sp.Symbol(name, real=True)
        if joint is not None:
            g = sp.sympify(joint)
            self._check_symbols([g], f"actuator {name!r}")
            if unit is None:
                units = {c.unit for c in self.coordinates if c.symbol in g.free_symbols}
                unit = _DUAL_UNIT.get(units.pop(), "") if len(units) == 1 else ""
            act = Actuator(name, sym, "joint", variable=g, unit=unit)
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
                           unit=unit if unit is not None else ("N m" if torque else "N"))
        self.actuators.append(act)
        return sym

    # -- studies --------------------------------------------------------------------------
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

    def pose(self, frame: str) -> Transform:
        """``N_T_frame`` as a product of the local transformations along the chain (eq. 5)."""
        T = Transform()
        for f in self.chain(frame):
            T = T * self.frames[f].transform
        return T

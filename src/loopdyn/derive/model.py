"""``derive(mechanism) -> SymbolicModel``: the symbolic layer, unreduced and small."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..errors import ModelError, SingularConfigurationError
from ..mechanism import Mechanism
from .constraints import eliminate_trivial, raw_rows, select_constraints
from .kane import kane
from .kinematics import Kinematics

# operations of the eliminated Ĵ past which the symbolic B is refused: 2RSS+PPaP's elimination stays
# under 350 (B printed in 2 s), the 3-RRR's reaches 2142 (its first entry alone simplifies for minutes)
B_MAX_OPS = 2000


def coordinate_index(model_name: str, coordinate_names, names) -> list:
    """Indices of the coordinates ``names`` (names or symbols) among ``coordinate_names``."""
    table = {name: i for i, name in enumerate(coordinate_names)}
    try:
        return [table[str(x)] for x in names]
    except KeyError as exc:
        raise ModelError(f"{exc.args[0]!r} is not a coordinate of {model_name!r} "
                         f"(coordinates: {', '.join(table)})") from None


@dataclass
class ConstraintReport:
    """What happened to the constraint equations (labels name loop and component)."""

    eliminated: list          # (coordinate name, replacement, row label): trivial q_i = ±q_j + c
    vanishing: list           # labels of rows identically zero (e.g. rotation rows of a translating chain)
    selected: list            # labels of the independent rows kept, in order
    redundant: list           # labels of the rows found dependent on the selected ones


@dataclass
class SymbolicModel:
    """The symbolic model: ``f, J, w, bias, M, h, Q`` over all n coordinates and speeds.

    Shapes: ``f`` (m_h, 1), ``Phi_q`` (m_h, n), ``J`` (m, n), ``w`` (m, 1), ``bias`` (m, 1),
    ``V`` (n, n), ``wk`` (n, 1), ``M`` (n, n), ``h`` (n, 1), ``Q`` (n, k).  ``m = m_h + m_nh``.
    """

    name: str
    coordinates: tuple            # SymPy symbols q, in order
    speeds: tuple                 # SymPy symbols u
    roles: tuple                  # role of each coordinate
    units: tuple                  # SI unit of each coordinate ('m', 'rad', …)
    inputs: tuple                 # SymPy symbols τ
    input_units: tuple            # SI unit of each input ('N', 'N m', …)
    t: sp.Symbol
    parameters: dict              # symbol -> default value
    f: sp.Matrix
    Phi_q: sp.Matrix
    J: sp.Matrix
    w: sp.Matrix
    bias: sp.Matrix
    V: sp.Matrix
    wk: sp.Matrix
    M: sp.Matrix
    h: sp.Matrix
    Q: sp.Matrix
    U: sp.Expr
    dissipation: sp.Expr
    points: dict                  # name -> (3, 1) base position of frame origins and centres of mass
    segments: list                # (point name, point name) pairs for stick figures
    ee_partials: sp.Matrix | None  # (6, n): partial angular (body) and linear velocities of the end-effector
    constraints: ConstraintReport
    guess: np.ndarray             # reference assembly (coordinates' guesses)
    timings: dict = field(default_factory=dict)
    mechanism: Mechanism | None = None
    rotations: dict = field(default_factory=dict)   # frame -> (3, 3) N_R_frame of loops closed in rotation

    @property
    def coordinate_names(self) -> list:
        return [str(q) for q in self.coordinates]

    @property
    def input_names(self) -> list:
        return [str(a) for a in self.inputs]

    @property
    def n(self) -> int:
        return len(self.coordinates)

    @property
    def m(self) -> int:
        return self.J.shape[0]

    def index(self, names) -> list:
        """Indices of coordinates given by name (or symbol)."""
        return coordinate_index(self.name, [str(q) for q in self.coordinates], names)

    def B(self, independent, progress=None, max_ops: int = B_MAX_OPS) -> sp.Matrix:
        """Symbolic ``B`` of eq. (12) for the independent speeds named, for display only.

        Solves ``Ĵ B_dep = -J_ind`` by Gaussian elimination (no explicit inverse), then
        simplifies each entry, reporting each step to ``progress`` (a callable taking a line).
        Refused with :class:`ModelError` as soon as the eliminated matrix exceeds ``max_ops``
        operations (``sympy.count_ops``): unchecked, the elimination swells (20×20: minutes)
        and simplifying the result takes minutes to hours (the delta's: 62 974 operations);
        the numeric ``B`` (:func:`loopdyn.partition`) is what the algorithms use.
        """
        say = progress or (lambda msg: None)
        ind = self.index(independent)
        dep = [i for i in range(self.n) if i not in ind]
        if len(dep) != self.m:
            raise ModelError(f"{len(ind)} independent speeds given, the system has {self.n - self.m}")
        names = [self.coordinate_names[i] for i in dep]
        Bdep = _bounded_solve(self.J[:, dep], -self.J[:, ind], max_ops, say, names, self.name)
        B = sp.zeros(self.n, len(ind))
        for k, i in enumerate(ind):
            B[i, k] = 1
        for r, i in enumerate(dep):
            for k in range(len(ind)):
                say(f"B: simplifying entry {r * len(ind) + k + 1}/{len(dep) * len(ind)}")
                B[i, k] = sp.simplify(Bdep[r, k])
        return B

    def count_ops(self) -> int:
        """``sympy.count_ops`` of ``M``, ``h``, ``J`` and the bias together (before CSE)."""
        return int(sum(sp.count_ops(e) for mat in (self.M, self.h, self.J, self.bias) for e in mat))

    def _repr_html_(self) -> str:
        """A notebook's view: coordinates with roles and units, inputs, constraints, dof."""
        import html
        esc = lambda x: html.escape(str(x))          # noqa: E731
        coords = "".join(f"<tr><td>{esc(q)}</td><td>{esc(r)}</td><td>{esc(u)}</td></tr>"
                         for q, r, u in zip(self.coordinate_names, self.roles, self.units))
        inputs = ", ".join(f"{esc(a)} [{esc(u)}]" for a, u in zip(self.input_names, self.input_units)) or "none"
        rep = self.constraints
        return (f"<div><b>SymbolicModel {esc(self.name)}</b>: n = {self.n} coordinates, m = {self.m} independent "
                f"constraints, n - m = {self.n - self.m} independent speeds; inputs: {inputs}<br>"
                f"constraints selected: {esc(', '.join(rep.selected) or 'none')}"
                + "".join(f"; trivial {esc(row)}: {esc(name)} = {esc(repl)} (eliminated)"
                          for name, repl, row in rep.eliminated)
                + "<table><tr><th>coordinate</th><th>role</th><th>unit</th></tr>" + coords + "</table></div>")

    def _repr_latex_(self) -> str:
        """A notebook's LaTeX view: the constraints ``f(q) = 0`` and ``J u + w = 0`` (eq. 10)."""
        from .latex import latex
        u = sp.Matrix(self.speeds)
        return (r"$\displaystyle \begin{aligned} f(q) &= " + latex(self.f) + r" = 0 \\ J &= " + latex(self.J)
                + r", \quad J u + w = 0,\quad u = " + latex(u.T) + r"^{\mathsf{T}} \end{aligned}$")

    def latex(self, what: str = "J") -> str:
        """LaTeX of the matrix ``what`` ('f', 'J', 'M', …): a bmatrix, names upright, sin² + cos² folded."""
        from .latex import latex
        return latex(getattr(self, what))


def _bounded_solve(A: sp.Matrix, R: sp.Matrix, max_ops: int, say, names, model_name) -> sp.Matrix:
    """``X`` with ``A X = R`` by Gaussian elimination, the pivot of each column the smallest
    structurally non-zero entry; :class:`ModelError` once the entries' operations pass ``max_ops``,
    :class:`SingularConfigurationError` when a column has no pivot (``A`` singular)."""
    m, p = A.shape[0], R.shape[1]
    rows = [list(A.row(i)) + list(R.row(i)) for i in range(m)]
    ops = [[sp.count_ops(e) for e in row] for row in rows]
    symbols = sorted(A.free_symbols | R.free_symbols, key=str)
    rng = np.random.default_rng(0)
    points = [{s: sp.Float(v) for s, v in zip(symbols, rng.uniform(0.3, 1.3, len(symbols)))} for _ in range(2)]

    def nonzero(e) -> bool:
        # not identically zero: structurally, and at one of two generic points (catches sin² + cos² - 1)
        return e != 0 and any(abs(complex(e.xreplace(pt).evalf())) > 1e-9 for pt in points)

    def check(stage):
        total = sum(map(sum, ops))
        if total > max_ops:
            raise ModelError(f"the symbolic B of {model_name!r} passes {max_ops} operations ({total} at {stage} "
                             f"of the {m}×{m} Ĵ): use the numeric B, loopdyn.partition(model, q, independent).B, "
                             "or print J and M alone (--only J,M)")
    for k in range(m):
        say(f"B: elimination, column {k + 1}/{m}")
        candidates = [r for r in range(k, m) if nonzero(rows[r][k])]
        if not candidates:
            raise SingularConfigurationError(f"Ĵ (the columns of J of the dependent speeds {', '.join(names)})",
                                             float("inf"))
        r = min(candidates, key=lambda i: ops[i][k])
        rows[k], rows[r], ops[k], ops[r] = rows[r], rows[k], ops[r], ops[k]
        for r in range(k + 1, m):
            if rows[r][k] != 0:            # eliminated even if zero at the points: no harm, exact
                factor = rows[r][k] / rows[k][k]
                rows[r] = [0] * (k + 1) + [a - factor * b for a, b in zip(rows[r][k + 1:], rows[k][k + 1:])]
                ops[r] = [sp.count_ops(e) for e in rows[r]]
        check(f"column {k + 1}")
    X = [[0] * p for _ in range(m)]
    for i in reversed(range(m)):                  # back substitution
        for c in range(p):
            X[i][c] = (rows[i][m + c] - sum(rows[i][j] * X[j][c] for j in range(i + 1, m))) / rows[i][i]
        ops[i] = [sp.count_ops(e) for e in X[i]]
        check(f"row {i + 1} of the back substitution")
    return sp.Matrix(X)


def _speed_definition(mech: Mechanism, q, subs):
    """``q̇ = V u + wk`` (eq. 9); with ``u = X q̇ + y`` given, solve ``X V = I`` by LU once."""
    n = len(q)
    sp_ = mech.speeds
    if _speeds_are_rates(mech):
        return sp.eye(n), sp.zeros(n, 1)
    if subs:
        raise ModelError("custom generalised speeds cannot be combined with eliminated trivial coordinates "
                         f"({', '.join(map(str, subs))}); declare the coordinates without the trivial constraint")
    if sp_.V is not None:
        return sp_.V, sp_.w if sp_.w is not None else sp.zeros(n, 1)
    X = sp_.X
    V = X.LUsolve(sp.eye(n)).applyfunc(sp.simplify)
    y = sp_.y if sp_.y is not None else sp.zeros(n, 1)
    return V, (-V * y).applyfunc(sp.simplify)


def _speeds_are_rates(mech: Mechanism) -> bool:
    """Whether the generalised speeds are the coordinates' rates, u = q̇ (V = I in eq. 9)."""
    return mech.speeds.X is None and mech.speeds.V is None


def _incidence(hol, nh, q) -> int:
    """The entries of J = [Φ_q; A] (eq. 10 with u = q̇) not structurally zero, from the coordinates
    each constraint row holds (before J is formed: what the native build's path is chosen by)."""
    coords = set(q)
    return (sum(len(r.expr.free_symbols & coords) for r in hol)
            + sum(sum(1 for s, c in coef.items() if s in coords and c != 0) for _, coef, _ in nh))


def _stick_figure(mech: Mechanism, kin: Kinematics):
    points, segments = {"N": sp.zeros(3, 1)}, []
    for name, frame in mech.frames.items():
        points[name] = kin.pose(name).p
        segments.append((frame.parent, name))
    for body in mech.bodies:
        key = f"{body.name}*"
        points[key] = kin.point(body.frame, body.com)
        segments.append((body.frame, key))
    return points, segments


def derive(mech: Mechanism, seed: int = 0, progress=None, dimensions=None) -> "SymbolicModel":
    """Derive the symbolic model of ``mech``.

    ``progress``: optional callable receiving one line per stage (for the CLI).  ``dimensions``:
    optional callable receiving ``(n, m, m_h, k, nonzeros of J)`` as soon as the constraints are
    selected (the native build starts its runtime's compiler then, when the model keeps the dense
    path: :func:`loopdyn.native.library.prepare`; J's nonzeros None with speeds other than q̇).  The
    model keeps a frozen deep copy of ``mech`` as ``model.mechanism``; ``mech`` itself stays editable.
    """
    say = progress or (lambda msg: None)
    if not isinstance(mech, Mechanism):
        raise ModelError(f"derive: expected a Mechanism, got {type(mech).__name__}")
    mech = mech.frozen()     # the model keeps this snapshot: editing the user's object cannot change it
    rng = np.random.default_rng(seed)
    if not mech.coordinates:
        raise ModelError(f"mechanism {mech.name!r} has no coordinates")
    timings, t0 = {}, time.perf_counter()

    say("constraints: loop closures (eq. 5)")
    rows, subs, eliminated, vanishing = eliminate_trivial(raw_rows(mech), mech, rng)
    coords = [c for c in mech.coordinates if c.symbol not in subs]
    q = [c.symbol for c in coords]
    u = [sp.Symbol(f"u_{c.name}", real=True) for c in coords]
    u_subs = {sp.Symbol(f"u_{name}", real=True): sp.diff(repl, mech.t) + sum(
        sp.diff(repl, qj) * uj for qj, uj in zip(q, u)) for name, repl, _ in eliminated}
    all_subs = {**subs, **u_subs}
    nh_rows = [(r.name, {k.xreplace(subs): v.xreplace(subs) for k, v in r.coefficients.items()},
                r.rhs.xreplace(subs)) for r in mech.nonholonomic]
    kept, dropped = select_constraints(rows, nh_rows, q, mech, subs, rng)
    labels = [r.label for r in rows] + [r[0] for r in nh_rows]
    report = ConstraintReport(eliminated, vanishing, [labels[i] for i in kept], [labels[i] for i in dropped])
    hol = [rows[i] for i in kept if i < len(rows)]
    nh = [nh_rows[i - len(rows)] for i in kept if i >= len(rows)]
    if dimensions is not None:          # J's nonzeros known here for u = q̇ only (V = I, eq. 9)
        dimensions(len(q), len(kept), len(hol), len(mech.actuators),
                   _incidence(hol, nh, q) if _speeds_are_rates(mech) else None)
    timings["constraints"] = time.perf_counter() - t0

    say("kinematics: J, w and the bias (eq. 10)")
    V, wk = _speed_definition(mech, q, subs)
    kin = Kinematics(mech, q, u, V, wk, all_subs)
    f = sp.Matrix([r.expr for r in hol]) if hol else sp.zeros(0, 1)
    Phi_q = kin.graph.jacobian(f, q) if hol else sp.zeros(0, len(q))
    A = sp.Matrix([[coef.get(qj, 0) for qj in q] for _, coef, _ in nh]) if nh else sp.zeros(0, len(q))
    b = sp.Matrix([rhs for _, _, rhs in nh]) if nh else sp.zeros(0, 1)
    J = sp.Matrix.vstack(kin.product(Phi_q, V), A * V)           # eq. (10)
    w = sp.Matrix.vstack(kin.product(Phi_q, wk) + kin.graph.jacobian(f, [mech.t]), A * wk + b)
    bias = kin.rate_vector(kin.product(J, sp.Matrix(u)) + w)     # J̇u + ẇ
    timings["kinematics"] = time.perf_counter() - timings["constraints"] - t0

    say("Kane's equations: M, h, Q (eq. 13-17)")
    terms = kane(kin)
    points, segments = _stick_figure(mech, kin)
    ee = None
    if mech.end_effector is not None:
        ee = sp.Matrix.vstack(kin.partials(kin.omega(mech.end_effector)),
                              kin.partials(kin.point_velocity(mech.end_effector, (0, 0, 0))))
    timings["kane"] = time.perf_counter() - t0 - timings["constraints"] - timings["kinematics"]
    return SymbolicModel(
        name=mech.name, coordinates=tuple(q), speeds=tuple(u), roles=tuple(c.role for c in coords),
        units=tuple(c.unit for c in coords), inputs=tuple(a.symbol for a in mech.actuators),
        input_units=tuple(a.unit for a in mech.actuators), t=mech.t,
        parameters={p.symbol: p.value for p in mech.parameters},
        f=f, Phi_q=Phi_q, J=J, w=w, bias=bias, V=V, wk=wk, M=terms.M, h=terms.h, Q=terms.Q,
        U=terms.U, dissipation=terms.dissipation, points=points, segments=segments, ee_partials=ee,
        constraints=report, guess=np.array([c.guess for c in coords], dtype=float), timings=timings,
        mechanism=mech, rotations=_loop_rotations(mech, kin),
    )


def _loop_rotations(mech, kin) -> dict:
    """``N_R_a`` of every loop closed on rotation components or relative ones (and ``N_R_b`` on relative
    rotations), for its transmitted force and moment."""
    frames = [f for loop in mech.loops for f, used in
              ((loop.frame_a, any(c.startswith(("R", "a.")) for c in loop.components)),
               (loop.frame_b, any(c.startswith("a.R") for c in loop.components))) if used]
    return {f: kin.pose(f).R for f in dict.fromkeys(frames)}

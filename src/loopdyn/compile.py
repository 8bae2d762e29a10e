"""``compile(model, params) -> NumericModel``: CSE and code generation.

Each group of outputs (position, velocity, dynamics, …) becomes one generated function
whose common sub-expressions are shared across all its outputs.  One CSE is printed
three times: a batched Python variant over a leading sample axis (NumPy ufuncs, a whole
trajectory per call), a scalar Python variant on floats (``math``), and C (see
:mod:`loopdyn.native`), built into machine code at first use.  No SymPy at run time.
"""
from __future__ import annotations

import builtins
import functools
import marshal
import math
import pickle
from dataclasses import dataclass

import numpy as np
import sympy as sp
from sympy.core.relational import Relational
from sympy.functions.elementary.piecewise import ExprCondPair
from sympy.logic.boolalg import BooleanAtom
from sympy.printing.pycode import PythonCodePrinter

from .derive.graphs import Differentiator, Substitution
from .derive.model import SymbolicModel, coordinate_index
from .errors import ModelError
from .native.codegen import NATIVE_GROUPS, c_functions, c_source, patterns

# The functions the code generator prints, identically on every path (batched NumPy, scalar
# Python, C in double and long double), by their SymPy names.  Model files offer the same ones
# (loopdyn.io.expressions.FUNCTIONS, lower-case; Piecewise written ``where``); anything else is
# refused at compile time.  Piecewise conditions are relations combined by And, Or, Not.
FUNCTIONS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "asin": sp.asin, "acos": sp.acos, "atan": sp.atan,
    "atan2": sp.atan2, "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh, "exp": sp.exp, "log": sp.log,
    "sqrt": sp.sqrt, "Abs": sp.Abs, "sign": sp.sign, "Max": sp.Max, "Min": sp.Min, "Heaviside": sp.Heaviside,
    "Piecewise": sp.Piecewise,
}
_ELEMENTARY = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log", "sqrt")
_CLASSES = tuple(f for f in FUNCTIONS.values() if isinstance(f, type))     # sqrt is a Pow
_NODES = (sp.Symbol, sp.Number, sp.NumberSymbol, sp.Add, sp.Mul, sp.Pow, ExprCondPair, Relational, sp.And, sp.Or,
          sp.Not, BooleanAtom) + _CLASSES


def _sorted(args):
    """Arguments of an unordered construct (Max, And, …) in a fixed order: the printed code must
    not depend on the hash seed."""
    return sorted(args, key=sp.default_sort_key)


class _Printer(PythonCodePrinter):
    """Expressions that are valid Python and C alike: bare function names, floats to the last
    bit, small integer powers as products and other powers as ``pow``.  What has no common
    syntax is a call of a helper each target defines (``ld_select``, ``ld_and``, ``ld_sign``,
    ``ld_heaviside``, ``fmax``, ``ld_nan`` …: the namespaces below and the C header of
    :mod:`loopdyn.native.codegen`)."""

    def __init__(self):
        super().__init__({"fully_qualified_modules": False, "inline": True})

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Rational(self, expr):
        return repr(float(expr))

    def _print_Half(self, expr):
        return "0.5"

    def _print_NumberSymbol(self, expr):
        return repr(float(expr))

    _print_Pi = _print_Exp1 = _print_NumberSymbol

    def _print_NaN(self, expr):
        return "ld_nan"

    def _print_Infinity(self, expr):
        return "ld_inf"

    def _print_NegativeInfinity(self, expr):
        return "(-ld_inf)"

    def _print_BooleanTrue(self, expr):
        return "1"

    def _print_BooleanFalse(self, expr):
        return "0"

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.args
        b = self._print(base) if base.is_Symbol else f"({self._print(base)})"
        if exp.is_Integer and 1 <= abs(int(exp)) <= 4:
            product = "*".join([b] * abs(int(exp)))
            return f"({product})" if exp > 0 else f"(1.0/({product}))"
        if exp == sp.S.Half:
            return f"sqrt({self._print(base)})"
        if exp == -sp.S.Half:
            return f"(1.0/sqrt({self._print(base)}))"
        return f"pow({self._print(base)}, {self._print(exp)})"

    def _fold(self, helper, args):
        out = None
        for a in _sorted(args):
            out = self._print(a) if out is None else f"{helper}({out}, {self._print(a)})"
        return out

    def _print_Max(self, expr):
        return self._fold("fmax", expr.args)

    def _print_Min(self, expr):
        return self._fold("fmin", expr.args)

    def _print_And(self, expr):
        return self._fold("ld_and", expr.args)

    def _print_Or(self, expr):
        return self._fold("ld_or", expr.args)

    def _print_Not(self, expr):
        return f"ld_not({self._print(expr.args[0])})"

    def _print_Relational(self, expr):
        return f"({self._print(expr.lhs)} {expr.rel_op} {self._print(expr.rhs)})"

    def _print_sign(self, expr):
        return f"ld_sign({self._print(expr.args[0])})"

    def _print_Heaviside(self, expr):
        h0 = expr.args[1] if len(expr.args) > 1 else sp.S.Half     # SymPy's value at 0
        return f"ld_heaviside({self._print(expr.args[0])}, {self._print(h0)})"

    def _print_Piecewise(self, expr):
        """Nested selections, first true condition wins; NaN where no condition holds."""
        pairs = list(expr.args)
        out = "ld_nan"
        if pairs[-1].cond == sp.true:
            out = self._print(pairs.pop().expr)
        for e, c in reversed(pairs):
            out = f"ld_select({self._print(c)}, {self._print(e)}, {out})"
        return out


def _unsupported(exprs) -> set:
    """Names of the functions (and other constructs) in ``exprs`` the code generator cannot print."""
    bad = set()
    for e in exprs:
        nodes = sp.preorder_traversal(e)
        for node in nodes:
            if not isinstance(node, _NODES) or node is sp.zoo:
                bad.add(str(node) if node.is_Atom else node.func.__name__)
                nodes.skip()
    return bad


def _check_functions(group: str, outputs: list, exprs) -> None:
    """Refuse, naming the group, the outputs and the functions, what has no compiled form."""
    bad = _unsupported(exprs)
    if not bad:
        return
    where = [label for label, mat, _ in outputs if _unsupported([mat] if not isinstance(mat, sp.MatrixBase) else
                                                                  [e for e in mat if e != 0])]
    hint = (" (DiracDelta is the derivative of sign, Heaviside, or at one remove Abs, Max and Min: such a "
            "function in a constraint or a transform is differentiated twice for J and its rate; use Piecewise "
            "(where) or a smooth form such as tanh there)" if "DiracDelta" in bad else "")
    raise ModelError(f"group {group!r} ({', '.join(where)}): {', '.join(sorted(bad))} cannot be compiled{hint}; "
                     f"supported: {', '.join(FUNCTIONS)}, with Piecewise conditions made of "
                     "relations, And, Or, Not")


def _select(c, a, b):
    return a if c else b


def _sign(x):
    return 1.0 if x > 0 else -1.0 if x < 0 else x        # 0 and NaN as themselves, like np.sign


def _heaviside(x, h0):
    return 1.0 if x > 0 else 0.0 if x < 0 else h0 if x == 0 else x


def _fmax(a, b):
    return b if a < b or a != a else a                  # C's fmax: a NaN argument loses


def _fmin(a, b):
    return b if b < a or a != a else a


# the helpers and functions each Python variant calls; the C header defines the same names
_MATH_NS = ({name: getattr(math, name) for name in _ELEMENTARY}
            | {"abs": abs, "pow": math.pow, "fmax": _fmax, "fmin": _fmin, "ld_sign": _sign,
               "ld_heaviside": _heaviside, "ld_select": _select, "ld_and": lambda a, b: a and b,
               "ld_or": lambda a, b: a or b, "ld_not": lambda a: not a, "ld_nan": math.nan, "ld_inf": math.inf})
_NUMPY_NS = ({name: getattr(np, name) for name in _ELEMENTARY if hasattr(np, name)}
             | {"asin": np.arcsin, "acos": np.arccos, "atan": np.arctan, "atan2": np.arctan2,
                "abs": np.abs, "pow": np.power, "fmax": np.fmax, "fmin": np.fmin, "ld_sign": np.sign,
                "ld_heaviside": np.heaviside, "ld_select": np.where, "ld_and": np.logical_and,
                "ld_or": np.logical_or, "ld_not": np.logical_not, "ld_nan": np.nan, "ld_inf": np.inf})


@dataclass(frozen=True)
class _Reduced:
    """One group after CSE: ``repl`` (symbol, expression) pairs, the reduced non-zero entries,
    where each goes (output index, index strings), the output shapes and the op count."""

    repl: list                  # (symbol name, printed expression)
    reduced: list               # printed expressions
    where: list
    shapes: list
    ops: int


def _cse(group: str, outputs: list) -> _Reduced:
    """``outputs``: list of (label, SymPy matrix, shape) with shape () for scalars."""
    entries, where = [], []
    for k, (_, mat, shape) in enumerate(outputs):
        flat = [mat] if shape == () else list(mat)
        for idx, e in enumerate(flat):
            if e != 0:
                entries.append(e)
                where.append((k, [str(int(i)) for i in np.unravel_index(idx, shape)] if shape else []))
    repl, reduced = sp.cse(entries, symbols=sp.numbered_symbols("_x"), order="none")
    _check_functions(group, outputs, [e for _, e in repl] + reduced)
    ops = sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in reduced)
    printer = _Printer()
    return _Reduced([(str(sym), printer.doprint(e)) for sym, e in repl], [printer.doprint(e) for e in reduced],
                    where, [tuple(shape) for _, _, shape in outputs], ops)


def _python_sources(name: str, g: _Reduced, args: dict) -> tuple[str, str]:
    """Sources of ``def name(q, u, t, p)`` returning the output arrays, batched and scalar, from one
    printing of each expression.  ``args``: argument name -> the SymPy symbols it unpacks to
    (``t`` maps to one symbol; ``p``, the parameters, broadcasts against the samples)."""
    body = [f"    {sym} = {e}" for sym, e in g.repl]
    body += [f"    _o{k} = np.zeros(_shape + {shape!r}, _dtype)" for k, shape in enumerate(g.shapes)]
    ret = "    return " + ", ".join(f"_o{k}" for k in range(len(g.shapes))) + ("," if len(g.shapes) == 1 else "")
    first = next((a for a, syms in args.items() if a not in ("t", "p") and syms), None)

    def source(batched: bool) -> str:
        lines = [f"def {name}({', '.join(args)}):"]
        for arg, syms in args.items():
            if arg == "t":
                lines.append(f"    {syms[0]} = t")
            elif syms and batched:
                lines += [f"    {s} = {arg}[..., {i}]" for i, s in enumerate(syms)]
            elif syms:
                lines.append(f"    {', '.join(map(str, syms))}{',' if len(syms) == 1 else ''} = {arg}")
        # the batched outputs take the arguments' dtype: np.longdouble near singular positions
        lines += ([f"    _shape = np.broadcast_shapes({first}.shape[:-1], np.shape(t), p.shape[:-1])",
                   f"    _dtype = {first}.dtype"] if batched and first else ["    _shape = ()", "    _dtype = float"])
        lines += body
        for (k, idx), value in zip(g.where, g.reduced):
            key = ", ".join((["..."] if batched else []) + idx) or "..."
            lines.append(f"    _o{k}[{key}] = {value}")
        return "\n".join(lines + [ret]) + "\n"
    return source(True), source(False)


def _code(source: str, name: str):
    return builtins.compile(source, f"<loopdyn:{name}>", "exec")


def _function(code, name: str, batched: bool, selects: bool = False):
    """The function ``name`` from its code; ``selects``: the code holds Piecewise selections, whose
    branches NumPy evaluates everywhere (a branch not taken may warn of an invalid value)."""
    namespace = dict(_NUMPY_NS if batched else _MATH_NS)
    namespace["np"] = np
    exec(code, namespace)  # generated by _python_sources, not user text
    f = namespace[name]
    if not (batched and selects):
        return f

    @functools.wraps(f)
    def quiet(*args):
        with np.errstate(all="ignore"):
            return f(*args)
    return quiet


@dataclass
class _Group:
    batched: object
    scalar: object
    source: str
    scalar_source: str
    ops: int
    codes: tuple

    @classmethod
    def build(cls, name, source, scalar_source, ops, codes=None):
        """``codes``: the two code objects when they come from the cache (marshalled)."""
        codes = codes or (_code(source, name), _code(scalar_source, name))
        return cls(_function(codes[0], name, True, "ld_select(" in source), _function(codes[1], name, False),
                   source, scalar_source, ops, codes)

    def data(self) -> tuple:
        """Sources and marshalled code: loading skips Python's compiler (the cache key holds the
        Python version, the only thing the marshal format depends on)."""
        return self.source, self.scalar_source, self.ops, tuple(marshal.dumps(c) for c in self.codes)


def _limits(model: SymbolicModel) -> tuple:
    """``limits`` (n, 2) [lo, hi] of the coordinates and ``input_limits`` (k,) bounds on ``|τ|``
    from the description; ±inf where none is given."""
    mech = model.mechanism
    coords = {c.name: c for c in (mech.coordinates if mech is not None else ())}
    limits = np.array([getattr(coords.get(name), "limits", None) or (-np.inf, np.inf)
                       for name in model.coordinate_names], dtype=float).reshape(-1, 2)
    acts = {a.name: a for a in (mech.actuators if mech is not None else ())}
    bounds = [getattr(acts.get(name), "limit", None) for name in model.input_names]
    return limits, np.array([np.inf if b is None else b for b in bounds], dtype=float)


class _Shared:
    """What the :meth:`~NumericModel.with_params` copies of one model share: the loaded C library
    (None: not loaded yet, False: there is none), the symbolic model once unpickled, and ``memo``,
    facts of the equations that no parameter value changes (which coordinates the inputs drive)."""

    def __init__(self, symbolic=None):
        self.library, self.symbolic, self.memo = None, symbolic, {}

    def __getstate__(self):           # the library is loaded again, the symbolic model travels pickled
        return {"library": None, "symbolic": None, "memo": {}}


class NumericModel:
    """Fast numeric functions of ``(q, u, t)`` with parameters fixed.

    Arguments are ``q`` (n,) or (N, n), ``u`` like ``q``, ``t`` a float or (N,).
    Every method returns arrays with the same leading sample axes.
    """

    def __init__(self, model: SymbolicModel, params: dict | None = None):
        self._shared, self._symbolic_pickle = _Shared(model), None
        self.name = model.name
        self.coordinate_names = model.coordinate_names
        self.speed_names = [str(u) for u in model.speeds]
        self.input_names = model.input_names
        self.roles = model.roles
        self.coordinate_units, self.input_units = model.units, model.input_units
        self.n, self.m, self.m_h, self.k = model.n, model.m, model.f.shape[0], len(model.inputs)
        self.params = self._parameter_values(model, params or {})
        self._set_params(list(self.params.values()))
        self.guess = model.guess.copy()
        self.limits, self.input_limits = _limits(model)
        self.point_names = list(model.points)
        self.segments = model.segments
        q = [sp.Symbol(f"_q{i}") for i in range(self.n)]
        u = [sp.Symbol(f"_u{i}") for i in range(self.n)]
        t = sp.Symbol("_t")
        p = [sp.Symbol(f"_p{i}") for i in range(len(self.params))]      # run-time arguments, never folded in
        rename = Substitution(dict(zip(model.coordinates, q)) | dict(zip(model.speeds, u)) | {model.t: t}
                              | dict(zip(self.params, p)))      # shared by the groups: each node renamed once
        graph = Differentiator()                                # for the free symbols, each node visited once
        self._groups: dict[str, _Group] = {}
        functions, c_patterns = {}, {}

        def group(name, mats, with_u):
            """``mats``: (label, expression, kind) with kind 'matrix', 'vector' (a column) or 'scalar'."""
            outputs = []
            for label, mat, kind in mats:
                e = rename(sp.sympify(mat))
                shape = {"matrix": lambda: mat.shape, "vector": lambda: (mat.shape[0],), "scalar": tuple}[kind]()
                outputs.append((label, e, shape))
            self._check_free(name, outputs, set(q) | set(u) | {t} | set(p), graph.free_symbols)
            args = ({"q": q, "u": u} if with_u else {"q": q}) | {"t": [t], "p": p}
            reduced = _cse(name, outputs)
            self._groups[name] = _Group.build(name, *_python_sources(name, reduced, args), reduced.ops)
            if name in NATIVE_GROUPS:
                functions.update(c_functions(name, reduced, args))
                c_patterns[name] = patterns(reduced)

        mat, vec = "matrix", "vector"
        pts = sp.Matrix.hstack(*model.points.values()).T if model.points else sp.zeros(0, 3)
        J, bias, V, wk = ("J", model.J, mat), ("bias", model.bias, vec), ("V", model.V, mat), ("wk", model.wk, vec)
        group("position", [("f", model.f, vec), ("Phi_q", model.Phi_q, mat)], False)
        group("velocity", [J, ("w", model.w, vec), V, wk], False)
        group("bias", [bias], True)
        group("dynamics", [("M", model.M, mat), ("h", model.h, vec), ("Q", model.Q, mat), J, bias, V, wk], True)
        group("energy", [("U", model.U, "scalar"), ("dissipation", model.dissipation, "scalar")], True)
        group("points", [("points", pts, mat)], False)
        if model.ee_partials is not None:
            group("ee_partials", [("ee_partials", model.ee_partials, mat)], False)
        self.rotation_frames = list(getattr(model, "rotations", {}))
        if self.rotation_frames:
            group("rotations", [("rotations", sp.Matrix.vstack(*model.rotations.values()), mat)], False)
        self.c_source = c_source(self, functions, c_patterns)
        self._native = None

    def __getstate__(self):
        """Pickled as data: the generated sources, not the functions (see :mod:`loopdyn.cache`).

        The symbolic model goes in as a nested pickle that is opened only when asked for, so a
        cached model loads without rebuilding thousands of SymPy expressions."""
        state = dict(self.__dict__)
        state["_groups"] = {k: g.data() for k, g in self._groups.items()}
        state["_native"] = None                       # a loaded library is rebuilt from c_source
        if self._symbolic_pickle is None:              # pickled once for every copy of the model
            memo = self._shared.memo
            if "symbolic_pickle" not in memo:
                memo["symbolic_pickle"] = pickle.dumps(self._shared.symbolic, protocol=pickle.HIGHEST_PROTOCOL)
            state["_symbolic_pickle"] = memo["symbolic_pickle"]
        state.pop("_nominal_assembly", None)
        return state

    def __setstate__(self, state):
        groups = state.pop("_groups")
        self.__dict__.update(state)
        self._groups = {k: _Group.build(k, *v[:3], tuple(marshal.loads(c) for c in v[3])) for k, v in groups.items()}

    @property
    def symbolic(self) -> SymbolicModel:
        """The :class:`SymbolicModel` this was compiled from."""
        if self._shared.symbolic is None:
            self._shared.symbolic = pickle.loads(self._symbolic_pickle)   # loopdyn's own bytes, see __getstate__
        return self._shared.symbolic

    @staticmethod
    def _parameter_values(model, overrides):
        values = {str(s): v for s, v in model.parameters.items()}
        for key, v in overrides.items():
            if str(key) not in values:
                raise ModelError(f"unknown parameter {key!r} (parameters: {', '.join(values)})")
            if not math.isfinite(float(v)):
                raise ModelError(f"parameter {key!r}: value must be finite, got {v!r}")
            values[str(key)] = float(v)
        return {s: values[str(s)] for s in model.parameters}

    @staticmethod
    def _check_free(name, outputs, allowed, free_symbols):
        for _, mat, _ in outputs:
            extra = set().union(*map(free_symbols, mat if isinstance(mat, sp.MatrixBase) else [mat])) - allowed
            if extra:
                raise ModelError(f"{name}: symbols {sorted(map(str, extra))} have no value "
                                 "(inputs τ may not appear in loads; declare parameters)")

    # -- parameters ---------------------------------------------------------------------
    @property
    def parameter_names(self) -> list:
        """Names of the parameters, in the order of :meth:`parameter_vector`."""
        return [str(s) for s in self.params]

    def parameter_vector(self, values=None) -> np.ndarray:
        """The parameters as the generated code takes them: (npar,), or (P, npar) when some of
        ``values`` {name: value} are arrays of shape (P,).  Names not given keep this model's
        values; an unknown name or a non-finite value is a :class:`ModelError`."""
        values = dict(values or {})
        unknown = sorted(set(map(str, values)) - set(self.parameter_names))
        if unknown:
            raise ModelError(f"unknown parameter{'s' * (len(unknown) > 1)} {', '.join(map(repr, unknown))} of "
                             f"{self.name!r} (parameters: {', '.join(self.parameter_names) or 'none'})")
        given = {str(k): np.asarray(v, dtype=float) for k, v in values.items()}
        for key, v in given.items():
            if v.ndim > 1 or not np.isfinite(v).all():
                raise ModelError(f"parameter {key!r}: values must be finite numbers or a 1-d array, got {values[key]!r}")
        columns = [given.get(name, np.float64(self._p[i])) for i, name in enumerate(self.parameter_names)]
        shape = np.broadcast_shapes(*(c.shape for c in columns)) if columns else ()
        return np.stack([np.broadcast_to(c, shape) for c in columns], axis=-1) if columns else np.zeros(shape + (0,))

    def with_params(self, values=None, /, *, guess=None, **kw) -> "NumericModel":
        """This model with other parameter values, sharing the generated code and the compiled C
        library (nothing is generated or built again).

        ``values``: a mapping {name: value} (or keywords), or a (npar,) vector in the order of
        :attr:`parameter_names`.  ``guess`` (n,): the new design's reference assembly; by default
        the nominal one is carried to the new values by continuation in the parameters
        (:func:`loopdyn.solve.designs.carry`), so the new design is assembled on the same branch;
        :class:`~loopdyn.AssemblyError` when the continuation fails."""
        mapping = values is None or hasattr(values, "keys")
        vector = self._params_array({**(values or {}), **kw} if mapping else values)
        if vector.ndim != 1 or not np.isfinite(vector).all():
            raise ModelError(f"a parameter vector of {self.name!r} has {len(self._p)} finite entries "
                             f"({', '.join(self.parameter_names)}), got {values!r}")
        new = object.__new__(NumericModel)       # not copy.copy: that goes through __getstate__
        new.__dict__.update(self.__dict__)
        new._set_params(vector)
        if guess is None:
            from .solve.designs import carry
            guess = carry(self, vector)
        new.guess = np.array(guess, dtype=float).reshape(self.n)
        return new

    def _set_params(self, vector):
        self._p = np.array(vector, dtype=float)
        self._p.flags.writeable = False
        self._p_list = self._p.tolist()
        self.params = dict(zip(self.params, self._p_list))
        self._native = None                 # a view of the shared library bound to these values

    # -- evaluation -----------------------------------------------------------------------
    def _call(self, name, q, u=None, t=0.0, dtype=float, params=None):
        """One group; a single float state goes through the scalar variant, anything else (a
        batch, ``np.longdouble``, or per-sample ``params`` (…, npar)) through the batched one,
        whose outputs take ``dtype``.

        The scalar variant evaluates every branch of a Piecewise, and ``math`` raises where NumPy
        and C give NaN or inf: such a state is evaluated again by the batched variant."""
        g = self._groups[name]
        q = np.asarray(q, dtype=dtype)
        if params is None and dtype is float and q.ndim == 1 and np.ndim(t) == 0:
            args = (q.tolist(),) + ((np.asarray(u, dtype=float).tolist(),) if u is not None else ()) + (float(t),)
            try:
                return g.scalar(*args, self._p_list)
            except (ArithmeticError, ValueError):        # ZeroDivisionError, OverflowError, math domain
                if len(q) != self.n or (u is not None and np.size(u) != self.n):
                    raise                                 # a wrong-length state is not a NaN
        p = self._p if params is None else self._params_array(params)
        args = (q,) + ((np.asarray(u, dtype=dtype),) if u is not None else ()) + (np.asarray(t, dtype=dtype),)
        return g.batched(*args, p)

    def _params_array(self, params) -> np.ndarray:
        p = self.parameter_vector(params) if hasattr(params, "keys") else np.asarray(params, dtype=float)
        if p.shape[-1:] != self._p.shape:
            raise ModelError(f"params has shape {p.shape}, expected (..., {len(self._p)}) "
                             f"({', '.join(self.parameter_names)})")
        return p

    def position(self, q, t=0.0, params=None):
        """``f(q, t)`` (…, m_h) and ``∂f/∂q`` (…, m_h, n).

        ``params`` (every group): per-sample or per-design parameters, (…, npar) broadcasting
        against the leading axes of ``q`` (see :meth:`parameter_vector`), or a mapping of
        {name: (P,) array}; default this model's values."""
        return self._call("position", q, None, t, params=params)

    def velocity(self, q, t=0.0, params=None):
        """``J`` (…, m, n), ``w`` (…, m) of eq. (10) and ``V`` (…, n, n), ``wk`` (…, n) of eq. (9)."""
        return self._call("velocity", q, None, t, params=params)

    def bias(self, q, u, t=0.0, params=None):
        """``J̇u + ẇ`` (…, m): the acceleration constraint is ``J u̇ + bias = 0``."""
        return self._call("bias", q, u, t, params=params)[0]

    def dynamics(self, q, u, t=0.0, params=None):
        """``M`` (…, n, n), ``h`` (…, n), ``Q`` (…, n, k), ``J``, ``bias``, ``V``, ``wk`` in one call."""
        return self._call("dynamics", q, u, t, params=params)

    def extended(self, group: str, q, u=None, t=0.0):
        """A group at one state in extended precision: ``q``, ``u`` (n,) and the outputs are
        ``np.longdouble`` (a 64-bit mantissa on x86; used near singular positions)."""
        return self._call(group, q, u, t, dtype=np.longdouble)

    def energy(self, q, u, t=0.0, params=None):
        """Kinetic ``½ uᵀ M u``, potential ``U`` [J] and dissipated power [W], each (…)."""
        M = self.dynamics(q, u, t, params)[0]
        u = np.asarray(u, dtype=float)
        U, P = self._call("energy", q, u, t, params=params)
        return 0.5 * np.einsum("...i,...ij,...j->...", u, M, u), U, P

    def points(self, q, t=0.0, params=None):
        """Base positions [m] of frame origins and centres of mass: (…, len(point_names), 3)."""
        return self._call("points", q, None, t, params=params)[0]

    def rotations(self, q, t=0.0, params=None):
        """``N_R_frame`` (…, len(rotation_frames), 3, 3) of the frames loops close in rotation."""
        R = (self._call("rotations", q, None, t, params=params)[0] if self.rotation_frames
             else np.zeros(np.shape(q)[:-1] + (0, 3)))
        return R.reshape(R.shape[:-2] + (len(self.rotation_frames), 3, 3))

    def ee_partials(self, q, t=0.0, params=None):
        """(…, 6, n) partial angular (body components) and linear velocities of the end-effector."""
        if "ee_partials" not in self._groups:
            raise ModelError(f"mechanism {self.name!r} names no end-effector frame")
        return self._call("ee_partials", q, None, t, params=params)[0]

    @property
    def has_end_effector(self) -> bool:
        return "ee_partials" in self._groups

    def index(self, names) -> list:
        """Indices of coordinates given by name (or symbol)."""
        return coordinate_index(self.name, self.coordinate_names, names)

    def count_ops(self, group: str = "dynamics") -> int:
        """Operation count of a generated group after CSE."""
        return self._groups[group].ops

    def source(self, group: str = "dynamics") -> str:
        return self._groups[group].source


def compile(model: SymbolicModel, params: dict | None = None) -> NumericModel:  # noqa: A001 - public verb
    """Generate the numeric model; ``params`` overrides parameter defaults by name."""
    return NumericModel(model, params)


def generate(name: str, outputs: list, args: dict) -> _Group:
    """One group generated outside a :class:`NumericModel` by the same CSE and printer (batched and
    scalar Python; used by :mod:`loopdyn.studies.identify` for the regressor).  ``outputs``: (label, SymPy
    expression in the symbols of ``args``, shape); ``args``: argument name -> its symbols, as in
    :func:`_python_sources`.  ``group.batched(*arrays)`` returns the outputs."""
    reduced = _cse(name, outputs)
    return _Group.build(name, *_python_sources(name, reduced, args), reduced.ops)

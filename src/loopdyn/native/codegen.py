"""C source of a compiled model: the generated groups, then the fixed runtime.

The groups are printed from the same CSE as the Python variants, so both compute the same
expressions in the same order; :mod:`loopdyn.native.library` builds the source into a shared
library.  A group is ``static void R(ld_<name>)(const real *q[, const real *u], real t,
const double *p, real *o0, ...)`` writing its outputs row-major; ``p`` holds the parameters,
run-time arguments like the state (one build serves every design).  The position, velocity
and dynamics groups take first the table of the coordinates' sines and cosines that ``ld_trig``
fills (:data:`TABLE_GROUPS`).  The groups and the numeric chain
(``chain.c``) appear twice, in double and in long double (``R(name)`` = ``name`` and
``name_x``): the runtime (``runtime.h``, ``runtime.c``) repeats an evaluation in long double
where a singular position is near.  All of it is written against the dimensions ``LD_N``,
``LD_M``, ``LD_MH`` and ``LD_K``.  What Python and C spell differently (selections, logic, sign,
Heaviside, NaN) the printer writes as calls of helpers defined in the header below.

The source is one translation unit (what :mod:`loopdyn.io.export_c` ships) that also compiles as
units, ``-DLD_UNIT=1``, ``2`` and ``3``, which :func:`loopdyn.native.library.build` compiles in
parallel and links into the same library: unit 1 the double groups and everything in long double
(``evaluate_x`` through a hidden wrapper), unit 2 the double chain and the runtime's drivers,
unit 3 (on the sparse path, :func:`has_lanes`) the runtime's lanes.  Each function is compiled
once, by the same compiler and flags, so every build computes the same.

Large models with sparse ``J`` and ``M`` (:func:`sparse_path`) take the sparse path of the runtime,
``#define LD_SPARSE 1``: the structural nonzeros of ``J``, ``Φ_q``, ``M`` and ``V`` (the groups'
stores, :func:`patterns`) are printed as static CSR patterns, the groups no longer clear their
matrix outputs (the runtime zeroes its work arrays once, ``LD_ALLOC``, and every evaluation writes
the same nonzeros), and ``chain.c`` factors ``Ĵ`` as a band and solves eq. (20) in null-space form.
The define is the one line that chooses: the same source with it flipped builds the other path.

Units 2 and 3 read no generated expression: they compile from :func:`runtime_unit`, a text of the
dimensions alone (the groups' bodies left out; on the sparse path the patterns too), so their
objects are cached per dimension set and, on the dense path, unit 2's compiler can start before
the derivation ends; the full source names that text's digest.
"""
from __future__ import annotations

import hashlib
import re
from importlib import resources
from types import SimpleNamespace

import numpy as np

NATIVE_GROUPS = ("position", "velocity", "bias", "dynamics")
PRECISE_GROUPS = ("position", "position_f", "trig", "trig_some", "velocity", "dynamics")   # the ones chain.c evaluates
# Groups printed again with their first outputs only, for a caller that reads no more: name ->
# (group, outputs).  The inverse dynamics reads M, h, Q and J of the dynamics group; without J̇u + ẇ,
# V and wk its C compiler drops what only those need (2RSS+PPaP ID 0.95-0.97x).  The integrator's
# Newton takes chord steps on Φ alone (chain.c newton()).
SUBGROUPS = {"dynamics_id": ("dynamics", 4), "position_f": ("position", 1)}
# Groups that read the sines and cosines of the coordinates from a table, ``tr[i]`` = sin q_i and
# ``tr[LD_N + i]`` = cos q_i, which the group ``ld_trig`` fills and ``ld_trig_some`` refreshes for
# the coordinates a step moved.  libm's sincos was a quarter of the integrator's time: 33 angles an
# evaluation on the 2RSS+PPaP, where Newton's steps move the dependent coordinates only (4 of its 7
# angles) and the velocity and dynamics groups are evaluated at Newton's q.  The same libm values,
# so the same numbers bit for bit.
TABLE_GROUPS = ("position", "position_f", "velocity", "dynamics", "dynamics_id")


# The helpers the shared printer (loopdyn.compile._Printer) calls where Python and C have no
# common syntax; the Python variants find the same names in their namespaces.  The selection is
# a macro so that only the branch taken is evaluated; sign and Heaviside are functions of each
# precision (R(name) below), called through a macro so the printed name is the same in both.
_HELPERS = """#define abs(x) fabs(x)
#define ld_select(c, a, b) ((c) ? (a) : (b))
#define ld_and(a, b) ((a) && (b))
#define ld_or(a, b) ((a) || (b))
#define ld_not(a) (!(a))
#define ld_nan NAN
#define ld_inf INFINITY
#define ld_sign(x) R(ld_sign_)(x)
#define ld_heaviside(x, h0) R(ld_heaviside_)(x, h0)"""
_PRECISION_HELPERS = """static inline real R(ld_sign_)(real x) { return x > 0 ? 1 : x < 0 ? -1 : x; }
static inline real R(ld_heaviside_)(real x, real h0) { return x > 0 ? 1 : x < 0 ? 0 : x == 0 ? h0 : x; }"""


def _kept(g) -> tuple:
    """A group's outputs ``(k, flat index, text)`` and the common subexpressions ``(symbol,
    text)`` they read, in the order of definition."""
    stores = []
    for (k, idx), e in zip(g.where, g.reduced):
        shape = g.shapes[k]
        stores.append((k, int(np.ravel_multi_index(tuple(int(i) for i in idx), shape)) if shape else 0, e))
    return stores, _reached(stores, g.repl)[0]


def _reached(stores, repl) -> tuple:
    """The subexpressions ``(symbol, text)`` of ``repl`` that ``stores`` read, in order, and every
    name that those read."""
    used, kept = _symbols("\n".join(e for *_, e in stores)), []
    for sym, e in reversed(repl):
        if sym in used:
            kept.append((sym, e))
            used |= _symbols(e)
    return kept[::-1], used


def c_function(name: str, g, args: dict) -> str:
    """One group (a :class:`loopdyn.compile._Reduced`, printed in the subset shared by Python
    and C) as a C function; one of :data:`TABLE_GROUPS` reads its angles from ``tr``."""
    stores, repl = _kept(g)
    if name in TABLE_GROUPS:
        index = {str(sym): i for i, sym in enumerate(args["q"])}

        def table(text):
            return _ANGLE.sub(lambda m: m.group(0) if m.group(2) not in index else
                              f"tr[{'LD_N + ' if m.group(1) == 'cos' else ''}{index[m.group(2)]}]", text)
        stores, repl = [(k, flat, table(e)) for k, flat, e in stores], [(sym, table(e)) for sym, e in repl]
        args = {"tr": (), **args}
    # only what the outputs read is computed or unpacked (an angle's argument may go with the
    # table), and every argument is marked used, so the source compiles under -Wall -Wextra -Werror
    # (the exported library, loopdyn.io.export_c)
    repl, used = _reached(stores, repl)
    # a matrix is cleared through LD_CLEAR: on the sparse path (c_source) its zeros are written
    # once, when the work arrays are allocated, and each evaluation writes its nonzeros only
    body = _clear(g, "real") + [f"    const real {sym} = {e};" for sym, e in repl]
    body += [f"    o{k}[{flat}] = {e};" for k, flat, e in stores]
    lines = [_declaration(name, args, len(g.shapes)), "{"]
    lines += [f"    (void){arg};" for arg in args]
    for arg, syms in args.items():
        lines += [f"    const real {s} = {'t' if arg == 't' else f'{arg}[{i}]'};"
                  for i, s in enumerate(syms) if str(s) in used]
    return "\n".join(lines + body + ["}", ""])


# a table group's read of the table: group 1 "LD_N + " for a cosine (else a sine), group 2 the coordinate
TABLE_READ = re.compile(r"\btr\[(LD_N \+ )?(\d+)\]")


def trig_functions(functions: dict, n: int) -> dict:
    """``ld_trig``, the table of sines and cosines that the :data:`TABLE_GROUPS` among
    ``functions`` (name -> C text) read, each coordinate's by one sincos; and ``ld_trig_some``,
    which refreshes those of the ``count`` coordinates ``idx`` (n: the coordinates)."""
    read = sorted({int(i) for g in TABLE_GROUPS if g in functions for _, i in TABLE_READ.findall(functions[g])})
    # each angle read once, so that its sin and cos are one sincos (o0 might alias q)
    body = [f"    const real a{i} = q[{i}];\n    o0[{i}] = sin(a{i}), o0[LD_N + {i}] = cos(a{i});" for i in read]
    flags = ", ".join("1" if i in read else "0" for i in range(n))
    some = [f"    static const unsigned char angle[LD_N] = {{{flags}}};",
            "    for (int k = 0; k < count; k++) {", "        const int i = idx[k];",
            "        if (angle[i]) {", "            const real a = q[i];",
            "            o0[i] = sin(a), o0[LD_N + i] = cos(a);", "        }", "    }"]
    return {"trig": "\n".join([_declaration("trig", *_GROUPS["trig"]), "{", "    (void)q;", "    (void)o0;", *body, "}", ""]),
            "trig_some": "\n".join([_declaration("trig_some", *_GROUPS["trig_some"]), "{", *some, "}", ""])}


def _clear(g, real: str) -> list:
    """The lines that zero a group's outputs of type ``real`` (matrices through LD_CLEAR)."""
    return [f"    {'LD_CLEAR' if len(shape) == 2 else 'memset'}(o{k}, 0, {int(np.prod(shape, dtype=int))} * sizeof({real}));"
            for k, shape in enumerate(g.shapes)]


# The dynamics' groups in the lanes of a vector (runtime.c: lanes_forward, lanes_inverse): a
# group's expressions on LD_W samples at once, so the same operations in the same order lane by
# lane, the one-sample group's results bit for bit; the sines and cosines of the coordinates (and
# of the subexpressions of coordinates alone) from libm lane by lane before the arithmetic (a call
# inside it would spill every vector it holds), other calls lane by lane.  A group that calls
# another function than these, or holds a whole number a double does not hold exactly (which the
# vector types refuse to round), gets a stub that returns 0: the lanes then call the one-sample
# group sample by sample.  Group -> the guard its caller is built under.
LANE_GROUPS = {"dynamics": "LD_LANES", "dynamics_id": "LD_ID_LANES"}
_LANE_CALLS = {"sin", "cos", "sqrt"}
_ANGLE = re.compile(r"\b(sin|cos)\((_\w+)\)")
_CALL = re.compile(r"\b([A-Za-z_]\w*)\(")
_WHOLE = re.compile(r"(?<![\w.])\d+(?![\w.])")


def _lanes_declaration(name: str) -> str:
    outputs = ", ".join(f"ld_v *o{k}" for k in range(_GROUPS[name][1]))
    return (f"LD_LANE_CODE LD_LINK int ld_{name}_v(const double *const *q, const double *const *u, const double *t, "
            f"const double *p, {outputs})")


def _lanes_text(name: str, body: list) -> str:
    """The definition of ``ld_{name}_v`` with ``body``, under its guard."""
    return "\n".join([f"#if {LANE_GROUPS[name]}", _lanes_declaration(name), "{", *body, "}", "#endif", ""])


def lanes_stub(name: str) -> str:
    """``ld_{name}_v`` that returns 0: the lanes call the one-sample group (and unit 2's text)."""
    outputs = [f"o{k}" for k in range(_GROUPS[name][1])]
    return _lanes_text(name, [*(f"    (void){a};" for a in ("q", "u", "t", "p", *outputs)), "    return 0;"])


def lanes_function(name: str, g, args: dict) -> str:
    """``ld_{name}_v``: the group ``g`` in the lanes (:data:`LANE_GROUPS`), or its stub."""
    stores, repl = _kept(g)
    texts = [e for *_, e in stores] + [e for _, e in repl]
    calls = {c for text in texts for c in _CALL.findall(text)}
    whole = {int(x) for text in texts for x in _WHOLE.findall(text)}
    if calls - _LANE_CALLS or set(args) != set("qutp") or any(x > 2 ** 53 for x in whole):
        return lanes_stub(name)
    # the angles: the coordinates, and the subexpressions of coordinates alone (q3 - q5), whose
    # sines and cosines the group reads, each as one sample's C text of q[l]
    index = {str(sym): i for i, sym in enumerate(args["q"])}
    of_q = {sym: re.sub(r"\b_\w+\b", lambda m: f"q[l][{index[m.group(0)]}]", e)
            for sym, e in repl if _symbols(e) <= set(index)}
    of_q |= {coordinate: f"q[l][{i}]" for coordinate, i in index.items()}
    angles = sorted({m.group(2) for text in texts for m in _ANGLE.finditer(text) if m.group(2) in of_q},
                    key=lambda a: (a not in index, index.get(a, 0), a))
    at = {a: j for j, a in enumerate(angles)}

    def vector(text):
        """The text on vectors: sines and cosines of the angles read from s, other calls lane by lane."""
        def read(m):
            j = at.get(m.group(2))
            return m.group(0) if j is None else f"s[{j + (len(angles) if m.group(1) == 'cos' else 0)}]"
        if not _symbols(text):                  # a constant, the same in every lane
            return f"V_SPLAT({text})"
        return _CALL.sub(lambda m: f"V_MAP({m.group(1)}, ", _ANGLE.sub(read, text))
    stores = [(k, flat, vector(e)) for k, flat, e in stores]
    repl, used = _reached(stores, [(sym, vector(e)) for sym, e in repl])     # an angle's argument may go
    lines = [f"    (void){a};" for a in ("q", "u", "t", "p")]
    if angles:
        n = len(angles)
        lines += [f"    double tr[{2 * n}][LD_W];", f"    ld_v s[{2 * n}];", "    for (int l = 0; l < LD_W; l++) {"]
        for j, a in enumerate(angles):
            lines += [f"        const double a{j} = {of_q[a]};", f"        tr[{j}][l] = sin(a{j}), tr[{n + j}][l] = cos(a{j});"]
        lines += ["    }", "    memcpy(s, tr, sizeof tr);"]
    unpack = {"q": "V_GATHER(q, {i})", "u": "V_GATHER(u, {i})", "t": "((ld_v){{t[0], t[1], t[2], t[3]}})",
              "p": "V_SPLAT(p[{i}])"}
    for arg, syms in args.items():
        lines += [f"    const ld_v {sym} = {unpack[arg].format(i=i)};" for i, sym in enumerate(syms) if str(sym) in used]
    lines += _clear(g, "ld_v") + [f"    const ld_v {sym} = {e};" for sym, e in repl]
    lines += [f"    o{k}[{flat}] = {e};" for k, flat, e in stores]
    return _lanes_text(name, lines + ["    return 1;"])


def c_functions(name: str, g, args: dict) -> dict:
    """:func:`c_function` of a group and of its :data:`SUBGROUPS`, by name, and the copies in the
    lanes (:func:`lanes_function`, ``"<name>_v"``) of those in :data:`LANE_GROUPS`."""
    out = {name: c_function(name, g, args)}
    if name in LANE_GROUPS:
        out[f"{name}_v"] = lanes_function(name, g, args)
    for sub, (of, k) in SUBGROUPS.items():
        if of == name:
            kept = [i for i, (output, _) in enumerate(g.where) if output < k]
            first = SimpleNamespace(shapes=g.shapes[:k], repl=g.repl, where=[g.where[i] for i in kept],
                                    reduced=[g.reduced[i] for i in kept])
            out[sub] = c_function(sub, first, args)
            if sub in LANE_GROUPS:
                out[f"{sub}_v"] = lanes_function(sub, first, args)
    return out


def _declaration(name: str, args, outputs: int) -> str:
    """The first line of a group's definition: its arguments (names), then ``outputs`` pointers."""
    kinds = {"t": "real t", "p": "const double *p", "tr": "const real *restrict tr", "idx": "const int *idx",
             "count": "int count"}
    params = [kinds.get(a, f"const real *{a}") for a in args]
    params += [f"real *o{k}" for k in range(outputs)]
    return f"LD_GROUP LD_LINK void R(ld_{name})({', '.join(params)})"


# The arguments and the number of outputs of each group the runtime calls (loopdyn.compile):
# what unit 2 needs of the groups, known before any is generated.
_GROUPS = {"position": (("tr", *"qtp"), 2), "velocity": (("tr", *"qtp"), 4), "bias": ("qutp", 1),
           "dynamics": (("tr", *"qutp"), 7), "trig": ("q", 1), "trig_some": (("q", "idx", "count"), 1)}
_GROUPS |= {sub: (_GROUPS[of][0], k) for sub, (of, k) in SUBGROUPS.items()}


def _stub(name: str) -> str:
    """A group's stand-in in unit 2: unit 2 sees prototypes of the double groups (unit 1 defines
    them) and never calls the long double copies, whose bodies it builds as dead code; were it to
    call one, its NaN would reach every result instead of a plausible number.  (A bare prototype
    would do as well, but GCC then allocates the live functions' registers otherwise.)"""
    return f"{_declaration(name, *_GROUPS[name])}\n{{\n    o0[0] = NAN;\n}}\n"


def patterns(g) -> dict:
    """The structurally nonzero entries of a group's matrix outputs: output index -> set of
    (row, column), the stores :func:`c_function` prints (known at code generation)."""
    out = {k: set() for k, shape in enumerate(g.shapes) if len(shape) == 2}
    for k, idx in g.where:
        if k in out:
            out[k].add((int(idx[0]), int(idx[1])))
    return out


# The matrices the sparse path reads by pattern: name -> (group, output index), the union over
# the groups that write it (J and V come from the velocity and the dynamics groups alike).
_PATTERNS = {"J": (("velocity", 0), ("dynamics", 3)), "Phi": (("position", 1),), "M": (("dynamics", 0),),
             "V": (("velocity", 2), ("dynamics", 5)), "Q": (("dynamics", 2),)}
# The sparse path is chosen from this many coordinates on, where J and M are at most this dense.
# Measured in one process, interleaved, one thread (sparse / dense): 2RSS+PPaP (n = 11, J 28 %,
# M 15 % nonzero) ID 0.87, IK 0.81, RHS along its motion 0.74, 1 s of simulation 0.80; the Delta
# (n = 12, J 30 %) 0.94-1.00 and 1 s of simulation 0.86; the five-bar (J 50 %) and the 3-RRR
# (44 %) stay dense, where the sparse path is slower for ID (1.22, 1.06).  On the N four-bar it is
# faster from n = 7 on.  The two paths agree to rounding (tests/test_sparse.py); near a singular
# position the sparse one is the more accurate (its refinement step, chain.c).
SPARSE_MIN_N = 7
SPARSE_MAX_DENSITY = 0.3


def sparse_shape(n: int, m: int, nnz_J: int, nnz_M: int | None = None) -> bool:
    """Whether a model of n coordinates and m constraint rows takes the sparse path, J holding
    ``nnz_J`` nonzeros and M ``nnz_M`` (None: not known yet, only J decides)."""
    return (n >= SPARSE_MIN_N and m > 0 and nnz_J <= SPARSE_MAX_DENSITY * m * n
            and (nnz_M is None or nnz_M <= SPARSE_MAX_DENSITY * n * n))


def sparse_path(model, nonzero: dict) -> bool:
    """Whether the model's source takes the sparse path: large enough, with sparse J and M
    (``nonzero``: name -> set of (row, column), see :data:`_PATTERNS`)."""
    return sparse_shape(model.n, model.m, len(nonzero["J"]), len(nonzero["M"]))


def _pattern_text(name: str, rows: int, entries: set, id: int) -> str:
    """A matrix's pattern as C: row pointers (rows + 1) and ascending columns, row by row (CSR), and
    the matrix's number ``id`` (each unit holds a copy of the patterns at its own address: a band
    plan made in one unit knows its pattern by that number in the other, chain.c ``plan_fits``)."""
    ptr, col = [0], []
    for i in range(rows):
        col += sorted(j for r, j in entries if r == i)
        ptr.append(len(col))
    return (f"static const int ld_{name}_ptr[{rows + 1}] = {{{', '.join(map(str, ptr))}}};\n"
            f"static const int ld_{name}_col[{max(len(col), 1)}] = {{{', '.join(map(str, col)) or '0'}}};\n"
            f"static const ld_pattern_t ld_pattern_{name} = {{ld_{name}_ptr, ld_{name}_col, {id}}};")


def _sparsity(model, stored: dict | None) -> list:
    """The lines that choose the path (``#define LD_SPARSE 0`` or ``1``, the one line a test
    flips to build the other) and the patterns the sparse path reads."""
    nonzero = {name: set().union(*(stored[g][k] for g, k in where)) for name, where in _PATTERNS.items()} \
        if stored else None
    sparse = bool(nonzero) and sparse_path(model, nonzero)
    rows = {"J": model.m, "Phi": model.m_h, "M": model.n, "V": model.n, "Q": model.n}
    lines = ["typedef struct { const int *ptr, *col; int id; } ld_pattern_t;   /* a matrix's nonzeros, CSR; id: which */",
             f"#define LD_SPARSE {int(sparse)}", "#if LD_SPARSE",
             "#define LD_CLEAR(o, zero, size) ((void)(o))", "#define LD_ALLOC(size) calloc(1, size)",
             "#define LD_PATTERN(name) (&ld_pattern_##name)"]
    if nonzero:
        lines += [_pattern_text(name, rows[name], nonzero[name], k) for k, name in enumerate(_PATTERNS)]
        nnz = max(len(nonzero["J"]), len(nonzero["Phi"]))
        lines.append(f"#define LD_NNZ {nnz}   /* J's or Φ's nonzeros, the more */")
    lines += ["#else", "#define LD_CLEAR memset", "#define LD_ALLOC(size) malloc(size)",
              "#define LD_PATTERN(name) ((const ld_pattern_t *)0)", "#endif"]
    return lines


def _symbols(text: str) -> set:
    """The generated names (``_q0``, ``_p3``, ``_x12``, …) an expression's text reads."""
    return set(re.findall(r"\b_[A-Za-z]\w*\b", text))


# The last line of a source that compiles as units: a source with more after it (a test's
# probe, the export's entry points) is built as the one unit it is.
UNITS_END = "/* end of the units */"
# Linkage of the units (LD_UNIT 1, 2, 3; 0 or undefined: the single unit, everything static).
# What one unit defines and the other calls is hidden: the library exports the runtime's entry
# points only.
_UNITS = """#ifndef LD_UNIT
#define LD_UNIT 0
#endif
#if defined(__GNUC__)
#define LD_INTERNAL __attribute__((visibility("hidden")))
#else
#define LD_INTERNAL
#endif"""


# The double chain's small dense kernels at -O3 without the vectorisers: on loops of a few to
# some tens of iterations their prologues and epilogues cost what they save (2RSS+PPaP per
# sample, best of 7 in one run: ID 1.02 against 1.10 µs, RHS 1.64 against 1.71 µs) and they are
# a tenth of the compiler's time on unit 2 (0.84 -> 0.75 s of processor time).
_KERNELS_BEGIN = """#pragma push_macro("LD_KERNEL")
#if defined(__GNUC__) && !defined(__clang__)
#undef LD_KERNEL
#define LD_KERNEL __attribute__((optimize("O3", "no-tree-loop-vectorize", "no-tree-slp-vectorize")))
#endif"""
_KERNELS_END = """#pragma pop_macro("LD_KERNEL")"""
# The long double chain runs only near singular positions: built at -O1 with its kernels too
# (the double ones stay -O3), which halves the compiler's time on it (2RSS+PPaP: 0.52 -> 0.33 s
# of processor time for unit 1) and leaves the double path's code as it was.
_SELDOM_BEGIN = """#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC push_options
#pragma GCC optimize("O1")
#endif
#pragma push_macro("LD_KERNEL")
#undef LD_KERNEL
#define LD_KERNEL"""
_SELDOM_END = """#pragma pop_macro("LD_KERNEL")
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC pop_options
#endif"""


def c_source(model, functions: dict, stored: dict | None = None) -> str:
    """The whole translation unit for ``model`` (a NumericModel under construction) from its
    groups' C functions by name and their matrices' nonzeros (:func:`patterns` by group; None:
    the dense path); ``-DLD_UNIT=1`` / ``2`` select its units (module docstring).
    Where unit 2 of it is :func:`runtime_unit` (the groups' declarations as that one assumes), a
    line before :data:`UNITS_END` names the latter's digest (:func:`runtime_of` reads it)."""
    dims, sparsity = (model.n, model.m, model.m_h, model.k), _sparsity(model, stored)
    functions = {**functions, **trig_functions(functions, model.n)}
    source = _source("model " + model.name.replace("*/", ""), dims, sparsity, functions)
    same = all(_prototype(functions[g]) == _prototype(_stub(g)) for g in _GROUPS)
    if not (same and source.endswith(UNITS_END + "\n")):
        return source
    runtime = runtime_unit(*dims, sparsity=sparsity if _SPARSE in sparsity else None)
    return source[:-len(UNITS_END) - 1] + f"/* runtime unit {_digest(runtime)} */\n{UNITS_END}\n"


_SPARSE = "#define LD_SPARSE 1"


def runtime_unit(n: int, m: int, m_h: int, k: int, sparsity: list | None = None) -> str:
    """The text units 2 and 3 of every model of these dimensions compiles (``-DLD_UNIT=2``, ``3``): the source
    of :func:`c_source` with the groups' bodies left out, which unit 2 never calls (:func:`_stub`;
    the 2RSS+PPaP's unit 2 is the same machine code, instruction for instruction, either way).
    ``sparsity``: a sparse model's lines of :func:`_sparsity` (its patterns); None the dense path's,
    whose patterns the preprocessor drops."""
    lines = sparsity or _sparsity(SimpleNamespace(n=n, m=m, m_h=m_h), None)
    stubs = {g: _stub(g) for g in _GROUPS} | {f"{g}_v": lanes_stub(g) for g in LANE_GROUPS}
    return _source("the runtime", (n, m, m_h, k), lines, stubs)


def _sparse_source(source: str) -> bool:
    return re.search("^" + _SPARSE + "$", source, re.M) is not None


_UNIT3_GUARD = "#if LD_UNIT != 3"


def has_lanes(source: str) -> bool:
    """Whether ``source`` has a unit 3, the lanes of ``runtime.c`` (the sparse path; an empty
    object where the compiler builds no lanes).  A source generated before there was a unit 3
    (a model pickled by an older loopdyn) has no unit-3 guards, and builds as two units."""
    return _sparse_source(source) and _UNIT3_GUARD in source


def runtime_of(source: str):
    """The :func:`runtime_unit` text unit 2 of ``source`` compiles alike, or None (a source without
    units, or whose digest line does not match)."""
    found = re.search(r"^#define LD_N (\d+)\n#define LD_M (\d+)\n#define LD_MH (\d+)\n#define LD_K (\d+)$", source, re.M)
    digest = re.search(r"^/\* runtime unit ([0-9a-f]+) \*/\n" + re.escape(UNITS_END) + r"\s*$", source, re.M)
    if not (found and digest):
        return None
    sparsity = None
    if _sparse_source(source):
        block = re.search(r"^typedef struct \{ const int \*ptr, \*col; int id; \} ld_pattern_t;.*?^#endif$", source, re.M | re.S)
        sparsity = block.group(0).split("\n") if block else None
        if sparsity is None:
            return None
    text = runtime_unit(*map(int, found.groups()), sparsity=sparsity)
    return text if _digest(text) == digest.group(1) else None


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _source(title: str, dims, sparsity: list, functions: dict) -> str:
    """:func:`c_source` for ``title`` (a comment), the dimensions ``(n, m, m_h, k)`` and the
    lines of :func:`_sparsity`."""
    head = ["/* generated by loopdyn for " + title + " */",
            "#include <tgmath.h>", "#include <float.h>", "#include <string.h>", _HELPERS,
            f"#define LD_N {dims[0]}", f"#define LD_M {dims[1]}", f"#define LD_MH {dims[2]}",
            f"#define LD_K {dims[3]}", *sparsity, _text("runtime.h"), _UNITS]
    chain, runtime_h = _text("chain.c"), _text("runtime.h")
    evaluate, inputs = _signature(chain, r"static int R\(evaluate\)"), _signature(runtime_h, r"static int ld_inputs")
    units = evaluate is not None and inputs is not None
    if not units:                                              # the runtime changed shape: one unit only
        head.append("#if LD_UNIT\n#error this source has no units\n#endif")
    double = [*NATIVE_GROUPS, *SUBGROUPS, "trig", "trig_some"]
    lanes = LANE_GROUPS if _SPARSE in sparsity else ()       # (the lanes are the sparse path's)
    head += ["#define real double", "#define R(name) name", "#define REAL_EPSILON DBL_EPSILON", "#define LD_GROUP",
             "#define LD_INLINE LD_HOT", _PRECISION_HELPERS, "#if LD_UNIT == 0\n#define LD_LINK static\n#else\n#define LD_LINK LD_INTERNAL\n#endif",
             "#if LD_UNIT < 2", *(functions[g] for g in double), *(functions[f"{g}_v"] for g in lanes),
             "#else", *(_prototype(functions[g]) for g in double),
             *(f"#if {LANE_GROUPS[g]}\n{_lanes_declaration(g)};\n#endif" for g in lanes), "#endif",
             "#if LD_UNIT != 1", _KERNELS_BEGIN, chain, _KERNELS_END, "#endif",
             "#undef real", "#undef R", "#undef REAL_EPSILON", "#undef LD_GROUP", "#undef LD_LINK", "#undef LD_INLINE",
             # long double: in units 2 and 3 only for its types (its functions unused, so not compiled)
             "#define real long double", "#define R(name) name##_x", "#define REAL_EPSILON LDBL_EPSILON",
             "#define LD_GROUP LD_SELDOM", "#define LD_LINK static", "#define LD_INLINE", _PRECISION_HELPERS, _SELDOM_BEGIN,
             *(functions[g] for g in PRECISE_GROUPS), chain, _SELDOM_END]
    if units:          # what unit 2's runtime calls in unit 1, and unit 1's long double chain in unit 2
        head += ["#if LD_UNIT == 1",
                 f"LD_INTERNAL int ld_evaluate_x_ext({evaluate[0]}) {{ return R(evaluate)({evaluate[1]}); }}",
                 "#elif LD_UNIT >= 2", f"LD_INTERNAL int ld_evaluate_x_ext({evaluate[0]});",
                 "#define evaluate_x ld_evaluate_x_ext", "#endif",
                 "#if LD_UNIT == 1 || LD_UNIT == 3",           # (unit 3 calls neither: its chain is unused)
                 f"LD_INTERNAL int ld_inputs_ext({inputs[0]});",
                 f"static int ld_inputs({inputs[0]}) {{ return ld_inputs_ext({inputs[1]}); }}", "#endif"]
    head += ["#undef real", "#undef R", "#undef REAL_EPSILON", "#undef LD_GROUP", "#undef LD_LINK", "#undef LD_INLINE",
             "#if LD_UNIT != 1", *_dop853_tables()]
    tail = ["#if LD_UNIT == 2", f"LD_INTERNAL int ld_inputs_ext({inputs[0]}) {{ return ld_inputs({inputs[1]}); }}",
            "#endif", UNITS_END] if units else []
    return "\n".join(head) + "\n" + _text("runtime.c") + "\n" + "\n".join(tail[:-1] + ["#endif", *tail[-1:], ""])


def _signature(text: str, head: str):
    """``(parameters, arguments)`` of the C function whose declaration starts with ``head`` in
    ``text`` (a regular expression), e.g. ``("real t, const real *y", "t, y")``; None if absent."""
    m = re.search(head + r"\((.*?)\)\s*[{;]", text, re.S)
    if m is None:
        return None
    params = " ".join(m.group(1).split())
    names = [re.search(r"(\w+)\s*(\[[^]]*\])?$", p.strip()) for p in params.split(",")]
    return (params, ", ".join(n.group(1) for n in names)) if all(names) else None


def _prototype(function: str) -> str:
    """The declaration of a group printed by :func:`c_function`: its first line."""
    return function.split("\n", 1)[0] + ";"


def _text(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text()


def _dop853_tables() -> list:
    """SciPy's DOP853 coefficients, so the native integrator and the reference path take the
    same steps."""
    from scipy.integrate._ivp import dop853_coefficients as c
    stages = c.N_STAGES
    tables = {"DOP_A": c.A[:stages, :stages], "DOP_B": c.B, "DOP_C": c.C[:stages], "DOP_E3": c.E3, "DOP_E5": c.E5}
    out = []
    for name, a in tables.items():
        a = np.asarray(a, dtype=float).ravel()
        out.append(f"static const double {name}[{a.size}] = {{{', '.join(repr(float(x)) for x in a)}}};")
    return out

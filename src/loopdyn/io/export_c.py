"""A model's dynamics as a standalone C99 library for controllers (``loopdyn export MODEL --c DIR``).

The library is the model's own generated source (:attr:`~loopdyn.NumericModel.c_source`: the
groups of ``f, ∂f/∂q, J, M, h, Q, …`` with the parameters as run-time arguments, and the fixed
runtime that partitions and solves them), renamed under a prefix so that several models link
into one program, with one-state entry points (``native/export.c``): inverse dynamics (eq. 19,
the computed-torque feed-forward), the partitioned forward dynamics (eq. 20), and Newton's
assembly, one step or to a tolerance.  Beside it: a header that documents the calling
convention, a Makefile, a CMakeLists.txt and a small test program.  It needs libm only.
"""
from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import ModelError

COND_LIMIT = 1e6          # the limit of loopdyn.inverse_dynamics' default cond_limit/growth_limit
# the runtime's external entry points, renamed under the prefix (two models in one program)
_RUNTIME_SYMBOLS = ("ld_forward_dynamics", "ld_inverse_dynamics", "ld_inverse_kinematics", "ld_simulate", "ld_sizes",
                    "ld_work_size", "ld_forward_dynamics_1", "ld_inverse_dynamics_1", "ld_residual",
                    "ld_lanes")
_CODES = (("OK", 0, "success"), ("FAILED", 1, "not defined for this model or these arguments (inverse dynamics "
                                 "with K != P, max_iter < 1)"),
          ("CONDITION", 2, "B^T Q (inputs against independent motions) or the partition conditioned beyond "
                           "{prefix}_COND_LIMIT: a singular configuration"),
          ("SINGULAR", 4, "a singular matrix: the dependent block of J, or [B^T M; J] of eq. (20)"),
          ("NEWTON", 5, "Newton failed: a singular dependent block of df/dq, a non-finite residual, or "
                        "(assemble) |f| above tol after max_iter steps"),
          ("MEMORY", 8, "no memory for the work arrays"),
          ("INDEX", 9, "an index array with an entry out of range or repeated"))


def export_c(model, directory, prefix: str | None = None) -> list[Path]:
    """Write the C library of ``model`` (a :class:`~loopdyn.NumericModel`, or a
    :class:`~loopdyn.Mechanism`, derived through the cache) into ``directory``: ``PREFIX.h``,
    ``PREFIX.c``, ``PREFIX_test.c``, ``Makefile`` and ``CMakeLists.txt``.

    ``prefix``: the C identifier every exported name begins with (default the model's name,
    made an identifier).  The parameter values of ``model`` are the library's defaults
    (``PREFIX_parameter_values``, used when ``p`` is NULL).  Returns the paths written."""
    if not hasattr(model, "c_source"):
        from ..cache import cached_model
        model = cached_model(model)[0]
    if not model.c_source:
        raise ModelError(f"model {model.name!r} has no C form to export")
    prefix = _prefix(model.name if prefix is None else prefix, given=prefix is not None)
    folder = Path(directory)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelError(f"cannot create the export folder {folder}: {exc.strerror}") from None
    files = {f"{prefix}.h": header(model, prefix), f"{prefix}.c": source(model, prefix),
             f"{prefix}_test.c": test_program(model, prefix), "Makefile": makefile(prefix),
             "CMakeLists.txt": cmakelists(prefix)}
    for name, text in files.items():
        (folder / name).write_text(text)
    return [folder / name for name in files]


def _prefix(name: str, given: bool) -> str:
    if given:
        if not re.fullmatch(r"[A-Za-z_]\w*", name):
            raise ModelError(f"prefix {name!r} is not a C identifier (letters, digits, _; not a digit first)")
        return name
    name = re.sub(r"\W", "_", name.lower()).strip("_") or "model"
    return name if not name[0].isdigit() else f"m_{name}"


def reference(model) -> np.ndarray:
    """The reference assembly (n,): Newton from the model's guess to ``f = 0``."""
    from ..solve.assembly import assemble
    return assemble(model)


def partitions(model, q=None) -> tuple[list, list]:
    """The default independent speeds (P) and coordinates held by Newton (NQ) at the model's
    reference assembly ``q`` (found when not given): the actuators when they are independent (as
    loopdyn's inverse dynamics)."""
    from ..solve.partition import best_dependent, complement, default_independent
    q = reference(model) if q is None else q
    speeds = [int(i) for i in default_independent(model, q)]
    if model.m_h == model.m:
        return speeds, speeds
    return speeds, complement(model.n, best_dependent(model.position(q)[1], model.m_h))


# -- the files ------------------------------------------------------------------------------

def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _array(ctype: str, name: str, values: list, fmt=str) -> str:
    """A constant array; C has no empty ones, so an empty list is one unused 0."""
    body = ", ".join(fmt(v) for v in values) if values else "0"
    return f"const {ctype} {name}[{max(len(values), 1)}] = {{{body}}};"


def _table(names, units, what) -> str:
    return "\n".join(f" *   {i:3d}  {n:16s} [{u}]" for i, (n, u) in enumerate(zip(names, units))) or f" *   (no {what})"


def header(model, prefix: str) -> str:
    from .. import __version__
    P, up = model.n - model.m, prefix.upper()
    sizes = {"N": (model.n, "coordinates q and speeds u (the length of q, u, ud, qd)"),
             "M": (model.m, "constraints on the speeds (J u + w = 0, eq. 10)"),
             "MH": (model.m_h, "holonomic constraints f(q, t) = 0 (the dependent coordinates of Newton)"),
             "K": (model.k, "inputs tau"),
             "P": (P, "independent speeds, the degrees of freedom: N - M"),
             "NQ": (model.n - model.m_h, "coordinates Newton holds: N - MH"),
             "NP": (len(model.parameter_names), "parameters p")}
    codes = "\n".join(f"#define {up}_{name} {value}   /* {text.format(prefix=up)} */" for name, value, text in _CODES)
    params = "\n".join(f" *   {i:3d}  {n:16s} = {v!r}" for i, (n, v) in enumerate(zip(model.parameter_names, model._p_list)))
    guard = f"{up}_H"
    return f"""/* {prefix}.h: the dynamics of the mechanism {model.name!r} (exported by loopdyn {__version__}).
 *
 * A standalone C99 library ({prefix}.c, libm only): inverse dynamics (eq. 19, the computed-torque
 * feed-forward), forward dynamics (eq. 20) and Newton's assembly, for one state per call, with
 * the model's parameters as run-time arguments.  Build: `make` (Makefile) or CMake; compile
 * {prefix}.c with any C99 compiler and link with -lm.
 *
 * Calling convention
 *   - Every array is double (index arrays int), row-major, in SI units (m, kg, s, N, N m, rad),
 *     0-based.  Outputs never alias inputs (except q in {prefix}_newton_step/_assemble, updated
 *     in place).  t [s] is the time (models with time-dependent constraints or loads).
 *   - q, u, ud, qd: {up}_N entries in the order of {prefix}_coordinate_names; u are the generalised
 *     speeds (q' = V u + w, eq. 9; u = q' in most models), ud = du/dt.  A state is consistent
 *     when f(q, t) = 0 and J u + w = 0; the functions do not check it.
 *   - tau: {up}_K inputs in the order of {prefix}_input_names (NULL allowed when K = 0).
 *   - p: {up}_NP parameters in the order of {prefix}_parameter_names; NULL means
 *     {prefix}_parameter_values (the values at export).
 *   - Partitions are index arrays: ind_u lists the {up}_P independent speeds (eq. 12: u = B u_ind
 *     + d; the results do not depend on the choice away from singular positions); ind_q lists
 *     the {up}_NQ coordinates Newton holds (the others, MH of them, it moves).  NULL means the
 *     defaults {prefix}_independent_speeds / {prefix}_independent_coordinates (the actuators when
 *     independent).  Choose another set near a singular position of the default one.
 *   - Every function returns 0 ({up}_OK) or one of the codes below; after a failure the outputs
 *     (and q of Newton) hold no meaningful values, except cond and residual.
 *   - Re-entrant and thread-safe: each call allocates its work arrays on the heap (malloc, or
 *     calloc for a model on the sparse path) and frees them before returning; no global state.
 *
 * Coordinates (index, name, unit):
{_table(model.coordinate_names, model.coordinate_units, "coordinates")}
 * Inputs:
{_table(model.input_names, model.input_units, "inputs")}
 * Parameters (index, name = value at export):
{params or " *   (no parameters)"}
 */
#ifndef {guard}
#define {guard}

{chr(10).join(f"#define {up}_{k} {v}   /* {text} */" for k, (v, text) in sizes.items())}
#define {up}_COND_LIMIT {COND_LIMIT!r}   /* conditioning beyond which inverse dynamics returns {up}_CONDITION */

{codes}

#ifdef __cplusplus
extern "C" {{
#endif

/* Names, for a user interface or a log; arrays of at least one entry (C has no empty arrays). */
extern const char *const {prefix}_coordinate_names[];
extern const char *const {prefix}_coordinate_units[];
extern const char *const {prefix}_input_names[];
extern const char *const {prefix}_parameter_names[];
extern const double {prefix}_parameter_values[];   /* {up}_NP: the defaults for p */
extern const double {prefix}_q_reference[];        /* {up}_N: the reference assembly (f = 0 at the defaults) */
extern const int {prefix}_independent_speeds[];    /* {up}_P: the default ind_u */
extern const int {prefix}_independent_coordinates[];  /* {up}_NQ: the default ind_q */

/* Inverse dynamics, eq. (19): the inputs tau ({up}_K) that give the acceleration ud at (q, u, t),
 * from B^T Q tau = B^T (M ud + h) with B of the partition ind_u: the computed-torque feed-forward.
 * ud must satisfy J ud + (dJ/dt u + dw/dt) = 0.  cond (may be NULL): the 1-norm condition
 * number of B^T Q.  Needs as many inputs as degrees of freedom ({up}_FAILED when K != P);
 * {up}_CONDITION near a singular configuration. */
int {prefix}_inverse_dynamics(const double *p, double t, const double *q, const double *u, const double *ud,
        const int *ind_u, double *tau, double *cond);

/* Forward dynamics, eq. (20): q' ({up}_N, qd = V u + w) and u' ({up}_N, ud) at (q, u, t) under
 * the inputs tau, from [B^T M; J] ud = [B^T (Q tau - h); -(dJ/dt u + dw/dt)]. */
int {prefix}_forward_dynamics(const double *p, double t, const double *q, const double *u, const double *tau,
        const int *ind_u, double *qd, double *ud);

/* One Newton step of the assembly f(q, t) = 0: the coordinates not in ind_q move by
 * -(df/dq_dep)^-1 f(q) (rows scaled), q updated in place; residual (may be NULL): |f| (2-norm)
 * after the step. */
int {prefix}_newton_step(const double *p, double t, double *q, const int *ind_q, double *residual);

/* Newton's assembly to a tolerance: at most max_iter steps (>= 1), stopping when |f| and every
 * row's residual over its size are below tol (loopdyn's rule); {up}_NEWTON when |f| > tol then. */
int {prefix}_assemble(const double *p, double t, double *q, const int *ind_q, double tol, int max_iter,
        double *residual);

#ifdef __cplusplus
}}
#endif
#endif
"""


def source(model, prefix: str) -> str:
    """``PREFIX.c``: the names and defaults, the model's generated source with its entry points
    renamed under the prefix, then the one-state entry points."""
    q_ref = reference(model)
    speeds, coords = partitions(model, q_ref)
    strings = lambda names: [_c_string(s) for s in names]          # noqa: E731
    data = [_array("char *const", f"{prefix}_coordinate_names", strings(model.coordinate_names)),
            _array("char *const", f"{prefix}_coordinate_units", strings(model.coordinate_units)),
            _array("char *const", f"{prefix}_input_names", strings(model.input_names)),
            _array("char *const", f"{prefix}_parameter_names", strings(model.parameter_names)),
            _array("double", f"{prefix}_parameter_values", model._p_list, repr),
            _array("double", f"{prefix}_q_reference", [float(x) for x in q_ref], repr),
            _array("int", f"{prefix}_independent_speeds", speeds),
            _array("int", f"{prefix}_independent_coordinates", coords)]
    renames = [f"#define {name} {prefix}_{name}" for name in _RUNTIME_SYMBOLS]
    entry = resources.files("loopdyn.native").joinpath("export.c").read_text()
    return "\n".join([f"/* {prefix}.c: generated by loopdyn from the model {model.name!r}; see {prefix}.h. */",
                      f'#include "{prefix}.h"', "", *data, "",
                      "/* the runtime's own entry points, under the prefix too */", *renames,
                      model.c_source,
                      f"#define LDX(name) {prefix}_##name",
                      f"#define LDX_PARAMETER_VALUES {prefix}_parameter_values",
                      f"#define LDX_COND_LIMIT {prefix.upper()}_COND_LIMIT", entry])


def test_program(model, prefix: str) -> str:
    """``PREFIX_test.c``: Newton, forward and inverse dynamics at the reference assembly at rest,
    printed as ``label value…`` lines (%.17g); exits 1 when a call fails."""
    up = prefix.upper()
    inverse = (f"""    code = {prefix}_inverse_dynamics(NULL, 0.0, q, u, ud, NULL, tau, &cond);
    report("inverse_dynamics", code, tau, {up}_K);
    failed |= code;""" if model.k == model.n - model.m else
               f"    /* no inverse dynamics: {model.k} inputs for {model.n - model.m} degrees of freedom */")
    return f"""/* {prefix}_test.c: the exported library at the reference assembly at rest (generated by loopdyn).
 * Prints one line per result, `label v0 v1 ...` (%.17g), and exits 1 when a call fails. */
#include <stdio.h>
#include <string.h>
#include "{prefix}.h"

static void report(const char *label, int code, const double *x, int n)
{{
    printf("%s", label);
    if (code) printf(" failed %d", code);
    else for (int i = 0; i < n; i++) printf(" %.17g", x[i]);
    printf("\\n");
}}

int main(void)
{{
    double q[{up}_N], u[{up}_N] = {{0}}, qd[{up}_N], ud[{up}_N] = {{0}}, tau[{up}_K > 0 ? {up}_K : 1] = {{0}};
    double residual = 0.0, cond = 0.0;
    int code, failed = 0;
    (void)cond;
    memcpy(q, {prefix}_q_reference, sizeof q);
    code = {prefix}_newton_step(NULL, 0.0, q, NULL, &residual);
    report("newton_residual", code, &residual, 1);
    failed |= code;
    code = {prefix}_forward_dynamics(NULL, 0.0, q, u, tau, NULL, qd, ud);
    report("forward_dynamics_ud", code, ud, {up}_N);
    failed |= code;
    memset(ud, 0, sizeof ud);
{inverse}
    return failed ? 1 : 0;
}}
"""


def makefile(prefix: str) -> str:
    return f"""# Builds lib{prefix}.a and the test program (generated by loopdyn); `make test` runs it.
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -pedantic
AR ?= ar

all: lib{prefix}.a {prefix}_test

lib{prefix}.a: {prefix}.o
\t$(AR) rcs $@ {prefix}.o

{prefix}.o: {prefix}.c {prefix}.h
\t$(CC) $(CFLAGS) -c -o $@ {prefix}.c

{prefix}_test: {prefix}_test.c {prefix}.h lib{prefix}.a
\t$(CC) $(CFLAGS) -o $@ {prefix}_test.c lib{prefix}.a -lm

test: {prefix}_test
\t./{prefix}_test

clean:
\trm -f {prefix}.o lib{prefix}.a {prefix}_test

.PHONY: all test clean
"""


def cmakelists(prefix: str) -> str:
    return f"""# The library {prefix} and its test program (generated by loopdyn).
cmake_minimum_required(VERSION 3.10)
project({prefix} C)
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
add_library({prefix} {prefix}.c)
target_include_directories({prefix} PUBLIC ${{CMAKE_CURRENT_SOURCE_DIR}})
if(NOT WIN32)
  target_link_libraries({prefix} PUBLIC m)
endif()
add_executable({prefix}_test {prefix}_test.c)
target_link_libraries({prefix}_test PRIVATE {prefix})
enable_testing()
add_test(NAME {prefix}_test COMMAND {prefix}_test)
"""

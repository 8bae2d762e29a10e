"""Tables of designs: one row per design, one column per parameter (SI units of the parameter).

``grid`` is the Cartesian product of per-parameter values, ``latin_hypercube`` a stratified
random sample of a box (McKay's Latin hypercube: each parameter's range cut into ``n`` equal
strata, each stratum holding exactly one design).  ``design_table`` checks a user's table
against a model before any work.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ModelError


def _axis(name, spec) -> np.ndarray:
    """``(a, b, n)`` -> n values from a to b; a list or array -> those values."""
    if isinstance(spec, tuple):
        if len(spec) != 3 or isinstance(spec[2], float) and not float(spec[2]).is_integer():
            raise ModelError(f"grid {name!r}: a tuple is (first, last, count), got {spec!r}; give a list for values")
        a, b, n = float(spec[0]), float(spec[1]), int(spec[2])
        if n < 1:
            raise ModelError(f"grid {name!r}: the count must be at least 1, got {spec[2]!r}")
        values = np.linspace(a, b, n)
    else:
        values = np.asarray(spec, dtype=float).ravel()
    if not values.size or not np.all(np.isfinite(values)):
        raise ModelError(f"grid {name!r}: give finite values, got {spec!r}")
    return values


def grid(spec: dict):
    """The Cartesian product of ``spec`` ``{name: (a, b, n) | [values]}`` as a
    ``pandas.DataFrame`` (the first name varies slowest), ``prod(n_i)`` rows."""
    import pandas as pd
    if not spec:
        raise ModelError("grid: give at least one parameter")
    axes = [_axis(name, value) for name, value in spec.items()]
    mesh = np.meshgrid(*axes, indexing="ij")
    return pd.DataFrame({name: m.ravel() for name, m in zip(spec, mesh)})


def latin_hypercube(bounds: dict, n: int, seed=0):
    """``n`` designs in the box ``bounds`` ``{name: (lo, hi)}`` by a Latin hypercube
    (:class:`scipy.stats.qmc.LatinHypercube`): for every parameter each of the ``n`` equal
    sub-intervals of ``[lo, hi]`` holds exactly one design.  ``seed`` fixes the sample."""
    import pandas as pd
    from scipy.stats import qmc
    if not bounds:
        raise ModelError("latin_hypercube: give at least one parameter")
    if int(n) != n or n < 1:
        raise ModelError(f"latin_hypercube: n must be a positive integer, got {n!r}")
    lo, hi = (np.array([float(b[i]) for b in bounds.values()]) for i in (0, 1))
    bad = [name for name, a, b in zip(bounds, lo, hi) if not (math.isfinite(a) and math.isfinite(b) and a <= b)]
    if bad:
        raise ModelError(f"latin_hypercube: bounds of {', '.join(bad)} must be finite (lo, hi) with lo <= hi")
    try:
        sampler = qmc.LatinHypercube(d=len(bounds), rng=seed)
    except TypeError:                                   # SciPy before 1.15 names it seed
        sampler = qmc.LatinHypercube(d=len(bounds), seed=seed)
    unit = sampler.random(int(n))                       # (n, d) in [0, 1)
    return pd.DataFrame(qmc.scale(unit, lo, hi) if np.all(hi > lo) else lo + unit * (hi - lo), columns=list(bounds))


def design_table(model, designs) -> tuple[list, np.ndarray]:
    """``(names, values (D, len(names)))`` of a DataFrame or a mapping of equal-length arrays,
    checked against ``model``'s parameters: an unknown name or a non-finite value is a
    :class:`ModelError` naming it."""
    if hasattr(designs, "columns"):                     # a DataFrame
        names = [str(c) for c in designs.columns]
        columns = [designs[c].to_numpy() for c in designs.columns]
    elif isinstance(designs, dict):
        names, columns = [str(k) for k in designs], [np.atleast_1d(v) for v in designs.values()]
    else:
        raise ModelError(f"designs: give a DataFrame or a mapping of parameter arrays, got {type(designs).__name__}")
    known = model.parameter_names
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ModelError(f"designs: unknown parameter(s) {', '.join(unknown)} of {model.name!r} "
                         f"(parameters: {', '.join(known)})")
    if len(set(names)) != len(names):
        raise ModelError(f"designs: a parameter is given twice ({', '.join(names)})")
    lengths = {len(c) for c in columns}
    if len(lengths) > 1:
        raise ModelError(f"designs: the parameter arrays differ in length ({', '.join(map(str, sorted(lengths)))})")
    try:
        values = np.column_stack([np.asarray(c, dtype=float) for c in columns]) if columns else np.zeros((0, 0))
    except (TypeError, ValueError) as exc:
        raise ModelError(f"designs: parameter values must be numbers ({exc})") from None
    bad = [n for n, col in zip(names, values.T) if not np.all(np.isfinite(col))]
    if bad:
        raise ModelError(f"designs: non-finite values of {', '.join(bad)}")
    return names, values

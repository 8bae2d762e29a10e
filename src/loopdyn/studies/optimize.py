"""``optimize(model, bounds, objective, constraints, task)``: the best design within bounds.

SciPy's ``differential_evolution`` proposes whole populations; each population is evaluated
as one :func:`~loopdyn.sweep` (vectorised per design, on Dask when a client is given), and the
objective and the constraints read the sweep's metrics.  A design that fails (no assembly, a
singular configuration on the path, a limit) is infeasible, never a number.  The evolution's
best design is then polished by a local search from it (``scipy.optimize.minimize``) and the
better of the two kept.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError

_RELATION = re.compile(r"^\s*([A-Za-z_]\w*)\s*(<=|>=)\s*([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)\s*$")


@dataclass(frozen=True)
class Optimum:
    """``x`` {parameter: value} of the best design found, its ``metrics`` (the task's, a
    mapping), ``objective`` its value, ``feasible``, the sweeps' table of every design evaluated
    (``history``, with a ``generation`` column: -1 for the polish) and SciPy's result
    (``scipy_result``)."""

    x: dict
    objective: float
    metrics: dict
    feasible: bool
    evaluations: int
    history: object
    scipy_result: object


def optimize(model, bounds, objective, constraints=(), task="inverse_dynamics", client=None, seed=0,
             popsize=10, maxiter=30, tol=1e-3, polish=True, progress=None, **options) -> Optimum:
    """Minimise ``objective`` over designs with the parameters in ``bounds`` {name: (lo, hi)}.

    objective: a metric of the task (e.g. ``'tau3_peak'``) or a function of the sweep's table
    (a DataFrame, one row per design) returning (D,) values.
    constraints: each ``'metric >= value'`` / ``'metric <= value'``, or ``(metric or function,
    lo, hi)`` with None for an open side.
    task, options: as for :func:`~loopdyn.sweep` (e.g. ``trajectory='reference'``).
    client: None (in-process), ``'local'`` (one LocalCluster for the whole run) or a
    ``distributed.Client``.  ``seed`` makes the run repeatable.
    """
    from scipy.optimize import NonlinearConstraint, differential_evolution

    from .cluster import disconnect, local_cluster
    from .sweep import sweep

    names = list(bounds)
    if not names:
        raise ModelError("optimize: no parameter to vary (bounds is empty)")
    model.parameter_vector({n: 0.0 for n in names})            # unknown names: a ModelError now
    lo, hi = (np.array([float(bounds[n][k]) for n in names]) for k in (0, 1))
    if not (np.isfinite(lo).all() and np.isfinite(hi).all() and (lo < hi).all()):
        raise ModelError(f"optimize: bounds must be finite with lo < hi, got {bounds!r}")
    goal, limits = _reader(objective, "objective"), [_constraint(c) for c in constraints]
    owned = client == "local"
    client = local_cluster() if owned else client
    evaluator = _Evaluator(lambda designs: sweep(model, designs, task, client=client, **options), names, progress)
    try:
        probe = evaluator.table((lo + hi) / 2)                   # names of metrics checked before the search
        for read in (goal, *(f for f, _, _ in limits)):
            read(probe)
        # vectorised constraints return (1, S): one component for S designs
        rules = [NonlinearConstraint(lambda x: evaluator.ok(x)[None], 0.5, np.inf)]
        rules += [NonlinearConstraint(lambda x, f=f: evaluator.value(f, x)[None], a, b) for f, a, b in limits]
        found = differential_evolution(lambda x: evaluator.value(goal, x), list(zip(lo, hi)), constraints=rules,
                                       seed=seed, popsize=popsize, maxiter=maxiter, tol=tol, polish=False,
                                       vectorized=True, updating="deferred")
        best = found.x
        if polish and evaluator.feasible(best, limits):
            best = _polish(evaluator, goal, limits, best, lo, hi)
    finally:
        if owned:
            disconnect(client)
    row = evaluator.row(best)
    return Optimum(dict(zip(names, best.tolist())), float(evaluator.value(goal, best)[0]),
                   {k: v for k, v in row.items() if k not in names}, evaluator.feasible(best, limits),
                   evaluator.count, evaluator.history(), found)


def _reader(spec, what):
    """A function of the sweep table -> (D,) floats, from a metric name or a function."""
    if callable(spec):
        return lambda table: np.asarray(spec(table), dtype=float).reshape(len(table))
    if isinstance(spec, str):
        def column(table):
            if spec not in table:
                raise ModelError(f"optimize: {what} {spec!r} is not a metric of the task "
                                 f"(metrics: {', '.join(c for c in table.columns if c not in ('status', 'message'))})")
            return np.asarray(table[spec], dtype=float)
        return column
    raise ModelError(f"optimize: {what} must be a metric's name or a function of the sweep table, got {spec!r}")


def _constraint(spec):
    """``(reader, lo, hi)`` from ``'metric >= value'`` or ``(metric or function, lo, hi)``."""
    if isinstance(spec, str):
        match = _RELATION.match(spec)
        if not match:
            raise ModelError(f"optimize: constraint {spec!r} is not 'metric >= number' or 'metric <= number'")
        name, rel, value = match.group(1), match.group(2), float(match.group(3))
        return _reader(name, "constraint"), *((value, np.inf) if rel == ">=" else (-np.inf, value))
    try:
        what, a, b = spec
    except (TypeError, ValueError):
        raise ModelError(f"optimize: constraint {spec!r} is not (metric, lo, hi)") from None
    return _reader(what, "constraint"), -np.inf if a is None else float(a), np.inf if b is None else float(b)


class _Evaluator:
    """The sweeps behind the objective and the constraints: each population (or polish point)
    is swept once and its table kept, so the objective and every constraint read the same run."""

    def __init__(self, run, names, progress):
        self.run, self.names, self.progress = run, names, progress
        self.tables, self.count, self.generation = {}, 0, 0

    def table(self, x):
        x = np.asarray(x, dtype=float)
        X = x.reshape(len(self.names), -1)                       # (S, D): SciPy's vectorised layout
        key = X.tobytes()
        if key not in self.tables:
            table = self.run({n: X[i] for i, n in enumerate(self.names)})
            table.insert(0, "generation", self.generation if x.ndim > 1 else -1)
            self.tables[key] = table
            self.count += len(table)
            self.generation += x.ndim > 1
            if self.progress:
                ok = table[table["status"] == "ok"]
                self.progress(f"optimize: {self.count} designs evaluated, {len(ok)}/{len(table)} of the last ok")
        return self.tables[key]

    def ok(self, x):
        return (self.table(x)["status"] == "ok").to_numpy(dtype=float)

    def value(self, reader, x):
        table = self.table(x)
        return np.where(table["status"] == "ok", reader(table), np.inf)     # a failed design is infeasible anyway

    def feasible(self, x, limits) -> bool:
        if not self.ok(x)[0]:
            return False
        return all(a <= self.value(f, x)[0] <= b for f, a, b in limits)

    def row(self, x) -> dict:
        return self.table(x).iloc[0].to_dict()

    def history(self):
        import pandas as pd
        return pd.concat(list(self.tables.values()), ignore_index=True)


def _polish(evaluator, goal, limits, x0, lo, hi):
    """A local search (Nelder–Mead: the metrics are peaks along a path, not smooth) from the
    evolution's best; infeasible points count as +inf.  The better feasible point is returned."""
    from scipy.optimize import minimize

    def penalised(x):
        x = np.clip(x, lo, hi)
        return float(evaluator.value(goal, x)[0]) if evaluator.feasible(x, limits) else np.inf

    span = hi - lo
    simplex = np.vstack([x0] + [np.clip(x0 + 0.05 * span * e, lo, hi) for e in np.eye(len(x0))])
    local = minimize(penalised, x0, method="Nelder-Mead", bounds=list(zip(lo, hi)),
                     options={"initial_simplex": simplex, "xatol": 1e-4 * span.min(), "fatol": 0.0, "maxfev": 60})
    x = np.clip(local.x, lo, hi)
    return x if penalised(x) < penalised(x0) else x0


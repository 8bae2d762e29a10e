"""Prescribed motions of the independent coordinates -> samples of ``q̄, ū, u̇̄``.

With the default speeds (``u = q̇``) the independent speeds are the time derivatives
of the independent coordinates, which is what :meth:`Trajectory.sample` returns.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from .errors import ModelError

KINDS = ("quintic", "cubic_spline")


@dataclass(frozen=True)
class Trajectory:
    """Motion of ``names`` (independent coordinates): each a function of time [s].

    ``position``, ``velocity`` and ``acceleration`` map ``t`` (N,) to arrays (N, p).
    """

    names: tuple
    position: object
    velocity: object
    acceleration: object
    duration: float = 1.0
    together: object = None     # t (N,) -> the three at once, where that is cheaper (shared terms)

    @classmethod
    def from_expressions(cls, exprs: dict, t: sp.Symbol | None = None, duration: float = 1.0) -> "Trajectory":
        """From SymPy expressions in ``t``, differentiated exactly (``{'q2': 2*pi*t}``)."""
        t = t if t is not None else sp.Symbol("t", real=True)
        names = tuple(exprs)
        position, velocity, acceleration, together = _lambdified(tuple(sp.sympify(exprs[k]) for k in names), t)
        return cls(names, position, velocity, acceleration, duration, together)

    @classmethod
    def from_spec(cls, spec, t: sp.Symbol | None = None) -> "Trajectory":
        """From a mechanism's named trajectory (:class:`~loopdyn.mechanism.TrajectorySpec`)."""
        return cls.from_expressions(spec.motion, t, spec.duration)

    @classmethod
    def from_waypoints(cls, times, values, names=None, kind: str = "quintic", bc_type="not-a-knot") -> "Trajectory":
        """Through waypoints: ``times`` (K,) increasing [s], ``values`` (K, p) (or (K,) for one
        coordinate, or a dict {name: (K,)}) of the coordinates ``names``.

        ``kind``: 'quintic' moves from each waypoint to the next by the rest-to-rest blend
        :func:`quintic` (speed and acceleration zero at every waypoint: point-to-point motion);
        'cubic_spline' passes through them with continuous speed and acceleration (SciPy's
        ``CubicSpline``, end conditions ``bc_type``: 'not-a-knot', 'clamped' for zero end speeds,
        'natural').  Before the first and after the last waypoint the ends are held (zero rates).
        The duration is the last time.
        """
        names, t, X = _waypoints(times, values, names)
        if kind == "quintic":
            functions = _quintic_pieces(t, X)
        elif kind == "cubic_spline":
            functions = _spline(t, X, bc_type)
        else:
            raise ModelError(f"waypoints: kind must be one of {', '.join(KINDS)}, got {kind!r}")
        return cls(names, *functions, duration=float(t[-1]))

    @classmethod
    def from_csv(cls, path, names=None, kind: str = "cubic_spline", bc_type="not-a-knot") -> "Trajectory":
        """Through the rows of a CSV file: a header naming ``t`` [s] and coordinates, optionally a
        row of units (as loopdyn writes), then numbers; ``names`` picks columns (default: all but
        ``t``).  Interpolated as :meth:`from_waypoints` with ``kind``."""
        header, rows = _read_table(Path(path))
        if "t" not in header:
            raise ModelError(f"{path}: no column 't' (the times) in the header {header}")
        names = [h for h in header if h != "t"] if names is None else list(names)
        missing = [n for n in names if n not in header]
        if missing:
            raise ModelError(f"{path}: no column {missing[0]!r} (columns: {', '.join(header)})")
        data = {h: rows[:, i] for i, h in enumerate(header)}
        try:
            return cls.from_waypoints(data["t"], {n: data[n] for n in names}, kind=kind, bc_type=bc_type)
        except ModelError as exc:
            raise ModelError(f"{path}: {exc}") from None

    def sample(self, times):
        """``(q̄, q̄̇, q̄̈)``, each (N, p), at ``times`` (N,)."""
        if self.together is not None:
            return self.together(times)
        return self.position(times), self.velocity(times), self.acceleration(times)


@functools.lru_cache(maxsize=64)
def _lambdified(X: tuple, t) -> tuple:
    """Position, velocity and acceleration functions of the expressions ``X`` in ``t``, and one
    function of the three together: built once per motion (the derivatives and lambdify take
    ~0.1 s; a sweep asks for every chunk).  Common subexpressions are evaluated once: the three
    orders of the 2RSS+PPaP's motion at 10,000 times in 1.7 ms together against 7.8 ms apart."""
    p = len(X)
    orders = [[sp.diff(x, t, order) for x in X] for order in range(3)]

    def columns(exprs):
        fn = sp.lambdify(t, exprs, "numpy", cse=True)

        def call(times):
            times = np.asarray(times, dtype=float)
            cols = [np.broadcast_to(np.asarray(c, dtype=float), times.shape) for c in fn(times)]
            return np.stack(cols, axis=-1)
        return call
    every = columns([e for exprs in orders for e in exprs])

    def together(times):
        out = every(times)
        return tuple(np.ascontiguousarray(out[..., k * p:(k + 1) * p]) for k in range(3))
    return (*(columns(exprs) for exprs in orders), together)


def quintic(sigma):
    """The rest-to-rest blend ``s(σ) = 10σ³ - 15σ⁴ + 6σ⁵`` (0 -> 1 with zero end rates)."""
    return 10 * sigma**3 - 15 * sigma**4 + 6 * sigma**5


def _waypoints(times, values, names) -> tuple:
    """``(names, t (K,), X (K, p))`` checked: finite, times strictly increasing, shapes agreeing."""
    if isinstance(values, dict):
        if names is not None:
            raise ModelError("waypoints: give names= or a dict of values, not both")
        names, values = tuple(values), np.column_stack([np.asarray(v, dtype=float) for v in values.values()])
    t = np.asarray(times, dtype=float)
    X = np.asarray(values, dtype=float)
    X = X[:, None] if X.ndim == 1 else X
    names = tuple([names] if isinstance(names, str) else names or ())
    if t.ndim != 1 or len(t) < 2 or X.shape != (len(t), len(names)):
        raise ModelError(f"waypoints: expected times (K,) with K >= 2 and values (K, {len(names)}) for "
                         f"{', '.join(names) or 'names= (none given)'}, got {t.shape} and {X.shape}")
    for what, arr in (("times", t), ("values", X)):
        if not np.isfinite(arr).all():
            k = int(np.argwhere(~np.isfinite(arr))[0][0])
            raise ModelError(f"waypoints: {what} must be finite (row {k}: {arr[k]})")
    steps = np.diff(t)
    if (steps <= 0).any():
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ModelError(f"waypoints: times must increase (t[{k}] = {t[k]} then t[{k + 1}] = {t[k + 1]})")
    return names, t, X


def _held(t, fn):
    """``fn`` on times clipped to [t0, tK], its rates zero outside (the ends held)."""
    def call(times, order):
        times = np.asarray(times, dtype=float)
        inside = ((times >= t[0]) & (times <= t[-1]))[..., None]
        out = fn(np.clip(times, t[0], t[-1]), order)
        return out if order == 0 else np.where(inside, out, 0.0)
    return tuple(functools.partial(call, order=k) for k in range(3))


def _quintic_pieces(t, X):
    """Rest-to-rest quintic blends from each waypoint to the next."""
    def fn(times, order):
        k = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 2)
        h = (t[k + 1] - t[k])[..., None]
        sigma = ((times - t[k]) / (t[k + 1] - t[k]))[..., None]
        dX = X[k + 1] - X[k]
        blend = (quintic(sigma), 30 * sigma**2 * (1 - sigma) ** 2 / h,          # s, ds/dt
                 60 * sigma * (1 - sigma) * (1 - 2 * sigma) / h**2)[order]      # d²s/dt²
        return (X[k] if order == 0 else 0.0) + dX * blend
    return _held(t, fn)


def _spline(t, X, bc_type):
    from scipy.interpolate import CubicSpline
    try:
        spline = CubicSpline(t, X, axis=0, bc_type=bc_type)
    except ValueError as exc:
        raise ModelError(f"waypoints: cubic spline: {exc}") from None
    return _held(t, lambda times, order: spline(times, order))


def _read_table(path: Path) -> tuple:
    """Header and (rows, columns) float array of a CSV file; a second row of units is skipped."""
    from .io.columns import read_columns
    header, _, rows = read_columns(path)
    return header, rows

"""Prescribed motions of the independent coordinates -> samples of ``q̄, ū, u̇̄``.

With the default speeds (``u = q̇``) the independent speeds are the time derivatives
of the independent coordinates, which is what :meth:`Trajectory.sample` returns.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import sympy as sp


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

    @classmethod
    def from_expressions(cls, exprs: dict, t: sp.Symbol | None = None, duration: float = 1.0) -> "Trajectory":
        """From SymPy expressions in ``t``, differentiated exactly (``{'q2': 2*pi*t}``)."""
        t = t if t is not None else sp.Symbol("t", real=True)
        names = tuple(exprs)
        return cls(names, *_lambdified(tuple(sp.sympify(exprs[k]) for k in names), t), duration=duration)

    @classmethod
    def from_spec(cls, spec, t: sp.Symbol | None = None) -> "Trajectory":
        """From a mechanism's named trajectory (:class:`~loopdyn.mechanism.TrajectorySpec`)."""
        return cls.from_expressions(spec.motion, t, spec.duration)

    def sample(self, times):
        """``(q̄, q̄̇, q̄̈)``, each (N, p), at ``times`` (N,)."""
        return self.position(times), self.velocity(times), self.acceleration(times)


@functools.lru_cache(maxsize=64)
def _lambdified(X: tuple, t) -> tuple:
    """Position, velocity and acceleration functions of the expressions ``X`` in ``t``: built once
    per motion (the derivatives and lambdify take ~0.1 s; a sweep asks for every chunk)."""
    def wrap(fn):
        def call(times):
            times = np.asarray(times, dtype=float)
            cols = [np.broadcast_to(np.asarray(c, dtype=float), times.shape) for c in fn(times)]
            return np.stack(cols, axis=-1)
        return call
    return tuple(wrap(sp.lambdify(t, [sp.diff(x, t, order) for x in X], "numpy")) for order in range(3))


def quintic(sigma):
    """The rest-to-rest blend ``s(σ) = 10σ³ - 15σ⁴ + 6σ⁵`` (0 -> 1 with zero end rates)."""
    return 10 * sigma**3 - 15 * sigma**4 + 6 * sigma**5

"""Piecewise polynomials of time: the one form in which the compiled integrator reads a function of
``t`` (a table of inputs, a controller's reference), evaluated alike here and in ``runtime.c``
(``piecewise()``).

Breakpoints ``x`` (N + 1,) [s] and coefficients ``c`` (order + 1, N, k), highest power first, as
SciPy's ``PPoly``: on ``[x_i, x_{i+1}]`` the value is ``Σ_m c[m, i] (t - x_i)^(order - m)``.  Before
the first and after the last breakpoint the end is held (rates zero), as a trajectory's ends are.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError
from .law import Validated

KINDS = ("linear", "cubic_spline")      # interpolations of a table (order 1 and 3)


@dataclass(frozen=True, eq=False)
class Piecewise(Validated):
    """``x`` (N + 1,) breakpoints [s], ``c`` (order + 1, N, k) coefficients (SciPy's ``PPoly``)."""

    x: np.ndarray
    c: np.ndarray

    def __post_init__(self):
        x, c = (np.array(a, dtype=float) for a in (self.x, self.c))     # own, read-only copies
        if x.ndim != 1 or len(x) < 2 or c.ndim != 3 or c.shape[1] != len(x) - 1:
            raise ModelError(f"a piecewise polynomial needs breakpoints x (N + 1,) with N >= 1 and coefficients "
                             f"c (order + 1, N, k), got {x.shape} and {c.shape}")
        _finite_increasing(x, "breakpoints")
        if not np.isfinite(c).all():
            raise ModelError("the coefficients of a piecewise polynomial must be finite")
        for name, a in (("x", x), ("c", c)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def order(self) -> int:
        """The polynomials' degree (1 linear, 3 cubic, 5 quintic)."""
        return len(self.c) - 1

    def __call__(self, t, rate: int = 0) -> np.ndarray:
        """The ``rate``-th time derivative (0, 1, 2) at ``t`` (scalar or (M,)): (k,) or (M, k)."""
        t = np.asarray(t, dtype=float)
        tc = np.clip(t, self.x[0], self.x[-1])
        i = np.clip(np.searchsorted(self.x, tc, side="right") - 1, 0, len(self.x) - 2)
        s = (tc - self.x[i])[..., None]
        out = np.zeros(np.shape(t) + (self.c.shape[2],))
        order = self.order
        for m in range(order + 1 - rate):       # d^rate/ds^rate of Σ c[m] s^(order - m)
            power = order - m
            out = out + self.c[m, i] * (np.prod(np.arange(power, power - rate, -1)) * s ** (power - rate))
        held = ((t < self.x[0]) | (t > self.x[-1]))[..., None]
        return np.where(held, 0.0, out) if rate else out

    def native(self) -> dict:
        """The breakpoints and coefficients as :meth:`loopdyn.native.library.Library.set_law` takes them."""
        return {"x": self.x, "c": self.c}


def interpolate(times, values, kind: str = "cubic_spline") -> Piecewise:
    """Through samples ``values`` (N, k) at ``times`` (N,) [s]: 'linear' or 'cubic_spline'
    (SciPy's ``CubicSpline``, not-a-knot ends)."""
    from scipy.interpolate import CubicSpline
    t, v = _samples(times, values)
    if kind == "linear":
        return Piecewise(t, np.stack([np.diff(v, axis=0) / np.diff(t)[:, None], v[:-1]]))
    if kind == "cubic_spline":
        if len(t) < 4:
            raise ModelError(f"a cubic spline needs at least 4 samples, got {len(t)} (kind='linear' takes 2)")
        sp = CubicSpline(t, v, axis=0)
        return Piecewise(sp.x, np.ascontiguousarray(sp.c))
    raise ModelError(f"interpolation kind must be one of {', '.join(KINDS)}, got {kind!r}")


def hermite(times, z, zd, zdd) -> Piecewise:
    """Quintic Hermite interpolation matching values ``z``, rates ``zd`` and second rates ``zdd``
    (N, k) at ``times`` (N,) [s]: the error is O(h⁶) in the value, O(h⁴) in the second rate."""
    t, z = _samples(times, z)
    zd, zdd = (np.asarray(a, dtype=float).reshape(z.shape) for a in (zd, zdd))
    h = np.diff(t)[:, None]
    z0, z1, v0, v1, a0, a1 = z[:-1], z[1:], zd[:-1] * h, zd[1:] * h, zdd[:-1] * h**2, zdd[1:] * h**2
    # the quintic in σ = s / h through (z, h ż, h² z̈) at σ = 0 and 1, highest power first
    c5 = 6 * (z1 - z0) - 3 * (v0 + v1) + 0.5 * (a1 - a0)
    c4 = -15 * (z1 - z0) + 8 * v0 + 7 * v1 + 1.5 * a0 - a1
    c3 = 10 * (z1 - z0) - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1
    cs = np.stack([c5, c4, c3, 0.5 * a0, v0, z0])
    scale = (1.0 / h) ** np.arange(5, -1, -1)[:, None, None]        # σ^m = s^m / h^m
    return Piecewise(t, np.ascontiguousarray(cs * scale))


def _samples(times, values) -> tuple:
    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    v = v[:, None] if v.ndim == 1 else v
    if t.ndim != 1 or len(t) < 2 or v.shape[0] != len(t) or v.ndim != 2:
        raise ModelError(f"expected times (N,) with N >= 2 and values (N, k), got {t.shape} and {v.shape}")
    if not np.isfinite(v).all():
        raise ModelError("the times and values must be finite")
    _finite_increasing(t, "times")
    return t, v


def _finite_increasing(t, what) -> None:
    if not np.isfinite(t).all():
        raise ModelError(f"the {what} must be finite")
    if (np.diff(t) <= 0).any():
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise ModelError(f"the {what} must increase (t[{k}] = {t[k]} then t[{k + 1}] = {t[k + 1]})")

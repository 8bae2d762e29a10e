"""Measured time histories and what identification makes of them.

Speeds and accelerations come from the measured positions by a Savitzky–Golay differentiator
(``scipy.signal.savgol_filter``): a polynomial of degree ``order`` fitted by least squares over a
window of ``window`` samples, differentiated at its centre.  Being linear in the samples, it
amplifies white position noise of standard deviation ``σ`` to ``σ·‖c_d‖`` for the derivative
``d`` (``c_d`` the filter's coefficients, :func:`noise_gains`): the weights of
:func:`~loopdyn.studies.identify.identify` carry that.  The rest of the configuration comes from
inverse kinematics (the measured coordinates must be an independent set).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from ...errors import ModelError
from ...io.results import read_csv
from ...solve.assembly import assemble
from ...solve.inverse import inverse_kinematics
from ...solve.partition import choose_independent
from ...trajectory import Trajectory


@dataclass(frozen=True)
class Measurements:
    """``t`` (N,) [s], uniformly sampled; ``coordinates`` {name: (N,)} (SI units); ``inputs``
    {name: (N,)} (empty for a free response)."""

    t: np.ndarray
    coordinates: dict
    inputs: dict = field(default_factory=dict)

    @classmethod
    def from_csv(cls, path, model) -> "Measurements":
        """A CSV with a names row (``t``, coordinates and inputs of ``model``; other columns ignored)
        and a units row, as loopdyn writes them."""
        names, _, table = read_csv(path)
        if "t" not in names:
            raise ModelError(f"{path}: no column 't' (columns: {', '.join(names)})")
        col = {nm: table[:, i] for i, nm in enumerate(names)}
        return cls(col["t"], {c: col[c] for c in model.coordinate_names if c in col},
                   {a: col[a] for a in model.input_names if a in col})

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or len(t) < 5:
            raise ModelError(f"measurements: t must hold at least 5 samples, got shape {t.shape}")
        dt = np.diff(t)
        if not (dt > 0).all() or np.ptp(dt) > 1e-6 * dt.mean():
            raise ModelError("measurements: t must be uniformly sampled and increasing "
                             f"(steps {dt.min():.6g} … {dt.max():.6g} s)")
        for kind in ("coordinates", "inputs"):
            for name, x in getattr(self, kind).items():
                if np.shape(x) != t.shape or not np.isfinite(x).all():
                    raise ModelError(f"measurements: {kind[:-1]} {name!r} must be {len(t)} finite samples")

    @property
    def dt(self) -> float:
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))

    def window(self, start: int, stop: int) -> "Measurements":
        """The samples ``start:stop``."""
        cut = slice(start, stop)
        return Measurements(self.t[cut], {k: v[cut] for k, v in self.coordinates.items()},
                            {k: v[cut] for k, v in self.inputs.items()})


def noise_gains(window: int, order: int, dt: float) -> np.ndarray:
    """``‖c_d‖`` for d = 0, 1, 2: the standard deviation of the smoothed value, speed and
    acceleration per unit of white position noise (units 1, 1/s, 1/s²)."""
    from scipy.signal import savgol_coeffs        # scipy.signal costs 0.4 s: not at import loopdyn
    return np.array([np.linalg.norm(savgol_coeffs(window, order, deriv=d, delta=dt, use="dot")) for d in range(3)])


def differentiate(x, dt: float, window: int, order: int = 3):
    """``x`` (N,) smoothed, its rate and its second rate (each (N,)), and the noise of ``x`` estimated
    from the smoothing residual (``std(x - x̂)/√(1 - c₀)``, ``c₀`` the window's centre weight)."""
    if window % 2 == 0 or window <= order or window > len(x):
        raise ModelError(f"Savitzky–Golay window must be odd, above the order {order} and at most {len(x)} "
                         f"samples, got {window}")
    from scipy.signal import savgol_coeffs, savgol_filter
    d = [savgol_filter(x, window, order, deriv=k, delta=dt, mode="interp") for k in range(3)]
    c0 = savgol_coeffs(window, order, use="dot")[window // 2]
    sigma = float(np.std(x - d[0]) / np.sqrt(1.0 - c0))
    return d[0], d[1], d[2], sigma


def measured_set(model, data: Measurements, independent=None) -> list:
    """Names of the measured coordinates that fix the configuration: ``independent`` or, among the
    measured ones, the actuators', the end-effector's, or all of them, whichever is an independent set."""
    p = model.n - model.m
    if independent is not None:
        missing = [c for c in independent if c not in data.coordinates]
        if missing:
            raise ModelError(f"coordinates {', '.join(missing)} are not among the measurements "
                             f"({', '.join(data.coordinates) or 'none'})")
        return list(independent)
    have = [c for c in model.coordinate_names if c in data.coordinates]
    q0 = assemble(model)
    for role in ("actuator", "end_effector", None):
        names = [c for c, r in zip(model.coordinate_names, model.roles) if c in have and role in (None, r)]
        if len(names) == p and [model.coordinate_names[i] for i in choose_independent(model, q0, 0.0, names)] == names:
            return names
    if len(have) > p:
        ind = choose_independent(model, q0, 0.0, have)
        return [model.coordinate_names[i] for i in ind]
    raise ModelError(f"{model.name!r} has {p} degrees of freedom; the measurements hold {len(have)} of its "
                     f"coordinates ({', '.join(have) or 'none'}): not enough to fix the configuration")


@dataclass(frozen=True)
class Processed:
    """Measurements made consistent: ``kin`` (all q, u, u̇ by inverse kinematics), ``names`` the
    measured set, ``sigma_x`` (p,) their position noise, ``gains`` (3,) of :func:`noise_gains`,
    ``smoothed`` (N, p, 3) the filtered value, rate and second rate of each."""

    kin: object
    names: list
    sigma_x: np.ndarray
    gains: np.ndarray
    smoothed: np.ndarray
    trajectory: Trajectory          # the smoothed measured set, as a prescribed motion
    keep: slice                     # the samples kept: half a window from either end is dropped


def process(model, data: Measurements, window: int = 21, order: int = 3, independent=None,
            position_noise=None) -> Processed:
    """Differentiate the measured set (Savitzky–Golay, ``window`` samples, degree ``order``) and
    complete the configuration by inverse kinematics, half a window from either end left out.  ``position_noise`` {name: σ} overrides the
    noise estimated from the smoothing residual (for an encoder of resolution Δ: Δ/√12)."""
    names = measured_set(model, data, independent)
    dt = data.dt
    cols = [differentiate(np.asarray(data.coordinates[c], dtype=float), dt, window, order) for c in names]
    smoothed = np.stack([np.stack(c[:3], axis=-1) for c in cols], axis=1)
    sigma = np.array([(position_noise or {}).get(c, col[3]) for c, col in zip(names, cols)])
    splines = [CubicSpline(data.t, smoothed[:, :, d], axis=0) for d in range(3)]
    traj = Trajectory(tuple(names), *splines, duration=float(data.t[-1] - data.t[0]))
    # half a window from either end the filter extrapolates: noisier than its gains say, dropped
    keep = slice(window // 2, len(data.t) - window // 2)
    kin = inverse_kinematics(model, traj, data.t[keep])
    return Processed(kin, names, sigma, noise_gains(window, order, dt), smoothed[keep], traj, keep)

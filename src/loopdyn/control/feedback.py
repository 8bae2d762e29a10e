"""State-feedback controllers tracking a trajectory: PD and computed torque, evaluated inside the
compiled integrator at every evaluation of the right-hand side (``runtime.c``: ``ld_inputs``).

Input ``j`` drives the coordinate ``z_j`` it acts on (``Q``'s column ``j`` a unit vector); the
reference ``z_ref(t)`` of those coordinates is found by inverse kinematics along the trajectory
and interpolated (quintic Hermite through ``z, ż, z̈``, :func:`~loopdyn.control.piecewise.hermite`),
so the compiled loop reads it as one piecewise polynomial.  With ``e = z_ref - z``:

- PD: ``τ = kp e + kd ė``;
- computed torque: ``τ`` of eq. (19) for the accelerations ``z̈ = z̈_ref + kd ė + kp e`` of the
  actuated coordinates (the others from ``J u̇ + J̇u + ẇ = 0``), so with the exact model the error
  obeys ``ë + kd ė + kp e = 0``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError, SingularConfigurationError
from ..solve.inverse import inverse_kinematics
from ..solve.partition import accelerations, partition
from .piecewise import Piecewise, hermite
from .table import _same_inputs


@dataclass(frozen=True, eq=False)
class Feedback:
    """A tracking controller of ``model``: ``kind`` 'pd' or 'computed_torque', the controlled
    coordinates ``coordinates`` (k names, input j drives the j-th; indices ``act``), gains ``kp``,
    ``kd`` (k,) and the reference ``reference`` (a :class:`Piecewise` of the k coordinates)."""

    kind: str
    model: object
    coordinates: tuple
    act: tuple
    kp: np.ndarray
    kd: np.ndarray
    reference: Piecewise

    def error(self, t, q, u) -> tuple:
        """``(e, ė)`` (…, k) = reference - ``q``, ``u`` of the controlled coordinates at ``t``."""
        act = list(self.act)
        return self.reference(t) - np.asarray(q)[..., act], self.reference(t, 1) - np.asarray(u)[..., act]

    def __call__(self, t, q, u) -> np.ndarray:
        """The inputs τ (k,) at one state: ``t`` [s], ``q``, ``u`` (n,)."""
        e, ed = self.error(t, q, u)
        if self.kind == "pd":
            return self.kp * e + self.kd * ed
        a = self.reference(t, 2) + self.kd * ed + self.kp * e
        model, act = self.model, list(self.act)
        try:
            ud = accelerations(model, q, u, a, act, t, check=False)
            M, h, Q = model.dynamics(q, u, t)[:3]
            B = partition(model, q, act, t, check=False).B
            return np.linalg.solve(B.T @ Q, B.T @ (M @ ud + h))               # eq. (19)
        except np.linalg.LinAlgError:
            raise SingularConfigurationError("BᵀQ or Ĵ of the controlled coordinates (computed torque)", np.inf,
                                             q, t=t, names=model.coordinate_names) from None

    def native_law(self, model) -> dict | None:
        """The compiled form for :func:`~loopdyn.simulate` with ``model``; None for computed torque
        where ``model`` is not the controller's (other parameters: the feed-forward is the
        controller's model, which the reference path evaluates)."""
        _same_inputs(model, self.model.input_names)
        if tuple(model.coordinate_names) != tuple(self.model.coordinate_names):
            raise ModelError(f"the controller is for the coordinates of {self.model.name!r}, not those of {model.name!r}")
        same = (model.c_source == self.model.c_source
                and np.array_equal(model.parameter_vector(), self.model.parameter_vector()))
        if not same and self.kind == "computed_torque":
            return None
        return {"kind": self.kind, **self.reference.native(), "act": list(self.act), "kp": self.kp, "kd": self.kd}


def computed_torque(model, trajectory, kp, kd, t_span=None, dt=1e-3, coordinates=None) -> Feedback:
    """Computed-torque tracking of ``trajectory`` (a :class:`~loopdyn.Trajectory`) by ``model``'s
    inputs: the error ``e`` of the actuated coordinates obeys ``ë + kd ė + kp e = 0``.

    kp [1/s²], kd [1/s]: scalars or (k,), one per input (critically damped: ``kd² = 4 kp``).
    t_span: the reference's interval [s] (default ``(0, trajectory.duration)``; held outside);
    dt: its sampling step [s] for the inverse kinematics and the quintic Hermite interpolation.
    coordinates: the k coordinates the inputs drive, in input order (default: each input's
    coordinate, from the columns of ``Q``).  Needs as many inputs as degrees of freedom.
    Pass the result as ``tau`` to :func:`~loopdyn.simulate`.
    """
    if model.k != model.n - model.m:
        raise ModelError(f"computed torque needs as many inputs as degrees of freedom: {model.name!r} has "
                         f"{model.k} inputs and {model.n - model.m} degrees of freedom")
    return _feedback("computed_torque", model, trajectory, kp, kd, t_span, dt, coordinates)


def pd(model, trajectory, kp, kd, t_span=None, dt=1e-3, coordinates=None) -> Feedback:
    """PD tracking of ``trajectory``: ``τ_j = kp_j e_j + kd_j ė_j`` on the coordinate input j drives.

    kp [input unit / coordinate unit], kd [input unit · s / coordinate unit]: scalars or (k,);
    the other arguments as :func:`computed_torque`.  No model in the law: a steady error under
    loads (gravity) remains.
    """
    return _feedback("pd", model, trajectory, kp, kd, t_span, dt, coordinates)


def driven_coordinates(model) -> list:
    """Index of the coordinate each input acts on alone (``Q``'s column a unit vector at the
    reference assembly); a :class:`ModelError` names an input that does not."""
    Q = model.dynamics(np.asarray(model.guess, dtype=float), np.zeros(model.n), 0.0)[2]
    out = []
    for j, name in enumerate(model.input_names):
        rows = np.flatnonzero(Q[:, j])
        if len(rows) != 1 or Q[rows[0], j] != 1.0:
            raise ModelError(f"input {name!r} does not act on one coordinate alone: give coordinates= "
                             f"(the coordinate each input drives)")
        out.append(int(rows[0]))
    return out


def _feedback(kind, model, trajectory, kp, kd, t_span, dt, coordinates) -> Feedback:
    k = model.k
    if coordinates is None:
        act = driven_coordinates(model)
    else:
        missing = [c for c in coordinates if c not in model.coordinate_names]
        if missing or len(coordinates) != k:
            raise ModelError(f"coordinates: {k} coordinates of {model.name!r} expected, one per input, got "
                             f"{list(coordinates)}")
        act = [model.coordinate_names.index(c) for c in coordinates]
    if len(set(act)) != k:
        raise ModelError(f"the inputs of {model.name!r} drive the same coordinate twice ({act})")
    _rates_are_speeds(model, act)
    gains = [_gain(name, g, k) for name, g in (("kp", kp), ("kd", kd))]
    t0, t1 = (0.0, float(trajectory.duration)) if t_span is None else map(float, t_span)
    if not (t1 > t0 and dt > 0):
        raise ModelError(f"the reference needs t_span with t_end > t_start and dt > 0, got {(t0, t1)} and {dt}")
    times = np.linspace(t0, t1, max(2, int(np.ceil((t1 - t0) / dt)) + 1))
    kin = inverse_kinematics(model, trajectory, times)
    reference = hermite(times, kin.q[:, act], kin.u[:, act], kin.ud[:, act])
    names = tuple(model.coordinate_names[i] for i in act)
    return Feedback(kind, model, names, tuple(act), gains[0], gains[1], reference)


def _rates_are_speeds(model, act) -> None:
    """The laws read ``ė`` from the speeds: refuse a driven coordinate whose speed is not its rate
    (row of ``q̇ = V u + w``, eq. 9, other than ``q̇_i = u_i``)."""
    V, w = model.symbolic.V, model.symbolic.wk
    for i in act:
        if w[i] != 0 or any(V[i, j] != (1 if j == i else 0) for j in range(V.shape[1])):
            raise ModelError(f"the controllers read the rate of {model.coordinate_names[i]!r} from its speed, but "
                             f"{model.name!r} defines other generalised speeds (q̇ = V u + w, eq. 9)")


def _gain(name, g, k) -> np.ndarray:
    a = np.asarray(g, dtype=float)
    if a.shape not in ((), (k,)) or not np.isfinite(a).all():
        raise ModelError(f"{name} must be a finite number or {k} numbers, one per input, got {g!r}")
    return np.broadcast_to(a, (k,)).copy()

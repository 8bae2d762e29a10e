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
from .law import InputLaw, same_inputs
from .piecewise import Piecewise, hermite

KINDS = ("pd", "computed_torque")
MAX_SAMPLES = 1_000_000         # samples of the reference's inverse kinematics, refused beyond


@dataclass(frozen=True, eq=False)
class Feedback(InputLaw):
    """A tracking controller of ``model``: ``kind`` 'pd' or 'computed_torque', the controlled
    coordinates ``coordinates`` (k names, input j drives the j-th; indices ``act``), gains ``kp``,
    ``kd`` (k,) and the reference ``reference`` (a :class:`Piecewise` of the k coordinates, held
    past its last breakpoint as the trajectory is past its end).  ``span`` (t0, t1) [s]: where
    :func:`~loopdyn.simulate` may run it (anywhere when ``hold``)."""

    kind: str
    model: object
    coordinates: tuple
    act: tuple
    kp: np.ndarray
    kd: np.ndarray
    reference: Piecewise
    span: tuple
    hold: bool = False
    WHAT = "controller"

    def __post_init__(self):
        k = len(self.act)
        if self.kind not in KINDS:
            raise ModelError(f"Feedback: kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if len(self.coordinates) != k or not isinstance(self.reference, Piecewise) or self.reference.c.shape[2] != k:
            raise ModelError(f"Feedback: {k} coordinates and a reference of {k} columns expected, got "
                             f"{list(self.coordinates)}")
        for name in ("kp", "kd"):
            g = _gain(name, getattr(self, name), k)
            g.setflags(write=False)
            object.__setattr__(self, name, g)
        object.__setattr__(self, "span", tuple(map(float, self.span)))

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

    def check_model(self, model) -> None:
        """Refuse (:class:`ModelError`) a ``model`` with other inputs, input units or coordinates
        than the controller's, or whose inputs act on other coordinates (``Q``'s nonzeros at
        ``model``'s reference assembly)."""
        if model is self.model:
            return
        mine = self.model
        same_inputs(model, mine.input_names, mine.input_units, self.WHAT)
        if tuple(model.coordinate_names) != tuple(mine.coordinate_names):
            raise ModelError(f"the controller is for the coordinates of {mine.name!r}, not those of {model.name!r}")
        q = np.asarray(model.guess, dtype=float)
        Qa, Qb = (m.dynamics(q, np.zeros(m.n), 0.0)[2] != 0 for m in (mine, model))
        for j in np.flatnonzero((Qa != Qb).any(axis=0)):
            raise ModelError(f"input {model.input_names[j]!r} of {model.name!r} acts on "
                             f"{_names(model, Qb[:, j])}, in {mine.name!r} (the controller's) on {_names(mine, Qa[:, j])}")

    def native_law(self, model) -> dict | None:
        """The compiled form for :func:`~loopdyn.simulate` with ``model`` (after :meth:`check`);
        None for computed torque where ``model`` is not the controller's (other equations or
        parameters: the feed-forward is the controller's model, which the reference path
        evaluates)."""
        same = (model.c_source == self.model.c_source
                and np.array_equal(model.parameter_vector(), self.model.parameter_vector()))
        if not same and self.kind == "computed_torque":
            return None
        return {"kind": self.kind, **self.reference.native(), "act": list(self.act), "kp": self.kp, "kd": self.kd}


def computed_torque(model, trajectory, kp, kd, t_span=None, dt=1e-3, coordinates=None, hold=False) -> Feedback:
    """Computed-torque tracking of ``trajectory`` (a :class:`~loopdyn.Trajectory`) by ``model``'s
    inputs: the error ``e`` of the actuated coordinates obeys ``ë + kd ė + kp e = 0``.

    kp [1/s²], kd [1/s]: scalars or (k,), one per input (critically damped: ``kd² = 4 kp``).
    t_span: the interval [s] the controller is for (default ``(0, trajectory.duration)``): a run
    outside it is refused unless ``hold`` (then the reference holds its ends); past the
    trajectory's end the reference is the trajectory's held end.  dt: the reference's sampling
    step [s] for the inverse kinematics and the quintic Hermite interpolation (at most
    ``MAX_SAMPLES`` samples over the trajectory's part of ``t_span``).
    coordinates: the k coordinates the inputs drive, in input order (default: each input's
    coordinate, from the columns of ``Q``).  Needs as many inputs as degrees of freedom.
    Pass the result as ``tau`` to :func:`~loopdyn.simulate`.
    """
    if model.k != model.n - model.m:
        raise ModelError(f"computed torque needs as many inputs as degrees of freedom: {model.name!r} has "
                         f"{model.k} inputs and {model.n - model.m} degrees of freedom")
    return _feedback("computed_torque", model, trajectory, kp, kd, t_span, dt, coordinates, hold)


def pd(model, trajectory, kp, kd, t_span=None, dt=1e-3, coordinates=None, hold=False) -> Feedback:
    """PD tracking of ``trajectory``: ``τ_j = kp_j e_j + kd_j ė_j`` on the coordinate input j drives.

    kp [input unit / coordinate unit], kd [input unit · s / coordinate unit]: scalars or (k,);
    the other arguments as :func:`computed_torque`.  No model in the law: a steady error under
    loads (gravity) remains.
    """
    return _feedback("pd", model, trajectory, kp, kd, t_span, dt, coordinates, hold)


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


def _feedback(kind, model, trajectory, kp, kd, t_span, dt, coordinates, hold) -> Feedback:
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
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0 and dt > 0):
        raise ModelError(f"the reference needs finite t_span with t_end > t_start and dt > 0, got {(t0, t1)} and {dt}")
    times = _sample_times(t0, t1, float(trajectory.duration), dt)
    kin = inverse_kinematics(model, trajectory, times)
    reference = hermite(times, kin.q[:, act], kin.u[:, act], kin.ud[:, act])
    names = tuple(model.coordinate_names[i] for i in act)
    return Feedback(kind, model, names, tuple(act), gains[0], gains[1], reference, (t0, t1), bool(hold))


def _sample_times(t0, t1, duration, dt) -> np.ndarray:
    """The reference's samples every ``dt`` [s] over ``[t0, t1]`` up to the trajectory's end
    ``duration`` (held after it, so one step past it at most), refused past ``MAX_SAMPLES``."""
    end = min(t1, duration) if duration > t0 else min(t1, t0 + dt)
    count = np.ceil((end - t0) / dt) + 1
    if count > MAX_SAMPLES:
        raise ModelError(f"the reference over {t0:.6g} … {end:.6g} s every dt = {dt:g} s takes {count:.3g} samples; "
                         f"the limit is {MAX_SAMPLES:,} (give a larger dt)")
    return np.linspace(t0, end, max(2, int(count)))


def _rates_are_speeds(model, act) -> None:
    """The laws read ``ė`` from the speeds: refuse a driven coordinate whose speed is not its rate
    (row of ``q̇ = V u + w``, eq. 9, other than ``q̇_i = u_i``), checked numerically at the
    reference assembly and at a state away from it, at two times (no SymPy at run time)."""
    q = np.asarray(model.guess, dtype=float)
    away = q + np.random.default_rng(0).uniform(-0.5, 0.5, q.shape)
    rows = [model.velocity(x, t)[2:] for x, t in ((q, 0.0), (away, 0.37))]
    for i in act:
        if any(abs(wk[i]) > 0 or np.abs(V[i] - np.eye(len(V))[i]).max() > 1e-12 for V, wk in rows):
            raise ModelError(f"the controllers read the rate of {model.coordinate_names[i]!r} from its speed, but "
                             f"{model.name!r} defines other generalised speeds (q̇ = V u + w, eq. 9)")


def _names(model, column) -> str:
    """The coordinates a column of ``Q``'s nonzeros names, for messages."""
    return ", ".join(model.coordinate_names[i] for i in np.flatnonzero(column)) or "no coordinate"


def _gain(name, g, k) -> np.ndarray:
    """A gain (k,) from a number or k numbers, checked finite."""
    a = np.asarray(g, dtype=float)
    if a.shape not in ((), (k,)) or not np.isfinite(a).all():
        raise ModelError(f"{name} must be a finite number or {k} numbers, one per input, got {g!r}")
    return np.broadcast_to(a, (k,)).copy()

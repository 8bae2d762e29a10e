"""What a sweep computes for each design: a small registry of tasks.

A task has three steps: ``check(model)`` on the nominal model before any work (a bad trajectory
name is a :class:`ModelError` then, not a row per design), ``prepare(model)`` once per sweep on
the nominal model (what does not depend on the parameters: a trajectory's samples; the result
travels to the workers with the chunks, so it must pickle) and ``evaluate(model, prepared) ->
{metric: value}`` per design, vectorised over that design's samples.  ``evaluate`` may return
``status`` and ``message`` keys (a simulation that stopped); an exception it raises becomes the
design's failing row.  ``units(model)`` gives the metrics' SI units.  Any function
``f(model) -> dict`` is a task too.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelError, UnderactuatedError


@dataclass(frozen=True)
class _Sampled:
    """A prescribed motion already sampled: ``names`` and ``(q̄, q̄̇, q̄̈)`` (N, p) at the times
    they were taken at (what :func:`~loopdyn.inverse_kinematics` asks of a trajectory)."""

    names: tuple
    samples: tuple

    def sample(self, times):
        return self.samples


def _trajectory_spec(model, name):
    mech = model.symbolic.mechanism
    found = dict(getattr(mech, "trajectories", None) or {})
    if not found:
        raise ModelError(f"model {model.name!r} has no named trajectories")
    name = name or next(iter(found))
    if name not in found:
        raise ModelError(f"no trajectory {name!r} in {model.name!r} (trajectories: {', '.join(found)})")
    return mech, found[name]


def _closeness_roles(model) -> bool:
    """Whether the type I/II closeness is defined (p end-effector and p actuated coordinates)."""
    from ..solve.kinetostatics import roles
    try:
        roles(model)
    except ModelError:
        return False
    return True


@dataclass(frozen=True)
class InverseDynamics:
    """Inverse kinematics and inverse dynamics (eq. 19) along a named ``trajectory`` of the
    model (default: its first) at ``samples`` equally spaced times over its duration.

    Metrics per input ``j`` (its name, e.g. ``tau1``): ``<j>_peak`` max |τ_j|, ``<j>_rms`` the
    RMS of τ_j, ``<j>_power_peak`` max |τ_j s_j| [W] with ``s_j = Q[:, j]ᵀ u`` the speed input j
    drives (``Qτ`` is the inputs' generalised force, so ``τ_j s_j`` is input j's power); and,
    where the model has p end-effector and p actuated coordinates, ``type1_min`` and
    ``type2_min``, the smallest closeness to a type I / II singularity along the path
    (:func:`~loopdyn.singularity`) over every
    ``closeness_stride``-th sample and the last (the closeness' SVDs cost several times the
    inverse dynamics itself on the 2RSS+PPaP: a stride of 10 makes them a tenth; ``closeness``
    False leaves them out).  The closeness homogenises angles and lengths by one characteristic
    length for every design, the nominal model's (:func:`~loopdyn.characteristic_length`), so
    that the designs' values compare."""

    trajectory: str | None = None
    samples: int = 1001
    independent: tuple | None = None
    closeness: bool = True
    closeness_stride: int = 1

    def check(self, model):
        _trajectory_spec(model, self.trajectory)
        for what, value, least in (("samples", self.samples, 2), ("closeness_stride", self.closeness_stride, 1)):
            if int(value) != value or value < least:
                raise ModelError(f"inverse_dynamics: {what} must be an integer >= {least}, got {value!r}")
        p = model.n - model.m
        if model.k < p:
            raise UnderactuatedError(p, model.k, f" in {model.name!r}")

    def prepare(self, model):
        from ..trajectory import Trajectory
        mech, spec = _trajectory_spec(model, self.trajectory)
        times = np.linspace(0.0, spec.duration, int(self.samples))
        traj = Trajectory.from_spec(spec, mech.t)
        Q = model.symbolic.Q
        moving = Q.free_symbols & (set(model.symbolic.coordinates) | {model.symbolic.t})
        closeness = None
        if self.closeness and _closeness_roles(model):
            from ..solve import characteristic_length
            every = np.unique(np.r_[np.arange(0, len(times), int(self.closeness_stride)), len(times) - 1])
            closeness = every, characteristic_length(model)
        return times, _Sampled(traj.names, traj.sample(times)), closeness, not moving

    def evaluate(self, model, prepared):
        from ..solve import inverse_dynamics, inverse_kinematics, singularity
        times, motion, closeness, constant_Q = prepared
        kin = inverse_kinematics(model, motion, times)
        idr = inverse_dynamics(model, kin, independent=self.independent)
        # a joint actuator's Q does not move: one state, through the scalar variant (the batched
        # one costs 0.3 ms on a single 2RSS+PPaP state)
        Q = (np.asarray(model.dynamics(kin.q[0], kin.u[0], float(kin.t[0]))[2])[None] if constant_Q
             else model.dynamics(kin.q, kin.u, kin.t)[2])          # (1 | N, n, k)
        power = np.abs(idr.tau * np.einsum("ni,nij->nj", kin.u, np.broadcast_to(Q, (len(times),) + Q.shape[1:])))
        out = {}
        for j, name in enumerate(model.input_names):
            tau = idr.tau[:, j]
            out[f"{name}_peak"] = float(np.max(np.abs(tau)))
            out[f"{name}_rms"] = float(np.sqrt(np.mean(tau * tau)))
            out[f"{name}_power_peak"] = float(np.max(power[:, j]))
        if closeness is not None:
            every, length = closeness
            rep = singularity(model, kin.q[every], kin.t[every], length)
            out["type1_min"], out["type2_min"] = float(np.min(rep.type1)), float(np.min(rep.type2))
        return out

    def units(self, model):
        out = {}
        for name, unit in zip(model.input_names, model.input_units):
            out.update({f"{name}_peak": unit, f"{name}_rms": unit, f"{name}_power_peak": "W"})
        return out | {"type1_min": "", "type2_min": ""}                  # dimensionless


@dataclass(frozen=True)
class Workspace:
    """The workspace on a grid of end-effector coordinates (:func:`~loopdyn.workspace`,
    ``axes`` ``{coordinate: (lo, hi, count)}``, ``fixed`` the others held).  Metrics:
    ``reachable`` the reachable measure (area [m²] on a 2-D grid, volume on a 3-D one, in the
    axes' units), ``free`` that of the singularity-free region connected to the reference pose,
    ``gci`` the global conditioning index over the reachable points, ``points`` their count."""

    axes: dict = field(default_factory=dict)
    fixed: dict | None = None

    def check(self, model):
        if not self.axes:
            raise ModelError("workspace task: give axes {coordinate: (lo, hi, count)}")
        model.index(list(self.axes) + list(self.fixed or {}))

    def prepare(self, model):
        return None

    def evaluate(self, model, prepared):
        from ..solve import global_conditioning_index, workspace
        ws = workspace(model, self.axes, self.fixed)
        reached = ws.q[ws.reachable]
        gci = global_conditioning_index(model, reached) if len(reached) else float("nan")
        return {"reachable": ws.measure(), "free": ws.measure(ws.free), "gci": gci, "points": float(len(reached))}

    def units(self, model):
        units = [model.coordinate_units[model.index([a])[0]] or "1" for a in self.axes]
        unit = " ".join(units) if len(set(units)) > 1 else f"{units[0]}^{len(units)}"
        return {"reachable": unit, "free": unit, "gci": "", "points": ""}


@dataclass(frozen=True)
class Simulate:
    """Direct dynamics (eq. 20) over ``duration`` [s] from ``q0``, ``u0`` (as
    :func:`~loopdyn.simulate` takes them; default the reference assembly at rest) under constant
    inputs ``tau`` (k,) (default none).  Metrics: ``<coordinate>_final`` and
    ``u_<coordinate>_final``, the state at the end; ``energy_drift`` [J] the change of kinetic
    plus potential energy from the first to the last sample (conservative models: the
    integration error; with inputs or friction it includes their work).  A run that stops early
    is a row with status 'singular' or 'failed' and the state it reached."""

    duration: float = 1.0
    q0: object = None
    u0: object = None
    tau: object = None
    samples: int = 101

    def check(self, model):
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ModelError(f"simulate task: duration must be a positive number of seconds, got {self.duration!r}")

    def prepare(self, model):
        return np.linspace(0.0, float(self.duration), int(self.samples))

    def evaluate(self, model, times):
        from ..solve import simulate
        r = simulate(model, (0.0, float(self.duration)), self.q0, self.u0, tau=self.tau, t_eval=times)
        T, U, _ = model.energy(r.q[[0, -1]], r.u[[0, -1]], r.t[[0, -1]])
        out = {f"{c}_final": float(v) for c, v in zip(model.coordinate_names, r.q[-1])}
        out |= {f"u_{c}_final": float(v) for c, v in zip(model.coordinate_names, r.u[-1])}
        out["energy_drift"] = float((T[1] + U[1]) - (T[0] + U[0]))
        if r.status != "finished":
            out |= {"status": r.status, "message": r.message}
        return out

    def units(self, model):
        out = {f"{c}_final": u for c, u in zip(model.coordinate_names, model.coordinate_units)}
        return out | {f"u_{c}_final": f"{u}/s" for c, u in zip(model.coordinate_names, model.coordinate_units)} | \
            {"energy_drift": "J"}


@dataclass(frozen=True)
class Function:
    """A user's function of the design's model: ``f(model) -> {metric: value}``."""

    f: object

    def check(self, model):
        pass

    def prepare(self, model):
        return None

    def evaluate(self, model, prepared):
        out = self.f(model)
        if not isinstance(out, dict):
            raise ModelError(f"task {getattr(self.f, '__name__', self.f)!r} returned {type(out).__name__}, "
                             "expected a dict of metrics")
        return out

    def units(self, model):
        return {}


TASKS = {"inverse_dynamics": InverseDynamics, "workspace": Workspace, "simulate": Simulate}


def task(spec, **options):
    """A task from ``spec``: a task object, a registered name (``'inverse_dynamics'``,
    ``'workspace'``, ``'simulate'``; '-' for '_' accepted) with ``options`` (or a pair
    ``(name, {options})``), or a function of the model."""
    if isinstance(spec, tuple) and len(spec) == 2 and isinstance(spec[0], str):
        spec, options = spec[0], {**spec[1], **options}
    if isinstance(spec, str):
        key = spec.replace("-", "_")
        if key not in TASKS:
            raise ModelError(f"unknown task {spec!r} (tasks: {', '.join(TASKS)}, or a function of the model)")
        try:
            return TASKS[key](**options)
        except TypeError as exc:
            raise ModelError(f"task {spec!r}: {exc}") from None
    if options:
        raise ModelError(f"task options {', '.join(options)} go with a task name, not {spec!r}")
    if hasattr(spec, "evaluate") and hasattr(spec, "prepare"):
        return spec
    if callable(spec):
        return Function(spec)
    raise ModelError(f"task: give a task name ({', '.join(TASKS)}) or a function of the model, got {spec!r}")

"""The workspace over a grid of end-effector coordinates, on the reference branch.

Each grid point holds the end-effector coordinates at its values (the others of the grid's
coordinates fixed) and is assembled by Newton from a neighbour already assembled: the grid is
swept in waves of growing distance from the point nearest the reference assembly, so every
point is reached by continuation from the reference pose and branches never mix (a point that
only another branch reaches, or one cut off by the workspace boundary, stays unreached).  Each
wave is one batched Newton over its points.

On the points reached: the joint limits, the type I and type II closeness and the dexterity
(:mod:`loopdyn.solve.kinetostatics`), the singularity-free region connected to the reference
pose, and the static inputs that hold the mechanism under its own loads (eq. 19 at rest), with
the region where every actuator stays within its limit.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.ndimage

from ..errors import ModelError
from ..numerics import newton, newton_batch
from .assembly import assemble
from . import singular
from .partition import complement, partition, resolve_indices
from .parameters import takes_params

FREE_CLOSENESS = 1e-2      # a point this close to a type I or II singularity is not "free"


@dataclass(frozen=True)
class Workspace:
    """A workspace grid: ``axes`` {name: (n_i,)}; arrays over the grid's shape ``(n_1, …)``.

    ``q`` (…, n) is NaN where a point was not reached; ``reachable``, ``within_limits``,
    ``free`` (singularity-free and connected to the reference pose) and ``within_actuator_limits``
    are boolean; ``type1``, ``type2`` closeness in [0, 1] and ``kappa`` (condition number of the
    homogenised inverse Jacobian) are NaN where not reached; ``tau`` (…, k) the static inputs."""

    names: tuple
    axes: dict
    q: np.ndarray
    reachable: np.ndarray
    within_limits: np.ndarray
    type1: np.ndarray
    type2: np.ndarray
    kappa: np.ndarray
    free: np.ndarray
    tau: np.ndarray
    within_actuator_limits: np.ndarray
    start: tuple                 # grid index of the reference pose

    @property
    def cell(self) -> float:
        """The measure of one grid cell [m², m³ or mixed units of the axes]."""
        return float(np.prod([np.ptp(a) / max(len(a) - 1, 1) for a in self.axes.values()]))

    def measure(self, region=None) -> float:
        """Area (2-D grid) or volume (3-D) of ``region`` (default: the reachable points)."""
        return float(np.count_nonzero(self.reachable if region is None else region)) * self.cell


def grid(spec: dict) -> dict:
    """``{name: (lo, hi, count)}`` or ``{name: array}`` -> ``{name: 1-D array}``."""
    out = {}
    for name, value in spec.items():
        if isinstance(value, tuple) and len(value) == 3:
            lo, hi, count = value
            out[name] = np.linspace(float(lo), float(hi), int(count))
        else:
            out[name] = np.asarray(value, dtype=float).ravel()
        if out[name].size < 1 or not np.all(np.isfinite(out[name])):
            raise ModelError(f"workspace grid {name!r}: give finite values (lo, hi, count) or an array")
    return out


def _waves(shape, start):
    """Grid indices (k, d) by wave: points at grid distance d (sum of |index steps|) from start."""
    index = np.indices(shape).reshape(len(shape), -1).T
    dist = np.abs(index - np.asarray(start)).sum(axis=1)
    order = np.argsort(dist, kind="stable")
    bounds = np.searchsorted(dist[order], np.arange(dist.max() + 2))
    return [index[order[bounds[d]:bounds[d + 1]]] for d in range(dist.max() + 1)]


def _assemble_grid(model, names, axes, fixed, t):
    """Configurations (…, n) on the reference branch by wave continuation (NaN unreached)."""
    ind = resolve_indices(model, list(names) + list(fixed))
    free = complement(model.n, ind)
    if len(free) != model.m_h:
        raise ModelError(f"workspace of {model.name!r}: the grid and the fixed values hold {len(ind)} coordinates "
                         f"({', '.join(list(names) + list(fixed))}); the position constraints leave "
                         f"{model.n - model.m_h} to hold (fix the others with fixed=/--fixed)")
    q_ref = model.guess.copy()
    for name, value in fixed.items():
        q_ref[model.index([name])[0]] = value
    q_ref = assemble(model, q_ref, fixed=list(fixed), t=t)
    shape = tuple(len(a) for a in axes.values())
    cols = model.index(list(names))
    start = tuple(int(np.argmin(np.abs(a - q_ref[c]))) for a, c in zip(axes.values(), cols))
    q_ref = _towards(model, q_ref, cols, [a[i] for a, i in zip(axes.values(), start)], free, t)
    q = np.full(shape + (model.n,), np.nan)
    side = np.zeros(shape)                       # sign of det Ĵ with the end-effector held
    side_ref = _signs(model, q_ref[None], ind, t)[0]
    for wave in _waves(shape, start):
        guess = np.empty((len(wave), model.n))
        guess_side = np.empty(len(wave))
        known = np.zeros(len(wave), bool)
        for k, idx in enumerate(map(tuple, wave)):
            if idx == start:
                guess[k], guess_side[k], known[k] = q_ref, side_ref, True
                continue
            for axis in range(len(shape)):          # a neighbour one step nearer the start
                step = np.sign(start[axis] - idx[axis])
                if step:
                    nb = list(idx)
                    nb[axis] += int(step)
                    if np.isfinite(q[tuple(nb)][0]):
                        guess[k], guess_side[k], known[k] = q[tuple(nb)], side[tuple(nb)], True
                        break
        if not known.any():
            continue
        wave, guess, guess_side = wave[known], guess[known], guess_side[known]
        for axis, (c, a) in enumerate(zip(cols, axes.values())):
            guess[:, c] = a[wave[:, axis]]
        sol, res = newton_batch(model, guess, free, t)
        ok = res <= 1e-10
        # near the workspace boundary the two branches meet and Newton may land on the other:
        # a point whose det Ĵ changed sign from its neighbour's crossed a type I position
        sides = np.zeros(len(sol))
        sides[ok] = _signs(model, sol[ok], ind, t)
        ok &= sides == guess_side
        q[tuple(wave[ok].T)] = sol[ok]
        side[tuple(wave[ok].T)] = sides[ok]
    return q, start


def _held(model, q, t, independent, wrench):
    """The inputs (N, k) that balance ``wrench`` (6,) on the end-effector at rest: eq. (19) with
    the wrench's generalised force ``G = (∂ω/∂u, ∂v/∂u)ᵀ wrench`` (eq. 14): ``BᵀQ τ = -Bᵀ G``."""
    W = np.asarray(wrench, dtype=float).reshape(6)
    G = np.einsum("...ij,i->...j", model.ee_partials(q, t), W)
    B = partition(model, q, model.index(list(independent)), t, check=False).B
    Q = model.dynamics(q, np.zeros_like(q), t)[2]
    BT = np.swapaxes(B, -1, -2)
    with np.errstate(all="ignore"):          # minimum-norm where redundant (k > p) or singular (flagged)
        return np.einsum("...ij,...j->...i", np.linalg.pinv(np.nan_to_num(BT @ Q)), -np.einsum("...ij,...j->...i", BT, G))


def _towards(model, q, cols, target, free, t, steps=20):
    """The reference assembly carried to the grid point nearest it, in small steps (the grid
    need not hold the reference pose itself); ModelError when the way is not clear."""
    q = q.copy()
    start = q[cols].copy()
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        q[cols] = start + s * (np.asarray(target) - start)
        q, r, _ = newton(model, q, free, t)
        if not r <= 1e-10:
            raise ModelError(f"workspace of {model.name!r}: the reference assembly does not reach the grid point "
                             f"nearest it ({', '.join(f'{model.coordinate_names[c]}={v:.6g}' for c, v in zip(cols, target))});"
                             " centre the grid on the reference pose, or it is singular for these coordinates")
    return q


def _signs(model, q, ind, t):
    """Sign of det Ĵ (rows scaled) of the partition with ``ind`` independent at ``q`` (N, n)."""
    return singular.scan(model, q, np.full(len(q), float(t)), ind)[1] if len(q) else np.zeros(0)


@takes_params
def workspace(model, axes, fixed=None, t=0.0, closeness=FREE_CLOSENESS, progress=None,
              wrench=None) -> Workspace:
    """The workspace on a grid of end-effector coordinates (see the module).

    axes: ``{coordinate: (lo, hi, count)}`` or ``{coordinate: values}`` for 1 to 3 coordinates;
    fixed: ``{coordinate: value}`` for coordinates held at other values than the grid's (e.g.
    the other end-effector coordinates); closeness: the type I/II closeness below which a point
    does not count as singularity-free; wrench: a load on the end-effector frame besides the
    model's own, ``(moment [N m], force [N])`` (6,) in that frame's components, which the static
    inputs ``tau`` balance too.
    """
    from .inverse import inverse_dynamics
    from .kinetostatics import dexterity, roles, singularity
    axes = grid(axes)
    names = tuple(axes)
    fixed = dict(fixed or {})
    say = progress or (lambda msg: None)
    shape = tuple(len(a) for a in axes.values())
    say(f"workspace: assembling {int(np.prod(shape))} points by continuation")
    q, start = _assemble_grid(model, names, axes, fixed, t)
    reach = np.isfinite(q[..., 0])
    type1, type2, kappa = (np.full(shape, np.nan) for _ in range(3))
    tau = np.full(shape + (model.k,), np.nan)
    if reach.any():
        say(f"workspace: closeness and dexterity at {int(reach.sum())} points")
        qs = q[reach]
        rep = singularity(model, qs, t)
        type1[reach], type2[reach] = rep.type1, rep.type2
        kappa[reach] = dexterity(model, qs, t).kappa
        if model.k and model.k >= model.n - model.m:
            zero = np.zeros_like(qs)
            idr = inverse_dynamics(model, np.full(len(qs), float(t)), qs, zero, zero, allow_singular=True,
                                   allow_limits=True)
            tau[reach] = idr.tau if wrench is None else idr.tau + _held(model, qs, t, idr.independent, wrench)
    limits = getattr(model, "limits", None)
    within = reach.copy()
    if limits is not None:
        lo, hi = np.asarray(limits, dtype=float).T
        with np.errstate(invalid="ignore"):
            within &= np.all((q >= lo) & (q <= hi), axis=-1)
    regular = within & (type1 > closeness) & (type2 > closeness)
    actuators = roles(model)[1]
    if regular[start]:
        # a type II position crossed between two cells flips det Ĵ of the actuators' partition
        act_side = np.zeros(shape)
        act_side[reach] = _signs(model, q[reach], actuators, t)
        regular &= act_side == act_side[start]
    labels = scipy.ndimage.label(regular)[0]
    free = (labels == labels[start]) & regular if regular[start] else np.zeros(shape, bool)
    input_limits = getattr(model, "input_limits", None)
    ok_tau = reach.copy()
    if input_limits is not None and model.k:
        with np.errstate(invalid="ignore"):
            ok_tau &= np.all(np.abs(tau) <= np.asarray(input_limits, dtype=float), axis=-1)
    return Workspace(names, axes, q, reach, within, type1, type2, kappa, free, tau, ok_tau, start)

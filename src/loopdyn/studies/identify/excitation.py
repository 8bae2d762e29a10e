"""Excitation design: a finite Fourier series of the independent coordinates optimised for the
regressor's condition number.

Each independent coordinate follows ``q_j(t) = q_j0 + Σ_l a_jl sin(l ω t) + b_jl (cos(l ω t) - 1)``
(``ω = 2π/period``, ``l = 1 … harmonics``): periodic, starting at the reference assembly ``q_j0``.
The coefficients minimise the condition number of the stacked regressor, its columns scaled to
unit norm (so the criterion measures how far the parameters' effects on the inputs are from
collinear, whatever their units), at ``samples`` instants over one period.  A candidate whose
excursion passes ``amplitude`` or the coordinate limits is penalised; one that meets a singular
configuration (inverse kinematics refuses it: type I of the prescribed set, type II of the
inputs' through ``BᵀQ``) counts as infinitely bad.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ...errors import LoopdynError, ModelError
from ...solve.assembly import assemble
from ...solve.inverse import inverse_kinematics
from ...trajectory import Trajectory
from .regressor import Regressor

BAD = 1e12


@dataclass(frozen=True)
class Excitation:
    """The designed motion: ``trajectory`` (one period), ``coefficients`` (p, harmonics, 2) the
    ``a, b`` of each coordinate, ``condition`` of the scaled regressor, ``start`` its value for
    the initial coefficients, ``evaluations`` of the criterion."""

    trajectory: Trajectory
    coefficients: np.ndarray
    condition: float
    start: float
    evaluations: int


def fourier(names, q0, coefficients, period: float) -> Trajectory:
    """The Fourier-series :class:`~loopdyn.Trajectory` of ``names`` about ``q0`` (p,)."""
    C = np.asarray(coefficients, dtype=float)
    w = 2 * np.pi / period
    ell = np.arange(1, C.shape[1] + 1)

    def derivative(order):
        def call(times):
            phase = np.multiply.outer(np.asarray(times, dtype=float), ell * w)          # (N, H)
            s, c, f = np.sin(phase), np.cos(phase), (ell * w) ** order
            # d^k/dt^k of sin and cos: the k-th rotation of (sin, cos)
            ds = [s, c, -s][order] * f
            dc = ([c - 1, -s, -c][order]) * f
            return (q0 if order == 0 else 0) + ds @ C[:, :, 0].T + dc @ C[:, :, 1].T
        return call
    return Trajectory(tuple(names), derivative(0), derivative(1), derivative(2), duration=period)


def scaled_condition(Y) -> float:
    """Condition number of the stacked ``Y`` (N, k, n_π) with unit-norm columns."""
    W = Y.reshape(-1, Y.shape[-1])
    if not np.isfinite(W).all():
        return np.inf
    D = np.linalg.norm(W, axis=0)
    return float(np.linalg.cond(W / np.where(D > 0, D, 1.0))) if (D > 0).all() else np.inf


def excitation(model, params, independent=None, harmonics: int = 3, period: float = 2.0, amplitude=None,
               samples: int = 100, maxiter: int = 400, seed: int = 0, start=None) -> Excitation:
    """Design an exciting motion of ``independent`` (default: the end-effector coordinates, else the
    actuators') for the parameters ``params`` of ``model``.  ``amplitude`` (p,) the largest
    excursion of each from the reference assembly (default 0.3 rad or 0.1 characteristic lengths
    … given per coordinate in its unit); ``start`` (p, harmonics, 2) initial coefficients (default
    small random ones); Nelder–Mead for at most ``maxiter`` iterations."""
    R = Regressor(model, params)
    if independent is None:
        for role in ("end_effector", "actuator"):
            independent = [c for c, r in zip(model.coordinate_names, model.roles) if r == role]
            if len(independent) == model.n - model.m:
                break
    idx = model.index(independent)
    if len(idx) != model.n - model.m:
        raise ModelError(f"excitation: {model.n - model.m} independent coordinates needed, got {independent}")
    q_ref = assemble(model)
    q0 = q_ref[idx]
    amp = np.array([0.3 if model.coordinate_units[i] == "rad" else 0.05 for i in idx]) if amplitude is None \
        else np.broadcast_to(np.asarray(amplitude, dtype=float), (len(idx),))
    lo, hi = model.limits[idx, 0], model.limits[idx, 1]
    times = np.linspace(0, period, samples, endpoint=False)
    rng = np.random.default_rng(seed)
    x0 = (np.asarray(start, dtype=float) if start is not None else
          rng.uniform(-1, 1, (len(idx), harmonics, 2)) * amp[:, None, None] / (2 * harmonics)).ravel()
    shape = (len(idx), harmonics, 2)
    count = [0]

    def criterion(x):
        count[0] += 1
        traj = fourier(independent, q0, x.reshape(shape), period)
        path = traj.position(times)
        excess = np.maximum(np.abs(path - q0) / amp - 1, 0).max() + np.maximum(np.maximum(lo - path, path - hi), 0).max()
        if excess > 0:
            return np.log10(BAD) + 10 * excess
        try:
            kin = inverse_kinematics(model, traj, times, q_guess=q_ref)
            return np.log10(min(scaled_condition(R(kin.q, kin.u, kin.ud, kin.t)[0]), BAD))
        except (LoopdynError, np.linalg.LinAlgError):
            return np.log10(BAD)
    first = 10 ** criterion(x0)
    sol = minimize(criterion, x0, method="Nelder-Mead", options={"maxiter": maxiter, "xatol": 1e-6, "fatol": 1e-6})
    return Excitation(fourier(independent, q0, sol.x.reshape(shape), period), sol.x.reshape(shape),
                      float(10 ** sol.fun), float(first), count[0])

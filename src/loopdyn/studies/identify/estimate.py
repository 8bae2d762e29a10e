"""``identify(model, data, params, method)``: least-squares estimates of a model's parameters.

* ``'ols'``: ``τ = Y π + τ₀`` stacked over samples and inputs, ordinary least squares.
* ``'wls'``: the same, each residual weighted by its variance: the input sensor's (estimated
  from the residuals, per input, unless given) plus the position noise amplified by the
  differentiator into the speeds and accelerations and carried to ``τ`` through ``∂τ/∂ū`` and
  ``∂τ/∂u̇̄`` (:mod:`loopdyn.studies.identify.data`); iterated, since the variance depends on ``π``.
* ``'nonlinear'``: any parameters (lengths, offsets too): ``scipy.optimize.least_squares`` on the
  weighted input residual, inverse kinematics and dynamics of the run-time-parameter model per
  candidate (the compiled code is shared, nothing is rebuilt).
* ``'output_error'`` (chosen when no input is measured, a free response): the motion simulated
  with the candidate parameters from a fitted initial state matched to the measured coordinates.

Covariances: ``s² (AᵀA)⁻¹`` with ``A`` the weighted regressor (or the residual's Jacobian at the
optimum) and ``s²`` the weighted residual's mean square; intervals from Student's t.  The errors
of samples within one smoothing window are correlated, which the formula ignores: where the
position noise dominates, the intervals are optimistic.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from ...errors import LoopdynError, ModelError
from ...solve.direct import simulate
from ...solve.inverse import inverse_dynamics, inverse_kinematics
from ...solve.partition import partition
from .base import base_parameters
from .data import Measurements, differentiate, measured_set, process
from .regressor import Regressor
from .result import Identification

METHODS = ("ols", "wls", "nonlinear", "output_error")
ILL_CONDITIONED = 1e10     # column-scaled regressor beyond this: the parameters are not separable


def identify(model, data, params, method: str = "wls", window: int = 21, order: int = 3, independent=None,
             position_noise=None, input_noise=None, iterations: int = 3, regressor=None) -> Identification:
    """Estimate ``params`` (names, or one comma-separated string) of ``model`` from ``data``.

    ``data``: :class:`~loopdyn.studies.identify.Measurements` or a CSV path (:meth:`Measurements.from_csv`).
    ``window``, ``order``: the Savitzky–Golay differentiator (odd number of samples, degree).
    ``independent``: the measured coordinates that fix the configuration (default: chosen among
    those measured).  ``position_noise`` {coordinate: σ} and ``input_noise`` {input: σ}: sensor
    noise when known (else estimated).  ``regressor``: a :class:`Regressor` of ``params`` to reuse
    (the linear methods; else one is generated).  See the module's text for the methods."""
    if isinstance(data, (str, Path)):
        data = Measurements.from_csv(data, model)
    names = [s.strip() for s in params.split(",")] if isinstance(params, str) else list(params)
    if method not in METHODS:
        raise ModelError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    unknown = [n for n in names if n not in model.parameter_names]
    if not names or (unknown and (method in ("nonlinear", "output_error") or not data.inputs)):
        # the linear methods also take the standard inertial set (loopdyn.studies.identify.inertial), checked there
        raise ModelError(f"unknown parameter{'s' * (len(unknown) > 1)} {', '.join(map(repr, unknown)) or '(none given)'}"
                         f" of {model.name!r} (parameters: {', '.join(model.parameter_names)})")
    if not data.inputs or method == "output_error":
        return output_error(model, data, names, window, order, independent, position_noise)
    missing = [a for a in model.input_names if a not in data.inputs]
    if missing:
        raise ModelError(f"inputs {', '.join(missing)} of {model.name!r} are not among the measurements")
    proc = process(model, data, window, order, independent, position_noise)
    tau = np.column_stack([data.inputs[a] for a in model.input_names])[proc.keep]
    fit = _nonlinear if method == "nonlinear" else _linear
    if regressor is not None and regressor.names != names:
        raise ModelError(f"the regressor given is of {', '.join(regressor.names)}, not of {', '.join(names)}")
    return fit(model, proc, tau, names, method, input_noise, iterations, window, regressor)


def _weighted_solve(Y, y, var):
    """``π``, covariance and condition number of ``min Σ (y - Y π)²/var``; Y (N, k, n), y, var (N, k)."""
    sw = 1.0 / np.sqrt(var)
    A = (Y * sw[..., None]).reshape(-1, Y.shape[-1])
    b = (y * sw).ravel()
    D = np.linalg.norm(A, axis=0)
    D = np.where(D > 0, D, 1.0)
    x, *_ = np.linalg.lstsq(A / D, b, rcond=None)
    pi = x / D
    r = b - A @ pi
    dof = max(len(b) - len(pi), 1)
    cond = np.linalg.cond(A / D)
    cov = (r @ r / dof) * np.linalg.pinv((A / D).T @ (A / D)) / np.outer(D, D)
    return pi, cov, cond, dof


def _propagated(R, proc, pi) -> np.ndarray:
    """Variance (N, k) of ``τ`` from the position noise carried through the differentiator.

    The slopes ``∂τ/∂ū``, ``∂τ/∂u̇̄`` are central differences over ±2 standard deviations of the
    speed and acceleration noise: where ``τ`` is smooth that is the derivative, where it jumps
    (Coulomb friction at a reversal, closer than the noise to it) the jump shows as a large
    variance, and such samples lose their weight."""
    kin, model = proc.kin, R.model
    q, u, ud, t = kin.q, kin.u, kin.ud, kin.t
    B = partition(model, q, proc.names, t, check=False).B
    var = np.zeros((len(t), model.k))
    for j, sigma in enumerate(proc.sigma_x):
        for d, (du, dud) in ((1, (1, 0)), (2, (0, 1))):
            h = 2.0 * max(sigma * proc.gains[d], 1e-9 * max(1.0, float(np.abs(proc.smoothed[:, j, d]).max())))
            step = h * B[..., j]
            up = R.inputs(q, u + du * step, ud + dud * step, t, pi)
            down = R.inputs(q, u - du * step, ud - dud * step, t, pi)
            var += ((up - down) / (2 * h) * sigma * proc.gains[d]) ** 2
    return var


def _linear(model, proc, tau, names, method, input_noise, iterations, window, regressor):
    kin = proc.kin
    R = regressor or Regressor(model, names, independent=proc.names)
    Y, tau0 = R(kin.q, kin.u, kin.ud, kin.t)
    y = tau - tau0
    var = np.ones_like(y)
    pi, cov, cond, dof = _weighted_solve(Y, y, var)
    if cond > ILL_CONDITIONED:
        base = base_parameters(R, kin.q, kin.u, kin.ud, kin.t)
        raise ModelError(f"the parameters {', '.join(names)} are not separable from these data (condition number "
                         f"{cond:.3g}); identifiable: {', '.join(base.labels)}"
                         + (f"; no effect: {', '.join(base.unidentifiable)}" if base.unidentifiable else ""))
    for _ in range(iterations if method == "wls" else 0):
        prop = _propagated(R, proc, pi)
        r2 = np.mean((y - np.einsum("...ij,j->...i", Y, pi)) ** 2, axis=0)
        sensor = np.array([(input_noise or {}).get(a, np.nan) for a in model.input_names]) ** 2
        estimated = np.maximum(r2 - prop.mean(axis=0), 1e-3 * r2)
        var = np.where(np.isnan(sensor), estimated, sensor)[None, :] + prop
        pi, cov, cond, dof = _weighted_solve(Y, y, var)
    predicted = np.einsum("...ij,j->...i", Y, pi) + tau0
    return Identification(method, list(names), pi, cov, R.values(), list(model.input_names),
                          list(model.input_units), kin.t, tau, predicted, float(cond), dof, window)


def _run(model, names, theta, fixed_guess):
    """``model`` with ``names`` set to ``theta``, assembled from ``fixed_guess`` (no continuation)."""
    return model.with_params(dict(zip(names, theta)), guess=fixed_guess)


def _nonlinear(model, proc, tau, names, method, input_noise, iterations, window, regressor=None):
    theta0 = model.parameter_vector()[[model.parameter_names.index(n) for n in names]]
    t, q0 = proc.kin.t, proc.kin.q[0]

    def predict(theta):
        m = _run(model, names, theta, q0)
        kin = inverse_kinematics(m, proc.trajectory, t)
        return inverse_dynamics(m, kin, independent=proc.names).tau

    sigma = np.array([(input_noise or {}).get(a, np.nan) for a in model.input_names])
    scale = np.where(np.isnan(sigma), np.sqrt(np.mean((tau - predict(theta0)) ** 2, axis=0)) + 1e-300, sigma)

    def residual(theta):
        try:
            return ((tau - predict(theta)) / scale).ravel()
        except LoopdynError:                  # a candidate that does not assemble: far from the data
            return np.full(tau.size, 1e6)
    x_scale = np.where(theta0 != 0, np.abs(theta0), 1.0)
    for _ in range(2):                        # second pass: weights from the first fit's residuals
        sol = least_squares(residual, theta0, x_scale=x_scale, diff_step=1e-7)
        theta0 = sol.x
        rms = np.sqrt(np.mean((tau - predict(sol.x)) ** 2, axis=0))
        scale = np.where(np.isnan(sigma), rms + 1e-300, sigma)
    sol = least_squares(residual, theta0, x_scale=x_scale, diff_step=1e-7)
    return _from_jacobian(method, names, sol, model.parameter_vector()[[model.parameter_names.index(n) for n in names]],
                          list(model.input_names), list(model.input_units), t, tau, predict(sol.x), window)


def _from_jacobian(method, names, sol, nominal, outputs, units, t, measured, predicted, window):
    J = sol.jac
    D = np.linalg.norm(J, axis=0)
    D = np.where(D > 0, D, 1.0)
    dof = max(len(sol.fun) - len(sol.x), 1)
    s2 = float(sol.fun @ sol.fun) / dof
    cov = s2 * np.linalg.pinv((J / D).T @ (J / D)) / np.outer(D, D)
    return Identification(method, list(names), sol.x, cov, np.asarray(nominal), outputs, units, t, measured,
                          predicted, float(np.linalg.cond(J / D)), dof, window)


def output_error(model, data: Measurements, names, window: int = 21, order: int = 3, independent=None,
                 position_noise=None, initial: bool = True) -> Identification:
    """Fit ``names`` to a free response: simulate from a fitted initial state and match the measured
    coordinates (weighted by their noise).  ``initial``: the initial coordinates and speeds of the
    measured set are estimated too (as ``<name>(t0)``, ``u_<name>(t0)``), starting from the smoothed
    data; otherwise taken from it."""
    coords = measured_set(model, data, independent)
    idx = model.index(coords)
    t = data.t
    y = np.column_stack([data.coordinates[c] for c in coords])
    diffs = [differentiate(y[:, j], data.dt, window, order) for j in range(len(coords))]
    sigma = np.array([(position_noise or {}).get(c, d[3]) for c, d in zip(coords, diffs)])
    sigma = np.where(sigma > 0, sigma, 1e-12)
    start = np.array([d[0][0] for d in diffs] + [d[1][0] for d in diffs])
    pidx = [model.parameter_names.index(n) for n in names]
    nominal = model.parameter_vector()[pidx]
    theta0 = np.concatenate([nominal, start]) if initial else nominal
    p = len(coords)

    def predict(theta):
        m = _run(model, names, theta[:len(names)], model.guess)
        x0 = theta[len(names):] if initial else start
        run = simulate(m, (t[0], t[-1]), dict(zip(coords, x0[:p])), dict(zip(coords, x0[p:])), t_eval=t)
        if run.status != "finished" or len(run.t) != len(t):
            raise ModelError(f"output error: the simulation stopped ({run.message})")
        return run.q[:, idx]

    def residual(theta):
        try:
            return ((y - predict(theta)) / sigma).ravel()
        except LoopdynError:
            return np.full(y.size, 1e6)
    x_scale = np.concatenate([np.where(nominal != 0, np.abs(nominal), 1.0)] +
                             ([np.maximum(np.abs(start), 1e-3)] if initial else []))
    sol = least_squares(residual, theta0, x_scale=x_scale, diff_step=1e-6)
    labels = list(names) + ([f"{c}(t0)" for c in coords] + [f"u_{c}(t0)" for c in coords] if initial else [])
    units = [model.coordinate_units[i] for i in idx]
    return _from_jacobian("output_error", labels, sol, np.concatenate([nominal, start]) if initial else nominal,
                          coords, units, t, y, predict(sol.x), window)

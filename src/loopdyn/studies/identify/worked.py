"""The worked examples of identification, on measurements synthesised by loopdyn with known
parameters and documented sensor noise (``python -m loopdyn.studies.identify.worked`` prints them all).

1. :func:`pendulum_decay`: the paper's pendulum experiment, chain L released from an angle, its
   free decay read by an encoder; ``c_rev`` by output error, beside the logarithmic decrement.
2. :func:`prismatic`: the paper's prismatic-joint experiment, chain L driven along A-L1, force
   (load cell) and displacement (LVDT) read; ``c_pri`` (and Coulomb ``F_c``) by weighted least squares.
3. :func:`whole_mechanism`: the 2RSS+PPaP along a designed excitation, its masses and friction
   coefficients identified, the inputs predicted along the reference trajectory.
4. :func:`design_comparison`: the spread of the estimates over noise realisations, designed versus
   a naive excitation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy.signal import find_peaks
from scipy.stats import t as student

from ...compile import compile as compile_model
from ...derive import derive
from ...examples import chain_l, rss_ppap, rss_ppap_trajectory
from ...solve.inverse import inverse_dynamics, inverse_kinematics
from ...solve.direct import simulate
from ...solve.partition import partition
from ...trajectory import Trajectory
from .data import Measurements, differentiate
from .estimate import identify
from .excitation import excitation, fourier
from .regressor import Regressor
from .synthetic import measure

ENCODER = 2 * math.pi / 4096          # 12-bit encoder on the parallelogram [rad]
LVDT = 1e-5                           # LVDT resolution [m]
LOAD_CELL = 0.2                       # load cell noise, standard deviation [N]
RSS_ENCODER = 2 * math.pi / 65536     # 16-bit encoders on the 2RSS+PPaP's active revolutes [rad]
RSS_LVDT = 1e-6                       # the 2RSS+PPaP's slider scale [m]
RSS_NOISE = {"tau1": 0.005, "tau2": 0.005, "tau3": 0.05}   # torque and force sensors [N m, N m, N]
# the differentiator for the 2RSS+PPaP at 1 kHz: 63 ms, degree 5 (degree 3 or a longer window bias the
# accelerations of the excitation's harmonics by more than the noise they remove)
RSS_FILTER = {"window": 63, "order": 5}
RSS_PARAMS = ["m_crank", "m_rod", "m_L1", "m_bar", "m_L3", "m_B", "c_rev", "c_pri"]


def _model(mech):
    return compile_model(derive(mech))


@dataclass(frozen=True)
class Decay:
    """The pendulum experiment: ``fit`` (output error), the logarithmic-decrement estimate of
    ``c_rev`` with its 95 % interval, and the record."""

    fit: object
    log_decrement: float
    log_decrement_interval: tuple
    data: Measurements
    truth: float


def pendulum_decay(duration: float = 20.0, rate: float = 100.0, angle: float = 0.5, seed: int = 0,
                   guess: float = 0.003, model=None) -> Decay:
    """Chain L released at rest from ``angle`` [rad], ``phi1`` read at ``rate`` [Hz] by a 12-bit
    encoder (:data:`ENCODER`) for ``duration`` [s]; the fit starts from ``c_rev = guess``."""
    model = model or _model(chain_l("pendulum"))
    truth = model.parameter_vector()[model.parameter_names.index("c_rev")]
    t = np.arange(0.0, duration, 1.0 / rate)
    run = simulate(model, (0.0, t[-1]), {"phi1": angle}, None, t_eval=t)
    data = measure(run, {"phi1": ENCODER}, seed=seed)
    fit = identify(model.with_params({"c_rev": guess}), data, ["c_rev"], window=11)
    c, ci = log_decrement(model, data)
    return Decay(fit, c, ci, data, float(truth))


def log_decrement(model, data: Measurements, coordinate: str = "phi1", window: int = 11):
    """The classical estimate: the peaks ``A_i`` of the free decay decay as ``exp(-σ t)`` with
    ``σ = C/(2 I)`` (a linear oscillator); ``I`` the reduced inertia and ``C/c_rev`` the total
    damping per unit coefficient, both from the model at rest.  A line fitted to ``ln A_i``
    gives ``σ`` and its 95 % interval."""
    x, *_ = differentiate(data.coordinates[coordinate], data.dt, window)
    peaks, _ = find_peaks(x)
    tp, lnA = data.t[peaks], np.log(x[peaks])
    A = np.column_stack([np.ones_like(tp), tp])
    coef, res, *_ = np.linalg.lstsq(A, lnA, rcond=None)
    s2 = float(np.sum((lnA - A @ coef) ** 2)) / max(len(tp) - 2, 1)
    se = math.sqrt(s2 * np.linalg.inv(A.T @ A)[1, 1])
    q0 = model.guess
    B = partition(model, q0, [coordinate]).B[:, 0]
    M = model.dynamics(q0, np.zeros(model.n))[0]
    inertia = float(B @ M @ B)
    per_unit = float(model.with_params({"c_rev": 1.0}, guess=q0).energy(q0, B)[2])   # C/c_rev [1/rad² s]
    scale = 2 * inertia / per_unit
    k = student.ppf(0.975, max(len(tp) - 2, 1))
    return -coef[1] * scale, (float((-coef[1] - k * se) * scale), float((-coef[1] + k * se) * scale))


def _sweep(T):
    """The slider's displacement: two sines, 0.5 and 1.7 Hz, ±0.07 m [m]."""
    t = sp.Symbol("t", real=True)
    return Trajectory.from_expressions({"zL1": sp.Rational(5, 100) * sp.sin(sp.pi * t)
                                        + sp.Rational(2, 100) * sp.sin(sp.Rational(34, 10) * sp.pi * t)}, t, T)


def prismatic(duration: float = 10.0, coulomb: float = 0.0, seed: int = 0, rate: float = 1000.0,
              method: str = "wls", model=None):
    """Chain L driven along A-L1 (:func:`_sweep`), with Coulomb friction ``coulomb`` [N] besides
    the viscous 15 N s/m; force read with the load cell's noise (:data:`LOAD_CELL`), displacement
    by the LVDT (:data:`LVDT`).  Estimates ``c_pri``, and ``F_c`` when ``coulomb`` is not 0.
    Returns ``(identification, measurements)``."""
    model = model or _model(chain_l("slider"))
    truth = model.with_params({"F_c": coulomb}, guess=model.guess)
    t = np.arange(0.0, duration, 1.0 / rate)
    res = inverse_dynamics(truth, inverse_kinematics(truth, _sweep(duration), t))
    data = measure(res, {"zL1": LVDT}, {"F": LOAD_CELL}, seed=seed)
    params = ["c_pri", "F_c"] if coulomb else ["c_pri"]
    return identify(model, data, params, method=method, window=31), data


def rss_excitation(model=None, maxiter: int = 600, period: float = 1.0):
    """The designed excitation of the 2RSS+PPaP's end-effector (±4, ±6, ±4 cm)."""
    model = model or _model(rss_ppap())
    return excitation(model, RSS_PARAMS, harmonics=3, period=period, amplitude=[0.04, 0.06, 0.04], maxiter=maxiter)


def rss_measurements(model, trajectory, cycles: int, rate: float = 1000.0, seed: int = 0) -> Measurements:
    """The 2RSS+PPaP moved along ``trajectory`` (repeated ``cycles`` times), its actuators read:
    ``theta1, theta2`` by 16-bit encoders, ``q3`` (= the slider's ``zL1``) by a 1 µm scale, the
    inputs with :data:`RSS_NOISE`."""
    t = np.arange(0.0, cycles * trajectory.duration, 1.0 / rate)
    res = inverse_dynamics(model, inverse_kinematics(model, trajectory, t))
    return measure(res, {"theta1": RSS_ENCODER, "theta2": RSS_ENCODER, "q3": RSS_LVDT}, RSS_NOISE, seed=seed)


def whole_mechanism(model=None, design=None, cycles: int = 4, seed: int = 0):
    """Identify :data:`RSS_PARAMS` along the designed excitation; returns ``(identification,
    prediction RMS error per input along the reference trajectory (k,), the design)``."""
    model = model or _model(rss_ppap())
    design = design or rss_excitation(model)
    data = rss_measurements(model, design.trajectory, cycles, seed=seed)
    fit = identify(model, data, RSS_PARAMS, method="wls", independent=["theta1", "theta2", "q3"], **RSS_FILTER)
    ref = inverse_kinematics(model, rss_ppap_trajectory(), np.linspace(0, 1, 1001))
    R = Regressor(model, RSS_PARAMS)
    predicted = R.inputs(ref.q, ref.u, ref.ud, ref.t, fit.estimates)
    true = inverse_dynamics(model, ref).tau
    return fit, np.sqrt(np.mean((predicted - true) ** 2, axis=0)), design


def naive_trajectory(model, period: float = 1.0) -> Trajectory:
    """A naive excitation: one harmonic per coordinate at the design's amplitudes (±4, ±6, ±4 cm)."""
    q0 = model.guess[model.index(["q1", "q2", "q3"])]
    C = np.zeros((3, 1, 2))
    C[:, 0, 0] = [0.04, 0.06, 0.04]
    return fourier(["q1", "q2", "q3"], q0, C, period)


def design_comparison(model=None, design=None, runs: int = 10, cycles: int = 2):
    """Spread (standard deviation over ``runs`` noise realisations) of each estimate with the
    designed and the naive excitation, and the mean predicted standard deviations:
    ``{'designed'|'naive': (spread (n_π,), predicted (n_π,), condition)}``."""
    model = model or _model(rss_ppap())
    design = design or rss_excitation(model)
    out = {}
    measured = ["theta1", "theta2", "q3"]
    R = Regressor(model, RSS_PARAMS, independent=measured)
    for name, traj in (("designed", design.trajectory), ("naive", naive_trajectory(model))):
        fits = [identify(model, rss_measurements(model, traj, cycles, seed=s), RSS_PARAMS, method="wls",
                         independent=measured, regressor=R, **RSS_FILTER) for s in range(runs)]
        est = np.array([f.estimates for f in fits])
        out[name] = (est.std(axis=0, ddof=1), np.mean([f.std for f in fits], axis=0), fits[0].condition)
    return out


def pendulum_figure(path, dec: Decay | None = None):
    """The pendulum-decay fit: the encoder's readings, the fitted simulation and the decrement's
    peaks, saved to ``path`` (the README's figure)."""
    from ...plot import _finish, close, plt
    dec = dec or pendulum_decay()
    fit = dec.fit
    fig, ax = plt.subplots(figsize=(6.4, 2.8))
    every = 3
    ax.plot(fit.t[::every], fit.measured[::every, 0], ".", ms=2, color="0.55", label="encoder (12 bit)")
    ax.plot(fit.t, fit.predicted[:, 0], lw=1.0, label=f"output-error fit: c_rev = {fit['c_rev']:.5g} N m s/rad")
    lo, hi = fit.interval[0]
    ax.set_title(f"chain L released at 0.5 rad: c_rev 95 % interval [{lo:.5g}, {hi:.5g}]; "
                 f"log. decrement {dec.log_decrement:.5g}", fontsize=8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("phi1 [rad]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    close(_finish(fig, path))
    return path


def main(argv=None):
    import sys
    argv = sys.argv[1:] if argv is None else argv
    dec = pendulum_decay()
    if argv[:1] == ["--figure"]:
        print(pendulum_figure(argv[1], dec))
        return
    lo, hi = dec.log_decrement_interval
    print("1. pendulum decay (20 s at 100 Hz, 12-bit encoder):")
    print(dec.fit.summary())
    print(f"   logarithmic decrement: c_rev = {dec.log_decrement:.6g} [{lo:.6g}, {hi:.6g}] N m s/rad")
    for coulomb in (0.0, 2.0):
        fits = [prismatic(coulomb=coulomb, seed=s)[0] for s in range(8)]
        print(f"2. prismatic joint (10 s at 1 kHz, Coulomb {coulomb} N), seed 0:")
        print(fits[0].summary())
        for j, name in enumerate(fits[0].names):
            truth = 15.0 if name == "c_pri" else coulomb
            est = np.array([f.estimates[j] for f in fits])
            cover = sum(f.interval[j, 0] <= truth <= f.interval[j, 1] for f in fits)
            print(f"   {name} over 8 realisations: mean {est.mean():.6g}, spread {est.std(ddof=1):.3g}, "
                  f"intervals covering the truth {cover}/8")
    design = rss_excitation()
    print(f"3. 2RSS+PPaP: excitation condition {design.start:.3g} -> {design.condition:.3g}")
    fit, rms, _ = whole_mechanism(design=design)
    print(fit.summary())
    print("   prediction along the reference trajectory, RMS error:", rms)
    print("4. spread of the estimates, designed vs naive:")
    for name, (spread, predicted, cond) in design_comparison(design=design).items():
        print(f"   {name} (condition {cond:.3g}): spread {np.array2string(spread, precision=3)}")


if __name__ == "__main__":
    main()      # python -m loopdyn.studies.identify.worked [--figure docs/figures/identify_pendulum.png]

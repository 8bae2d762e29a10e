"""Inputs on the compiled path: tables of inputs, PD and computed-torque tracking (loopdyn.control).

References: the analytic solution of the designed error dynamics ë + kd ė + kp e = 0; a run
with constant inputs; the inverse kinematics of the trajectory the tabulated inputs came from,
with the convergence orders of linear (2) and cubic-spline (4) interpolation."""
import numpy as np
import pytest

import loopdyn as ld
from loopdyn import control
from loopdyn.cli import main
from loopdyn.io import write_csv

KP, KD = np.array([100.0, 144.0, 64.0]), np.array([20.0, 15.0, 16.0])    # critically, under- and critically damped
DE = (0.02, -0.01, 0.005)           # the start's offset from the reference [rad, rad, m]


@pytest.fixture(scope="module")
def model():
    return ld.compile(ld.derive(ld.examples.rss_ppap()))


@pytest.fixture(scope="module")
def traj():
    return ld.examples.rss_ppap_trajectory()


@pytest.fixture(scope="module")
def ct(model, traj):
    return control.computed_torque(model, traj, KP, KD)


def designed_error(t, e0, ed0, kp, kd):
    """e(t) of ë + kd ė + kp e = 0 from e(0) = e0, ė(0) = ed0 (each input its own gains), (N, k)."""
    out = []
    for a, b, p, d in zip(e0, ed0, kp, kd):
        disc = d * d - 4 * p
        if abs(disc) < 1e-12 * d * d:                       # critically damped: a double root
            w = d / 2
            out.append((a + (b + w * a) * t) * np.exp(-w * t))
        else:
            r1, r2 = (-d + np.sqrt(complex(disc))) / 2, (-d - np.sqrt(complex(disc))) / 2
            c1 = (b - r2 * a) / (r1 - r2)
            out.append(np.real(c1 * np.exp(r1 * t) + (a - c1) * np.exp(r2 * t)))
    return np.column_stack(out)


def perturbed_start(law):
    return {n: z + d for n, z, d in zip(law.coordinates, law.reference(0.0), DE)}


def test_the_inputs_drive_the_actuated_coordinates(model, ct):
    assert ct.coordinates == ("theta1", "theta2", "q3")       # tau3 acts on zL1 = q3
    assert ct.act == tuple(model.coordinate_names.index(c) for c in ct.coordinates)


def test_computed_torque_follows_the_designed_error_dynamics(model, ct):
    times = np.linspace(0.0, 1.0, 201)
    res = ld.simulate(model, (0.0, 1.0), perturbed_start(ct), None, tau=ct, t_eval=times, backend="native")
    assert res.status == "finished"
    e, ed = ct.error(res.t, res.q, res.u)
    np.testing.assert_allclose(e[0], -np.array(DE), atol=1e-12)       # started at rest off the reference
    ea = designed_error(res.t, e[0], ed[0], KP, KD)
    # measured max |e - e_designed| 4.4e-11 over 1 s (the reference's interpolation and the integration)
    assert np.abs(e - ea).max() < 5e-10
    assert np.abs(e[-1]).max() < 1.1 * np.abs(ea[-1]).max() + 5e-10     # 1.0e-5: converged as designed
    assert res.max_residual < 1e-11


def test_computed_torque_native_equals_the_reference_path(model, ct):
    """The law in C and in Python (the reference path, SciPy's DOP853) give one motion."""
    times = np.linspace(0.0, 0.3, 31)
    runs = [ld.simulate(model, (0.0, 0.3), perturbed_start(ct), None, tau=ct, t_eval=times, backend=b)
            for b in ("native", "python")]
    assert all(r.status == "finished" for r in runs)
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=5e-10)      # measured 4.9e-11
    np.testing.assert_allclose(runs[0].tau, runs[1].tau, rtol=0, atol=1e-8)   # measured 7.3e-10


def test_pd_with_the_same_gains_tracks_worse_but_bounded(model, traj, ct):
    pd = control.pd(model, traj, KP, KD)
    times = np.linspace(0.0, 1.0, 101)
    start = perturbed_start(ct)
    res = ld.simulate(model, (0.0, 1.0), start, None, tau=pd, t_eval=times, backend="native")
    ref = ld.simulate(model, (0.0, 1.0), start, None, tau=ct, t_eval=times, backend="native")
    assert res.status == "finished"
    e_pd, e_ct = (np.abs(ct.error(r.t, r.q, r.u)[0]) for r in (res, ref))
    assert e_pd.max() < 0.1                               # bounded: measured 0.051 (q3, held up by gravity)
    assert e_pd[-1].max() > 100 * e_ct[-1].max()          # measured 6.5e-3 against 1.5e-5
    # the PD law in C is the one in Python: a short stretch on the reference path agrees
    short = [ld.simulate(model, (0.0, 0.02), start, None, tau=pd, t_eval=[0.02], backend=b) for b in ("native", "python")]
    np.testing.assert_allclose(short[0].q[-1], short[1].q[-1], atol=1e-12)   # measured 8.9e-16


def test_a_table_of_constant_inputs_is_the_constant_input_run(model):
    tau = np.array([0.4, -0.3, 2.0])
    times = np.linspace(0.0, 0.5, 51)
    base = ld.simulate(model, (0.0, 0.5), tau=tau, t_eval=times, backend="native")
    for kind in ("linear", "cubic_spline"):
        law = control.tabulated(model, np.linspace(0.0, 0.4, 9), np.tile(tau, (9, 1)), kind)   # held after 0.4 s
        run = ld.simulate(model, (0.0, 0.5), tau=law, t_eval=times, backend="native")
        assert run.status == base.status == "finished"
        np.testing.assert_allclose(run.q, base.q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(run.tau, base.tau, rtol=0, atol=1e-12)


def test_inputs_from_inverse_dynamics_reproduce_the_trajectory(model, traj, tmp_path):
    """Inverse dynamics sampled every h, written to CSV, read back and simulated: the motion
    returns with the error of the interpolation, O(h²) linear and O(h⁴) cubic spline."""
    fine = np.linspace(0.0, 1.0, 201)
    ref = ld.inverse_kinematics(model, traj, fine)
    errors = {"linear": [], "cubic_spline": []}
    for N in (26, 51, 101):
        path = write_csv(tmp_path / f"tau{N}.csv", model,
                         ld.inverse_dynamics(model, ld.inverse_kinematics(model, traj, np.linspace(0.0, 1.0, N))))
        for kind, errs in errors.items():
            law = control.inputs_from_csv(model, path, kind)
            run = ld.simulate(model, (0.0, 1.0), ref.q[0], ref.u[0], tau=law, t_eval=fine, backend="native")
            assert run.status == "finished"
            errs.append(np.abs(run.q - ref.q).max())
    lin, cub = (np.array(errors[k]) for k in ("linear", "cubic_spline"))
    # measured: linear 9.8e-3, 2.5e-3, 6.2e-4 (ratios 3.95, 3.99); cubic 9.4e-5, 4.5e-6, 2.7e-7 (20.7, 16.7)
    assert np.all((lin[:-1] / lin[1:] > 3.5) & (lin[:-1] / lin[1:] < 4.5))
    assert np.all((cub[:-1] / cub[1:] > 12) & (cub[:-1] / cub[1:] < 28))
    assert cub[-1] < 3e-6 and lin[-1] < 7e-3


def test_simulate_inputs_from_on_the_command_line(model, traj, tmp_path, capsys):
    kin = ld.inverse_kinematics(model, traj, np.linspace(0.0, 1.0, 101))
    table = write_csv(tmp_path / "tau.csv", model, ld.inverse_dynamics(model, kin))
    out = tmp_path / "run.csv"
    start = [a for n in ("q1", "q2", "q3") for a in ("--initial", f"{n}={float(kin.q[0, model.coordinate_names.index(n)])!r}")]
    assert main(["simulate", "rss_ppap", "--inputs-from", str(table), *start, "--dt", "0.01", "--out", str(out),
                 "--quiet"]) == 0
    rows = np.loadtxt(out, delimiter=",", skiprows=1)
    q = rows[:, 1:1 + model.n]
    assert np.abs(q - kin.q).max() < 3e-6                 # the cubic spline's error at h = 0.01 s (measured 2.7e-7)
    capsys.readouterr()


@pytest.mark.parametrize("header, row, message", [
    ("t [s],tau1 [N m],tau2 [N m]", "0,0,0", "no column 'tau3'"),
    ("t [s],tau1 [N m],tau2 [N m],tau3 [N m]", "0,0,0,0", "'tau3' is in [N m]; tau3 is in [N]"),
    ("t,tau1,tau2,tau3,torque", "0,0,0,0,0", "column 'torque' is not t, an input"),
])
def test_inputs_from_errors_are_one_line(tmp_path, capsys, header, row, message):
    bad = tmp_path / "bad.csv"
    bad.write_text(f"{header}\n{row}\n" + row.replace("0", "1", 1) + "\n")
    assert main(["simulate", "rss_ppap", "--inputs-from", str(bad), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and message in err


def test_laws_refuse_what_they_cannot_do(model, traj):
    with pytest.raises(ld.ModelError, match="kp must be a finite number or 3 numbers"):
        control.pd(model, traj, [1.0, 2.0], 1.0)
    with pytest.raises(ld.ModelError, match=r"expected values \(N, 3\)"):
        control.tabulated(model, [0.0, 1.0], [[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(ld.ModelError, match="not an input"):
        control.tabulated(model, [0.0, 1.0], {"tau9": [0.0, 1.0]})


def test_laws_refuse_a_coordinate_whose_speed_is_not_its_rate():
    import sympy as sp
    m = ld.Mechanism("pendulum_other_speed")
    th = m.coordinate("th", "actuator", unit="rad")
    m.frame("link", "N", ld.rot_z(th))
    m.body("link", "link", 1.0, com=(0.5, 0, 0), inertia=sp.diag(0, 0.1, 0.1))
    m.actuator("tau", joint=th)
    m.set_speeds(X=[[2]])                    # u = 2 q̇: e' would be read wrong from u
    pendulum = ld.compile(ld.derive(m))
    traj = ld.Trajectory.from_waypoints([0.0, 1.0], {"th": [0.0, 1.0]})
    for law in (control.pd, control.computed_torque):
        with pytest.raises(ld.ModelError, match="read the rate of 'th' from its speed"):
            law(pendulum, traj, 10.0, 5.0, coordinates=["th"])

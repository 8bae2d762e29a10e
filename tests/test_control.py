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
    # independently: at an assembled state away from the reference assembly, the generalised
    # force of a unit input j is the unit vector of the coordinate the mechanism's actuator names
    q = ld.inverse_kinematics(model, ld.examples.rss_ppap_trajectory(), [0.7]).q[0]
    Q = model.dynamics(q, np.zeros(model.n), 0.7)[2]
    expected = [model.coordinate_names.index(c) for c in ("theta1", "theta2", "q3")]
    np.testing.assert_array_equal(Q, np.eye(model.n)[:, expected])
    assert ct.act == tuple(expected)


def test_computed_torque_follows_the_designed_error_dynamics(model, ct):
    times = np.linspace(0.0, 1.0, 201)
    res = ld.simulate(model, (0.0, 1.0), perturbed_start(ct), None, tau=ct, t_eval=times, backend="native")
    assert res.status == "finished"
    e, ed = ct.error(res.t, res.q, res.u)
    np.testing.assert_allclose(e[0], -np.array(DE), atol=1e-12)       # started at rest off the reference
    ea = designed_error(res.t, e[0], ed[0], KP, KD)
    # measured max |e - e_designed| 4.4e-11 over 1 s (the reference's interpolation and the integration)
    assert np.abs(e - ea).max() < 5e-10
    assert res.max_residual < 1e-11


def test_computed_torque_native_equals_the_reference_path(model, ct):
    """The law in C and in Python (the reference path, SciPy's DOP853) give one motion."""
    times = np.linspace(0.0, 0.3, 31)
    runs = [ld.simulate(model, (0.0, 0.3), perturbed_start(ct), None, tau=ct, t_eval=times, backend=b)
            for b in ("native", "python")]
    assert all(r.status == "finished" for r in runs)
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=5e-10)      # measured 4.9e-11
    np.testing.assert_allclose(runs[0].tau, runs[1].tau, rtol=0, atol=1e-8)   # measured 7.3e-10


def test_pd_tracks_within_bounds_alike_native_and_python(model, traj, ct):
    """A secondary check (the reference is the rotor below): PD on the 2RSS+PPaP stays bounded,
    and the law in C is the one in Python over the whole run."""
    pd = control.pd(model, traj, KP, KD)
    times = np.linspace(0.0, 1.0, 101)
    start = perturbed_start(ct)
    res = ld.simulate(model, (0.0, 1.0), start, None, tau=pd, t_eval=times, backend="native")
    assert res.status == "finished"
    e_pd = np.abs(ct.error(res.t, res.q, res.u)[0])
    assert e_pd.max() < 0.1                               # bounded: measured 0.051 (q3, held up by gravity)
    # the PD law in C is the one in Python: the reference path over the whole run agrees
    slow = ld.simulate(model, (0.0, 1.0), start, None, tau=pd, t_eval=times, backend="python")
    np.testing.assert_allclose(res.q, slow.q, rtol=0, atol=3e-13)       # measured 2.7e-14


def rotors(driven):
    """Two rotors about z (no gravity torque: centres of mass on the axis), Izz = I_ROTOR [kg m²],
    the input 'tau' [N m] on rotor ``driven``."""
    import sympy as sp
    m = ld.Mechanism(f"rotors_{driven}")
    for name in ("a", "b"):
        z = m.coordinate(name, "actuator", unit="rad")
        m.frame(f"r{name}", "N", ld.rot_z(z))
        m.body(f"r{name}", f"r{name}", 1.0, com=(0, 0, 0), inertia=sp.diag(1.0, 1.0, I_ROTOR))
        if name == driven:
            m.actuator("tau", joint=z)
    return ld.compile(ld.derive(m))


I_ROTOR = 0.1


def test_pd_on_a_rotor_is_a_damped_oscillator():
    """A rotor under PD about a ramp z_ref = 0.5 + 0.3 t (z̈_ref = 0): I ë + kd ė + kp e = 0."""
    import sympy as sp
    plant = rotors("a")
    t = sp.Symbol("t", real=True)
    traj = ld.Trajectory.from_expressions({"a": 0.5 + 0.3 * t, "b": sp.Integer(0)}, t, duration=1.0)
    kp, kd = 10.0, 0.6                                    # ω = 10 rad/s, ζ = 0.3: under-damped
    law = control.pd(plant, traj, kp, kd)
    times = np.linspace(0.0, 1.0, 101)
    runs = [ld.simulate(plant, (0.0, 1.0), {"a": 0.52, "b": 0.0}, {"a": 0.3, "b": 0.0}, tau=law, t_eval=times,
                        backend=b) for b in ("native", "python")]
    assert all(r.status == "finished" for r in runs)
    e, ed = law.error(runs[0].t, runs[0].q, runs[0].u)
    ea = designed_error(runs[0].t, [-0.02], [0.0], [kp / I_ROTOR], [kd / I_ROTOR])
    assert np.abs(e - ea).max() < 2e-13                   # measured 1.6e-14 (|e| up to 0.02)
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=3e-10)        # measured 3.3e-11


def test_a_table_of_constant_inputs_is_the_constant_input_run(model):
    tau = np.array([0.4, -0.3, 2.0])
    times = np.linspace(0.0, 0.5, 51)
    base = ld.simulate(model, (0.0, 0.5), tau=tau, t_eval=times, backend="native")
    for kind in ("linear", "cubic_spline"):
        with pytest.raises(ld.ModelError, match=r"covers 0 … 0.4 s, the run 0 … 0.5 s"):
            ld.simulate(model, (0.0, 0.5), tau=control.tabulated(model, np.linspace(0.0, 0.4, 9),
                                                                 np.tile(tau, (9, 1)), kind), t_eval=times)
        law = control.tabulated(model, np.linspace(0.0, 0.4, 9), np.tile(tau, (9, 1)), kind, hold=True)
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
    ("t,tau1,tau2,tau3\nms,N m,N m,N", "0,0,0,0", "column 't' is in [ms]; t is in [s]"),          # a row of units
    ("t,tau1,tau2,tau3\ns,N m,N m,kN", "0,0,0,0", "column 'tau3' is in [kN]; tau3 is in [N]"),
    ("t,tau1,tau2,tau3\ns,N mm,N m,N", "0,0,0,0", "column 'tau1' is in [N mm]; tau1 is in [N m]"),
    ("t,tau1 [N m],tau2,tau3\ns,N mm,N m,N", "0,0,0,0", "'tau1' is in [N m] in the header and [N mm] in the row"),
    ("t,tau1,tau2,tau3,tau1", "0,0,0,0,5", "column 'tau1' appears twice"),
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


def test_a_row_of_units_as_loopdyn_writes_it_is_read(model, tmp_path):
    good = tmp_path / "units_row.csv"
    good.write_text("t,tau1,tau2,tau3\ns,N m,N m,N\n0,0,0,1\n0.5,0,0,2\n")
    law = control.inputs_from_csv(model, good, "linear")
    np.testing.assert_allclose(law(0.25), [0.0, 0.0, 1.5], rtol=0, atol=1e-15)


@pytest.mark.parametrize("backend, method", [("python", "DOP853"), ("auto", "RK45"), ("auto", "DOP853")])
def test_a_law_for_another_model_is_refused_on_every_path(model, backend, method):
    """A table for the 2RSS+PPaP (tau3 in N) on models with other input names or units."""
    table = control.tabulated(model, [0.0, 0.5, 1.0], np.ones((3, 3)), "linear")
    for other, message in (("rpr3", "is for the inputs tau1, tau2, tau3; 'rpr3' has f1, f2, f3"),
                           ("rrr3", r"gives tau3 in \[N\]; tau3 of 'rrr3' is in \[N m\]"),
                           ("five_bar", "'five_bar' has tau1, tau2")):
        with pytest.raises(ld.ModelError, match=message):
            ld.simulate(other_model(other), (0.0, 0.05), tau=table, backend=backend, method=method, t_eval=[0.05])


def other_model(name, cache={}):
    if name not in cache:
        cache[name] = ld.compile(ld.derive(getattr(ld.examples, name)()))
    return cache[name]


def test_a_controller_for_other_actuation_is_refused():
    crank = ld.compile(ld.derive(ld.examples.slider_crank(rigid=True)))
    piston = ld.compile(ld.derive(ld.examples.slider_crank(rigid=True, actuated="piston")))
    traj = ld.Trajectory.from_waypoints([0.0, 1.0], {"q2": [0.3, 1.0]})
    law = control.pd(crank, traj, 5.0, 0.5)
    for backend in ("native", "python"):
        with pytest.raises(ld.ModelError, match=r"gives tau in \[N m\]; tau of 'slider_crank_rigid' is in \[N\]"):
            ld.simulate(piston, (0.0, 1.0), tau=law, backend=backend, t_eval=[1.0])
    # same names and units, the input on the other coordinate
    on_a, on_b = rotors("a"), rotors("b")
    ramp = ld.Trajectory.from_waypoints([0.0, 1.0], {"a": [0.0, 1.0], "b": [0.0, 0.0]})
    with pytest.raises(ld.ModelError, match="input 'tau' of 'rotors_b' acts on b, in 'rotors_a' .* on a"):
        ld.simulate(on_b, (0.0, 1.0), tau=control.pd(on_a, ramp, 1.0, 1.0), backend="python", t_eval=[1.0])


def test_a_run_past_a_law_is_refused_unless_held(model, traj):
    table = control.tabulated(model, [1.0, 1.25, 1.5], np.ones((3, 3)), "linear")
    with pytest.raises(ld.ModelError, match=r"input table covers 1 … 1.5 s, the run 0 … 0.5 s"):
        ld.simulate(model, (0.0, 0.5), tau=table, backend="python")
    ct = control.computed_torque(model, traj, 100.0, 20.0, t_span=(0.0, 0.6))
    with pytest.raises(ld.ModelError, match=r"controller covers 0 … 0.6 s, the run 0 … 1.2 s.*hold=True"):
        ld.simulate(model, (0.0, 1.2), tau=ct)
    # held: the reference path and the compiled one hold the reference's ends alike
    held = control.computed_torque(model, traj, 100.0, 20.0, t_span=(0.0, 0.6), hold=True)
    start = dict(zip(held.coordinates, held.reference(0.0) + np.array(DE)))
    times = np.linspace(0.0, 1.2, 25)
    runs = [ld.simulate(model, (0.0, 1.2), start, tau=held, t_eval=times, backend=b) for b in ("native", "python")]
    assert all(r.status == "finished" for r in runs)
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=2e-9)        # measured 2.3e-10


def test_a_long_span_samples_the_trajectory_only(model, traj):
    law = control.pd(model, traj, 1.0, 1.0, t_span=(0.0, 1e9))
    assert law.span == (0.0, 1e9) and law.reference.x[-1] == traj.duration and law.reference.x.size == 1001
    kin = ld.inverse_kinematics(model, traj, [traj.duration])
    np.testing.assert_allclose(law.reference(5e8), kin.q[0, list(law.act)], rtol=0, atol=1e-12)  # the held end
    with pytest.raises(ld.ModelError, match=r"takes 1e\+07 samples; the limit is 1,000,000 \(give a larger dt\)"):
        control.pd(model, traj, 1.0, 1.0, dt=1e-7)


def test_the_laws_classes_validate_and_are_read_only(model, ct):
    with pytest.raises(ld.ModelError, match="kind must be one of pd, computed_torque, got 'PD'"):
        control.Feedback("PD", model, ct.coordinates, ct.act, ct.kp, ct.kd, ct.reference, ct.span)
    with pytest.raises(ld.ModelError, match="breakpoints must increase"):
        control.Piecewise([0.0, 2.0, 1.0], np.zeros((2, 2, 1)))
    with pytest.raises(ld.ModelError, match=r"coefficients c \(order \+ 1, N, k\)"):
        control.Piecewise([0.0, 1.0], np.zeros((2, 1)))
    for a in (ct.kp, ct.kd, ct.reference.x, ct.reference.c):
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 0.0


def test_simulate_inputs_from_defaults_to_the_table_and_refuses_past_it(tmp_path, capsys):
    table = tmp_path / "short.csv"
    table.write_text("t [s],tau1 [N m],tau2 [N m],tau3 [N]\n0,0,0,0\n0.1,0,0,0.5\n0.2,0,0,0.7\n0.3,0,0,1\n")
    out = tmp_path / "run.csv"
    assert main(["simulate", "rss_ppap", "--inputs-from", str(table), "--dt", "0.05", "--out", str(out), "--quiet"]) == 0
    assert np.loadtxt(out, delimiter=",", skiprows=1)[-1, 0] == pytest.approx(0.3, abs=1e-12)
    capsys.readouterr()
    assert main(["simulate", "rss_ppap", "--inputs-from", str(table), "--duration", "0.5", "--out", str(out),
                 "--quiet"]) == 2
    assert "covers 0 … 0.3 s, the run 0 … 0.5 s" in capsys.readouterr().err
    assert main(["simulate", "rss_ppap", "--inputs-from", str(table), "--duration", "0.5", "--inputs-hold",
                 "--dt", "0.05", "--out", str(out), "--quiet"]) == 0
    assert np.loadtxt(out, delimiter=",", skiprows=1)[-1, 0] == pytest.approx(0.5, abs=1e-12)
    capsys.readouterr()


def test_simulate_refuses_inputs_options_it_would_ignore(tmp_path, capsys):
    out = ["--out", str(tmp_path / "run.csv"), "--quiet"]                # never into the working directory
    assert main(["simulate", "rss_ppap", "--inputs-kind", "linear", *out]) == 2
    assert "--inputs-kind applies to --inputs-from only" in capsys.readouterr().err
    table = tmp_path / "tau.csv"
    table.write_text("t,tau\n0,0\n1,0\n")
    assert main(["simulate", "slider_crank_rigid", "--simulation", "driven", "--inputs-from", str(table), *out]) == 2
    assert "the simulation's inputs (tau) would be replaced" in capsys.readouterr().err


def test_computed_torque_of_other_parameters_says_where_it_ran(model, ct):
    """The feed-forward is the controller's model: with other parameters only the reference path
    evaluates it; 'auto' says so, 'native' refuses with that reason."""
    params = {"b": 0.2}                                       # twice the base's b [m]
    res = ld.simulate(model, (0.0, 0.05), tau=ct, t_eval=[0.05], backend="auto", params=params)
    assert res.status == "finished" and "on the reference path: the computed-torque controller" in res.message
    with pytest.raises(ld.LoopdynError, match="computed-torque controller is for another model or other parameters"):
        ld.simulate(model, (0.0, 0.05), tau=ct, t_eval=[0.05], backend="native", params=params)


def test_laws_pickle_and_stay_read_only(model, traj, ct):
    import pickle
    table = control.tabulated(model, np.linspace(0.0, 1.0, 11), np.random.default_rng(1).normal(size=(11, 3)))
    q, u = ld.inverse_kinematics(model, traj, [0.4]).q[0], np.full(model.n, 0.1)
    for law in (ct, control.pd(model, traj, KP, KD), table):
        back = pickle.loads(pickle.dumps(law))
        np.testing.assert_array_equal(back(0.4, q, u), law(0.4, q, u))
        piece = back.table if law is table else back.reference
        assert not piece.x.flags.writeable and not piece.c.flags.writeable


def test_a_table_on_the_long_double_path_is_the_constant_run():
    """Through the flat position of two four-bars the compiled run re-evaluates in long double:
    a constant table there gives the constant-input motion bit for bit."""
    m = ld.compile(ld.derive(ld.examples.n_four_bar(2, actuated=True)))
    q0 = dict(zip(m.coordinate_names, m.guess))
    u0 = {f"phi{i}": -1.0 for i in range(3)}
    times = np.linspace(0.0, 3.0, 31)
    base = ld.simulate(m, (0.0, 3.0), q0, u0, tau=[0.5], t_eval=times, backend="native")
    run = ld.simulate(m, (0.0, 3.0), q0, u0, tau=control.tabulated(m, np.linspace(0, 3, 7), np.full((7, 1), 0.5)),
                      t_eval=times, backend="native")
    assert base.nfev_extended > 0 and run.status == base.status == "finished"
    np.testing.assert_array_equal(run.q, base.q)


def test_computed_torque_across_a_change_of_partition():
    """Two turns of the rigid slider-crank with gravity, started on independent q1 so the loop
    re-partitions: both paths follow ë + kd ė + kp e = 0 (critically damped) and agree."""
    m = ld.compile(ld.derive(ld.examples.slider_crank(rigid=True, gravity=True)))
    traj = ld.Trajectory.from_waypoints([0.0, 2.0], {"q2": [0.3, 0.3 + 4 * np.pi]})
    law = control.computed_torque(m, traj, 400.0, 40.0)
    times = np.linspace(0.0, 2.0, 201)
    runs = [ld.simulate(m, (0.0, 2.0), {"q2": 0.35}, None, tau=law, t_eval=times, backend=b, independent=["q1"])
            for b in ("native", "python")]
    for r in runs:
        assert r.status == "finished" and len(r.partitions) >= 2
        e, ed = law.error(r.t, r.q, r.u)
        ea = designed_error(r.t, e[0], ed[0], [400.0], [40.0])
        assert np.abs(e - ea).max() < 2e-9                 # measured 1.7e-10 native, 1.1e-10 python
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=1.5e-9)    # measured 1.4e-10

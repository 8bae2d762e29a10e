"""Identification: the regressor, base parameters, the estimators and the paper's experiments (§4).

The measurements are synthesised by loopdyn with known parameters and documented sensor noise
(:mod:`loopdyn.studies.identify.synthetic`); an estimate is checked against the truth it was made with,
through its own 95 % interval, and intervals against the 1/√N law of independent samples.
"""
import csv
import sys

import numpy as np
import pytest
from scipy.stats import chi2

import loopdyn as ld
from loopdyn.studies.identify import fourier, noise_gains, worked
from loopdyn.native import library

RSS_TRUTH = np.array([0.20, 0.10, 0.80, 0.15, 0.30, 0.50, 0.001, 15.0])     # rss_ppap's values of RSS_PARAMS


@pytest.fixture(scope="module")
def rss():
    return ld.compile(ld.derive(ld.examples.rss_ppap()))


@pytest.fixture(scope="module")
def slider():
    return ld.compile(ld.derive(ld.examples.chain_l("slider")))


@pytest.fixture(scope="module")
def pendulum():
    return ld.compile(ld.derive(ld.examples.chain_l("pendulum")))


@pytest.fixture(scope="module")
def design(rss):
    return worked.rss_excitation(rss)


def _inside(fit, name, truth):
    lo, hi = fit.interval[fit.names.index(name)]
    return lo <= truth <= hi


# -- the regressor ---------------------------------------------------------------------------

def test_regressor_is_the_inverse_dynamics_for_any_parameters(rss):
    """τ = Y π + τ₀ with other masses and friction equals eq. (19) solved by a model given them."""
    R = ld.Regressor(rss, worked.RSS_PARAMS)
    kin = ld.inverse_kinematics(rss, ld.examples.rss_ppap_trajectory(), np.linspace(0, 1, 201))
    rng = np.random.default_rng(3)
    pi = RSS_TRUTH * rng.uniform(0.5, 1.5, len(RSS_TRUTH))
    other = rss.with_params(dict(zip(worked.RSS_PARAMS, pi)), guess=rss.guess)   # masses move no geometry
    tau = ld.inverse_dynamics(other, kin).tau
    assert np.abs(R.inputs(kin.q, kin.u, kin.ud, kin.t, pi) - tau).max() <= 1e-11 * np.abs(tau).max()
    Y, _ = R(kin.q, kin.u, kin.ud, kin.t)
    assert Y.shape == (201, 3, 8)


def test_a_length_is_refused_by_name(rss):
    with pytest.raises(ld.ModelError, match="'l'.*non-linearly"):
        ld.Regressor(rss, ["m_B", "l"])
    with pytest.raises(ld.ModelError, match="'nope'"):
        ld.Regressor(rss, ["nope"])


def test_base_parameters_of_the_slider(slider):
    """Bars, coupler and slider translate together: only their total mass acts on F; gravity
    (along x0) and the bars' length do not act on a force along z0 at all."""
    R = ld.Regressor(slider, ["m_L1", "m_bar", "m_L3", "c_pri", "F_c", "g", "h"])
    base = ld.base_parameters(R)
    assert base.rank == 3 and sorted(base.unidentifiable) == ["g", "h"]
    rows = {tuple(np.round(row, 9)) for row in base.T}
    assert rows == {(1, 2, 1, 0, 0, 0, 0), (0, 0, 0, 1, 0, 0, 0), (0, 0, 0, 0, 1, 0, 0)}
    assert "m_L1 + 2*m_bar + m_L3" in base.labels or "m_L1 + m_L3 + 2*m_bar" in base.labels
    with pytest.raises(ld.ModelError, match="not separable.*m_L1"):
        ld.identify(slider, worked.prismatic(duration=2.0, model=slider)[1], ["m_L1", "m_L3"], method="ols")


def test_base_parameters_of_the_2rss_ppap(rss):
    base = ld.base_parameters(ld.Regressor(rss, worked.RSS_PARAMS))
    assert base.rank == 8 and base.unidentifiable == [] and np.allclose(base.T, np.eye(8))


# -- 1. the pendulum experiment --------------------------------------------------------------

def test_pendulum_decay(pendulum):
    """c_rev from the free decay by output error, beside the logarithmic decrement: the fit covers the
    truth (0.001 N m s/rad, §4) and narrows with the record; the decrement, a linear oscillator's
    formula, is further from it at a 0.5 rad release (the pendulum's decay depends on the amplitude)."""
    fits = [worked.pendulum_decay(duration=T, model=pendulum) for T in (10.0, 30.0)]
    widths = []
    for dec in fits:
        assert dec.truth == 0.001 and _inside(dec.fit, "c_rev", 0.001)
        assert abs(dec.fit["c_rev"] - 0.001) < abs(dec.log_decrement - 0.001)
        assert abs(dec.log_decrement - 0.001) < 0.02 * 0.001                   # the classical value is close
        widths.append(np.diff(dec.fit.interval[0])[0])
        assert dec.fit.residual_rms["phi1"] < 1.5 * worked.ENCODER / np.sqrt(12)  # quantisation noise alone
    assert widths[1] < widths[0] / 1.5


def test_output_error_with_a_length(pendulum):
    """The bars' length h enters non-linearly (the period): fitted with c_rev from the same free decay,
    from h = 0.27 m, both inside their 95 % intervals."""
    dec = worked.pendulum_decay(duration=10.0, model=pendulum)
    fit = ld.identify(pendulum.with_params({"c_rev": 0.003, "h": 0.27}), dec.data, ["c_rev", "h"], window=11)
    assert fit.method == "output_error" and fit.names[:2] == ["c_rev", "h"]
    assert _inside(fit, "c_rev", 0.001) and _inside(fit, "h", 0.25)


# -- 2. the prismatic-joint experiment -------------------------------------------------------

@pytest.mark.parametrize("coulomb", [0.0, 2.0])
def test_prismatic_joint(slider, coulomb):
    """c_pri (15 N s/m, §4), with Coulomb friction where the data hold it: over 8 noise realisations
    the 95 % intervals cover the truth at least 6 times (5 or fewer: probability 0.6 %), and four
    times the record halves the interval (independent samples: 1/√N)."""
    truth = {"c_pri": 15.0, "F_c": coulomb}
    fits = [worked.prismatic(coulomb=coulomb, seed=s, model=slider)[0] for s in range(8)]
    for name in fits[0].names:
        assert sum(_inside(f, name, truth[name]) for f in fits) >= 6
        assert abs(np.mean([f[name] for f in fits]) - truth[name]) < 3 * fits[0].std[fits[0].names.index(name)]
    assert fits[0].names == (["c_pri", "F_c"] if coulomb else ["c_pri"])
    assert abs(fits[0].residual_rms["F"] - worked.LOAD_CELL) < 0.05 * worked.LOAD_CELL
    short, long = (worked.prismatic(duration=T, coulomb=coulomb, model=slider)[0] for T in (5.0, 20.0))
    assert 1.6 < short.std[0] / long.std[0] < 2.5


# -- 3. the whole 2RSS+PPaP ------------------------------------------------------------------

def test_whole_mechanism(rss, design):
    """All eight base parameters along the designed excitation: jointly inside their 99 % confidence
    ellipsoid, c_rev and c_pri inside their 95 % intervals; the inputs predicted along the reference
    trajectory (a different motion) within the sensors' noise."""
    fit, rms, _ = worked.whole_mechanism(rss, design)
    e = fit.estimates - RSS_TRUTH
    assert e @ np.linalg.solve(fit.cov, e) < chi2.ppf(0.99, 8)
    assert _inside(fit, "c_rev", 0.001) and _inside(fit, "c_pri", 15.0)
    noise = np.array([worked.RSS_NOISE[a] for a in rss.input_names])
    assert (rms < noise).all()


def test_nonlinear_fit_of_a_length_builds_nothing(rss, design, monkeypatch):
    """The rods' length l (non-linear) with c_pri and m_B, from l = 0.31 m: least squares on the
    run-time-parameter model, no code generated or built along the way; the estimates jointly inside
    their 99 % confidence ellipsoid."""
    data = worked.rss_measurements(rss, design.trajectory, 1, seed=1)
    start = rss.with_params({"l": 0.31})
    monkeypatch.setattr(library, "build", lambda *a, **k: pytest.fail("built again"))
    monkeypatch.setattr(sys.modules["loopdyn.compile"], "_cse", lambda *a, **k: pytest.fail("generated again"))
    fit = ld.identify(start, data, ["l", "c_pri", "m_B"], method="nonlinear", independent=["theta1", "theta2", "q3"],
                       **worked.RSS_FILTER)
    e = fit.estimates - [0.30, 15.0, 0.5]
    assert e @ np.linalg.solve(fit.cov, e) < chi2.ppf(0.99, 3)
    assert abs(e[0]) < 1e-3 and fit.std[0] < 1e-3


# -- 4. excitation design ------------------------------------------------------------------

def test_excitation_design(rss, design):
    """The designed motion conditions the regressor better than its start and than one harmonic; over
    noise realisations its masses spread less, and the spreads agree with the predicted deviations."""
    assert design.condition < design.start / 3
    out = worked.design_comparison(rss, design, runs=5)
    (s_d, p_d, c_d), (s_n, p_n, c_n) = out["designed"], out["naive"]
    assert c_d < c_n
    masses = slice(0, 6)
    assert np.mean(s_d[masses] / RSS_TRUTH[masses]) < np.mean(s_n[masses] / RSS_TRUTH[masses])
    for spread, predicted in ((s_d, p_d), (s_n, p_n)):
        ratio = spread / predicted
        assert 0.4 < np.exp(np.mean(np.log(ratio))) < 1.6          # 5 runs: a spread is known to ~±35 %


def test_fourier_trajectory_derivatives():
    """The series' rate and second rate against central differences of its positions."""
    C = np.random.default_rng(0).normal(size=(2, 3, 2))
    traj = fourier(["a", "b"], np.array([0.1, -0.2]), C, 1.5)
    t, h = np.linspace(0, 1.5, 7), 1e-5
    x = traj.position(t)
    assert np.allclose(x[0], [0.1, -0.2]) and np.allclose(traj.position(t + 1.5), x)
    assert np.allclose(traj.velocity(t), (traj.position(t + h) - traj.position(t - h)) / (2 * h), atol=1e-6)
    assert np.allclose(traj.acceleration(t), (traj.velocity(t + h) - traj.velocity(t - h)) / (2 * h), atol=1e-5)


# -- data and the command line ---------------------------------------------------------------

def test_savitzky_golay_noise_gains():
    """The gains against the spread of the filter's outputs on white noise."""
    rng = np.random.default_rng(0)
    x = rng.normal(size=200_000)
    dt = 1e-3
    gains = noise_gains(31, 3, dt)
    from scipy.signal import savgol_filter
    for d in range(3):
        y = savgol_filter(x, 31, 3, deriv=d, delta=dt)[100:-100]
        assert abs(np.std(y) / gains[d] - 1) < 0.02


def test_measurements_refused():
    with pytest.raises(ld.ModelError, match="uniformly sampled"):
        ld.Measurements(np.array([0, 0.1, 0.3, 0.4, 0.5, 0.6]), {"q": np.zeros(6)})
    with pytest.raises(ld.ModelError, match="'q'"):
        ld.Measurements(np.linspace(0, 1, 6), {"q": np.zeros(5)})


def test_cli_identify(slider, tmp_path, capsys):
    from loopdyn.cli import main
    from loopdyn.io import write_csv
    model_file = ld.save(ld.examples.chain_l("slider"), tmp_path / "chain_l_slider.yaml")
    _, data = worked.prismatic(coulomb=2.0, seed=1, model=slider)

    class Table:
        t, q, u = data.t, data.coordinates["zL1"][:, None], np.zeros((len(data.t), 1))
        tau = data.inputs["F"][:, None]
        coordinate_names, input_names = tuple(slider.coordinate_names), tuple(slider.input_names)
    write_csv(tmp_path / "data.csv", slider, Table)
    out = tmp_path / "report"
    assert main(["identify", str(model_file), str(tmp_path / "data.csv"), "--params", "c_pri,F_c", "--window", "31",
                 "--out", str(out), "--quiet"]) == 0
    with (out / "estimates.csv").open() as fh:
        rows = {r["parameter"]: r for r in csv.DictReader(fh)}
    for name, truth in (("c_pri", 15.0), ("F_c", 2.0)):
        assert float(rows[name]["lower95"]) <= truth <= float(rows[name]["upper95"])
    assert (out / "fit.png").stat().st_size > 10_000 and "| c_pri |" in (out / "summary.md").read_text()
    capsys.readouterr()
    assert main(["identify", str(model_file), str(tmp_path / "data.csv"), "--params", "c_pri,l", "--quiet",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'l'" in err[0]


# -- the standard inertial set ---------------------------------------------------------------

@pytest.fixture(scope="module")
def rss_standard():
    from loopdyn.studies.identify import inertial_mechanism, standard_names
    mech = inertial_mechanism(ld.examples.rss_ppap())
    model = ld.compile(ld.derive(mech))
    names = [n for b in mech.bodies for n in standard_names(b.name)] + ["c_rev", "c_pri"]
    return model, ld.Regressor(model, names)


def test_standard_inertial_set_regressor(rss, rss_standard):
    """Each body's m, m·c, I_O: Y φ + τ₀ is the original model's eq. (19), and Y does not depend on the
    bodies' values (the chain rule through c = h/m, I_c = I_O - (|h|²1 - hhᵀ)/m is exact)."""
    model, R = rss_standard
    kin = ld.inverse_kinematics(rss, ld.examples.rss_ppap_trajectory(), np.linspace(0, 1, 101))
    tau = ld.inverse_dynamics(rss, kin).tau
    assert np.abs(R.inputs(kin.q, kin.u, kin.ud, kin.t) - tau).max() <= 1e-12 * np.abs(tau).max()
    other = {"cx__crank1": 0.01, "m__rod1": 0.3, "Icyy__bar1": 0.01, "cy__B": 0.02, "Icxy__rod2": 1e-4}
    Y1, Y2 = R(kin.q, kin.u, kin.ud, kin.t)[0], R(kin.q, kin.u, kin.ud, kin.t, params=other)[0]
    assert np.abs(Y1 - Y2).max() <= 1e-12 * np.abs(Y1).max()
    phi = R.values(model.parameter_vector(other))
    i = R.names.index("mx__crank1"), R.names.index("Izz__crank1")
    assert np.isclose(phi[i[0]], 0.2 * 0.01) and np.isclose(phi[i[1]], 0.2 * 0.12**2 / 12 + 0.2 * 0.01**2)


def test_standard_inertial_base_parameters(rss_standard):
    """The classical regrouping: the slider carries L1, both bars and L3 (their masses add up), the
    parallelogram's rotation carries L3 at distance h (Izz_bar1 + Izz_bar2 + h² m_L3, h m_L3 into the
    bars' first moment), the crank carries the rod's end at r (Izz_crank + r² m_rod …); B only translates."""
    _, R = rss_standard
    base = ld.base_parameters(R)
    rows = {R.names[i]: dict(zip(R.names, row)) for i, row in zip(base.columns, base.T)}
    h, r = 0.25, 0.12
    total = rows["m__L1"]
    assert all(np.isclose(total[b], 1) for b in ("m__bar1", "m__bar2", "m__L3"))
    assert np.isclose(rows["Izz__bar1"]["Izz__bar2"], 1) and np.isclose(rows["Izz__bar1"]["m__L3"], h * h)
    assert np.isclose(rows["mx__bar1"]["mx__bar2"], 1) and np.isclose(rows["mx__bar1"]["m__L3"], h)
    assert np.isclose(rows["Izz__crank1"]["m__rod1"], r * r) and np.isclose(rows["mx__crank1"]["m__rod1"], r)
    assert {"Izz__B", "mx__B", "m__crank1", "Izz__L1"} <= set(base.unidentifiable)
    assert base.rank == 28 and "c_rev" in base.labels and "c_pri" in base.labels

"""Motions from waypoints and from data: Trajectory.from_waypoints, from_csv, `--motion-from`."""
import csv

import numpy as np
import pytest

import loopdyn as ld
from loopdyn.cli import main
from loopdyn.io import read_csv

T = np.array([0.0, 0.3, 0.5, 1.0])
X = np.array([[0.0, 1.0], [0.4, 0.5], [0.1, 0.7], [0.2, 1.2]])


def test_quintic_stops_at_every_waypoint_and_blends_between():
    traj = ld.Trajectory.from_waypoints(T, X, names=["a", "b"])
    q, v, a = traj.sample(T)
    assert np.array_equal(q, X) and np.abs(v).max() == 0 and np.abs(a).max() < 1e-12
    tm = np.array([0.15, 0.4, 0.75])                  # midpoints: s(1/2) = 1/2, s'(1/2) = 15/8, s''(1/2) = 0
    q, v, a = traj.sample(tm)
    h = np.diff(T)[[0, 1, 2]][:, None]
    assert np.allclose(q, (X[:-1] + X[1:]) / 2, atol=1e-15)
    assert np.allclose(v, 15 / 8 * np.diff(X, axis=0) / h, atol=1e-12) and np.abs(a).max() < 1e-10
    t = np.linspace(0.01, 0.99, 50)                   # rates are the derivatives of the position
    dt = 1e-6
    assert np.abs((traj.position(t + dt) - traj.position(t - dt)) / (2 * dt) - traj.velocity(t)).max() < 1e-7
    assert np.abs((traj.velocity(t + dt) - traj.velocity(t - dt)) / (2 * dt) - traj.acceleration(t)).max() < 1e-5
    assert traj.duration == 1.0 and traj.names == ("a", "b")


def test_cubic_spline_reproduces_a_cubic():
    """A not-a-knot cubic spline is exact on a cubic polynomial (and its rates are the polynomial's)."""
    poly = np.polynomial.Polynomial([0.3, -1.0, 2.0, 1.5])
    t = np.array([0.0, 0.2, 0.45, 0.7, 1.0])
    traj = ld.Trajectory.from_waypoints(t, {"q": poly(t)}, kind="cubic_spline")
    s = np.linspace(0, 1, 101)
    q, v, a = traj.sample(s)
    for got, p in ((q, poly), (v, poly.deriv()), (a, poly.deriv(2))):
        assert np.abs(got[:, 0] - p(s)).max() < 1e-12


def test_the_ends_are_held():
    traj = ld.Trajectory.from_waypoints([0.2, 1.0], [1.0, 3.0], names="q")
    q, v, a = traj.sample(np.array([0.0, 0.1, 1.5]))
    assert np.array_equal(q[:, 0], [1.0, 1.0, 3.0]) and not v.any() and not a.any()


def _write(path, header, rows, units=None):
    with open(path, "w", newline="") as handle:
        w = csv.writer(handle)
        w.writerow(header)
        if units:
            w.writerow(units)
        w.writerows(rows)
    return path


def test_from_csv_is_from_waypoints_of_its_columns(tmp_path):
    t = np.linspace(0, 1, 21)
    rows = np.column_stack([t, np.sin(3 * t), np.cos(2 * t)])
    path = _write(tmp_path / "data.csv", ["t", "q1", "q2"], rows.tolist(), units=["s", "rad", "rad"])
    traj = ld.Trajectory.from_csv(path)
    ref = ld.Trajectory.from_waypoints(t, rows[:, 1:], names=["q1", "q2"], kind="cubic_spline")
    s = np.linspace(0, 1, 77)
    assert traj.names == ("q1", "q2") and all(np.array_equal(x, y) for x, y in zip(traj.sample(s), ref.sample(s)))
    assert np.abs(traj.position(s)[:, 0] - np.sin(3 * s)).max() < 1e-5        # h = 0.05: error ~ h⁴ f''''
    only = ld.Trajectory.from_csv(path, names=["q2"], kind="quintic")
    assert only.names == ("q2",) and only.position(np.array([0.05]))[0, 0] == pytest.approx(np.cos(0.1))


@pytest.mark.parametrize("times, values, kw, message", [
    ([0.0, 0.5, 0.5], [1, 2, 3], {"names": "q"}, r"times must increase \(t\[1\] = 0.5 then t\[2\] = 0.5\)"),
    ([0.0, 1.0], [1, np.nan], {"names": "q"}, "values must be finite"),
    ([0.0, 1.0], [[1, 2], [3, 4]], {"names": "q"}, r"values \(K, 1\)"),
    ([0.0], [1], {"names": "q"}, "K >= 2"),
    ([0.0, 1.0], [1, 2], {"names": "q", "kind": "linear"}, "kind must be one of quintic, cubic_spline"),
])
def test_waypoint_errors(times, values, kw, message):
    with pytest.raises(ld.ModelError, match=message):
        ld.Trajectory.from_waypoints(times, values, **kw)


def test_csv_errors(tmp_path):
    for header, rows, message in [
        (["time", "q"], [[0, 1], [1, 2]], "no column 't'"),
        (["t", "q"], [[0, 1], [1, "x"]], "row 2 is not 2 numbers"),
        (["t", "q"], [[0, 1], [0, 2]], "times must increase"),
    ]:
        path = _write(tmp_path / "bad.csv", header, rows)
        with pytest.raises(ld.ModelError, match=message):
            ld.Trajectory.from_csv(path)
    with pytest.raises(ld.ModelError, match="no column 'zz'"):
        ld.Trajectory.from_csv(_write(tmp_path / "ok.csv", ["t", "q"], [[0, 1], [1, 2]]), names=["zz"])


def test_motion_from_csv_on_the_command_line(tmp_path, monkeypatch, capsys):
    """A cubic crank motion given as 11 rows of data (the spline is exact on it) gives the inputs of
    the same motion given as an expression."""
    monkeypatch.chdir(tmp_path)
    t = np.linspace(0, 1, 11)
    _write(tmp_path / "crank.csv", ["t", "q2", "other"], np.column_stack([t, 0.3 + 2 * t + 1.5 * t**3, t]).tolist(),
           units=["s", "rad", "-"])
    assert main(["inverse-dynamics", "slider_crank_rigid", "--motion-from", "crank.csv", "--out", "a.csv",
                 "--quiet"]) == 0
    assert main(["inverse-dynamics", "slider_crank_rigid", "--motion", "q2=0.3 + 2*t + 1.5*t**3", "--out", "b.csv",
                 "--quiet"]) == 0
    (na, _, a), (nb, _, b) = read_csv(tmp_path / "a.csv"), read_csv(tmp_path / "b.csv")
    assert na == nb and a.shape == b.shape == (1001, len(na))
    assert np.abs(a - b).max() < 1e-13 * np.abs(b).max()          # measured 4e-15 of 6.5
    capsys.readouterr()
    _write(tmp_path / "none.csv", ["t", "z"], [[0, 1], [1, 2]])
    assert main(["inverse-dynamics", "slider_crank_rigid", "--motion-from", "none.csv", "--quiet"]) == 2
    assert "no column is a coordinate of 'slider_crank_rigid'" in capsys.readouterr().err
    assert main(["inverse-dynamics", "slider_crank_rigid", "--motion-from", "missing.csv", "--quiet"]) == 2
    assert not (tmp_path / "inverse_dynamics.csv").exists()


def test_expressions_sample_their_exact_derivatives_together_and_apart():
    """The three orders of a motion given by expressions, evaluated together (shared terms), equal
    the closed-form derivatives written out by hand, and each order evaluated alone."""
    import sympy as sp
    t = sp.Symbol("t", real=True)
    s = 12 * t**5 - 30 * t**4 + 20 * t**3
    traj = ld.Trajectory.from_expressions({"a": sp.cos(sp.pi * s), "b": t**2}, t)
    times = np.linspace(0.0, 1.0, 101)
    q, qd, qdd = traj.sample(times)
    sn = 12 * times**5 - 30 * times**4 + 20 * times**3
    s1 = 60 * times**4 - 120 * times**3 + 60 * times**2
    s2 = 240 * times**3 - 360 * times**2 + 120 * times
    assert np.allclose(q[:, 0], np.cos(np.pi * sn), rtol=0, atol=1e-14)
    assert np.allclose(qd[:, 0], -np.pi * s1 * np.sin(np.pi * sn), rtol=0, atol=1e-12)
    assert np.allclose(qdd[:, 0], -np.pi * s2 * np.sin(np.pi * sn) - (np.pi * s1) ** 2 * np.cos(np.pi * sn),
                       rtol=0, atol=1e-11)
    assert np.array_equal(q[:, 1], times**2) and np.allclose(qd[:, 1], 2 * times) and np.allclose(qdd[:, 1], 2.0)
    for together, alone in zip((q, qd, qdd), (traj.position(times), traj.velocity(times), traj.acceleration(times))):
        assert together.shape == alone.shape == (101, 2)
        assert np.allclose(together, alone, rtol=1e-14, atol=1e-13)

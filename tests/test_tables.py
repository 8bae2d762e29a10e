"""Results as tables: pandas frames, a CSV that a plain ``pandas.read_csv`` reads (units in the
header names), the earlier two-row layout still read, and the notebook displays."""
import numpy as np
import pandas as pd
import pytest
import sympy as sp

import loopdyn as ld
from loopdyn.io import read_csv, write_csv


@pytest.fixture(scope="module")
def slider_crank():
    sym = ld.derive(ld.examples.slider_crank(rigid=True))
    model = ld.compile(sym)
    t = np.linspace(0, 1, 21)
    kin = ld.inverse_kinematics(model, ld.Trajectory.from_expressions({"q2": 0.3 + 2 * sp.pi * sym.t}, sym.t), t)
    return sym, model, kin, ld.inverse_dynamics(model, kin)


def test_dataframe_holds_the_result(slider_crank):
    _, model, kin, idr = slider_crank
    df = idr.to_dataframe()
    assert list(df.columns) == ["t", "q1", "q2", "q3", "q4", "u_q1", "u_q2", "u_q3", "u_q4", "tau"]
    assert np.array_equal(df["tau"], idr.tau[:, 0]) and np.array_equal(df[["q1", "q2", "q3", "q4"]], idr.q)
    assert df.attrs["units"] == {"t": "s", "q1": "m", "q2": "rad", "q3": "rad", "q4": "m", "u_q1": "m/s",
                                 "u_q2": "rad/s", "u_q3": "rad/s", "u_q4": "m/s", "tau": "N m"}
    assert list(kin.to_dataframe().columns) == list(df.columns[:-1])


def test_csv_reads_with_plain_pandas_and_with_loopdyn(slider_crank, tmp_path):
    _, model, _, idr = slider_crank
    write_csv(tmp_path / "id.csv", model, idr)
    df = pd.read_csv(tmp_path / "id.csv")
    assert list(df.columns) == ["t [s]", "q1 [m]", "q2 [rad]", "q3 [rad]", "q4 [m]", "u_q1 [m/s]", "u_q2 [rad/s]",
                                "u_q3 [rad/s]", "u_q4 [m/s]", "tau [N m]"]
    assert df.dtypes.map(lambda d: d.kind).eq("f").all() and len(df) == 21
    assert np.array_equal(df["tau [N m]"], idr.tau[:, 0]) and np.array_equal(df["t [s]"], idr.t)   # 17 digits
    names, units, table = read_csv(tmp_path / "id.csv")
    assert names == list(idr.to_dataframe().columns) and units[-1] == "N m" and np.array_equal(table, df.to_numpy())


def test_earlier_two_row_layout_is_still_read(tmp_path):
    (tmp_path / "old.csv").write_text("t,q1,tau\ns,m,N m\n0.0,0.5,1.0\n0.1,0.6,2.0\n")
    names, units, table = read_csv(tmp_path / "old.csv")
    assert names == ["t", "q1", "tau"] and units == ["s", "m", "N m"] and table.tolist() == [[0, 0.5, 1], [0.1, 0.6, 2]]


def test_notebook_displays(slider_crank):
    sym, _, kin, idr = slider_crank
    page = sym._repr_html_()
    assert "slider_crank_rigid" in page and "<td>q2</td><td>actuator</td><td>rad</td>" in page
    tex = sym._repr_latex_()
    assert tex.startswith("$") and tex.endswith("$") and tex.count(r"\begin{bmatrix}") == 3
    lo, hi = idr.tau.min(), idr.tau.max()
    assert rf"\tau \in [{lo:.6g}, {hi:.6g}]\ \mathrm{{N\,m}}" in idr._repr_latex_()
    view = idr._repr_html_()
    assert "InverseDynamicsResult" in view and "tau [N m]" in view and f"min {lo:+.6g} N m" in view
    assert r"\max |f(q)|" in kin._repr_latex_() and "KinematicsResult" in kin._repr_html_()
    sim = ld.simulate(ld.compile(sym), (0, 0.1), kin.q[0], kin.u[0], t_eval=np.linspace(0, 0.1, 5))
    assert "finished" in sim._repr_html_() and "finished" in sim._repr_latex_()
    assert len(sim.to_dataframe()) == 5

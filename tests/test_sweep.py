"""Design sweeps in-process: design tables, rows against the single-design pipeline on a model
compiled with the design's values, failing designs as rows, bad input before any work."""
import numpy as np
import pytest

import loopdyn as ld
from loopdyn.cache import cached_model
from loopdyn.studies.sweep import default_chunk


@pytest.fixture(scope="module")
def five_bar():
    return cached_model(ld.examples.five_bar())[0]


def test_grid_is_the_cartesian_product_first_name_slowest():
    g = ld.grid({"L1": (0.15, 0.25, 11), "mP": [0.4, 0.5, 0.6]})
    assert list(g.columns) == ["L1", "mP"] and len(g) == 33
    assert np.array_equal(g["L1"].to_numpy()[::3], np.linspace(0.15, 0.25, 11))
    assert np.array_equal(g["mP"].to_numpy()[:3], [0.4, 0.5, 0.6])
    assert len({tuple(r) for r in g.to_numpy()}) == 33            # every pair once
    with pytest.raises(ld.ModelError, match="L1"):
        ld.grid({"L1": (0.1, 0.2, 0)})
    with pytest.raises(ld.ModelError, match="m_B"):
        ld.grid({"m_B": [1.0, np.nan]})


def test_latin_hypercube_puts_one_design_in_every_stratum():
    bounds = {"L1": (0.15, 0.25), "L2": (0.2, 0.3), "mP": (0.05, 0.5)}
    n = 40
    d = ld.latin_hypercube(bounds, n, seed=3)
    assert list(d.columns) == list(bounds) and len(d) == n
    for name, (lo, hi) in bounds.items():
        x = d[name].to_numpy()
        assert np.all((x >= lo) & (x < hi))
        strata = np.floor((x - lo) / (hi - lo) * n).astype(int)
        assert sorted(strata) == list(range(n)), name                # McKay's property
    assert d.equals(ld.latin_hypercube(bounds, n, seed=3))
    assert not d.equals(ld.latin_hypercube(bounds, n, seed=4))


def _reference(model_values, mech, length):
    """The single-design pipeline on a model compiled with the design's values (the closeness
    with the nominal model's characteristic length ``length``, as a sweep takes it)."""
    model = ld.compile(ld.derive(mech), model_values)
    spec = mech.trajectories["circle"]
    times = np.linspace(0, spec.duration, 201)
    kin = ld.inverse_kinematics(model, ld.Trajectory.from_spec(spec, mech.t), times)
    tau = ld.inverse_dynamics(model, kin).tau
    drive = kin.u[:, model.index(["theta1", "theta2"])]          # the joint each motor turns
    rep = ld.singularity(model, kin.q, kin.t, length)
    return {"tau1_peak": np.abs(tau[:, 0]).max(), "tau2_rms": np.sqrt(np.mean(tau[:, 1] ** 2)),
            "tau1_power_peak": np.abs(tau[:, 0] * drive[:, 0]).max(),
            "tau2_power_peak": np.abs(tau[:, 1] * drive[:, 1]).max(),
            "type1_min": rep.type1.min(), "type2_min": rep.type2.min()}


def test_rows_equal_the_pipeline_on_a_model_compiled_with_the_values(five_bar):
    designs = {"L1": np.array([0.19, 0.21]), "mP": np.array([0.3, 0.1])}
    df = ld.sweep(five_bar, designs, "inverse_dynamics", trajectory="circle", samples=201)
    assert list(df["status"]) == ["ok", "ok"]
    assert list(df.columns[:2]) == ["L1", "mP"] and {"status", "message", "wall_time"} <= set(df.columns)
    mech = ld.examples.five_bar()
    for i in range(2):
        ref = _reference({"L1": designs["L1"][i], "mP": designs["mP"][i]}, mech, ld.characteristic_length(five_bar))
        for key, value in ref.items():
            assert df[key][i] == pytest.approx(value, rel=1e-12, abs=1e-14), key
    assert df.attrs["units"]["tau1_peak"] == "N m" and df.attrs["units"]["tau1_power_peak"] == "W"


def test_failing_designs_are_rows_with_their_reason(five_bar):
    # L1 = 0.05: no assembly; 0.17: the circle leaves the workspace; 0.4: a type II crossing
    df = ld.sweep(five_bar, {"L1": [0.05, 0.17, 0.2, 0.4]}, "inverse_dynamics", samples=201, chunk=3)
    assert list(df["L1"]) == [0.05, 0.17, 0.2, 0.4]
    assert list(df["status"]) == ["assembly", "assembly", "ok", "singular"]
    assert "did not converge" in df["message"][0] and "singular configuration" in df["message"][3]
    assert np.isnan(df["tau1_peak"][[0, 1, 3]]).all() and df["tau1_peak"][2] > 0
    assert df["message"][2] == ""


def test_user_task_and_its_exceptions(five_bar):
    def reach(model):
        L1 = model.params[[s for s in model.params if str(s) == "L1"][0]]
        if L1 > 0.3:
            raise RuntimeError("too long")
        return {"L1_seen": L1, "x": float(ld.assemble(model)[0])}
    df = ld.sweep(five_bar, {"L1": [0.2, 0.35]}, reach)
    assert list(df["status"]) == ["ok", "error"] and df["message"][1] == "too long"
    assert df["L1_seen"][0] == 0.2 and np.isnan(df["L1_seen"][1])


def test_bad_input_is_refused_before_any_work(five_bar):
    calls = []
    with pytest.raises(ld.ModelError, match="m_B.*parameters: d, L1"):
        ld.sweep(five_bar, {"L1": [0.2], "m_B": [0.5]}, lambda m: calls.append(1) or {})
    with pytest.raises(ld.ModelError, match="no trajectory 'square'"):
        ld.sweep(five_bar, {"L1": [0.2]}, "inverse_dynamics", trajectory="square")
    with pytest.raises(ld.ModelError, match="unknown task 'dance'"):
        ld.sweep(five_bar, {"L1": [0.2]}, "dance")
    with pytest.raises(ld.ModelError, match="non-finite values of L1"):
        ld.sweep(five_bar, {"L1": [0.2, np.inf]}, "inverse_dynamics")
    assert not calls


def test_workspace_and_simulate_tasks(five_bar):
    axes = {"x": (-0.3, 0.3, 31), "y": (0.0, 0.5, 26)}
    df = ld.sweep(five_bar, {"L2": [0.25]}, "workspace", axes=axes)
    ws = ld.workspace(five_bar, axes)
    assert df["reachable"][0] == pytest.approx(ws.measure(), rel=1e-12)
    assert df["gci"][0] == pytest.approx(ld.global_conditioning_index(five_bar, ws.q[ws.reachable]), rel=1e-12)
    assert df.attrs["units"]["reachable"] == "m^2"
    sim = ld.sweep(five_bar, {"g": [0.0]}, "simulate", duration=0.2)
    # no gravity, at rest: nothing moves and the energy stays zero
    q0 = ld.assemble(five_bar)
    assert sim["status"][0] == "ok"
    assert sim["x_final"][0] == pytest.approx(q0[0], abs=1e-12) and abs(sim["energy_drift"][0]) < 1e-12


def test_free_fall_energy_is_conserved_along_a_sweep_of_gravity(five_bar):
    sim = ld.sweep(five_bar, {"g": [9.81, 3.0]}, "simulate", duration=0.3)
    assert list(sim["status"]) == ["ok", "ok"]
    assert np.all(np.abs(sim["energy_drift"]) < 1e-7)                # conservative: energy kept
    assert sim["y_final"][0] < sim["y_final"][1]                      # falls further under more gravity


def test_chunks_depend_on_the_count_alone():
    assert [default_chunk(n) for n in (1, 16, 17, 1000, 100_000)] == [1, 1, 2, 63, 64]


def test_closeness_on_every_kth_sample_is_the_minimum_over_those_samples(five_bar):
    full = ld.sweep(five_bar, {"L1": [0.2]}, "inverse_dynamics", samples=201)
    strided = ld.sweep(five_bar, {"L1": [0.2]}, "inverse_dynamics", samples=201, closeness_stride=10)
    spec = ld.examples.five_bar().trajectories["circle"]
    kin = ld.inverse_kinematics(five_bar, ld.Trajectory.from_spec(spec, five_bar.symbolic.t), np.linspace(0, 1, 201))
    rep = ld.singularity(five_bar, kin.q[::10], kin.t[::10])                  # samples 0, 10, …, 200
    assert strided["type2_min"][0] == pytest.approx(rep.type2.min(), rel=1e-12)
    assert strided["type2_min"][0] >= full["type2_min"][0]
    assert strided["tau1_peak"][0] == full["tau1_peak"][0]
    off = ld.sweep(five_bar, {"L1": [0.2]}, "inverse_dynamics", samples=201, closeness=False)
    assert "type2_min" not in off.columns


def test_import_needs_neither_pandas_nor_dask_and_dask_is_asked_for_by_name():
    import subprocess
    import sys
    code = ("import sys\nsys.modules['distributed'] = None\nimport loopdyn as ld\n"
            "print('pandas' in sys.modules, 'dask' in sys.modules)\n"
            "m = ld.compile(ld.derive(ld.examples.pendulum()))\n"
            "try:\n    ld.sweep(m, {'g': [9.81]}, lambda model: {}, client='local')\n"
            "except ld.ModelError as exc:\n    print(exc)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.splitlines()
    assert out[0] == "False False"
    assert out[1] == "sweeps on Dask need dask.distributed: pip install 'loopdyn[distributed]'"


def test_a_design_leaving_a_joint_limit_is_a_limit_row():
    # the rigid slider-crank's piston q1 reaches a2 + a3 (0.4 m nominal); a limit of 0.42 m on it
    from dataclasses import replace
    mech = ld.examples.slider_crank(rigid=True)
    mech.coordinates[0] = replace(mech.coordinates[0], limits=(0.0, 0.42))
    model = ld.compile(ld.derive(mech))
    df = ld.sweep(model, {"a2": [0.1, 0.11, 0.13]}, "inverse_dynamics", samples=201)
    assert list(df["status"]) == ["ok", "ok", "limit"]
    assert "coordinate 'q1'" in df["message"][2] and "leaves its limits" in df["message"][2]


def test_progress_lines_follow_the_chunks_at_most_twenty(five_bar):
    shown = []
    ld.sweep(five_bar, {"L1": np.linspace(0.2, 0.21, 50)}, lambda model: {}, chunk=1, progress=shown.append)
    assert len(shown) == 20 and shown[0] == "sweep: 3/50 designs (3 chunks)"
    assert shown[-1] == "sweep: 50/50 designs (50 chunks)"
    few = []
    ld.sweep(five_bar, {"L1": [0.2, 0.21, 0.22]}, lambda model: {}, chunk=1, progress=few.append)
    assert few == [f"sweep: {k}/3 designs ({k} chunks)" for k in (1, 2, 3)]

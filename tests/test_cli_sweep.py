"""``loopdyn sweep`` and ``loopdyn plot SWEEP.csv``: the CSV round trip to the last bit, the
same table on a 2-worker LocalCluster, the heatmap's cells, bad input in one line."""
import numpy as np
import pytest

import loopdyn as ld
from loopdyn.cache import cached_model
from loopdyn.cli import main
from loopdyn.io import read_table
from loopdyn.plot import close, plot_sweep


@pytest.fixture(autouse=True)
def _cache(monkeypatch, tmp_path_factory):
    monkeypatch.setenv("LOOPDYN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def _bits(a, b, columns):
    for c in columns:
        x, y = np.asarray(a[c], dtype=float), np.asarray(b[c], dtype=float)
        assert np.array_equal(x.view(np.int64), y.view(np.int64)), c


ARGS = ["sweep", "five_bar", "--param", "L1=0.19:0.22:3", "--param", "mP=0.1,0.3", "--task", "inverse-dynamics:circle",
        "--samples", "101", "--chunk", "2", "--quiet"]


def test_sweep_csv_is_the_library_table_and_workers_give_the_same_bits(tmp_path, capsys):
    serial, parallel = tmp_path / "s.csv", tmp_path / "p.csv"
    assert main(ARGS + ["--out", str(serial)]) == 0
    out = capsys.readouterr().out
    assert "sweep of five_bar: 6 designs over L1, mP, inverse dynamics along 'circle', 101 samples" in out
    assert "6 ok" in out
    assert main(ARGS + ["--out", str(parallel), "--workers", "2"]) == 0
    assert "on a Dask LocalCluster of 2 worker processes" in capsys.readouterr().out
    a, b = read_table(serial), read_table(parallel)
    metrics = [c for c in a.columns if c not in ("status", "message", "wall_time")]
    _bits(a, b, metrics)
    assert list(a["status"]) == list(b["status"]) == ["ok"] * 6
    assert a.attrs["units"]["tau1_peak"] == "N m" and a.attrs["units"]["L1"] == "m"
    model = cached_model(ld.examples.five_bar())[0]
    lib = ld.sweep(model, ld.grid({"L1": (0.19, 0.22, 3), "mP": [0.1, 0.3]}), "inverse_dynamics", samples=101, chunk=2)
    _bits(a, lib, metrics)                                         # the CSV holds every bit


def test_plot_of_a_sweep_heatmap_and_line(tmp_path, capsys):
    table = tmp_path / "s.csv"
    assert main(ARGS + ["--out", str(table)]) == 0
    heat, line = tmp_path / "h.png", tmp_path / "l.png"
    assert main(["plot", str(table), "--x", "L1", "--y", "mP", "--z", "tau1_peak", "--out", str(heat)]) == 0
    assert "heatmap of tau1_peak over L1 and mP, 6 of 6 designs ok" in capsys.readouterr().out
    assert main(["plot", str(table), "--x", "L1", "--z", "tau2_rms", "--out", str(line)]) == 0
    assert heat.stat().st_size > 1000 and line.stat().st_size > 1000
    frame = read_table(table)
    fig = plot_sweep(frame, "L1", "tau1_peak", "mP")
    cells = fig.axes[0].collections[0].get_array()                 # rows mP, columns L1
    expected = frame["tau1_peak"].to_numpy().reshape(3, 2).T       # the grid: L1 slowest
    assert np.array_equal(np.asarray(cells).reshape(2, 3), expected)
    close(fig)


@pytest.mark.parametrize("argv, message", [
    (["sweep", "five_bar", "--param", "m_B=0.4,0.5"], "--param 'm_B=0.4,0.5': expected NAME=A:B:N"),
    (["sweep", "five_bar", "--param", "L1=0.1:0.2"], "A:B:N is N >= 1 values"),
    (["sweep", "five_bar", "--param", "L1=0.2", "--task", "inverse-dynamics:square"], "no trajectory 'square'"),
    (["sweep", "five_bar", "--param", "L1=0.2", "--task", "dance"], "--task 'dance'"),
    (["sweep", "five_bar", "--param", "L1=0.2", "--workers", "0"], "--workers 0"),
    (["sweep", "five_bar"], "give at least one --param"),
])
def test_bad_sweep_input_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(argv + ["--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and message in err and "\n" not in err
    assert not list(tmp_path.iterdir())


def test_plot_of_a_sweep_refuses_a_results_csv_and_unknown_columns(tmp_path, capsys):
    results = tmp_path / "r.csv"
    assert main(["ik", "five_bar", "--out", str(results), "--dt", "0.1", "--quiet"]) == 0
    assert main(["plot", str(results), "--x", "L1", "--z", "tau1_peak", "--out", str(tmp_path / "x.png")]) == 2
    assert "not a sweep CSV" in capsys.readouterr().err
    table = tmp_path / "s.csv"
    assert main(ARGS + ["--out", str(table)]) == 0
    assert main(["plot", str(table), "--x", "L1", "--z", "nope", "--out", str(tmp_path / "x.png")]) == 2
    assert "nope not a column of the sweep" in capsys.readouterr().err


def test_sweep_on_a_running_scheduler(tmp_path, capsys):
    from loopdyn.studies.cluster import local_cluster
    serial, remote = tmp_path / "s.csv", tmp_path / "r.csv"
    args = ["sweep", "five_bar", "--param", "L1=0.2,0.21", "--samples", "51", "--quiet"]
    assert main(args + ["--out", str(serial)]) == 0
    with local_cluster(1) as client:
        address = client.scheduler.address
        assert main(args + ["--out", str(remote), "--scheduler", address]) == 0
        assert f"on the Dask scheduler at {address}" in capsys.readouterr().out
        assert len(client.scheduler_info()["workers"]) == 1         # the cluster outlives the command
    a, b = read_table(serial), read_table(remote)
    _bits(a, b, [c for c in a.columns if c not in ("status", "message", "wall_time")])


def test_sweep_of_the_workspace_task(tmp_path, capsys):
    table = tmp_path / "ws.csv"
    assert main(["sweep", "five_bar", "--param", "L2=0.22,0.28", "--task", "workspace", "--grid", "x=-0.3:0.3:21",
                 "--grid", "y=0:0.5:21", "--out", str(table), "--quiet"]) == 0
    assert "workspace over x, y" in capsys.readouterr().out
    frame = read_table(table)
    model = cached_model(ld.examples.five_bar())[0]
    for L2, area in zip(frame["L2"], frame["reachable"]):
        ws = ld.workspace(model.with_params(L2=L2), {"x": (-0.3, 0.3, 21), "y": (0, 0.5, 21)})
        assert area == ws.measure()
    assert frame["reachable"][0] < frame["reachable"][1]          # longer distal links reach further
    assert frame.attrs["units"]["reachable"] == "m^2"

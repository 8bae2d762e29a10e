"""Sweeps on a Dask LocalCluster: the serial table to the last bit, one model load per worker,
a worker killed mid-sweep costs no design, a design that kills its workers is a 'crashed' row."""
import os
import signal
import sys
import time

import cloudpickle
import dask
import distributed  # noqa: F401 - its config defaults loaded before dask.config.set below
import numpy as np
import pytest

import loopdyn as ld
from loopdyn.cache import cached_model
from loopdyn.studies import shipped
from loopdyn.studies.cluster import local_cluster

cloudpickle.register_pickle_by_value(sys.modules[__name__])     # the workers cannot import this file


@pytest.fixture(scope="module")
def five_bar():
    return cached_model(ld.examples.five_bar())[0]


def _same(a, b):
    """Tables equal to the last bit, wall times aside (NaN equal to NaN)."""
    a, b = a.drop(columns="wall_time"), b.drop(columns="wall_time")
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.int64), y.view(np.int64)), c      # bits, not approximately
        else:
            assert list(x) == list(y), c


def _param(model, name):
    return next(v for s, v in model.params.items() if str(s) == name)


def slow_assembly(model):
    """The reference assembly, slowly enough that a worker can be killed in the middle."""
    time.sleep(0.15)
    q = ld.assemble(model)
    return {"x": float(q[0]), "theta1": float(q[2]), "pid": float(os.getpid())}


def crash_at_021(model):
    if abs(_param(model, "L1") - 0.21) < 1e-12:
        os._exit(3)                          # the whole worker process dies
    return {"theta1": float(ld.assemble(model)[2])}


def library_counts():
    """C libraries (compiled, loaded) by this process."""
    from loopdyn.native import library
    return library.builds, library.loads


def lean_settings():
    """A worker's malloc trim threshold and whether its profiler runs (see cluster.LOCAL_CONFIG)."""
    return os.environ.get("MALLOC_TRIM_THRESHOLD_"), dask.config.get("distributed.worker.profile.enabled")


def test_local_cluster_equals_serial_bit_for_bit_and_loads_the_model_once(five_bar):
    designs = ld.grid({"L1": (0.19, 0.22, 3), "mP": [0.1, 0.3]})
    serial = ld.sweep(five_bar, designs, "inverse_dynamics", samples=201, chunk=2)
    with local_cluster(2) as client:
        shown = []
        on_dask = ld.sweep(five_bar, designs, "inverse_dynamics", samples=201, chunk=2, client=client,
                           progress=shown.append)
        loads, libraries = client.run(shipped.load_count), client.run(library_counts)
        settings = client.run(lean_settings)
    _same(serial, on_dask)
    assert set(settings.values()) == {(None, False)}           # no malloc trimming, no profiler
    assert list(on_dask["status"]) == ["ok"] * 6
    assert shown[-1] == "sweep: 6/6 designs (3 chunks)" and len(shown) == 3
    assert sorted(loads.values()) in ([1, 1], [0, 1])          # once per worker, not per chunk
    # the serial run built the C library into the shared cache; each worker loaded it once for all designs
    assert {w: c[1] for w, c in libraries.items()} == loads and all(c[0] == 0 for c in libraries.values())


def test_a_worker_killed_mid_sweep_costs_no_design(five_bar):
    designs = {"L1": np.linspace(0.19, 0.23, 12)}
    serial = ld.sweep(five_bar, designs, slow_assembly, chunk=2)
    with local_cluster(2) as client:
        pids = list(client.run(os.getpid).values())
        killed = []

        def kill_one(msg):
            if not killed:                   # after the first chunk, while the others run
                os.kill(pids[0], signal.SIGKILL)
                killed.append(msg)
        on_dask = ld.sweep(five_bar, designs, slow_assembly, chunk=2, client=client, progress=kill_one)
        after = set(client.run(os.getpid).values())
        settings = client.run(lean_settings)
    assert killed and pids[0] not in after                  # it did die (and its nanny started another)
    assert set(settings.values()) == {(None, False)}       # ... with the same lean settings
    assert list(on_dask["L1"]) == list(designs["L1"])      # every design once, in order
    assert list(on_dask["status"]) == ["ok"] * 12
    _same(serial.drop(columns="pid"), on_dask.drop(columns="pid"))


def test_a_design_that_kills_its_workers_is_a_crashed_row(five_bar):
    designs = {"L1": [0.2, 0.205, 0.21, 0.215, 0.22, 0.225]}
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        with local_cluster(2) as client:
            df = ld.sweep(five_bar, designs, crash_at_021, chunk=2, client=client)
    assert list(df["L1"]) == designs["L1"]
    assert list(df["status"]) == ["ok", "ok", "crashed", "ok", "ok", "ok"]
    assert "killed the worker" in df["message"][2] and np.isnan(df["theta1"][2])
    others = [0, 1, 3, 4, 5]
    serial = ld.sweep(five_bar, {"L1": [designs["L1"][i] for i in others]}, crash_at_021)
    assert np.array_equal(df["theta1"][others].to_numpy(), serial["theta1"].to_numpy())


def test_client_local_starts_and_closes_its_own_cluster(five_bar):
    designs = {"L1": [0.2, 0.21, 0.22]}
    serial = ld.sweep(five_bar, designs, slow_assembly)
    local = ld.sweep(five_bar, designs, slow_assembly, client="local")
    _same(serial.drop(columns="pid"), local.drop(columns="pid"))
    assert os.getpid() not in set(local["pid"])                   # it ran in other processes

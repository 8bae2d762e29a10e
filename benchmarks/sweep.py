"""A design study at scale: the 2RSS+PPaP's inverse kinematics (branch tracking) and inverse
dynamics along its 1001-sample reference motion for 10,000 designs, four ways in one run.

    python benchmarks/sweep.py [--designs 10000] [--samples 1001] [--quick] [--json PATH]

* single-design pipeline: what a user writes by hand per design (``model.with_params(...)``,
  then ``inverse_kinematics`` and ``inverse_dynamics``), timed on a subset;
* ``loopdyn.sweep`` serial, in this process;
* the same chunks on a plain ``concurrent.futures.ProcessPoolExecutor`` of one process per core
  (spawned, as Dask's workers are), with its start and again on the running pool;
* ``loopdyn.sweep(client="local")``: a Dask ``LocalCluster`` of one worker process per core,
  started and closed inside the timing, and on a cluster already running: its first sweep (the
  workers import loopdyn and load the model) and a second, which is what the pool's second round
  is.

Every parallel table is compared with the serial one bit for bit (wall-time columns aside),
and the per-worker counts show what each worker derived, unpickled and built.  Timings are
wall-clock on whatever else the machine is doing; nothing here fails on a timing.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

import loopdyn as ld
from loopdyn.cache import cached_model
from loopdyn.examples import rss_ppap, rss_ppap_trajectory
from loopdyn.studies import shipped as shipping
from loopdyn.studies.cluster import disconnect, local_cluster
from loopdyn.studies.sweep import _chunks, default_chunk, run_chunk
from loopdyn.studies.tasks import task

BOUNDS = {"r": (0.10, 0.16), "l": (0.28, 0.34), "m_B": (0.40, 0.60)}


def metrics_of(table):
    """The table without its wall-time column, as an array of the metric columns and the statuses."""
    cols = [c for c in table.columns if c not in ("wall_time", "message", "status")]
    return table[cols].to_numpy(dtype=float), table["status"].tolist()


def same_bits(a, b) -> bool:
    (x, sa), (y, sb) = metrics_of(a), metrics_of(b)
    return sa == sb and x.shape == y.shape and bool(np.all((x == y) | (np.isnan(x) & np.isnan(y))))


def single_pipeline(model, designs, samples, count):
    """Seconds per design of the hand-written loop, over the first ``count`` designs."""
    traj, t = rss_ppap_trajectory(), np.linspace(0, 1, samples)
    t0 = time.perf_counter()
    for i in range(count):
        mi = model.with_params({k: float(designs[k].iloc[i]) for k in BOUNDS})
        ld.inverse_dynamics(mi, ld.inverse_kinematics(mi, traj, t))
    return (time.perf_counter() - t0) / count


def pool_rows(model, designs, samples, workers):
    """The sweep's chunks on a ProcessPoolExecutor, twice on one pool: ``(rows, seconds with the
    pool's start, seconds on the running pool)``."""
    job = task("inverse_dynamics", trajectory="reference", samples=samples, closeness=False)
    names, values = list(BOUNDS), designs[list(BOUNDS)].to_numpy(dtype=float)
    chunks = _chunks(len(values), default_chunk(len(values)))
    box, prepared = shipping.Shipped(model), job.prepare(model)
    times = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        for _ in range(2):
            futures = [pool.submit(run_chunk, box, job, prepared, names, values[s:e]) for s, e in chunks]
            rows = [r for f in futures for r in f.result()]
            times.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
    return rows, times[0], times[1]


def rows_equal_table(rows, table) -> bool:
    keys = [c for c in table.columns if c not in ("wall_time", "message", "status", *BOUNDS)]
    for i, (metrics, status, _, _) in enumerate(rows):
        if status != table["status"].iloc[i]:
            return False
        for k in keys:
            a, b = metrics.get(k, np.nan), table[k].iloc[i]
            if not (a == b or (np.isnan(a) and np.isnan(b))):
                return False
    return True


def worker_counts(client):
    """Per worker: models unpickled by the sweep (Shipped) and native libraries compiled."""
    def counts():
        from loopdyn.native import library
        from loopdyn.studies import shipped
        return {"models_unpickled": shipped.loads, "c_builds": library.builds, "c_loads": library.loads}
    return client.run(counts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=10_000)
    ap.add_argument("--samples", type=int, default=1001)
    ap.add_argument("--quick", action="store_true", help="200 designs of 201 samples (CI)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    D, N = (200, 201) if args.quick else (args.designs, args.samples)
    workers = os.cpu_count() or 1
    model = cached_model(rss_ppap())[0]
    designs = ld.latin_hypercube(BOUNDS, D, seed=0)
    options = dict(trajectory="reference", samples=N, closeness=False)
    ld.sweep(model, designs.iloc[:4], "inverse_dynamics", **options)            # library loaded, caches warm

    fig = {"designs": D, "samples": N, "workers": workers}
    fig["single_s_per_design"] = single_pipeline(model, designs, N, min(D, 200))
    t0 = time.perf_counter()
    serial = ld.sweep(model, designs, "inverse_dynamics", **options)
    fig["serial_s"] = time.perf_counter() - t0
    rows, fig["pool_start_s"], fig["pool_s"] = pool_rows(model, designs, N, workers)
    fig["pool_equal"] = rows_equal_table(rows, serial)
    t0 = time.perf_counter()
    dask_table = ld.sweep(model, designs, "inverse_dynamics", client="local", **options)
    fig["dask_local_s"] = time.perf_counter() - t0
    fig["dask_equal"] = same_bits(serial, dask_table)
    t0 = time.perf_counter()
    client = local_cluster(workers)
    try:
        client.wait_for_workers(workers)
        fig["dask_start_s"] = time.perf_counter() - t0
        for key in ("dask_first_s", "dask_running_s"):        # as the pool: a first sweep, then a second
            t0 = time.perf_counter()
            warm = ld.sweep(model, designs, "inverse_dynamics", client=client, **options)
            fig[key] = time.perf_counter() - t0
        fig["dask_running_equal"] = same_bits(serial, warm)
        fig["per_worker"] = worker_counts(client)
    finally:
        disconnect(client)
    fig["ok_designs"] = int((serial["status"] == "ok").sum())
    report(fig)
    if args.json:
        args.json.write_text(json.dumps(fig, indent=2, default=str))
    return 0


def report(fig):
    D = fig["designs"]
    per = fig["serial_s"] / D
    print(f"\n2RSS+PPaP, {D} designs x {fig['samples']} samples (IK with branch tracking + ID), "
          f"{fig['workers']} cores; {fig['ok_designs']} designs ok\n")
    print(f"{'route':48s} {'wall [s]':>9s} {'designs/s':>10s} {'vs serial':>10s} {'vs pool':>8s}  same bits")
    rows = [("single-design pipeline (hand-written loop)", fig["single_s_per_design"] * D, "-"),
            ("sweep, serial in-process", fig["serial_s"], "ref"),
            ("ProcessPoolExecutor, same chunks (incl. start)", fig["pool_start_s"], fig["pool_equal"]),
            ("ProcessPoolExecutor, running", fig["pool_s"], fig["pool_equal"]),
            ("sweep on Dask LocalCluster (incl. start)", fig["dask_local_s"], fig["dask_equal"]),
            ("Dask LocalCluster started, first sweep", fig["dask_first_s"], fig["dask_running_equal"]),
            ("Dask LocalCluster, running (second sweep)", fig["dask_running_s"], fig["dask_running_equal"])]
    for name, wall, same in rows:
        print(f"{name:48s} {wall:9.2f} {D / wall:10.0f} {fig['serial_s'] / wall:10.2f} "
              f"{fig['pool_s'] / wall:8.2f}  {same}")
    print(f"\nsweep cost per design {per * 1e3:.3f} ms against {fig['single_s_per_design'] * 1e3:.3f} ms "
          f"by hand: overhead {100 * (per / fig['single_s_per_design'] - 1):+.1f} %")
    print(f"Dask against the process pool: {100 * (fig['dask_running_s'] / fig['pool_s'] - 1):+.1f} % running, "
          f"{100 * (fig['dask_local_s'] / fig['pool_start_s'] - 1):+.1f} % with the start of each")
    print(f"starting the LocalCluster (scheduler, nannies, workers): {fig['dask_start_s']:.2f} s")
    print("per worker (the model arrives compiled: no derivation):", fig["per_worker"])


if __name__ == "__main__":
    sys.exit(main())

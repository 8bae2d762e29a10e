"""loopdyn against SymPy's KanesMethod, Pinocchio and MuJoCo, in one run on one machine.

    python benchmarks/run.py [--quick] [--json PATH]

For each mechanism (five-bar, 3-RRR, 2RSS+PPaP, 3-RSS Delta, N four-bar): derive + compile time
cold and cached, operation count after CSE, one right-hand-side evaluation, 1 s of simulation
(DOP853, rtol 1e-8), and inverse dynamics over 10,000 samples, each beside the alternative on
the same mechanism; then how loopdyn's cost grows with N on the N four-bar.  Then the peers on
the five-bar and the 2RSS+PPaP: Pinocchio's inverse and forward dynamics on its own spanning
tree, from Python (``pin_lean``) and in C++ when built (``pin_cpp/driver.py``, optional), and
MuJoCo on the five-bar (``mj_forward`` and 1 s of simulation at loopdyn's accuracy), optional.
Timings are medians of interleaved repeats; every ratio comes from this run; each route's
error is printed beside its time.  Writes the same as JSON.  ``--quick`` (CI) runs small
sizes and asserts nothing about time.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path
from unittest import mock

# NumPy's OpenBLAS workers spin for a while after a large product, on the cores loopdyn's threads
# need: the thread figures measure loopdyn's own (README, "Native code")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import loopdyn as ld  # noqa: E402
from loopdyn.cache import cached_model  # noqa: E402
from loopdyn.native.library import native, ptr  # noqa: E402
from loopdyn.solve.partition import (choose_independent, complement, default_independent, partition,  # noqa: E402
                                     resolve_indices)
import flops  # noqa: E402
from sympy_route import SympyModel  # noqa: E402

MECHANISMS = {
    "five_bar": lambda: ld.examples.five_bar(),
    "rrr3": lambda: ld.examples.rrr3(),
    "rss_ppap": lambda: ld.examples.rss_ppap(friction=False),
    "delta": lambda: ld.examples.delta(),
    "four_bar_2": lambda: ld.examples.n_four_bar(2),
}


def median_time(fn, repeat=5, number=1):
    """Median wall time [s] of one call of ``fn``."""
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t0) / number)
    return statistics.median(out)


def interleaved(fns, repeat=5, number=1):
    """Median times of several functions measured in turn, so drifts of the machine hit all alike."""
    samples = [[] for _ in fns]
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            samples[k].append(median_time(fn, 1, number))
    return [statistics.median(s) for s in samples]


def state(model, speed=0.5):
    """A consistent state at the reference assembly with every independent speed ``speed``."""
    q = ld.assemble(model)
    ind = choose_independent(model, q)
    u = partition(model, q, ind).B @ np.full(len(ind), speed)
    return q, u, ind


# -- loopdyn ---------------------------------------------------------------------------------
class _Phases:
    """Wall time [s] of each call of the derivation and of the code generation made while in use
    (``cached_model`` looks both up when it runs), so a cold ``cached_model`` splits in two."""

    def __init__(self):
        self.times = {"derive": 0.0, "compile": 0.0}

    def __enter__(self):
        derive_pkg, compile_mod = sys.modules["loopdyn.derive"], sys.modules["loopdyn.compile"]   # not the functions
        self.saved = [(derive_pkg, "derive", derive_pkg.derive), (compile_mod, "compile", compile_mod.compile)]
        for module, name, fn in self.saved:
            setattr(module, name, self._timed(name, fn))
        return self

    def _timed(self, name, fn):
        def call(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.times[name] += time.perf_counter() - t0
        return call

    def __exit__(self, *exc):
        for module, name, fn in self.saved:
            setattr(module, name, fn)


def build_times(mech):
    """``(model, library, figures)``: derive, compile and the C build on an empty cache (each, and
    the three together: the cold path), and the load of both from the cache (median of 3)."""
    # a cold cache, native library included
    with tempfile.TemporaryDirectory() as tmp, mock.patch.dict(os.environ, LOOPDYN_CACHE=tmp):
        t0 = time.perf_counter()
        with _Phases() as phases:
            model, _ = cached_model(mech, directory=tmp)
        t1 = time.perf_counter()
        lib = native(model)                       # the compiler, the first time
        t2 = time.perf_counter()

        def cached():
            m, hit = cached_model(mech, directory=tmp)
            assert hit
            return native(m)
        t_cached = median_time(cached, 3)
    return model, lib, dict(derive_compile_s=t1 - t0, derive_s=phases.times["derive"],
                            compile_s=phases.times["compile"], c_build_s=t2 - t1, cold_s=t2 - t0, cached_s=t_cached)


def loopdyn_figures(mech, samples):
    model, lib, fig = build_times(mech)
    fig["ops"] = sum(model.count_ops(g) for g in ("position", "velocity", "bias", "dynamics"))
    q, u, ind = state(model)
    dep = complement(model.n, ind)
    N = samples
    Q, U, T = np.tile(q, (N, 1)), np.tile(u, (N, 1)), np.zeros(N)
    tau0 = np.zeros(max(model.k, 1))
    fig["rhs_batch_us"] = median_time(lambda: lib.forward_dynamics(T, Q, U, tau0[:model.k], ind, dep), 3) / N * 1e6
    qd, ud, bad = np.empty(model.n), np.empty(model.n), np.zeros(1, np.int32)
    I, D, t1a = lib.indices(ind), lib.indices(dep), np.zeros(1)
    args = (ptr(lib.params), 1, 1, ptr(t1a), ptr(q), ptr(u), ptr(tau0), ptr(I), ptr(D), ptr(qd), ptr(ud), ptr(bad))
    f = lib.lib.ld_forward_dynamics
    buffers = (q, u, tau0, I, D, qd, ud, bad, t1a)   # alive as long as the call: args holds bare addresses
    fig["rhs_ctypes_us"] = median_time(lambda _keep=buffers: f(*args), 5, 2000) * 1e6   # one state through ctypes
    fig.update(single_call_figures(model, lib, q, u, ind, dep, tau0[:model.k]))
    fig["rhs_error"] = float(np.abs(lib.forward_dynamics(T[:1], Q[:1], U[:1], tau0[:model.k], ind, dep)[2][0]
                                    - ld.forward_dynamics(model, q, u, tau0[:model.k])).max())
    return model, fig


def single_call_figures(model, lib, q, u, ind, dep, tau, N=10_000):
    """One evaluation called from Python (``Library.single``, the C extension module) against the
    same evaluation per state of a batched call of ``N`` states on one thread, one sample at a time
    as the single call runs it (``$LOOPDYN_LANES=0``: the batch's four samples in vector lanes are
    another evaluation): the call's overhead [µs] is the difference.  ``call``: the single RHS
    call, for the comparisons below."""
    single = lib.single(ind, dep)
    T, Q, U = np.zeros(N), np.tile(q, (N, 1)), np.tile(u, (N, 1))
    qd, ud = single.forward_dynamics(0.0, q, u, tau)
    fd, inv = single.forward_dynamics, single.inverse_dynamics
    fig = {"call": lambda: fd(0.0, q, u, tau), "call_kind": type(single).__module__}

    def calls(f, ud_or_tau):
        for _ in range(N):
            f(0.0, q, u, ud_or_tau)
    batch, call = interleaved([lambda: _one_at_a_time(lib.forward_dynamics, T, Q, U, tau, ind, dep, threads=1),
                               lambda: calls(fd, tau)], 5)
    fig.update(rhs_batch1_us=batch / N * 1e6, rhs_call_us=call / N * 1e6, rhs_overhead_us=(call - batch) / N * 1e6)
    if model.k == model.n - model.m:
        UD = np.tile(ud, (N, 1))
        batch, call = interleaved([lambda: _one_at_a_time(lib.inverse_dynamics, T, Q, U, UD, ind, dep, 1e6, threads=1),
                                   lambda: calls(inv, ud)], 5)
        fig.update(id_batch1_us=batch / N * 1e6, id_call_us=call / N * 1e6, id_overhead_us=(call - batch) / N * 1e6)
    return fig


def _one_at_a_time(call, *args, **kwargs):
    """``call`` with the compiled runtime's vector lanes off (``$LOOPDYN_LANES=0``)."""
    with mock.patch.dict(os.environ, LOOPDYN_LANES="0"):
        return call(*args, **kwargs)


def simulate_loopdyn(model, q, u, tau=None):
    return ld.simulate(model, (0, 1), q, u, tau=tau, rtol=1e-8, atol=1e-10, backend="native")


def inverse_dynamics_figures(mech, model, samples):
    """Inverse dynamics given consistent q, u, u̇ (10,000 samples), and the whole pipeline."""
    spec = next(iter(mech.trajectories.values()), None)
    if spec is None:
        return {}, None
    traj = ld.Trajectory.from_spec(spec, mech.t)
    t = np.linspace(0, spec.duration, samples)
    kin = ld.inverse_kinematics(model, traj, t)
    ind = default_independent(model, kin.q[0], t[0])
    names = [model.coordinate_names[i] for i in ind]
    t_id = median_time(lambda: ld.inverse_dynamics(model, kin, independent=names), 5)
    t_all = median_time(lambda: ld.inverse_dynamics(model, ld.inverse_kinematics(model, traj, t)), 3)
    return dict(id_us=t_id / samples * 1e6, pipeline_us=t_all / samples * 1e6), kin


# -- the alternatives -----------------------------------------------------------------------------
def sympy_figures(mech, model, solver, q, u, tau=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torques = None if tau is None else dict(zip(model.input_names, tau))
        sm = SympyModel(mech, model.symbolic, model, solver, torques)
        x0 = np.concatenate([q, u])
        d = sm.rhs(x0)
    ref = ld.forward_dynamics(model, q, u, tau)
    err = float(np.abs(d[model.n:] - ref).max())
    return sm, dict(derive_s=sm.derive_time, lambdify_s=sm.lambdify_time, ops=sm.ops,
                    rhs_error=err if np.isfinite(err) else float("nan"))


def simulate_sympy(sm, q, u):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solve_ivp(lambda t, x: sm.rhs(x), (0, 1), np.concatenate([q, u]), method="DOP853",
                         rtol=1e-8, atol=1e-10)


def pinocchio_tree(name, model):
    """``(ClosedLoop on the Pinocchio tree, map of loopdyn rows (N, n) onto the tree's (N, nv))``."""
    from pin_lean import ClosedLoop
    names = model.coordinate_names
    if name == "five_bar":
        import pin_five_bar as pf
        pm, _, tips, idx = pf.build()
        i = [names.index(n) for n in ("theta1", "beta1", "theta2", "beta2")]
        loop = ClosedLoop(pm, [(tips[0], tips[1], 2)], [idx["theta1"], idx["theta2"]])
        return loop, lambda arr: np.array([pf.tree_state(*x[i], idx) for x in arr])
    import pin_rss_ppap as pr
    pm, _, (d1, d2, hinge), idx = pr.build()
    # the hinge's z row is identically zero (both sides ride on the prismatic z): two rows kept
    loop = ClosedLoop(pm, [(*d1, 3), (*d2, 3), (*hinge, 2)], [idx["theta1"], idx["theta2"], idx["zL1"]],
                      lambda v: pr.friction_forces(v, idx))
    return loop, lambda arr: np.array([pr.tree_state(dict(zip(names, x)), idx) for x in arr])


def pinocchio_figures(name, kin, model):
    """Pinocchio on the same samples as loopdyn: inverse dynamics given q, u, u̇, and forward
    dynamics under loopdyn's τ (which must give back u̇), each per sample with its error.

    Routes: the lean Python loop (``pin_lean``), and the C++ program when built (optional).
    The tree states are mapped before the clock starts."""
    from pin_cpp import driver
    loop, to_tree = pinocchio_tree(name, model)
    tau = ld.inverse_dynamics(model, kin).tau
    q, v, a = (to_tree(x) for x in (kin.q, kin.u, kin.ud))
    N = len(kin.t)
    ind = default_independent(model, kin.q[0], kin.t[0])
    lib, dep = native(model), complement(model.n, ind)
    names = [model.coordinate_names[j] for j in ind]
    exe, result = driver.built(), {}

    def ld_id():
        result["ld_tau"] = ld.inverse_dynamics(model, kin, independent=names).tau

    def ld_fd():               # compiled eq. (20), all samples in one call
        result["ld_ud"] = lib.forward_dynamics(kin.t, kin.q, kin.u, tau, ind, dep)[2]

    def py_id():
        result["py_tau"] = np.array([loop.inverse_dynamics(q[k], v[k], a[k]) for k in range(N)])

    def py_fd():
        result["py_a"] = np.array([loop.forward_dynamics(q[k], v[k], tau[k]) for k in range(N)])

    # the routes in turn, five rounds, the least time of each: on a busy machine (the other
    # figures' medians) preemption only adds time, and it hits the µs-scale routes unevenly
    times = {key: [] for key in ("ld_id", "ld_fd", "py_id", "py_fd", "id_us", "kkt_us", "cd_us")}
    for _ in range(5):
        for key, fn in (("ld_id", ld_id), ("ld_fd", ld_fd), ("py_id", py_id), ("py_fd", py_fd)):
            times[key].append(median_time(fn, 1) / N * 1e6)
        if exe is not None:
            result["cpp"] = driver.run(exe, loop.describe(), q, v, a, tau)
            for key in ("id_us", "kkt_us", "cd_us"):
                times[key].append(result["cpp"][key])
    t = {key: min(x) if x else float("nan") for key, x in times.items()}
    err = lambda x, ref: float(np.abs(x - ref).max())  # noqa: E731
    fig = dict(id_us=t["ld_id"], fd_us=t["ld_fd"], fd_error=err(result["ld_ud"], kin.ud), samples=N)
    fig["pin_py"] = dict(id_us=t["py_id"], tau_error=err(result["py_tau"], tau),
                         fd_us=t["py_fd"], fd_error=err(result["py_a"], a))
    if exe is None:
        fig["pin_cpp"] = "not built (python benchmarks/pin_cpp/driver.py builds it once, a few minutes)"
    else:
        r = result["cpp"]
        fig["pin_cpp"] = dict(id_us=t["id_us"], tau_error=err(r["tau"], tau), kkt_us=t["kkt_us"],
                              kkt_error=err(r["a_kkt"], a), cd_us=t["cd_us"], cd_error=err(r["a_cd"], a),
                              cd_iter=r["cd_iter"])
    scale_a = float(np.abs(a).max())
    fig["tau_scale"], fig["ud_scale"] = float(np.abs(tau).max()), scale_a
    return fig


def mujoco_figures(model, quick):
    """MuJoCo on the five-bar: ``mj_forward`` per state beside loopdyn's RHS, and 1 s of
    simulation from the benchmark's state at the time step that reaches loopdyn's accuracy.

    Accuracy of both: the largest error of the angles at t = 0.1, 0.2, ..., 1 s against loopdyn
    at rtol 1e-13 (the free five-bar amplifies errors: rtol 1e-10 is off by ~3e-5 at 1 s)."""
    import mujoco
    import mujoco_five_bar as mf
    q, u, ind = state(model)
    names = model.coordinate_names
    i = [names.index(n) for n in ("theta1", "beta1", "theta2", "beta2")]
    checks = np.linspace(0.1, 1.0, 10)
    ref = ld.simulate(model, (0, 1), q, u, t_eval=checks, rtol=1e-13, atol=1e-15, backend="native")
    ref_q = np.array([mf.tree_state(*x[i]) for x in ref.q])
    mine = ld.simulate(model, (0, 1), q, u, t_eval=checks, rtol=1e-8, atol=1e-10, backend="native")
    ld_error = float(np.abs(np.array([mf.tree_state(*x[i]) for x in mine.q]) - ref_q).max())
    t_ld = median_time(lambda: ld.simulate(model, (0, 1), q, u, t_eval=checks, rtol=1e-8, atol=1e-10,
                                           backend="native"), 3)
    m, d = mf.build(1e-3)
    q0, v0 = mf.tree_state(*q[i]), mf.tree_state(*u[i])
    d.qpos[:], d.qvel[:] = q0, v0
    mujoco.mj_forward(m, d)
    ud = ld.forward_dynamics(model, q, u, np.zeros(model.k))
    fig = dict(forward_us=median_time(lambda: mujoco.mj_forward(m, d), 5, 2000) * 1e6,
               forward_error=float(np.abs(d.qacc - mf.tree_state(*ud[i])).max()), ud_scale=float(np.abs(ud).max()),
               loopdyn_sim_s=t_ld, loopdyn_sim_error=ld_error, steps={})

    def run(dt):
        mm, dd = mf.build(dt)
        out = []
        mujoco.mj_resetData(mm, dd)
        dd.qpos[:], dd.qvel[:] = q0, v0
        t0 = time.perf_counter()
        for tk in checks:           # the check times are whole numbers of steps
            mujoco.mj_step(mm, dd, int(round(tk / dt)) - int(round(dd.time / dt)))
            out.append(dd.qpos.copy())
        return time.perf_counter() - t0, float(np.abs(np.array(out) - ref_q).max())
    for dt in ([1e-3] if quick else [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5]):
        wall, err = run(dt)
        fig["steps"][f"{dt:g}"] = dict(sim_s=wall, error=err)
        if err <= ld_error:
            break
    return fig


# -- the run ---------------------------------------------------------------------------------------
HOLD = {"delta"}     # free, the Delta falls into its stretched (singular) pose within 1 s: held static


def compare(name, mech, samples, solvers):
    print(f"  {name}: loopdyn", file=sys.stderr, flush=True)
    model, fig = loopdyn_figures(mech, samples)
    q, u, _ = state(model)
    tau = None
    if name in HOLD:           # the static torques at the reference pose, in both routes
        tau = ld.inverse_dynamics(model, [0.0], q[None], np.zeros((1, model.n)), np.zeros((1, model.n))).tau[0]
        fig["sim_inputs"] = dict(zip(model.input_names, map(float, tau)))
    for solver in solvers:
        print(f"  {name}: SymPy KanesMethod ({solver})", file=sys.stderr, flush=True)
        sm, sfig = sympy_figures(mech, model, solver, q, u, tau)
        x0 = np.concatenate([q, u])
        t_ld, t_sp = interleaved([fig["call"], lambda: sm.rhs(x0)], 5, 500)
        sfig["rhs_us"], sfig["rhs_loopdyn_call_us"] = t_sp * 1e6, t_ld * 1e6
        # a route whose u̇ is wrong (SymPy's LU elimination dividing by a near-zero pivot) is not
        # timed: it integrates another system, and can crawl for hours
        if sfig["rhs_error"] < 1e-6 * max(1.0, float(np.abs(ld.forward_dynamics(model, q, u, tau)).max())):
            t0 = time.perf_counter()
            r = simulate_sympy(sm, q, u)
            t_sim_sp = time.perf_counter() - t0      # repeated only when short (the LU route may crawl)
            t_sim_sp = median_time(lambda: simulate_sympy(sm, q, u), 3) if t_sim_sp < 5 else t_sim_sp
            res = float(np.abs(model.position(r.y[:model.n].T)[0]).max()) if model.m_h else 0.0
            sfig |= dict(sim_s=t_sim_sp, sim_nfev=int(r.nfev), sim_residual=res,
                         final=r.y[:model.n, -1])
        fig[f"sympy_{solver}"] = sfig
    r = simulate_loopdyn(model, q, u, tau)
    fig |= dict(sim_s=median_time(lambda: simulate_loopdyn(model, q, u, tau), 5), sim_nfev=int(r.nfev),
                sim_residual=r.max_residual, sim_status=r.status)
    for solver in solvers:
        final = fig[f"sympy_{solver}"].pop("final", None)
        if final is not None:
            fig[f"sympy_{solver}"]["sim_agreement"] = float(np.abs(final - r.q[-1]).max())
    idfig, kin = inverse_dynamics_figures(mech, model, samples)
    fig |= idfig
    fig["limits"] = flops.limits(model)
    fig.pop("call")
    return model, fig, kin


def growth(sizes, samples):
    rows = []
    for N in sizes:
        mech = ld.examples.n_four_bar(N, actuated=True)          # a torque on the first crank, for τ
        print(f"  N four-bar, N = {N}", file=sys.stderr, flush=True)
        model, lib, times = build_times(mech)
        q, u, ind = state(model)
        dep = complement(model.n, ind)
        Q, U, T = np.tile(q, (samples, 1)), np.tile(u, (samples, 1)), np.zeros(samples)
        rhs = median_time(lambda: lib.forward_dynamics(T, Q, U, [0.0], ind, dep), 3) / samples * 1e6
        kin_t = np.linspace(0, 0.5, samples)
        # inverse dynamics on a free motion: the simulated samples and their accelerations
        sim = ld.simulate(model, (0, 0.5), q, u, t_eval=kin_t, rtol=1e-8, atol=1e-10)
        ud = lib.forward_dynamics(sim.t, sim.q, sim.u, [0.0], ind, dep)[2]
        assert lib.inverse_dynamics(sim.t, sim.q, sim.u, ud, ind, dep, 1e10)[0] == "ok"
        ID = median_time(lambda: lib.inverse_dynamics(sim.t, sim.q, sim.u, ud, ind, dep, 1e10), 3) / samples * 1e6
        rows.append(dict(N=N, bodies=2 * N + 1, **times, rhs_us=rhs, id_us=ID))
    if len(rows) > 1:
        b = np.log([r["bodies"] for r in rows])
        for key in ("derive_compile_s", "rhs_us", "id_us"):
            rows[-1][f"exponent_{key}"] = float(np.polyfit(b, np.log([r[key] for r in rows]), 1)[0])
    return rows


def wall_and_cpu(fns, repeat=5, number=1):
    """Median (wall, process CPU summed over threads) [s] of one call of each of ``fns``, in turn."""
    out = [[] for _ in fns]
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            w0, c0 = time.perf_counter(), time.process_time()
            for _ in range(number):
                fn()
            out[k].append(((time.perf_counter() - w0) / number, (time.process_time() - c0) / number))
    return [tuple(statistics.median(x[i] for x in s) for i in (0, 1)) for s in out]


def thread_scaling(samples, sizes):
    """The batched compiled calls of the 2RSS+PPaP (IK, ID, RHS) over 1 and 2 threads at
    ``samples`` samples, and ID, RHS at the batch ``sizes`` (where threading starts to pay: the
    break-even the default's MIN_SAMPLES rests on).  Per row the wall time per sample and its
    ratio, and the CPU time summed over the threads: 2 x CPU(1) / CPU(2) is the ratio an idle
    machine gives with perfect balance (what threading costs in work), which a busy machine's wall
    times cannot show.  Results must be equal bit for bit; the load average is printed beside."""
    from loopdyn.native.threads import cores
    mech = ld.examples.rss_ppap(friction=False)
    model = ld.compile(ld.derive(mech))
    lib = native(model)
    spec = mech.trajectories["reference"]
    traj = ld.Trajectory.from_spec(spec, mech.t)

    def calls(N):
        t = np.linspace(0.0, spec.duration, N)
        ind_q = resolve_indices(model, traj.names)
        free = complement(model.n, ind_q)
        qi, ui, udi = traj.sample(t)
        kin = ld.inverse_kinematics(model, traj, t, threads=1)
        ind = default_independent(model, kin.q[0], t[0])
        dep = complement(model.n, ind)
        tau = ld.inverse_dynamics(model, kin, independent=[model.coordinate_names[i] for i in ind], threads=1).tau
        return {"IK": lambda T: lib.inverse_kinematics(t, qi, ui, udi, ind_q, free, kin.q[0], threads=T),
                "ID": lambda T: lib.inverse_dynamics(t, kin.q, kin.u, kin.ud, ind, dep, 1e10, threads=T),
                "RHS": lambda T: lib.forward_dynamics(t, kin.q, kin.u, tau, ind, dep, threads=T)}

    rows = []
    for N in [samples, *sizes]:
        for name, call in calls(N).items():
            if name == "IK" and N != samples:
                continue
            outs = [call(T) for T in (1, 2)]
            equal = all(np.array_equal(a, b, equal_nan=True) for a, b in zip(outs[0][1:], outs[1][1:]))
            rows.append(_row(name, N, equal, wall_and_cpu([lambda: call(1), lambda: call(2)], 7, max(1, 2000 // N))))
    one = next(r for r in rows if r["algorithm"] == "ID" and r["N"] == samples)
    rows.append(_control(one["us_1"] * samples * 1e-6, samples))
    return dict(cores=cores(), load=os.getloadavg(), rows=rows)


def _row(algorithm, N, equal, timed) -> dict:
    """A thread-table row from ``timed`` = ((wall, CPU) on one thread, (wall, CPU) on two) [s] of
    a call over ``N`` samples."""
    (w1, c1), (w2, c2) = timed
    return dict(algorithm=algorithm, N=N, equal=equal, us_1=w1 / N * 1e6, us_2=w2 / N * 1e6, ratio_2=w1 / w2,
                cpu_us_1=c1 / N * 1e6, cpu_us_2=c2 / N * 1e6, idle_estimate_2=2 * c1 / c2)


def _control(seconds, samples) -> dict:
    """The thread-table row of ``machine.py``'s kernel, as long a call as ``seconds`` (the ID's
    batch): what the machine's two cores give code that shares nothing, beside loopdyn's rows (its
    per-sample times are those of a batch of ``samples`` as long as the ID's)."""
    import machine
    spin = machine.kernel()
    if spin is None:
        return _row("C kernel", samples, None, ((np.nan, np.nan), (np.nan, np.nan)))
    n = machine.sized(spin, seconds)
    return _row("C kernel", samples, None, wall_and_cpu([lambda: spin(n, 1), lambda: spin(n, 2)], 7))


def thread_table(scaling) -> str:
    lines = [f"Threads (2RSS+PPaP, {scaling['cores']} cores available, load average "
             f"{scaling['load'][0]:.2f}: the wall ratio means something on an idle machine only, beside the C "
             f"kernel's, which shares nothing: benchmarks/machine.py)",
             f"{'algorithm':<10}{'N':>7}{'wall us 1 thr':>15}{'2 thr':>8}{'ratio':>7}{'CPU us 1 thr':>14}{'2 thr':>8}"
             f"{'idle est.':>11}  equal bit for bit"]
    for r in scaling["rows"]:
        lines.append(f"{r['algorithm']:<10}{r['N']:>7}{r['us_1']:>15.3f}{r['us_2']:>8.3f}{r['ratio_2']:>7.2f}"
                     f"{r['cpu_us_1']:>14.3f}{r['cpu_us_2']:>8.3f}{r['idle_estimate_2']:>11.2f}  "
                     f"{'-' if r['equal'] is None else 'yes' if r['equal'] else 'NO'}")
    return "\n".join(lines) + "\n"


def table(results, rows):
    def ratio(a, b):
        return f"{a / b:7.1f}x" if b and np.isfinite(a) else "    n/a"
    lines = [f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
             f"Python {platform.python_version()}", ""]
    head = (f"{'mechanism':12s} {'route':16s} {'derive+compile':>14s} {'cached':>8s} {'ops':>6s} {'RHS µs':>8s} "
            f"{'ratio':>8s} {'sim 1 s':>9s} {'ratio':>8s} {'nfev':>6s} {'max|f|':>8s} {'ID µs':>7s} {'ratio':>8s}")
    lines += [head, "-" * len(head)]
    for name, fig in results.items():
        lines.append(f"{name:12s} {'loopdyn':16s} {fig['derive_compile_s']:12.2f} s {fig['cached_s']:6.3f} s "
                     f"{fig['ops']:6d} {fig['rhs_batch_us']:8.2f} {'':>8s} {fig['sim_s'] * 1e3:6.2f} ms {'':>8s} "
                     f"{fig['sim_nfev']:6d} {fig['sim_residual']:8.1e} "
                     f"{fig.get('id_us', float('nan')):7.2f} {'':>8s}")
        lines.append(f"{'':12s} {'  (call from Py)':16s} {'+ C build':>14s} {fig['c_build_s']:6.2f} s {'':>6s} "
                     f"{fig['rhs_call_us']:8.2f}   (ctypes {fig['rhs_ctypes_us']:.2f} µs)")
        idc = (f"; ID {fig['id_call_us']:.2f} - {fig['id_batch1_us']:.2f} = {fig['id_overhead_us']:.2f} µs"
               if "id_call_us" in fig else "")
        lines.append(f"{'':12s} {'  call overhead':16s} one state per call from Python ({fig['call_kind']}) minus per "
                     f"state of 10,000 on one thread without lanes: RHS {fig['rhs_call_us']:.2f} - {fig['rhs_batch1_us']:.2f} = "
                     f"{fig['rhs_overhead_us']:.2f} µs{idc}")
        lines.append(f"{'':12s} {'  cold path':16s} derive {fig['derive_s']:.2f} s + compile {fig['compile_s']:.2f} s "
                     f"+ C build {fig['c_build_s']:.2f} s = {fig['cold_s']:.2f} s (empty cache)")
        for key, sfig in fig.items():
            if not key.startswith("sympy_"):
                continue
            sim = sfig.get("sim_s", float("nan"))
            lines.append(f"{'':12s} {'SymPy ' + key[6:]:16s} {sfig['derive_s'] + sfig['lambdify_s']:12.2f} s "
                         f"{'':>8s} {sfig['ops']:6d} {sfig['rhs_us']:8.1f} {ratio(sfig['rhs_us'], sfig['rhs_loopdyn_call_us'])} "
                         f"{sim * 1e3:6.1f} ms {ratio(sim, fig['sim_s'])} {sfig.get('sim_nfev', 0):6d} "
                         f"{sfig.get('sim_residual', float('nan')):8.1e}   u̇ error {sfig['rhs_error']:.1e}")
        if "pipeline_us" in fig:
            lines.append(f"{'':12s} {'  IK+vel+acc+ID':16s} {'':>14s} {'':>8s} {'':>6s} {'':>8s} {'':>8s} {'':>9s} "
                         f"{'':>8s} {'':>6s} {'':>8s} {fig['pipeline_us']:7.2f}")
    if rows:
        lines += ["", "N four-bar growth (loopdyn):",
                  f"{'N':>4s} {'bodies':>6s} {'derive+compile':>15s} {'C build':>8s} {'cold':>8s} {'cached':>8s} "
                  f"{'RHS µs':>8s} {'ID µs':>8s}"]
        for r in rows:
            lines.append(f"{r['N']:4d} {r['bodies']:6d} {r['derive_compile_s']:13.2f} s {r['c_build_s']:6.2f} s "
                         f"{r['cold_s']:6.2f} s {r['cached_s']:6.3f} s {r['rhs_us']:8.2f} {r['id_us']:8.2f}")
        last = rows[-1]
        if "exponent_rhs_us" in last:
            lines.append(f"fitted exponent in the number of bodies: derive+compile {last['exponent_derive_compile_s']:.2f}, "
                         f"RHS {last['exponent_rhs_us']:.2f}, ID {last['exponent_id_us']:.2f}")
    return "\n".join(lines)


def peer_table(peers, results):
    """Pinocchio and MuJoCo beside loopdyn, every ratio from this run (peer time / loopdyn time)."""
    def ratio(a, b):
        return f"{a / b:6.1f}x"
    lines = ["", "Against Pinocchio (the same samples; FD under loopdyn's τ must give back u̇) and MuJoCo:",
             f"{'mechanism':18s} {'route':34s} {'ID µs':>7s} {'ratio':>7s} {'|Δτ|':>8s} {'FD µs':>7s} {'ratio':>7s} {'|Δu̇|':>8s}"]
    lines.append("-" * len(lines[-1]))
    for name, p in peers.items():
        if "pin_py" not in p:
            continue
        lines.append(f"{name:18s} {'loopdyn (ID from Py, FD compiled)':34s} {p['id_us']:7.2f} {'':7s} {'ref':>8s} "
                     f"{p['fd_us']:7.2f} {'':7s} {p['fd_error']:8.1e}")
        py = p["pin_py"]
        lines.append(f"{'':18s} {'Pinocchio, lean loop from Python':34s} {py['id_us']:7.2f} {ratio(py['id_us'], p['id_us'])} "
                     f"{py['tau_error']:8.1e} {py['fd_us']:7.2f} {ratio(py['fd_us'], p['fd_us'])} {py['fd_error']:8.1e}")
        c = p["pin_cpp"]
        if isinstance(c, str):
            lines.append(f"{'':18s} Pinocchio C++: {c}")
        else:
            lines.append(f"{'':18s} {'Pinocchio C++, rnea+LU / KKT':34s} {c['id_us']:7.2f} {ratio(c['id_us'], p['id_us'])} "
                         f"{c['tau_error']:8.1e} {c['kkt_us']:7.2f} {ratio(c['kkt_us'], p['fd_us'])} {c['kkt_error']:8.1e}")
            lines.append(f"{'':18s} {'Pinocchio C++, constraintDynamics':34s} {'':7s} {'':7s} {'':8s} "
                         f"{c['cd_us']:7.2f} {ratio(c['cd_us'], p['fd_us'])} {c['cd_error']:8.1e}")
        lines.append(f"{'':18s} (|τ| up to {p['tau_scale']:.3g}, |u̇| up to {p['ud_scale']:.3g}, {p['samples']} samples)")
    mj = peers.get("five_bar", {}).get("mujoco")
    if mj:
        rhs = results["five_bar"]["rhs_call_us"]
        lines += ["", f"five_bar, MuJoCo (equality connect, RK4; its equality constraint is soft):",
                  f"  mj_forward from Python {mj['forward_us']:.2f} µs per state, loopdyn eq. (20) per call from Python "
                  f"{rhs:.2f} µs: {ratio(mj['forward_us'], rhs).strip()}; MuJoCo's u̇ off by {mj['forward_error']:.1e} "
                  f"(|u̇| {mj['ud_scale']:.3g})",
                  f"  1 s simulation, largest angle error at t = 0.1, ..., 1 s against loopdyn at rtol 1e-13:",
                  f"    loopdyn DOP853 rtol 1e-8: {mj['loopdyn_sim_s'] * 1e3:8.2f} ms, error {mj['loopdyn_sim_error']:.1e}"]
        for dt, r in mj["steps"].items():
            lines.append(f"    MuJoCo RK4 dt {dt:>6s}:   {r['sim_s'] * 1e3:8.2f} ms, error {r['error']:.1e}  "
                         f"({ratio(r['sim_s'], mj['loopdyn_sim_s']).strip()} loopdyn's time"
                         f"{', equal accuracy' if r['error'] <= mj['loopdyn_sim_error'] else ''})")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, for CI (asserts nothing about time)")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore", category=RuntimeWarning)     # SymPy's LU route dividing by zero
    os.environ["LOOPDYN_THREADS"] = "1"     # the one-core figures; the thread table asks for its counts
    samples = 500 if args.quick else 10_000
    names = ["five_bar", "rss_ppap"] if args.quick else list(MECHANISMS)
    solvers = ["CRAMER"] if args.quick else ["LU", "CRAMER"]
    results, five_bar = {}, None
    for name in names:
        mech = MECHANISMS[name]()
        model, fig, kin = compare(name, mech, samples, solvers if name != "four_bar_2" or not args.quick else [])
        results[name] = fig
        five_bar = (kin, model) if name == "five_bar" else five_bar
    # the peers: the five-bar as compared above; the 2RSS+PPaP with its friction (Pinocchio's tree has it)
    peers = {}
    try:
        peers["five_bar"] = pinocchio_figures("five_bar", *five_bar)
        mech = ld.examples.rss_ppap()
        model = ld.compile(ld.derive(mech))
        _, kin = inverse_dynamics_figures(mech, model, samples)
        peers["rss_ppap_friction"] = pinocchio_figures("rss_ppap_friction", kin, model)
    except ImportError:
        print("Pinocchio is not installed (pip install loopdyn[xcheck]): its column is left out", file=sys.stderr)
    try:
        peers.setdefault("five_bar", {})["mujoco"] = mujoco_figures(five_bar[1], args.quick)
    except ImportError:
        print("MuJoCo is not installed (pip install loopdyn[bench]): its column is left out", file=sys.stderr)
    rows = growth([2, 5] if args.quick else [2, 5, 10, 20, 40], samples)
    scaling = thread_scaling(samples, [64, 256] if args.quick else [32, 64, 128, 256, 512, 1024, 4096])
    print(table(results, rows))
    print(peer_table(peers, results))
    print(thread_table(scaling))
    print("Against the counted-flop limit (benchmarks/flops.py; ID through the API over the trajectory's "
          "samples, RHS compiled per state):")
    print(flops.table([(name, fig["limits"], fig["id_us"], fig["rhs_batch_us"]) for name, fig in results.items()
                       if np.isfinite(fig.get("id_us", np.nan))]))
    if args.json:
        args.json.write_text(json.dumps({"machine": platform.platform(), "quick": args.quick, "mechanisms": results,
                                         "peers": peers, "growth": rows,
                                         "threads": scaling}, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())

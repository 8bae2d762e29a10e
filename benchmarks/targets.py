"""The per-sample figures of the speed issue, robust to a machine whose speed flips between modes.

    python benchmarks/targets.py [--rounds 12] [--quick]

For the 2RSS+PPaP (with friction, as in ``run.py``'s peer table) and the five-bar: inverse
dynamics through ``ld.inverse_dynamics``, the IK + ID pipeline from the end-effector motion, the
compiled right-hand side batched (one state repeated, and along the motion), 1 s of simulation
(its first call apart; and the part of it in the compiled loop, the rest being Python), the ID
and the RHS on two threads beside the controls of ``machine.py`` (what the machine's two cores
give at that moment), and Pinocchio in C++ on the same samples when built
(``pin_cpp/driver.py``). Every route runs in turn, three calls in a row, ``--rounds`` times, and
each figure is the least of its calls: on a machine shared with others (or whose speed changes
by itself) the least is what both the route and its peer reach, so the ratios compare like with
like. The thread ratios are given twice: from the least of each route, and as the median of
pairs of calls back to back. One thread unless said. Prints one table; asserts nothing about
time.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# NumPy's OpenBLAS workers spin for a while after a large product, on the cores loopdyn's threads
# need: the thread figures measure loopdyn's own (README, "Native code")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import loopdyn as ld  # noqa: E402
from loopdyn.cache import cached_model  # noqa: E402
from loopdyn.native.library import native  # noqa: E402
from loopdyn.solve.partition import complement, default_independent  # noqa: E402
import machine  # noqa: E402
from run import pinocchio_tree, simulate_loopdyn, state  # noqa: E402

MODELS = {"rss_ppap_friction": ld.examples.rss_ppap, "five_bar": ld.examples.five_bar}


def routes(name, samples):
    """``(routes, peer)``: name -> (callable, samples it covers) and the C++ peer's callable or None."""
    mech = MODELS[name]()
    model = cached_model(mech)[0]
    lib = native(model)
    spec = next(iter(mech.trajectories.values()))
    traj = ld.Trajectory.from_spec(spec, mech.t)
    t = np.linspace(0, spec.duration, samples)
    kin = ld.inverse_kinematics(model, traj, t)
    ind = default_independent(model, kin.q[0], t[0])
    dep, names = complement(model.n, ind), [model.coordinate_names[i] for i in ind]
    tau = ld.inverse_dynamics(model, kin, independent=names).tau
    q0, u0, ind0 = state(model)
    dep0 = complement(model.n, ind0)
    Q, U, T, zero = np.tile(q0, (samples, 1)), np.tile(u0, (samples, 1)), np.zeros(samples), np.zeros(model.k)
    lib.simulate = _timed(lib.simulate)       # the simulation's compiled loop, timed apart from its Python
    out = {"ID": (lambda: ld.inverse_dynamics(model, kin, independent=names), samples),
           "IK + ID": (lambda: ld.inverse_dynamics(model, ld.inverse_kinematics(model, traj, t)), samples),
           "RHS, one state": (lambda: lib.forward_dynamics(T, Q, U, zero, ind0, dep0, threads=1), samples),
           "RHS, the motion": (lambda: lib.forward_dynamics(kin.t, kin.q, kin.u, tau, ind, dep, threads=1), samples),
           "ID, 2 threads": (lambda: ld.inverse_dynamics(model, kin, independent=names, threads=2), samples),
           "RHS, 2 threads": (lambda: lib.forward_dynamics(kin.t, kin.q, kin.u, tau, ind, dep, threads=2), samples),
           "1 s of simulation": (lambda: simulate_loopdyn(model, q0, u0), 1e3)}       # µs / 1e3: ms
    _controls(out, samples)
    peer = None
    try:
        from pin_cpp import driver
        exe = driver.built()
    except ImportError:
        exe = None
    if exe is not None:
        loop, to_tree = pinocchio_tree(name, model)
        tree = [to_tree(x) for x in (kin.q, kin.u, kin.ud)]
        peer = lambda: driver.run(exe, loop.describe(), *tree, tau)  # noqa: E731
    return out, peer


def _controls(out, samples):
    """The controls' routes added to ``out``: each one-thread batch twice at once (twice its
    samples, so that the ratio per sample is 2 t(one call) / t(twice at once)), and the kernel as
    long a call as the ID on one thread."""
    for one, two in CONTROLS.values():
        if two.endswith("twice at once"):
            out[two] = (machine.TwiceAtOnce(out[one][0]), 2 * samples)
    spin = machine.kernel()
    if spin is not None:
        t0 = time.perf_counter()
        out["ID"][0]()
        n = machine.sized(spin, time.perf_counter() - t0)
        out[KERNEL[0]] = (lambda: spin(n, 1), n / 1e3)          # µs per 1e3 rounds: ns per round
        out[KERNEL[1]] = (lambda: spin(n, 2), n / 1e3)


SPENT = [0.0]          # [s] in Library.simulate since the last reset


def _timed(call):
    def timed(*args):
        t0 = time.perf_counter()
        try:
            return call(*args)
        finally:
            SPENT[0] += time.perf_counter() - t0
    return timed


# Every route runs CALLS times in a row each round, as run.py's median of consecutive calls (and
# timeit) would: a single call a round measured the machine's state left by the route before it
# (on this machine kind a vCPU that idled, or whose speed the host changed, as often as the route:
# the 2RSS+PPaP's ID 0.36 µs in one call a round where three in a row reached 0.30).  The
# simulation's first call, right after the 10,000-sample batches have emptied the caches, is a
# row of its own (its Python takes 0.3-0.5 ms longer)
CALLS = 3
FIRST = {"1 s of simulation": "1 s of simulation, first call after the batches"}
# The controls (machine.py), each (one-thread route, two-thread route) under the label of its ratio
# rows; the kernel's round on one thread also tells the machine's own speed of the moment (the
# host's slower modes slow it as they slow loopdyn and Pinocchio)
CONTROLS = {"the machine for the ID (its batch twice at once)": ("ID", "ID, twice at once"),
            "the machine for the RHS (its batch twice at once)": ("RHS, the motion", "RHS, twice at once"),
            "the machine (a C kernel)": ("the machine's speed (a C kernel's round)", "a C kernel, 2 threads")}
KERNEL = CONTROLS["the machine (a C kernel)"]
# The thread ratios also from pairs of calls back to back, one thread then two or the other way
# round in turn: the two routes' least may come from minutes apart, when the host ran the vCPUs
# at other speeds (both vCPUs 0.55-0.60 µs per ID sample at one moment, 0.30 at another)
PAIRS = {"ID": ("ID", "ID, 2 threads"), "RHS": ("RHS, the motion", "RHS, 2 threads"), **CONTROLS}


def _time(fn, n) -> float:
    SPENT[0] = 0.0
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) / n * 1e6


def measure(name, samples, rounds) -> dict:
    """The least over ``rounds`` of each route [µs per sample; ms for the simulation], and the
    median over the rounds of each thread ratio of a pair of calls back to back (``"pairs"``)."""
    out, peer = routes(name, samples)
    best, pairs = {}, {key: [] for key, (a, _) in PAIRS.items() if a in out}
    for r in range(rounds):
        for key, (fn, n) in out.items():
            for call in range(CALLS):
                took = _time(fn, n)
                label = key if call else FIRST.get(key, key)
                best[label] = min(best.get(label, np.inf), took)
                if key == "1 s of simulation":
                    loop = "1 s of simulation, its compiled loop"
                    best[loop] = min(best.get(loop, np.inf), SPENT[0] / n * 1e6)
        for key in pairs:
            routes_ = PAIRS[key]
            order = routes_ if r % 2 else routes_[::-1]
            took = {k: _time(*out[k]) for k in order}
            pairs[key].append(took[routes_[0]] / took[routes_[1]])
        if peer is not None:
            cpp = peer()
            for key, label in (("id_us", "Pinocchio C++ ID"), ("kkt_us", "Pinocchio C++ KKT"),
                               ("cd_us", "Pinocchio C++ constraintDynamics")):
                best[label] = min(best.get(label, np.inf), cpp[key])
    best["pairs"] = {key: float(np.median(v)) for key, v in pairs.items()}
    return best


def table(figures) -> str:
    names = list(figures)
    controls = {two for _, two in CONTROLS.values()}
    keys = list(dict.fromkeys(k for f in figures.values() for k in f if k != "pairs" and k not in controls))
    unit = {k: " [ms]" if k.startswith("1 s of simulation") else " [ns]" if k == KERNEL[0] else " [µs]" for k in keys}
    ratios = [("ID / Pinocchio C++ ID", "Pinocchio C++ ID", "ID"),
              ("FD: Pinocchio C++ KKT / RHS", "Pinocchio C++ KKT", "RHS, the motion"),
              ("FD: constraintDynamics / RHS", "Pinocchio C++ constraintDynamics", "RHS, the motion"),
              ("ID: 1 / 2 threads", "ID", "ID, 2 threads"), ("RHS: 1 / 2 threads", "RHS, the motion", "RHS, 2 threads"),
              *((f"{label}: 1 / 2 threads", *routes_) for label, routes_ in CONTROLS.items())]
    paired = {key: f"{key}: 1 / 2 threads, back to back (median)" for key in PAIRS}
    width = max(map(len, [k + unit[k] for k in keys] + [r[0] for r in ratios] + list(paired.values()))) + 2
    lines = ["figure".ljust(width) + "".join(f"{n:>20}" for n in names)]
    for key in keys:
        lines.append((key + unit[key]).ljust(width) + "".join(f"{figures[n].get(key, np.nan):>20.3f}" for n in names))
    for label, num, den in ratios:
        row = [figures[n].get(num, np.nan) / figures[n].get(den, np.nan) for n in names]
        lines.append(label.ljust(width) + "".join(f"{x:>19.2f}x" for x in row))
    for key, label in paired.items():
        row = [figures[n]["pairs"].get(key, np.nan) for n in names]
        lines.append(label.ljust(width) + "".join(f"{x:>19.2f}x" for x in row))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=12, help="rounds of every route (the least of each is kept)")
    ap.add_argument("--quick", action="store_true", help="500 samples, 2 rounds (CI; asserts nothing about time)")
    args = ap.parse_args(argv)
    os.environ["LOOPDYN_THREADS"] = "1"
    samples, rounds = (500, 2) if args.quick else (10_000, args.rounds)
    figures = {name: measure(name, samples, rounds) for name in MODELS}
    print(f"least of {rounds} rounds, {samples} samples, one thread unless said; load average "
          f"{os.getloadavg()[0]:.2f}")
    print(table(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())

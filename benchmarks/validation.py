"""Full validation tables: each benchmark problem's reference values beside loopdyn's.

    python benchmarks/validation.py            # the tables (~20 s)
    python benchmarks/validation.py --sweep    # and the A02 N = 2 run at rtol 1e-6 … 1e-13 (~20 s)

Prints one table (problem, quantity, reference, loopdyn, error) and the wall time of each
problem; asserts nothing.  The shortened versions run in CI (tests/test_validation.py).
"""
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import test_validation as v  # noqa: E402  (the references live with the tests)

import loopdyn as ld  # noqa: E402


def _drift(model, r) -> float:
    """max |T + U - (T + U)(0)| [J] over the samples of a free motion."""
    E = sum(model.energy(r.q, r.u)[:2])
    return float(np.abs(E - E[0]).max())


def rows_pendulum():
    model, r, times = v.simulate_pendulum(100.0)
    for t in times:
        k = int(np.flatnonzero(np.isclose(r.t, t))[0])
        for i, axis in enumerate("xy"):
            yield f"A01 pendulum {axis}({t:g} s) [m]", v.PENDULUM[t][i], r.q[k, i]
    yield "A01 pendulum max |E - E0| [J]", 0.0, _drift(model, r)
    yield "A01 pendulum max |f(q)| [m^2]", 0.0, r.max_residual


def rows_four_bar(N, t_end, backend="auto"):
    model, r, times = v.simulate_four_bar(N, t_end, backend=backend)
    b0 = v.four_bar_b0(r)[1:]
    tag = f"A02 N={N}" + (" ref." if backend == "python" else "")
    for k, t in enumerate(times):
        for i, name in enumerate(("x", "y", "vx", "vy")):
            yield f"{tag} {name}({t:g} s)", v.FOUR_BAR[N][t][i], b0[k, i]
    r = v.simulate_four_bar(N, t_end, t_eval=False, backend=backend, model=model)[1]   # energy at every step
    yield f"{tag} max |E - E0| [J]", 0.0, _drift(model, r)
    yield f"{tag} max |f(q)| [m]", 0.0, r.max_residual


def rows_rrr3():
    model, kin, idr = _rrr3()
    for t, ref in v.RRR3.items():
        for i in range(3):
            yield f"3-RRR tau{i + 1}({t:g} s) [N m]", ref[i], idr.tau[int(round(t * 1000)), i]


def _rrr3():
    mech = ld.examples.rrr3()
    model = ld.compile(ld.derive(mech))
    kin = ld.inverse_kinematics(model, ld.Trajectory.from_spec(mech.trajectories["thesis"], mech.t),
                                np.linspace(0, 16, 16001))
    return model, kin, ld.inverse_dynamics(model, kin)


def rows_quick_return():
    mech = ld.examples.quick_return()
    model = ld.compile(ld.derive(mech))
    t = np.linspace(0, 16, 16001)
    tau = ld.inverse_dynamics(model, ld.inverse_kinematics(
        model, ld.Trajectory.from_spec(mech.trajectories["thesis"], mech.t), t)).tau[:, 0]
    yield "quick-return tau(0) [N m]", 0.0365, tau[0]
    w = t < 4
    yield "quick-return max tau [N m]", 0.9523, tau[w].max()
    yield "quick-return t(max) [s]", 2.295, t[w][tau[w].argmax()]
    yield "quick-return min tau [N m]", -1.0041, tau[w].min()
    yield "quick-return t(min) [s]", 2.655, t[w][tau[w].argmin()]


def sweep():
    """The A02 N = 2 four-bar over 10 s at each tolerance on both paths: the largest error at the
    tabulated times, the energy drift over every step, the evaluations (long double ones)."""
    model = ld.compile(ld.derive(ld.examples.n_four_bar(2)))
    print(f"\n{'A02 N = 2, 10 s':16s} {'rtol':>6s} {'status':>9s} {'max error':>10s} {'|E - E0| J':>11s} "
          f"{'nfev':>6s} {'long double':>11s}")
    ref = np.array([v.FOUR_BAR[2][t] for t in (1, 2, 5, 10)])
    for backend in ("auto", "python"):
        for k in range(6, 14):
            rtol = 10.0 ** -k
            r = v.simulate_four_bar(2, 10.0, backend=backend, model=model, rtol=rtol)[1]
            err = np.abs(v.four_bar_b0(r)[1:] - ref).max() if r.success else np.nan
            every = v.simulate_four_bar(2, 10.0, t_eval=False, backend=backend, model=model, rtol=rtol)[1]
            name = "compiled" if backend == "auto" else "reference path"
            print(f"{name:16s} {rtol:6.0e} {r.status:>9s} {err:10.1e} {_drift(model, every):11.1e} "
                  f"{every.nfev:6d} {every.nfev_extended:11d}")


def main():
    problems = [("A01 pendulum, 100 s", rows_pendulum), ("A02 N = 2, 10 s", lambda: rows_four_bar(2, 10.0)),
                ("A02 N = 2, 10 s, reference path", lambda: rows_four_bar(2, 10.0, "python")),
                ("A02 N = 40, 5 s", lambda: rows_four_bar(40, 5.0)), ("3-RRR, 16 s", rows_rrr3),
                ("quick-return, 16 s", rows_quick_return)]
    print(f"{'quantity':36s} {'reference':>16s} {'loopdyn':>20s} {'error':>10s}")
    walls = []
    for title, fn in problems:
        t0 = time.perf_counter()
        for name, ref, got in fn():
            print(f"{name:36s} {ref:16.9f} {got:20.12f} {abs(got - ref):10.2e}")
        walls.append((title, time.perf_counter() - t0))
    print("\nwall time (derive + compile + solve):")
    for title, wall in walls:
        print(f"  {title:34s} {wall:7.1f} s")
    if "--sweep" in sys.argv[1:]:
        sweep()


if __name__ == "__main__":
    main()

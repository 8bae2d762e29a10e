"""Cost of one right-hand side of the compiled direct dynamics under each input law, in one run:
constant inputs, a table (cubic spline), PD and computed torque on the 2RSS+PPaP.

    python benchmarks/control.py [--rounds 5]

Each law is simulated over 1 s from the same perturbed start with tight tolerances; the time is
that of the compiled calls alone (Python's set-up and output excluded), divided by the
evaluations, the least of the rounds, the laws taken in turn every round.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import loopdyn as ld
from loopdyn import control
from loopdyn.native import library


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args(argv)
    model = ld.compile(ld.derive(ld.examples.rss_ppap()))
    traj = ld.examples.rss_ppap_trajectory()
    ct = control.computed_torque(model, traj, 100.0, 20.0)
    tau = np.array([0.5, -0.5, 0.0])
    laws = {"constant": tau, "table": control.tabulated(model, np.linspace(0, 1, 101), np.tile(tau, (101, 1))),
            "pd": control.pd(model, traj, 100.0, 20.0), "computed torque": ct}
    start = dict(zip(ct.coordinates, ct.reference(0.0) + [0.02, -0.01, 0.005]))
    spent, call = [0.0], library.Library.simulate

    def timed(self, rhs, sim):                     # the compiled calls alone
        t0 = time.perf_counter()
        try:
            return call(self, rhs, sim)
        finally:
            spent[0] += time.perf_counter() - t0

    library.Library.simulate = timed
    best = {name: np.inf for name in laws}
    nfev = {}
    for _ in range(args.rounds):
        for name, law in laws.items():
            spent[0] = 0.0
            run = ld.simulate(model, (0, 1), start, tau=law, t_eval=[1.0], rtol=1e-13, atol=1e-14, backend="native")
            nfev[name] = run.nfev
            best[name] = min(best[name], spent[0] / run.nfev)
    library.Library.simulate = call
    print(f"{'input law':16s} {'nfev':>7s} {'µs/RHS':>8s} {'ratio':>6s}")
    for name in laws:
        print(f"{name:16s} {nfev[name]:7d} {1e6 * best[name]:8.2f} {best[name] / best['constant']:6.2f}")


if __name__ == "__main__":
    main()

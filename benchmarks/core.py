"""Core figures of a model: derive + compile time, operation counts, inverse dynamics per sample.

    python benchmarks/core.py [slider_crank|rss_ppap] [--samples 10000]

Prints one table; asserts nothing about time.
"""
import argparse
import time

import numpy as np

import loopdyn as ld


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("example", nargs="?", default="slider_crank")
    ap.add_argument("--samples", type=int, default=10_000)
    args = ap.parse_args()
    build = getattr(ld.examples, args.example)
    mech = build(rigid=True) if args.example == "slider_crank" else build()
    t0 = time.perf_counter()
    sym = ld.derive(mech)
    t1 = time.perf_counter()
    model = ld.compile(sym)
    t2 = time.perf_counter()
    rng = np.random.default_rng(0)
    N = args.samples
    traj = getattr(ld.examples, f"{args.example}_trajectory", None)
    if traj is not None:          # the example's own motion
        kin = ld.inverse_kinematics(model, traj(), np.linspace(0, 1, N))
        q, u, ud = kin.q, kin.u, kin.ud
        ind = ld.choose_independent(model, q[0])
    else:                         # a random walk of consistent samples on one branch
        q0 = ld.assemble(model)
        ind = ld.choose_independent(model, q0)
        q = np.empty((N, model.n))
        q_prev = q0
        for k in range(N):
            g = q_prev.copy()
            g[ind] += rng.normal(0, 0.01, len(ind))
            q[k] = q_prev = ld.assemble(model, g, fixed=ind)
        u = ld.velocities(model, q, rng.normal(0, 1, (N, len(ind))), ind)
        ud = ld.accelerations(model, q, u, rng.normal(0, 1, (N, len(ind))), ind)
    t = np.zeros(N)
    best = np.inf
    for _ in range(5):
        s = time.perf_counter()
        ld.inverse_dynamics(model, t, q, u, ud, independent=ind)
        best = min(best, time.perf_counter() - s)
    rows = [("derive [s]", t1 - t0), ("compile [s]", t2 - t1),
            ("count_ops(M, h, J, bias) before CSE", sym.count_ops()),
            ("ops of the generated dynamics after CSE", model.count_ops("dynamics")),
            (f"inverse dynamics, {N} samples [s]", best), ("  per sample [µs]", best / N * 1e6)]
    print(f"{model.name}: n = {model.n}, m = {model.m}, p = {model.n - model.m}")
    for name, value in rows:
        print(f"  {name:42s} {value:12.4g}")


if __name__ == "__main__":
    main()

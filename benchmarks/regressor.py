"""Evaluation speed of the identification regressor ``τ = Y π + τ₀`` (µs per sample).

    python benchmarks/regressor.py [rss_ppap] [--samples 10000]

Along the model's reference trajectory (the first one): the generated ``Y_full, τ₀_full, Q`` alone
and the projected ``Y`` (``(BᵀQ)⁻¹ Bᵀ`` per sample, with ``B`` from the numeric partition), the
best of five calls; beside them ``inverse_dynamics`` (eq. 19) on the same samples.
"""
import argparse
import time

import numpy as np

import loopdyn as ld
from loopdyn.studies.identify import Regressor
from loopdyn.studies.identify.worked import RSS_PARAMS


def best(fn, repeat=5):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("model", nargs="?", default="rss_ppap")
    ap.add_argument("--samples", type=int, default=10000)
    args = ap.parse_args()
    mech = ld.examples.CATALOGUE[args.model]()
    model = ld.compile(ld.derive(mech))
    names = RSS_PARAMS if args.model == "rss_ppap" else [p for p in model.parameter_names if p.startswith(("m", "c"))]
    t0 = time.perf_counter()
    R = Regressor(model, names)
    build = time.perf_counter() - t0
    spec = mech.trajectories[next(iter(mech.trajectories))]
    traj = ld.Trajectory.from_spec(spec)
    t = np.linspace(0, spec.duration, args.samples)
    kin = ld.inverse_kinematics(model, traj, t)
    N = len(t)
    full = best(lambda: R.full(kin.q, kin.u, kin.ud, kin.t))
    projected = best(lambda: R(kin.q, kin.u, kin.ud, kin.t))
    inverse = best(lambda: ld.inverse_dynamics(model, kin))
    print(f"{args.model}: {len(names)} parameters, {N} samples, regressor generated in {build:.2f} s "
          f"({R.ops} operations after CSE)")
    print(f"  Y_full, tau0_full (generated, NumPy)   {full / N * 1e6:7.2f} us/sample")
    print(f"  Y = (B^T Q)^-1 B^T Y_full, tau0        {projected / N * 1e6:7.2f} us/sample")
    print(f"  inverse_dynamics (eq. 19), for scale   {inverse / N * 1e6:7.2f} us/sample")


if __name__ == "__main__":
    main()

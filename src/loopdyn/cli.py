"""The ``loopdyn`` command.

Exit codes: 0 success, 2 bad input (a message, no traceback), 1 a failure of the run itself.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from . import examples as _examples
from .errors import LoopdynError, ModelError

EXAMPLES = {
    "rss_ppap": ("the paper's 2RSS+PPaP 3-dof parallel mechanism (§4)", _examples.rss_ppap),
    "slider_crank": ("the paper's slider-crank with an elastic connecting rod (§3)", _examples.slider_crank),
}


class _Clock:
    """Stage timings for the summary, with a progress line per stage on stderr."""

    def __init__(self, quiet=False):
        self.stages, self.quiet = [], quiet

    def say(self, msg: str) -> None:
        if not self.quiet:
            print(f"  … {msg}", file=sys.stderr, flush=True)

    def stage(self, name):
        clock = self

        class _Stage:
            def __enter__(self):
                clock.say(name)
                self.t0 = time.perf_counter()

            def __exit__(self, *exc):
                clock.stages.append((name, time.perf_counter() - self.t0))
        return _Stage()


def demo(args) -> int:
    """Derive, compile, mobility, inverse kinematics, inverse dynamics, forward round trip, plots."""
    from . import compile as compile_model, derive, inverse_dynamics, inverse_kinematics, mobility, simulate
    from .io import write_csv
    from .plot import close, plot_inputs, plot_path

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    clock = _Clock(args.quiet)
    with clock.stage("derive (constraints, kinematics, Kane's equations)"):
        sym = derive(_examples.rss_ppap(), progress=clock.say)
    with clock.stage("compile (CSE, NumPy code)"):
        model = compile_model(sym)
    with clock.stage("mobility"):
        mob = mobility(model)
    times = np.round(np.arange(0, 1001) * 1e-3, 12)
    with clock.stage("inverse kinematics, 1001 samples"):
        kin = inverse_kinematics(model, _examples.rss_ppap_trajectory(), times, progress=clock.say)
    with clock.stage("inverse dynamics (eq. 19)"):
        idr = inverse_dynamics(model, kin)
    with clock.stage("direct dynamics driven by τ(t) (eq. 20)"):
        sim = simulate(model, (0.0, 1.0), kin.q[0], kin.u[0], tau=idr.input_function(), t_eval=times,
                       progress=clock.say)
    if not sim.success:
        print(f"error: the forward round trip stopped: {sim.message}", file=sys.stderr)
        return 1
    with clock.stage("plots and CSV"):
        files = [write_csv(out / "inverse_dynamics.csv", model, idr)]
        for name, fig in (("fig5_path.png", plot_path(kin, title="Fig. 5: imposed end-effector path")),
                          ("fig6_tau1_tau2.png", plot_inputs(idr, ["tau1", "tau2"], "N m",
                                                             title="Fig. 6: revolute actuator torques")),
                          ("fig7_tau3.png", plot_inputs(idr, ["tau3"], "N", title="Fig. 7: prismatic actuator force"))):
            fig.savefig(out / name, dpi=120)
            close(fig)
            files.append(out / name)
    err = float(np.abs(sim.q[:, :3] - kin.q[:, :3]).max())
    print(f"loopdyn demo: {model.name} (paper §4)")
    print("  " + mob.summary().replace("\n", "\n  "))
    print("  actuator extremes over 0 <= t <= 1 s:")
    for name, unit, (lo, tlo, hi, thi) in zip(idr.input_names, model.input_units, idr.extremes().values()):
        print(f"    {name}: min {lo:+.6f} {unit} at t = {tlo:.3f} s, max {hi:+.6f} {unit} at t = {thi:.3f} s")
    print(f"  static inputs at t = 0: {np.array2string(idr.tau[0], precision=6)}")
    print(f"  forward round trip: max |P_sim - P_imposed| = {err:.2e} m, max |f(q)| = {sim.max_residual:.1e}, "
          f"{sim.nfev} evaluations")
    print("  stage times: " + ", ".join(f"{n.split(' (')[0]} {dt:.2f} s" for n, dt in clock.stages))
    print(f"  total {sum(dt for _, dt in clock.stages):.2f} s; outputs written to {out.resolve()}/")
    for f in files:
        print(f"    {f.name}")
    return 0


def list_examples(args) -> int:
    for name, (text, _) in EXAMPLES.items():
        print(f"{name:14s} {text}")
    return 0


def info(args) -> int:
    from . import compile as compile_model, derive, mobility
    if args.model not in EXAMPLES:
        raise ModelError(f"unknown example {args.model!r}; `loopdyn examples` lists them")
    sym = derive(EXAMPLES[args.model][1]())
    model = compile_model(sym)
    print(f"{sym.name}: {sym.n} coordinates, {len(sym.inputs)} inputs")
    for name, role, unit in zip(sym.coordinate_names, sym.roles, sym.units):
        print(f"  {name:10s} {role:13s} [{unit}]")
    print("selected constraints: " + ", ".join(sym.constraints.selected))
    print(mobility(model).summary())
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="loopdyn", description="Dynamics of parallel robots and closed-loop "
                                "mechanisms: redundant coordinates, loop closures and Kane's method.")
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="run the 2RSS+PPaP end to end and write its figures",
                       epilog="example: loopdyn demo --out loopdyn-demo",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    d.add_argument("--out", default="loopdyn-demo", help="folder for the outputs (default: %(default)s)")
    d.add_argument("--quiet", action="store_true", help="no progress lines")
    d.set_defaults(func=demo)
    e = sub.add_parser("examples", help="list the built-in examples", epilog="example: loopdyn examples")
    e.set_defaults(func=list_examples)
    i = sub.add_parser("info", help="coordinates, constraints and mobility of a model",
                       epilog="example: loopdyn info rss_ppap")
    i.add_argument("model", help="a built-in example name")
    i.set_defaults(func=info)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ModelError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except LoopdynError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

"""The ``loopdyn`` command.

Every subcommand that takes a MODEL accepts a model file (``.yaml``), an MJCF (``.xml``) or URDF
(``.urdf``) file (read by Pinocchio's parsers) or the name of a built-in example (``loopdyn examples``).  Exit codes: 0 success, 2 bad input (a message,
no traceback, nothing written), 1 a failure of the run itself (assembly, singularity).
Arguments and output paths are checked before any work; a run asks at most
``MAX_SAMPLES`` output samples (duration / dt).  This module only parses and prints.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import __version__
from .errors import LoopdynError, ModelError, UnderactuatedError

_BAD_INPUT = 2
_RUN_FAILED = 1
MAX_NFEV = 200_000          # simulate's budget of evaluations: an exploding run gives up in about a minute
MAX_SAMPLES = 1_000_000     # output samples of one run: ~0.3 GB of q, u, u̇ for n = 11, a CSV of ~0.5 GB
MODEL_FORMAT = Path(__file__).resolve().parent / "model-format.md"    # installed with the package


class BadInput(ModelError):
    """A command-line argument that cannot be used."""


class _Console:
    """Progress lines on stderr (unless quiet) and stage timings for the summary."""

    def __init__(self, quiet=False):
        self.stages, self.quiet = [], quiet

    def say(self, msg: str) -> None:
        if not self.quiet:
            print(f"  … {msg}", file=sys.stderr, flush=True)

    def run(self, name, fn, *args, **kw):
        self.say(name)
        t0 = time.perf_counter()
        out = fn(*args, **kw)
        self.stages.append((name, time.perf_counter() - t0))
        return out

    def timings(self) -> str:
        return ", ".join(f"{n} {dt:.2f} s" for n, dt in self.stages)


# -- inputs --------------------------------------------------------------------------------

def _mechanism(spec: str, fix_base: bool = False):
    """A model file, an MJCF (``.xml``) or URDF (``.urdf``) file read by Pinocchio's parsers (a free
    root joint held at its placement with ``fix_base``), or a built-in example."""
    from . import examples
    from .io import load
    path = Path(spec)
    if path.suffix.lower() == ".xml":
        from .io import load_mjcf
        return load_mjcf(path, fix_base=fix_base)
    if path.suffix.lower() == ".urdf":
        from .io import load_urdf
        return load_urdf(path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        try:
            return load(path)
        except UnicodeDecodeError as exc:          # a binary file, where the loader lets it through
            raise BadInput(f"{path}: not a text (UTF-8) model file: {exc.reason} at byte {exc.start}") from None
    if spec in examples.CATALOGUE:
        return load(examples.path(spec))
    raise BadInput(f"{spec!r} is neither a model file nor a built-in example (`loopdyn examples` lists them)")


def _numeric(console, mech):
    """The numeric model of ``mech``, from the disk cache when it holds it (a stage either way)."""
    from .cache import cached_model
    model, hit = console.run("derive + compile", cached_model, mech, progress=console.say)
    if hit:
        console.stages[-1] = ("model from the cache", console.stages[-1][1])
    return model


def _model(args, console):
    mech = _mechanism(args.model, getattr(args, "fix_base", False))
    return mech, _numeric(console, mech)


def _names(text, allowed, what):
    names = [n.strip() for n in text.split(",") if n.strip()] if text else []
    bad = [n for n in names if n not in allowed]
    if bad:
        raise BadInput(f"{what}: {', '.join(bad)} not known (known: {', '.join(allowed)})")
    return names


def _assignments(items, mech, names_ok, what, symbols="tqu"):
    """``["q2=0.3", ...]`` -> {name: SymPy expression}, parsed by the whitelist.

    The expressions may hold the parameters (replaced by their values) and, as ``symbols``
    says, ``t``, the coordinates ``q`` and the speeds ``u_*``; infinities are refused.
    """
    import sympy as sp
    from .io import parse
    coords = mech.coordinates
    table = {**{p.name: p.symbol for p in mech.parameters},
             **({"t": mech.t} if "t" in symbols else {}),
             **({c.name: c.symbol for c in coords} if "q" in symbols else {}),
             **({f"u_{c.name}": mech.speed_symbol(c.name) for c in coords} if "u" in symbols else {})}
    values = {p.symbol: sp.Float(p.value) for p in mech.parameters}
    out = {}
    for item in items or []:
        if "=" not in item:
            raise BadInput(f"{what}: expected NAME=VALUE, got {item!r}")
        name, text = (s.strip() for s in item.split("=", 1))
        if name not in names_ok:
            why = " (eliminated by a trivial constraint: give the coordinate it equals, see `loopdyn info`)" \
                if name in mech.coordinate_names() else ""
            raise BadInput(f"{what}: {name!r} is not one of {', '.join(names_ok)}{why}")
        expr = sp.sympify(parse(text, table)).xreplace(values)
        if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
            raise BadInput(f"{what} {item}: the expression is not finite")
        out[name] = expr
    return out


def _numbers(items, mech, names_ok, what) -> dict:
    """``["q2=0.3", ...]`` -> {name: float}: numbers, or expressions of the parameters."""
    out = {}
    for name, expr in _assignments(items, mech, names_ok, what, symbols="").items():
        value = complex(expr)
        if value.imag or not np.isfinite(value.real):
            raise BadInput(f"{what} {name}={expr}: give a finite real number")
        out[name] = value.real
    return out


def _duration(value, default: float) -> float:
    """``--duration`` [s] when given (0 and negative refused, not taken as missing), else ``default``."""
    if value is None:
        return default
    if not (np.isfinite(value) and value > 0):
        raise BadInput(f"--duration {value:g}: give a positive number of seconds")
    return float(value)


def _times(duration, dt):
    """Sample times 0, dt, … duration [s], refused past ``MAX_SAMPLES`` before allocating."""
    if not (np.isfinite(dt) and dt > 0):
        raise BadInput(f"--dt {dt:g}: give a positive number of seconds")
    count = duration / dt + 1
    if not count <= MAX_SAMPLES:
        raise BadInput(f"--dt {dt:g} over {duration:g} s asks {count:.3g} samples; the limit is "
                       f"{MAX_SAMPLES:,} (give a larger --dt or a shorter --duration)")
    n = int(np.floor(duration / dt + 1e-9))          # never past the duration (0.6 s steps over 1 s: 0, 0.6)
    return np.round(np.arange(n + 1) * dt, 12)


def _writable(path, what: str, suffixes=None) -> Path:
    """``path`` once it can be written: its suffix one of ``suffixes``, its folder existing and
    writable (tried with a temporary file, which also catches read-only file systems)."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise BadInput(f"{what} {path}: give a {' or '.join(suffixes)} name")
    if path.is_dir():
        raise BadInput(f"{what} {path}: is a folder, give a file name")
    return _folder_writable(path.parent, what, path)


def _folder_writable(folder: Path, what: str, path) -> Path:
    if not folder.is_dir():
        raise BadInput(f"{what} {path}: no folder {folder}")
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise BadInput(f"{what} {path}: cannot write in {folder} ({exc.strerror})") from None
    return Path(path)


def _trajectory(args, mech):
    from .trajectory import Trajectory
    coords = mech.coordinate_names()
    if getattr(args, "motion_from", None):
        return _motion_from(args, mech)
    motion = _assignments(args.motion, mech, coords, "--motion", symbols="t")
    if motion:
        return Trajectory.from_expressions(motion, mech.t, _duration(args.duration, 1.0))
    if not mech.trajectories:
        raise BadInput(f"model {mech.name!r} has no trajectories: give --motion NAME=EXPR")
    name = args.trajectory or next(iter(mech.trajectories))
    if name not in mech.trajectories:
        raise BadInput(f"no trajectory {name!r} in {mech.name!r} (trajectories: {', '.join(mech.trajectories)})")
    spec = mech.trajectories[name]
    traj = Trajectory.from_spec(spec, mech.t)
    return traj if args.duration is None else dataclasses.replace(traj, duration=_duration(args.duration, spec.duration))


def _motion_from(args, mech):
    """``--motion-from data.csv``: the CSV's columns named after coordinates, through a cubic spline."""
    from .trajectory import Trajectory
    if args.motion or args.trajectory:
        raise BadInput("--motion-from: give it instead of --motion and --trajectory, not with them")
    try:
        with open(args.motion_from, newline="", encoding="utf-8") as handle:
            header = [h.strip() for h in next(csv.reader(handle), [])]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise BadInput(f"--motion-from {args.motion_from}: cannot read it as CSV ({exc})") from None
    names = [h for h in header if h in mech.coordinate_names()]
    if not names:
        raise BadInput(f"--motion-from {args.motion_from}: no column is a coordinate of {mech.name!r} "
                       f"(coordinates: {', '.join(mech.coordinate_names())})")
    traj = Trajectory.from_csv(args.motion_from, names)
    return traj if args.duration is None else dataclasses.replace(traj, duration=_duration(args.duration, traj.duration))


def _outputs(args, default):
    """The CSV (and NPZ) paths, checked before the work."""
    out = _writable(args.out or default, "--out", (".csv",))
    if args.npz:
        _writable(args.npz, "--npz", (".npz",))
    return out


def _write(model, result, out, npz):
    from .io import write_csv, write_npz
    files = [write_csv(out, model, result)]
    if npz:
        files.append(write_npz(npz, model, result))
    return files


# -- commands ------------------------------------------------------------------------------

def cmd_examples(args) -> int:
    from . import examples
    from .io import load
    for name in examples.CATALOGUE:
        mech = load(examples.path(name))
        print(f"{name:20s} {mech.description}")
    return 0


def cmd_info(args) -> int:
    from .solve import mobility
    console = _Console(args.quiet)
    mech, model = _model(args, console)
    sym = model.symbolic
    rep = sym.constraints
    print(f"{mech.name}: {mech.description}")
    print(f"coordinates ({sym.n}):")
    for name, role, unit in zip(sym.coordinate_names, sym.roles, sym.units):
        print(f"  {name:10s} {role:13s} {unit}")
    print(f"inputs: {', '.join(f'{n} [{u}]' for n, u in zip(sym.input_names, sym.input_units)) or 'none'}")
    print(f"constraints selected ({len(rep.selected)}): {', '.join(rep.selected) or 'none'}")
    for name, repl, row in rep.eliminated:
        print(f"trivial constraint {row}: {name} = {repl} (eliminated)")
    print(f"redundant constraints found: {', '.join(rep.redundant) or 'none'}")
    print(mobility(model).summary())
    if mech.trajectories or mech.simulations:
        print(f"trajectories: {', '.join(mech.trajectories) or 'none'}; "
              f"simulations: {', '.join(mech.simulations) or 'none'}")
    return 0


def cmd_convert(args) -> int:
    """A model (MJCF, URDF or YAML) written as a loopdyn model file, or as MJCF for MuJoCo's viewer
    when the output ends in .xml; nothing is derived."""
    from .io import save, save_mjcf
    mech = _mechanism(args.model, args.fix_base)
    (save_mjcf if Path(args.output).suffix.lower() == ".xml" else save)(mech, args.output)
    print(f"{args.output}: {mech.name}, {len(mech.coordinates)} coordinates, {len(mech.loops)} loops")
    return 0


def cmd_equations(args) -> int:
    import sympy as sp
    console = _Console(args.quiet)
    mech, model = _model(args, console)
    sym = model.symbolic
    what = _names(args.only, ["f", "J", "w", "bias", "M", "h", "Q", "B"], "--only") or ["f", "J", "M", "h", "Q", "B"]
    ind = _independent_for_B(args, model) if "B" in what else None
    show = (lambda e: sp.pretty(e, use_unicode=True, wrap_line=False)) if args.pretty else sp.sstr
    mats = {key: sym.B(ind, progress=console.say) if key == "B" else getattr(sym, key) for key in what}
    if args.latex or args.standalone:
        print(_latex_equations(sym, mats, ind, args.standalone))
        return 0
    print(f"coordinates q = ({', '.join(sym.coordinate_names)}), speeds u = q̇ unless redefined")
    for key, mat in mats.items():
        label = f"B (independent {', '.join(ind)}), eq. (12)" if key == "B" else key
        print(f"\n{label} {tuple(mat.shape)}:")
        for i in range(mat.shape[0]):
            print("  [" + ", ".join(show(e) for e in mat.row(i)) + "]")
    return 0


LATEX_LABELS = {"f": "f(q)", "J": "J", "w": "w", "bias": r"\dot{J} u + \dot{w}", "M": "M", "h": "h", "Q": "Q", "B": "B"}


def _latex_equations(sym, mats, ind, standalone) -> str:
    """The matrices as LaTeX display equations (names upright, sin² + cos² folded), or, with
    ``standalone``, a whole document that compiles."""
    from .derive.latex import document, equations, latex
    blocks = [(LATEX_LABELS[key], latex(mat)) for key, mat in mats.items()]
    body = equations(blocks, fit=standalone)
    if not standalone:
        return body
    speeds = ", ".join(latex(u) for u in sym.speeds)
    intro = (rf"Coordinates $q = ({', '.join(latex(q) for q in sym.coordinates)})$, speeds $u = ({speeds})$"
             + (rf"; $B$ for the independent speeds of ${', '.join(latex(sym.coordinates[i]) for i in sym.index(ind))}$"
                if ind else "") + ".\n")
    return document(intro + body, title=f"{sym.name}: equations of motion")


def _independent_for_B(args, model) -> list:
    """The independent speeds for the symbolic B: given, or the default at the reference assembly;
    a choice whose Ĵ is singular there is refused before the symbolic solve."""
    from .solve import assemble
    from .solve.partition import default_independent, partition
    q = assemble(model) if model.m_h else model.guess
    if not args.independent:
        return [model.coordinate_names[i] for i in default_independent(model, q)]
    ind = _names(args.independent, model.coordinate_names, "--independent")
    partition(model, q, ind)          # SingularConfigurationError (exit 1) when Ĵ is singular there
    return ind


def _prescribed_motion(args, mech):
    """Trajectory and sample times, checked before any work."""
    traj = _trajectory(args, mech)
    return traj, _times(traj.duration, args.dt)


def _footer(console, files) -> int:
    print(f"  stages: {console.timings()}")
    print("  wrote " + ", ".join(str(f) for f in files))
    return 0


def _singular_keyword(args) -> dict:
    # passed only when asked, so the solvers' defaults (refusal at singular samples) stay theirs
    return {"allow_singular": True} if getattr(args, "allow_singular", False) else {}


def _print_singular(t, *flags) -> None:
    """The samples flagged singular (``result.singular``, with --allow-singular), if any."""
    flags = np.logical_or.reduce([np.broadcast_to(f, np.shape(t)) for f in flags])
    if flags.any():
        first = int(np.flatnonzero(flags)[0])
        print(f"  {int(flags.sum())} sample(s) at or across a singular configuration, the first at "
              f"t = {t[first]:.6g} s (--allow-singular: their values are not to be trusted)")


def cmd_ik(args) -> int:
    from .solve import inverse_kinematics
    console = _Console(args.quiet)
    mech = _mechanism(args.model)
    out = _outputs(args, f"{mech.name}_ik.csv")
    traj, times = _prescribed_motion(args, mech)
    model = _numeric(console, mech)
    kin = console.run(f"inverse kinematics, {len(times)} samples", inverse_kinematics, model, traj, times,
                      progress=console.say, **_singular_keyword(args))
    files = _write(model, kin, out, args.npz)
    print(f"inverse kinematics of {mech.name}: {len(kin.t)} samples over {traj.duration:g} s, prescribed "
          f"{', '.join(traj.names)}; max |f(q)| = {kin.residual.max():.1e}")
    _print_singular(kin.t, getattr(kin, "singular", False))
    return _footer(console, files)


def cmd_inverse_dynamics(args) -> int:
    from .plot import FIGURE_SUFFIXES, close, plot_inputs
    from .solve import inverse_dynamics, inverse_kinematics
    console = _Console(args.quiet)
    mech = _mechanism(args.model)
    out = _outputs(args, f"{mech.name}_inverse_dynamics.csv")
    if args.plot:
        _writable(args.plot, "--plot", FIGURE_SUFFIXES)
    model = _numeric(console, mech)
    if model.k < model.n - model.m:
        raise UnderactuatedError(model.n - model.m, model.k, f" in {mech.name!r}")
    traj, times = _prescribed_motion(args, mech)
    ind = _names(args.independent, model.coordinate_names, "--independent") or None
    singular = _singular_keyword(args)
    kin = console.run(f"inverse kinematics, {len(times)} samples", inverse_kinematics, model, traj, times,
                      progress=console.say, **singular)
    idr = console.run("inverse dynamics (eq. 19)" + (" and reactions" if args.reactions else ""), inverse_dynamics,
                      model, kin, independent=ind, **singular, **({"reactions": True} if args.reactions else {}))
    files = _write(model, idr, out, args.npz)
    if args.plot:
        close(plot_inputs(idr, title=f"{mech.name}: inputs", path=args.plot))
        files.append(args.plot)
    print(f"inverse dynamics of {mech.name}: {len(kin.t)} samples over {traj.duration:g} s, "
          f"independent speeds {', '.join(idr.independent)}")
    for name, unit, (lo, tlo, hi, thi) in zip(idr.input_names, model.input_units, idr.extremes().values()):
        print(f"  {name}: min {lo:+.6g} {unit} at {tlo:.3f} s, max {hi:+.6g} {unit} at {thi:.3f} s")
    if args.reactions:
        _print_reactions(idr.reactions)
    _print_singular(idr.t, getattr(kin, "singular", False), getattr(idr, "singular", False))
    return _footer(console, files)


def _print_reactions(reac) -> None:
    """The largest force [N] and moment [N m] transmitted at each loop closure."""
    for loop in reac.force:
        F, T = (np.linalg.norm(np.nan_to_num(v), axis=-1) for v in (reac.force[loop], reac.moment[loop]))
        print(f"  loop {loop}: max |F| {F.max():.6g} N at {reac.t[F.argmax()]:.3f} s, "
              f"max |M| {T.max():.6g} N m at {reac.t[T.argmax()]:.3f} s (columns F_{loop}_*, M_{loop}_*)")


def _at(args, mech):
    """``--at x=0.1,y=0.3`` -> {end-effector coordinate: value}, checked."""
    names = [c.name for c in mech.coordinates if c.role == "end_effector"]
    items = [i for i in (args.at or "").split(",") if i.strip()]
    bad = [i.split("=", 1)[0].strip() for i in items if "=" in i and i.split("=", 1)[0].strip() not in names]
    if bad:
        raise BadInput(f"--at: {', '.join(bad)} not an end-effector coordinate of {mech.name!r} "
                       f"(end-effector coordinates: {', '.join(names)})")
    return _numbers(items, mech, names, "--at")


def _configuration(model, at):
    """The reference assembly, or the assembly with the ``at`` coordinates held at their values."""
    from .solve import assemble
    q = assemble(model)
    if not at:
        return q
    names = list(model.coordinate_names)
    for name, value in at.items():
        if name not in names:
            raise BadInput(f"--at: {name!r} is eliminated by a trivial constraint (see `loopdyn info`)")
        q[names.index(name)] = value
    return assemble(model, q, fixed=list(at))


def _matrix(label, A, rows, cols) -> None:
    print(f"{label} (rows {', '.join(rows)}; columns {', '.join(cols)}):")
    for name, row in zip(rows, np.atleast_2d(A)):
        print(f"  {name:10s} " + " ".join(f"{v:+.9g}" for v in row))


def cmd_jacobians(args) -> int:
    from .solve import dexterity, jacobians, singularity
    console = _Console(args.quiet)
    mech = _mechanism(args.model)
    at = _at(args, mech)
    model = _numeric(console, mech)
    q = console.run("assembly", _configuration, model, at)
    jac = console.run("Jacobians", jacobians, model, q)
    rep, dex = singularity(model, q), dexterity(model, q)
    where = ", ".join(f"{n}={v:.9g}" for n, v in at.items()) or "the reference assembly"
    print(f"Jacobians of {mech.name} at {where}:")
    print("  q: " + ", ".join(f"{n}={v + 0.0:.9g}" for n, v in zip(model.coordinate_names, q)))
    _matrix("J_inv (ż = J_inv ẋ)", jac.J_inv, jac.actuators, jac.end_effector)
    _matrix("J_fwd (ẋ = J_fwd ż)", jac.J_fwd, jac.end_effector, jac.actuators)
    for flag, what in ((jac.type1, "type I: J_inv"), (jac.type2, "type II: J_fwd")):
        if np.any(flag):
            print(f"  at or next to a {what} is not to be trusted")
    print(f"closeness (0 = singular; L = {rep.length:.6g} m): type I {float(rep.type1):.6g}, "
          f"type II {float(rep.type2):.6g}, constraint {float(rep.constraint):.6g}; closest: {rep.kind}")
    print(f"κ (homogenised J_inv) {float(dex.kappa):.6g}, 1/κ {float(dex.lci):.6g}, "
          f"manipulability {float(dex.manipulability):.6g}")
    print(f"  stages: {console.timings()}")
    return 0


def cmd_singularities(args) -> int:
    from .plot import FIGURE_SUFFIXES, close, plot_closeness
    from .solve import inverse_kinematics, singularities
    from .solve.kinetostatics import roles
    console = _Console(args.quiet)
    mech = _mechanism(args.model)
    figure = _writable(args.plot, "--plot", FIGURE_SUFFIXES) if args.plot else None
    traj, times = _prescribed_motion(args, mech)
    model = _numeric(console, mech)
    roles(model)            # a mechanism without the two-Jacobian form is refused before the motion
    kin = console.run(f"inverse kinematics, {len(times)} samples", inverse_kinematics, model, traj, times,
                      progress=console.say, allow_singular=True)
    sing = console.run("singularities", singularities, model, kin)
    files = []
    if figure is not None:
        close(plot_closeness(sing, path=figure, title=f"{mech.name}: singularity closeness"))
        files.append(figure)
    print(f"singularities of {mech.name} along {len(kin.t)} samples over {traj.duration:g} s "
          f"(closeness 0 = singular, L = {sing.report.length:.6g} m):")
    for a in (sing.type1, sing.type2, sing.constraint):
        cross = "; ".join(f"{t0:.6g}-{t1:.6g} s" for t0, t1 in a.crossings) or "none"
        print(f"  {a.kind:10s} closest {a.closest:.6g} at t = {a.t:.6g} s; crossings: {cross}")
    print(f"  stages: {console.timings()}")
    if files:
        print("  wrote " + ", ".join(str(f) for f in files))
    return 0


def cmd_simulate(args) -> int:
    from .errors import InconsistentStateError
    from .inputs import input_function
    from .solve import simulate
    console = _Console(args.quiet)
    mech = _mechanism(args.model)
    spec = None
    if args.simulation or (mech.simulations and not (args.initial or args.speed or args.input or args.inputs_from)):
        name = args.simulation or next(iter(mech.simulations))
        if name not in mech.simulations:
            raise BadInput(f"no simulation {name!r} in {mech.name!r} "
                           f"(simulations: {', '.join(mech.simulations) or 'none'})")
        spec = mech.simulations[name]
    _inputs_options(args, spec)
    out = _outputs(args, f"{mech.name}_simulation.csv")
    model = _numeric(console, mech)
    coords = model.coordinate_names
    initial = {**(spec.initial if spec else {}), **_numbers(args.initial, mech, coords, "--initial")}
    speeds = {**(spec.speeds if spec else {}), **_numbers(args.speed, mech, coords, "--speed")}
    inputs = {**(spec.inputs if spec else {}), **_assignments(args.input, mech, model.input_names, "--input")}
    tau = _inputs_from(args, model) if args.inputs_from else input_function(model, inputs)
    duration = _duration(args.duration, tau.span[1] if args.inputs_from else spec.duration if spec else 1.0)
    times = _times(duration, args.dt)
    try:
        res = console.run(f"direct dynamics over {duration:g} s", simulate, model, (0.0, duration),
                          initial or None, speeds or None, tau=tau, t_eval=times, progress=console.say,
                          max_nfev=args.max_nfev, **({"project": True} if args.project else {}))
    except InconsistentStateError as exc:
        raise BadInput(f"{exc} (on the command line: --project)") from None
    files = _write(model, res, out, args.npz)
    T, U, P = model.energy(res.q, res.u, res.t)
    print(f"simulation of {mech.name}: {res.status} ({res.message}); {len(res.t)} samples to t = "
          f"{res.t[-1]:.6g} s, {res.nfev} evaluations, max |f(q)| = {res.max_residual:.1e}")
    print("  initial state: " + ", ".join(f"{n}={v + 0.0:.9g}" for n, v in zip(coords, res.q[0])) + "; "
          + ", ".join(f"u_{n}={v + 0.0:.9g}" for n, v in zip(coords, res.u[0])))
    start = getattr(res, "initial", None)
    if start is not None and start.projected:
        print(f"  projected onto the constraints (--project): max |Δq| = {np.abs(start.dq).max():.3g}, "
              f"max |Δu| = {np.abs(start.du).max():.3g}")
    if res.nfev_extended:
        print(f"  {res.nfev_extended} evaluations near singular positions repeated in long double")
    print(f"  energy T + U: {T[0] + U[0]:.9g} J -> {T[-1] + U[-1]:.9g} J; partitions: "
          + "; ".join(f"t={t:.3g} s: {', '.join(n)}" for t, n in res.partitions[:5])
          + (f" … ({len(res.partitions)} in all)" if len(res.partitions) > 5 else ""))
    _footer(console, files)
    return 0 if res.status == "finished" else _RUN_FAILED


def _inputs_options(args, spec) -> None:
    """Refuse the --inputs-from options that would be ignored or would ignore something."""
    if not args.inputs_from and (args.inputs_kind or args.inputs_hold):
        raise BadInput(f"{'--inputs-kind' if args.inputs_kind else '--inputs-hold'} applies to --inputs-from only")
    if args.inputs_from and spec is not None and spec.inputs:
        raise BadInput(f"--inputs-from: the simulation's inputs ({', '.join(spec.inputs)}) would be replaced; "
                       f"give --inputs-from without --simulation, or not at all")


def _inputs_from(args, model):
    """``--inputs-from tau.csv``: the inputs interpolated through a table (t and every input)."""
    from .control import inputs_from_csv
    if args.input:
        raise BadInput("--inputs-from: give it instead of --input, not with it")
    return inputs_from_csv(model, args.inputs_from, kind=args.inputs_kind or "cubic_spline", hold=args.inputs_hold)


def cmd_plot(args) -> int:
    from .plot import FIGURE_SUFFIXES, close, plot_csv
    out = _writable(args.out, "--out", FIGURE_SUFFIXES)
    if args.x or args.y or args.z:
        return _plot_sweep(args, out)
    fig = plot_csv(args.results, args.inputs, args.coordinates, args.path, args.title or "")
    fig.savefig(out, dpi=120)
    lines = sum(len(ax.lines) for ax in fig.axes)
    close(fig)
    print(f"plot: {lines} line(s) from {args.results} -> {out}")
    return 0


def _plot_sweep(args, out) -> int:
    """``loopdyn plot sweep.csv --x P [--y Q] --z METRIC``: a line or a heatmap of a sweep."""
    from .io import read_table
    from .plot import PlotError, close, plot_sweep
    if not (args.x and args.z):
        raise BadInput("a sweep's plot needs --x PARAMETER and --z METRIC (and --y PARAMETER for a heatmap)")
    path = Path(args.results)
    if not path.is_file():
        raise BadInput(f"{path}: no such file")
    try:
        table = read_table(path)
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise PlotError(f"{path}: not a sweep CSV ({exc})") from None
    if "status" not in table.columns:
        raise PlotError(f"{path}: not a sweep CSV (no status column; write one with `loopdyn sweep`)")
    close(plot_sweep(table, args.x, args.z, args.y, path=out, title=args.title or ""))
    shown = int((table["status"] == "ok").sum())
    kind = "heatmap" if args.y else "line"
    print(f"plot: {kind} of {args.z} over {args.x}{' and ' + args.y if args.y else ''}, {shown} of {len(table)} "
          f"designs ok -> {out}")
    return 0


def cmd_animate(args) -> int:
    from .plot import animate, check_animation, configurations, read_results
    console = _Console(args.quiet)
    if not (args.out or args.html):
        raise BadInput("give --out (a .gif or .mp4) or --html (an interactive page), or both")
    every = 1 if args.every is None else args.every          # checked here; None passed on: real time
    out = _writable(check_animation(args.out, args.fps, every), "--out") if args.out else None
    page = _writable(_html_path(args.html), "--html") if args.html else None
    read_results(args.results)
    mech, model = _model(args, console)
    t, q = configurations(model, args.results)
    if page is not None:
        _animate_html(console, model, t, q, page, every)
    if out is not None:
        frames = console.run("animation", animate, model, t, q, out, fps=args.fps, every=args.every,
                             progress=console.say)
        print(f"animate: {frames} frames of {mech.name} ({len(model.segments)} segments) at {args.fps} "
              f"frames/s over {t[-1] - t[0]:g} s -> {out} ({_size(out)})")
    print(f"  stages: {console.timings()}")
    return 0


def _html_path(text) -> Path:
    from .interactive import check_html
    return check_html(text)


def _animate_html(console, model, t, q, page, every) -> None:
    from .interactive import write_html
    frames = console.run("interactive page", write_html, model, t, q, page, every=every)
    print(f"animate: {frames} frames of {model.name} ({len(model.segments)} segments) -> {page} "
          f"({_size(page)}; open it in a browser)")


def _size(path) -> str:
    return f"{Path(path).stat().st_size / 1e6:.1f} MB"


def _design_axes(items, mech) -> dict:
    """``["L1=0.15:0.25:11", "m_B=0.4,0.5,0.6"]`` -> {parameter: (a, b, n) | [values]}, checked."""
    known = [p.name for p in mech.parameters]
    axes = {}
    for item in items or []:
        name, sep, text = (s.strip() for s in item.partition("="))
        if not sep or name not in known:
            raise BadInput(f"--param {item!r}: expected NAME=A:B:N or NAME=V1,V2,… with NAME a parameter of "
                           f"{mech.name!r} ({', '.join(known)})")
        if name in axes:
            raise BadInput(f"--param {name}: given twice")
        try:
            if ":" in text:
                a, b, n = text.split(":")
                axes[name] = (float(a), float(b), int(n))
                ok = axes[name][2] >= 1
            else:
                axes[name] = [float(v) for v in text.split(",")]
                ok = bool(axes[name])
        except ValueError:
            ok = False
        if not ok or not np.all(np.isfinite(np.asarray(axes[name][:2] if ":" in text else axes[name], dtype=float))):
            raise BadInput(f"--param {item!r}: A:B:N is N >= 1 values from A to B, V1,V2,… the values (finite numbers)")
    if not axes:
        raise BadInput("give at least one --param NAME=A:B:N or NAME=V1,V2,…")
    return axes


def _sweep_task(args, mech):
    """``--task inverse-dynamics[:TRAJECTORY] | workspace | simulate`` -> (task, description)."""
    from .studies import task
    kind, _, arg = args.task.partition(":")
    if kind == "inverse-dynamics":
        if not mech.trajectories:
            raise BadInput(f"--task inverse-dynamics: model {mech.name!r} has no trajectories")
        name = arg or next(iter(mech.trajectories))
        if name not in mech.trajectories:
            raise BadInput(f"--task inverse-dynamics:{name}: no trajectory {name!r} in {mech.name!r} "
                           f"(trajectories: {', '.join(mech.trajectories)})")
        if args.samples < 2:
            raise BadInput(f"--samples {args.samples}: give at least 2")
        return task("inverse_dynamics", trajectory=name, samples=args.samples), \
            f"inverse dynamics along {name!r}, {args.samples} samples"
    if kind == "workspace" and not arg:
        axes = _grid_axes(args.grid, mech.coordinate_names())
        return task("workspace", axes=axes), f"workspace over {', '.join(axes)}"
    if kind == "simulate" and not arg:
        return task("simulate", duration=_duration(args.duration, 1.0)), "direct dynamics from rest"
    raise BadInput(f"--task {args.task!r}: give inverse-dynamics[:TRAJECTORY], workspace (with --grid) or simulate")


def cmd_sweep(args) -> int:
    from .io import write_table
    from .studies import grid, sweep
    console = _Console(args.quiet)
    mech = _mechanism(args.model)
    designs = grid(_design_axes(args.param, mech))
    if len(designs) > MAX_SAMPLES:
        raise BadInput(f"{len(designs):,} designs: the limit is {MAX_SAMPLES:,}")
    job, what = _sweep_task(args, mech)
    out = _writable(args.out or f"{mech.name}_sweep.csv", "--out", (".csv",))
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers {args.workers}: give at least 1")
    if args.chunk is not None and args.chunk < 1:
        raise BadInput(f"--chunk {args.chunk}: give at least 1")
    model = _numeric(console, mech)
    client, where = None, "in this process"
    try:
        if args.workers is not None or args.scheduler:
            from .studies.cluster import connect
            client, where = console.run("Dask cluster", connect, args.scheduler, args.workers)
        table = console.run(f"sweep of {len(designs)} designs", sweep, model, designs, job, client=client,
                            chunk=args.chunk, progress=console.say)
    finally:
        if client is not None:
            from .studies.cluster import disconnect
            disconnect(client)
    write_table(out, table)
    counts = table["status"].value_counts()
    failed = ", ".join(f"{k} {v}" for k, v in counts.items() if k != "ok")
    print(f"sweep of {mech.name}: {len(table)} designs over {', '.join(designs.columns)}, {what}, {where}")
    print(f"  {int(counts.get('ok', 0))} ok" + (f", failed: {failed}" if failed else ""))
    return _footer(console, [out])


def _demo_folder(out: Path) -> Path:
    """The demo's output folder: an existing folder, or one to create under a writable folder."""
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out {out}: exists and is not a folder")
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not existing.is_dir():
        raise BadInput(f"--out {out}: {existing} is not a folder")
    return _folder_writable(existing, "--out", out)


def _grid_axes(items, names_ok):
    """``["x=-0.3:0.3:201", ...]`` -> {name: (lo, hi, count)}, checked."""
    axes = {}
    for item in items or []:
        name, _, text = item.partition("=")
        name = name.strip()
        parts = text.split(":")
        if name not in names_ok or len(parts) != 3:
            raise BadInput(f"--grid {item!r}: expected COORD=LO:HI:COUNT with COORD one of {', '.join(names_ok)}")
        try:
            lo, hi, count = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise BadInput(f"--grid {item!r}: LO and HI are numbers, COUNT a whole number") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi and 2 <= count <= 2000):
            raise BadInput(f"--grid {item!r}: need LO < HI and 2 <= COUNT <= 2000")
        axes[name] = (lo, hi, count)
    if not 1 <= len(axes) <= 3 or int(np.prod([a[2] for a in axes.values()])) > MAX_SAMPLES:
        raise BadInput(f"give one to three --grid axes of at most {MAX_SAMPLES:,} points in all")
    return axes


def cmd_workspace(args) -> int:
    from .plot import FIGURE_SUFFIXES, close, plot_workspace, plot_workspace_3d
    from .solve import workspace
    console = _Console(args.quiet)
    mech = _mechanism(args.model)
    names = mech.coordinate_names()
    axes = _grid_axes(args.grid, names)
    fixed = _numbers(args.fixed, mech, names, "--fixed")
    figure = _writable(args.out, "--out", FIGURE_SUFFIXES) if args.out else None
    if figure is not None and len(axes) == 1:
        raise BadInput("--out draws a 2-D slice or a 3-D point cloud: give two or three --grid axes")
    table = _writable(args.npz, "--npz", (".npz",)) if args.npz else None
    wrench = _wrench(args.wrench, mech)
    model = _numeric(console, mech)
    ws = console.run(f"workspace over {int(np.prod([a[2] for a in axes.values()]))} points", workspace, model,
                     axes, fixed, progress=console.say, wrench=wrench)
    files = []
    if figure is not None:
        draw = plot_workspace if len(axes) == 2 else plot_workspace_3d
        close(draw(ws, args.field, path=figure, title=f"{mech.name}: {args.field}"))
        files.append(figure)
    if table is not None:
        np.savez(table, **{f"axis_{n}": a for n, a in ws.axes.items()}, q=ws.q, reachable=ws.reachable,
                 free=ws.free, type1=ws.type1, type2=ws.type2, kappa=ws.kappa, tau=ws.tau)
        files.append(table)
    units = [model.coordinate_units[model.index([n])[0]] or "1" for n in ws.names]
    unit = " ".join(units) if len(set(units)) > 1 else f"{units[0]}^{len(units)}"
    print(f"workspace of {mech.name} over {', '.join(ws.names)}: {int(ws.reachable.sum())} of {ws.reachable.size} "
          f"points reached on the reference branch, {ws.measure():.6g} {unit}; singularity-free and connected to "
          f"the reference pose: {ws.measure(ws.free):.6g} {unit}")
    if np.any(ws.reachable):
        print(f"  closeness type I min {np.nanmin(ws.type1):.3g}, type II min {np.nanmin(ws.type2):.3g}; "
              f"κ {np.nanmin(ws.kappa):.3g} … {np.nanmax(ws.kappa):.3g}")
        load = "the model's loads" + (" and the wrench" if wrench is not None else "")
        for j, (name, unit) in enumerate(zip(model.input_names, model.input_units)):
            if np.isfinite(ws.tau[..., j]).any():
                print(f"  static {name} under {load}: {np.nanmin(ws.tau[..., j]):+.4g} … "
                      f"{np.nanmax(ws.tau[..., j]):+.4g} {unit}; within its limit at "
                      f"{int(ws.within_actuator_limits.sum())} points")
    return _footer(console, files)


def _wrench(text, mech):
    """``--wrench Mx,My,Mz,Fx,Fy,Fz`` -> (6,) in the end-effector frame's components, or None."""
    if text is None:
        return None
    if mech.end_effector is None:
        raise BadInput(f"--wrench: {mech.name!r} names no end-effector frame")
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        values = np.zeros(0)
    if values.shape != (6,) or not np.all(np.isfinite(values)):
        raise BadInput(f"--wrench {text!r}: give six numbers Mx,My,Mz,Fx,Fy,Fz [N m, N]")
    return values


def cmd_demo(args) -> int:
    """Derive, compile, mobility, inverse kinematics, inverse dynamics, forward round trip, plots."""
    from . import examples
    from .io import write_csv
    from .plot import close, plot_inputs, plot_path
    from .solve import inverse_dynamics, inverse_kinematics, mobility, simulate

    out = _demo_folder(Path(args.out))
    console = _Console(args.quiet)
    model = _numeric(console, examples.rss_ppap())
    mob = console.run("mobility", mobility, model)
    times = np.round(np.arange(0, 1001) * 1e-3, 12)
    kin = console.run("inverse kinematics", inverse_kinematics, model, examples.rss_ppap_trajectory(), times,
                      progress=console.say)
    idr = console.run("inverse dynamics", inverse_dynamics, model, kin)
    sim = console.run("direct dynamics", simulate, model, (0.0, 1.0), kin.q[0], kin.u[0],
                      tau=idr.input_function(), t_eval=times, progress=console.say)
    if not sim.success:
        print(f"error: the forward round trip stopped: {sim.message}", file=sys.stderr)
        return _RUN_FAILED
    out.mkdir(parents=True, exist_ok=True)

    def outputs():
        files = [write_csv(out / "inverse_dynamics.csv", model, idr)]
        figures = {"fig5_path.png": lambda p: plot_path(kin, title="Fig. 5: imposed end-effector path", path=p),
                   "fig6_tau1_tau2.png": lambda p: plot_inputs(idr, ["tau1", "tau2"], "N m", path=p,
                                                               title="Fig. 6: revolute actuator torques"),
                   "fig7_tau3.png": lambda p: plot_inputs(idr, ["tau3"], "N", path=p,
                                                          title="Fig. 7: prismatic actuator force")}
        for name, draw in figures.items():
            close(draw(out / name))
            files.append(out / name)
        return files
    files = console.run("plots and CSV", outputs)
    err = float(np.abs(sim.q[:, :3] - kin.q[:, :3]).max())
    print(f"loopdyn demo: {model.name} (paper §4)")
    print("  " + mob.summary().replace("\n", "\n  "))
    print("  actuator extremes over 0 <= t <= 1 s:")
    for name, unit, (lo, tlo, hi, thi) in zip(idr.input_names, model.input_units, idr.extremes().values()):
        print(f"    {name}: min {lo:+.6f} {unit} at t = {tlo:.3f} s, max {hi:+.6f} {unit} at t = {thi:.3f} s")
    print(f"  static inputs at t = 0: {np.array2string(idr.tau[0], precision=6)}")
    print(f"  forward round trip: max |P_sim - P_imposed| = {err:.2e} m, max |f(q)| = {sim.max_residual:.1e}, "
          f"{sim.nfev} evaluations")
    print(f"  stage times: {console.timings()}")
    print(f"  total {sum(dt for _, dt in console.stages):.2f} s; outputs written to {out.resolve()}/")
    for f in files:
        print(f"    {f.name}")
    return 0


def cmd_identify(args) -> int:
    from .studies.identify import Measurements, identify
    from .studies.identify.report import write_report
    console = _Console(args.quiet)
    data_path = Path(args.data)
    if not data_path.is_file():
        raise BadInput(f"data {data_path}: no such file")
    out = Path(args.out)
    _folder_writable(out if out.is_dir() else out.parent, "--out", out)
    mech = _mechanism(args.model)
    model = _numeric(console, mech)
    try:
        data = Measurements.from_csv(data_path, model)
    except (ValueError, IndexError) as exc:
        raise BadInput(f"data {data_path}: not a results CSV (names row, units row, numbers): {exc}") from None
    independent = args.independent.split(",") if args.independent else None
    method = args.method if data.inputs else "output_error"            # a free response: no input measured
    fit = console.run(f"identification ({method}), {len(data.t)} samples", identify, model, data, args.params,
                      method=method, window=args.window, order=args.order, independent=independent)
    print(fit.summary())
    return _footer(console, write_report(fit, out, mech.name))


def cmd_export(args) -> int:
    from .io.export_c import export_c
    console = _Console(args.quiet)
    out = Path(args.c)
    _folder_writable(out if out.is_dir() else out.parent, "--c", out)
    mech, model = _model(args, console)
    files = console.run("C library", export_c, model, out, prefix=args.prefix)
    return _footer(console, files)


# -- parser --------------------------------------------------------------------------------

def _sub(sub, name, fn, help_, example, model=True):
    # argparse %-formats a subcommand's help (not its description): "95 %" must reach it as "95 %%"
    p = sub.add_parser(name, help=help_.replace("%", "%%"), description=help_, epilog=f"example:\n  {example}",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    if model:
        p.add_argument("model", help="a model file (.yaml), an MJCF (.xml) or URDF (.urdf) file or a built-in example "
                       "name")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=fn)
    return p


def _trajectory_args(p):
    p.add_argument("--trajectory", help="a named trajectory of the model file (default: the first)")
    p.add_argument("--motion", action="append", metavar="COORD=EXPR",
                   help="prescribe a coordinate as an expression in t (repeatable), instead of --trajectory")
    p.add_argument("--motion-from", metavar="CSV",
                   help="prescribe the coordinates named in a CSV's header (a column t [s], a units row "
                        "allowed) through a cubic spline of its rows, instead of --trajectory")
    p.add_argument("--duration", type=float, help="seconds (default: the trajectory's)")
    p.add_argument("--dt", type=float, default=1e-3,
                   help=f"sample step [s] (default: %(default)s; at most {MAX_SAMPLES:,} samples)")


def _motion_args(p):
    _trajectory_args(p)
    p.add_argument("--out", help="CSV to write")
    p.add_argument("--npz", help="also write the samples as NumPy .npz")
    p.add_argument("--allow-singular", action="store_true",
                   help="return the samples at or across singular configurations, flagged, instead of stopping")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="loopdyn", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Dynamics of parallel robots and closed-loop mechanisms: homogeneous transformations, "
                    "redundant coordinates, loop closures and Kane's method.",
        epilog="a session:\n  loopdyn examples\n  loopdyn info rss_ppap\n"
               "  loopdyn inverse-dynamics rss_ppap --plot tau.png\n\n"
               f"MODEL is a model file (its format: {MODEL_FORMAT}) or a built-in example name.\n"
               "exit codes: 0 success, 2 bad input, 1 the run itself failed")
    p.add_argument("--version", action="version", version=f"loopdyn {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _sub(sub, "examples", cmd_examples, "list the built-in examples", "loopdyn examples", model=False)
    i = _sub(sub, "info", cmd_info, "coordinates, constraints, dof of the system and the end-effector",
             "loopdyn info slider_crank")
    c = _sub(sub, "convert", cmd_convert, "write a model (MJCF .xml, URDF .urdf or a model file) as a loopdyn "
             "model file", "loopdyn convert robot.xml model.yaml")
    c.add_argument("output", help="the model file to write (.yaml), or MJCF for MuJoCo's viewer (.xml)")
    for p_ in (i, c):
        p_.add_argument("--fix-base", action="store_true",
                        help="MJCF: hold a free root joint (a floating base) at its placement")
    e = _sub(sub, "equations", cmd_equations, "print f, J, M, h, Q and B (eq. 12) as text or LaTeX",
             "loopdyn equations slider_crank --only J,B --independent q1,q2 --latex")
    e.add_argument("--only", help="comma-separated subset of f,J,w,bias,M,h,Q,B")
    e.add_argument("--independent", help="independent coordinates for B (default: actuators if independent)")
    e.add_argument("--latex", action="store_true", help="LaTeX display equations instead of text (names upright, "
                                                        "one bmatrix per matrix, sin² + cos² folded)")
    e.add_argument("--standalone", action="store_true", help="with or without --latex: a whole LaTeX document that "
                                                             "compiles (pdflatex)")
    e.add_argument("--pretty", action="store_true", help="2-D text")
    i = _sub(sub, "ik", cmd_ik, "inverse kinematics along a trajectory -> CSV of q and u",
             "loopdyn ik rss_ppap --trajectory reference --out ik.csv")
    _motion_args(i)
    d = _sub(sub, "inverse-dynamics", cmd_inverse_dynamics, "inputs along a trajectory (eq. 19) -> CSV",
             "loopdyn inverse-dynamics slider_crank_rigid --motion 'q2=2*pi*t' --out tau.csv --plot tau.png")
    _motion_args(d)
    d.add_argument("--independent", help="independent speeds for B (the result does not depend on it)")
    d.add_argument("--plot", help="also plot the inputs (PNG/SVG/PDF)")
    d.add_argument("--reactions", action="store_true",
                   help="also the force [N] and moment [N m] at every loop closure (CSV columns F_<loop>_x … M_<loop>_z)")
    s = _sub(sub, "simulate", cmd_simulate, "direct dynamics (eq. 20) -> CSV",
             "loopdyn simulate slider_crank --simulation free_spin --out run.csv")
    s.add_argument("--simulation", help="a named simulation of the model file (default: the first)")
    s.add_argument("--initial", action="append", metavar="COORD=VALUE", help="initial coordinate (repeatable)")
    s.add_argument("--speed", action="append", metavar="COORD=VALUE", help="initial speed (repeatable)")
    s.add_argument("--input", action="append", metavar="INPUT=EXPR", help="input as an expression of t, q, u_*")
    s.add_argument("--inputs-from", metavar="CSV",
                   help="inputs from a table: columns t [s] and every input (units in brackets optional, "
                        "e.g. 'tau1 [N m]'; coordinate and speed columns ignored), interpolated")
    s.add_argument("--inputs-kind", choices=("cubic_spline", "linear"),
                   help="interpolation of --inputs-from (default: cubic_spline)")
    s.add_argument("--inputs-hold", action="store_true",
                   help="--inputs-from: hold the table's end values when the run goes past its times "
                        "(default: refuse)")
    s.add_argument("--project", action="store_true",
                   help="move inconsistent --initial/--speed values onto the constraints (default: refuse them)")
    s.add_argument("--duration", type=float,
                   help="seconds (default: the --inputs-from table's last time, else the simulation's, else 1)")
    s.add_argument("--dt", type=float, default=1e-2,
                   help=f"output step [s] (default: %(default)s; at most {MAX_SAMPLES:,} samples)")
    s.add_argument("--max-nfev", type=int, default=MAX_NFEV, metavar="N",
                   help="give up (status failed, samples kept) after N evaluations of the right-hand side "
                        "(default: %(default)s, about a minute where the inputs depend on time)")
    s.add_argument("--out", help="CSV to write")
    s.add_argument("--npz", help="also write the samples as NumPy .npz")
    pl = _sub(sub, "plot", cmd_plot, "time histories or a 3-D path from a results CSV; a sweep's line or heatmap",
              "loopdyn plot rss_ppap_inverse_dynamics.csv --inputs tau1,tau2 --out fig6.png", model=False)
    pl.add_argument("results", help="a CSV written by ik, inverse-dynamics, simulate or sweep")
    pl.add_argument("--inputs", help="input columns to plot (default: all tau*)")
    pl.add_argument("--coordinates", help="coordinate columns to plot")
    pl.add_argument("--path", help="three coordinates for a 3-D path (Fig. 5)")
    pl.add_argument("--title")
    pl.add_argument("--x", help="a sweep's parameter along the horizontal axis")
    pl.add_argument("--y", help="a sweep's second parameter: a heatmap")
    pl.add_argument("--z", help="the sweep's metric drawn (failed designs blank)")
    pl.add_argument("--out", required=True, help="PNG, SVG or PDF")
    a = _sub(sub, "animate", cmd_animate, "stick-figure animation of a result to GIF or MP4, or an interactive 3-D page",
             "loopdyn animate slider_crank run.csv --out run.gif --html run.html")
    a.add_argument("results", help="a CSV with the model's coordinates")
    a.add_argument("--out", help=".gif or .mp4 (MP4 needs ffmpeg)")
    a.add_argument("--html", help="an interactive 3-D page (.html, self-contained; needs loopdyn[html]): rotate, "
                                  "zoom, play/pause, a time slider, one frame per sample")
    a.add_argument("--fps", type=int, default=20, help="GIF/MP4 frames per second, at least 1 (default: %(default)s)")
    a.add_argument("--every", type=int, help="use every N-th sample (default: the page every sample; the GIF/MP4 "
                                             "the stride that plays in real time at --fps)")
    w = _sub(sub, "workspace", cmd_workspace, "reachable workspace on the reference branch, its singularity "
             "closeness and dexterity over a grid",
             "loopdyn workspace five_bar --grid x=-0.3:0.3:201 --grid y=0:0.5:201 --out ws.png")
    w.add_argument("--grid", action="append", metavar="COORD=LO:HI:COUNT", help="a grid axis (one to three)")
    w.add_argument("--fixed", action="append", metavar="COORD=VALUE", help="hold another coordinate (repeatable)")
    w.add_argument("--wrench", metavar="Mx,My,Mz,Fx,Fy,Fz",
                   help="a load on the end-effector [N m, N] (its frame's components) besides the model's own "
                        "(gravity where it has it), balanced by the static inputs")
    w.add_argument("--field", choices=("type1", "type2", "kappa"), default="type2", help="what --out maps")
    w.add_argument("--out", help="a figure (PNG/SVG/PDF): a 2-D slice, or a point cloud of a 3-axis grid")
    w.add_argument("--npz", help="the grid's arrays as NumPy .npz")
    j = _sub(sub, "jacobians", cmd_jacobians, "inverse and forward Jacobians, singularity closeness and κ at a pose",
             "loopdyn jacobians five_bar --at x=0.05,y=0.3")
    j.add_argument("--at", metavar="COORD=VALUE,…",
                   help="end-effector coordinates to hold (default: the reference assembly)")
    sg = _sub(sub, "singularities", cmd_singularities, "closest approach to each singularity type along a "
              "trajectory, and the crossings", "loopdyn singularities five_bar --plot closeness.png")
    _trajectory_args(sg)
    sg.add_argument("--plot", help="closeness over time (PNG/SVG/PDF)")
    sw = _sub(sub, "sweep", cmd_sweep, "one task over a grid of designs (parameter values) -> CSV, in this "
              "process or on Dask", "loopdyn sweep five_bar --param L1=0.18:0.24:7 --param mP=0.1,0.2 "
              "--task inverse-dynamics:circle --out sweep.csv --workers 2")
    sw.add_argument("--param", action="append", metavar="NAME=A:B:N|V1,V2,…",
                    help="a parameter's values: N from A to B, or a list (repeatable; the designs are the product)")
    sw.add_argument("--task", default="inverse-dynamics",
                    help="inverse-dynamics[:TRAJECTORY] (default, the first trajectory), workspace (with --grid) "
                         "or simulate (from rest, --duration)")
    sw.add_argument("--samples", type=int, default=1001, help="inverse-dynamics: samples along the trajectory "
                    "(default: %(default)s)")
    sw.add_argument("--grid", action="append", metavar="COORD=LO:HI:COUNT", help="workspace: a grid axis")
    sw.add_argument("--duration", type=float, help="simulate: seconds (default 1)")
    sw.add_argument("--out", help="CSV to write (default: MODEL_sweep.csv)")
    sw.add_argument("--chunk", type=int, help="designs per chunk of work (default: about 16 chunks, at most 64 each)")
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N", help="run on a Dask LocalCluster of N worker processes")
    where.add_argument("--scheduler", metavar="ADDR", help="run on the Dask scheduler at ADDR (tcp://host:8786)")
    dm = _sub(sub, "demo", cmd_demo, "the 2RSS+PPaP end to end: figures 5-7 and a CSV",
              "loopdyn demo --out loopdyn-demo", model=False)
    dm.add_argument("--out", default="loopdyn-demo", help="folder for the outputs (default: %(default)s)")
    idf = _sub(sub, "identify", cmd_identify, "estimate parameters from measured motion and inputs: estimates "
               "with 95 %% intervals (CSV), a Markdown summary and figures",
               "loopdyn identify chain_l_slider.yaml data.csv --params c_pri,F_c --out report/")
    idf.add_argument("data", help="a CSV (headers such as 'q1 [m]'): t, the measured coordinates, the inputs "
                     "(none: a free response, fitted by output error)")
    idf.add_argument("--params", required=True, help="comma-separated parameters to estimate")
    idf.add_argument("--method", choices=("ols", "wls", "nonlinear", "output_error"), default="wls",
                     help="estimator (default: %(default)s; output_error when the data hold no input)")
    idf.add_argument("--window", type=int, default=21, help="Savitzky–Golay window, odd, samples (default: %(default)s)")
    idf.add_argument("--order", type=int, default=3, help="Savitzky–Golay degree (default: %(default)s)")
    idf.add_argument("--independent", help="the measured coordinates that fix the configuration (default: chosen)")
    idf.add_argument("--out", default="identify-report", help="folder for the report (default: %(default)s)")
    ex = _sub(sub, "export", cmd_export, "the model as a standalone C99 library for controllers: inverse and "
              "forward dynamics (eq. 19, 20) and Newton's assembly, parameters as arguments",
              "loopdyn export rss_ppap --c rss_ppap_c && make -C rss_ppap_c test")
    ex.add_argument("--c", required=True, metavar="DIR", help="folder for PREFIX.h, PREFIX.c, PREFIX_test.c, "
                                                              "Makefile and CMakeLists.txt (created)")
    ex.add_argument("--prefix", help="C identifier every exported name begins with (default: the model's name)")
    return p


def _one_line(exc) -> str:
    """The error's message on one line (a compiler's log joined with ' | ')."""
    from .native.library import BuildError
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    text = lines[0] + (" " + " | ".join(lines[1:]) if len(lines) > 1 else "") if lines else type(exc).__name__
    if isinstance(exc, BuildError):
        text += " (LOOPDYN_NATIVE=0 runs without compiled code)"
    text = text.replace("pass allow_singular=True", "pass --allow-singular")     # the library's advice, as a flag
    return text


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ModelError, UnderactuatedError) as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return _BAD_INPUT
    except LoopdynError as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return _RUN_FAILED
    except BrokenPipeError:          # `loopdyn info … | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

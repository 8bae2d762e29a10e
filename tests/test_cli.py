"""The `loopdyn` command end to end in a temporary folder, and its refusals of bad input."""
import os

import numpy as np
import pytest
from PIL import Image

import loopdyn as ld
from loopdyn.cli import main
from loopdyn.io import read_csv
from loopdyn.plot import plot_csv, stick_figure


@pytest.fixture
def run(tmp_path, tmp_path_factory, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LOOPDYN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))

    def call(*argv):
        code = main(list(argv) + ["--quiet"] if argv[0] not in ("examples", "plot") else list(argv))
        out = capsys.readouterr()
        return code, out.out, out.err
    return call


@pytest.fixture(scope="module")
def rigid():
    return ld.compile(ld.derive(ld.examples.slider_crank(rigid=True)))


def test_examples_lists_every_builtin(run):
    code, out, _ = run("examples")
    assert code == 0
    lines = out.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == sorted(ld.examples.CATALOGUE)
    assert all(len(ln.split(None, 1)) == 2 for ln in lines)


def test_info(run):
    code, out, _ = run("info", "rss_ppap")
    assert code == 0
    assert "degrees of freedom p = 3" in out and "zL1 = q3" in out and "3 translations, 0 rotations" in out
    assert "redundant constraints found: none" in out


def test_equations_text_and_latex(run):
    code, out, _ = run("equations", "slider_crank", "--only", "J,B", "--independent", "q1,q2")
    assert code == 0 and "a2*cos(q2 + q3)/(a3 + q4)" in out and "J (2, 4)" in out
    code, out, _ = run("equations", "slider_crank", "--only", "M", "--latex")
    assert code == 0 and out.count("\\begin{bmatrix}") == 1 and "m_{1}" in out


def test_ik_and_inverse_dynamics_csv_equal_the_api(run, tmp_path, rigid):
    code, out, _ = run("inverse-dynamics", "slider_crank_rigid", "--dt", "0.01", "--out", "id.csv",
                       "--npz", "id.npz", "--plot", "tau.png")
    assert code == 0 and "tau: min" in out
    names, units, table = read_csv(tmp_path / "id.csv")
    assert names == ["t", "q1", "q2", "q3", "q4", "u_q1", "u_q2", "u_q3", "u_q4", "tau"]
    assert units == ["s", "m", "rad", "rad", "m", "m/s", "rad/s", "rad/s", "m/s", "N m"]
    mech = ld.examples.slider_crank(rigid=True)
    traj = ld.Trajectory.from_spec(mech.trajectories["spin"], mech.t)
    kin = ld.inverse_kinematics(rigid, traj, table[:, 0])
    idr = ld.inverse_dynamics(rigid, kin)
    assert np.allclose(table[:, 1:5], kin.q, rtol=1e-12, atol=1e-12)
    assert np.allclose(table[:, -1], idr.tau[:, 0], rtol=1e-10, atol=1e-12)
    npz = np.load(tmp_path / "id.npz")
    assert list(npz["names"]) == names and np.array_equal(npz["data"], table)
    Image.open(tmp_path / "tau.png").verify()
    code, _, _ = run("ik", "rss_ppap", "--dt", "0.05", "--out", "ik.csv")
    names, units, table = read_csv(tmp_path / "ik.csv")
    assert code == 0 and table.shape == (21, 1 + 2 * 11) and names[-1] == "u_s" and units[-1] == "m/s"


def test_motion_on_the_command_line(run, tmp_path):
    code, out, _ = run("inverse-dynamics", "slider_crank_rigid", "--motion", "q2=0.2 + 2*pi*t", "--dt", "0.05",
                       "--out", "m.csv")
    _, _, table = read_csv(tmp_path / "m.csv")
    assert code == 0 and np.allclose(table[:, 2], 0.2 + 2 * np.pi * table[:, 0])


def test_simulate_named_and_from_arguments(run, tmp_path):
    code, out, _ = run("simulate", "slider_crank", "--simulation", "driven", "--duration", "0.2", "--out", "s.csv")
    names, _, table = read_csv(tmp_path / "s.csv")
    assert code == 0 and "finished" in out
    assert np.allclose(table[:, names.index("tau")], 0.5 + 0.3 * np.sin(7 * table[:, 0]))
    assert table[0, names.index("q2")] == pytest.approx(0.3)
    code, out, _ = run("simulate", "slider_crank_rigid", "--initial", "q2=1.0", "--speed", "q2=2",
                       "--input", "tau=-0.01*u_q2", "--duration", "0.3", "--out", "s2.csv")
    names, _, table = read_csv(tmp_path / "s2.csv")
    assert code == 0
    assert table[0, names.index("q2")] == pytest.approx(1.0) and table[0, names.index("u_q2")] == pytest.approx(2)
    assert np.allclose(table[:, names.index("tau")], -0.01 * table[:, names.index("u_q2")])


def test_plot_lines_are_the_csv_columns(run, tmp_path):
    run("ik", "rss_ppap", "--dt", "0.02", "--out", "ik.csv")
    names, _, table = read_csv(tmp_path / "ik.csv")
    for out in ("c.png", "c.svg", "c.pdf"):
        code, text, _ = run("plot", "ik.csv", "--coordinates", "theta1,theta2", "--out", out)
        assert code == 0 and (tmp_path / out).stat().st_size > 1000
    Image.open(tmp_path / "c.png").verify()
    assert (tmp_path / "c.pdf").read_bytes()[:4] == b"%PDF" and b"<svg" in (tmp_path / "c.svg").read_bytes()
    fig = plot_csv(tmp_path / "ik.csv", coordinates="theta1,theta2")
    for line, name in zip(fig.axes[0].lines, ("theta1", "theta2")):
        assert np.array_equal(line.get_xdata(), table[:, 0]) and np.array_equal(line.get_ydata(),
                                                                                 table[:, names.index(name)])
    fig = plot_csv(tmp_path / "ik.csv", path3d="q1,q2,q3")
    x, y, z = fig.axes[0].lines[0].get_data_3d()
    assert np.array_equal(x, table[:, 1]) and np.array_equal(z, table[:, 3])
    code, _, _ = run("plot", "ik.csv", "--path", "q1,q2,q3", "--out", "p.png")
    assert code == 0


def test_animation_frames_come_from_the_result(run, tmp_path, rigid):
    run("inverse-dynamics", "slider_crank_rigid", "--dt", "0.05", "--out", "id.csv")
    code, out, _ = run("animate", "slider_crank_rigid", "id.csv", "--out", "a.gif")
    assert code == 0 and "21 frames" in out
    gif = Image.open(tmp_path / "a.gif")
    assert gif.format == "GIF" and gif.n_frames == 21
    names, _, table = read_csv(tmp_path / "id.csv")
    q = table[:, 1:5]
    seg = stick_figure(rigid, q)
    pts = rigid.points(q)
    piston = rigid.point_names.index("piston")
    assert np.allclose(pts[:, piston, 0], q[:, 0]) and seg.shape == (21, len(rigid.segments), 2, 3)
    code, out, _ = run("animate", "rss_ppap", "id.csv", "--out", "b.gif")
    assert code == 2 and not (tmp_path / "b.gif").exists()


BAD_FILE = {
    "yaml syntax": ("frames: {a: [", "YAML syntax error"),
    "unknown key": ("  rod: {parent: crank, colour: red, transform: 'trans(a2, 0, 0)'}", "unknown key 'colour'"),
    "parent missing": ("  rod: {parent: nowhere, transform: 'trans(a2, 0, 0)'}", "does not exist"),
    "undeclared symbol": ("  rod: {parent: crank, transform: 'trans(a9, 0, 0)'}", "unknown symbol 'a9'"),
    "disallowed function": ("  rod: {parent: crank, transform: 'open(a2)'}", "function 'open' is not allowed"),
    "code injection": ("  rod: {parent: crank, transform: \"__import__('os').system('touch HACKED')\"}",
                       "only plain function names"),
}


def _model_file(tmp_path, replace=None, append=""):
    text = ld.examples.path("slider_crank_rigid").read_text()
    if replace:
        lines = text.splitlines()
        i = next(k for k, ln in enumerate(lines) if ln.startswith("  rod:"))
        lines[i] = replace
        text = "\n".join(lines) + "\n"
    path = tmp_path / "model.yaml"
    path.write_text(text + append)
    return path


def _assert_refused(run, tmp_path, args, message, code=2):
    """Exit ``code``, one line on stderr holding ``message``, no traceback, the folder unchanged."""
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    got, out, err = run(*args)
    assert got == code, (out, err)
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: "), err
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == before, "nothing may be written on bad input"


@pytest.mark.parametrize("case", sorted(BAD_FILE))
def test_bad_model_files_are_refused(run, tmp_path, case):
    line, message = BAD_FILE[case]
    path = _model_file(tmp_path, replace=line)
    _assert_refused(run, tmp_path, ["inverse-dynamics", str(path), "--out", "x.csv"], message)
    assert not (tmp_path / "HACKED").exists()


@pytest.mark.parametrize("old, new, message", [
    ("mass: m2", "mass: -1", "non-negative"),
    ("inertia: [0, a2**2*m2/12, a2**2*m2/12]", "inertia: [[1, 2, 0], [0, 1, 0], [0, 0, 1]]", "symmetric"),
    ("inertia: [0, a2**2*m2/12, a2**2*m2/12]", "inertia: [-1, 1, 1]", "semi-definite"),
    ("a2: {value: 0.1, unit: m}", "a2: {value: .nan, unit: m}", "finite"),
    ("motion: {q2:", "motion: {q7:", "'q7' is not a coordinate"),
    ("  b: piston", "  b: rod_end", "and itself"),
])
def test_bad_values_are_refused(run, tmp_path, old, new, message):
    path = tmp_path / "model.yaml"
    text = ld.examples.path("slider_crank_rigid").read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    _assert_refused(run, tmp_path, ["inverse-dynamics", str(path), "--out", "x.csv"], message)


def test_missing_file_and_bad_arguments(run, tmp_path):
    _assert_refused(run, tmp_path, ["info", "missing.yaml"], "no such file")
    _assert_refused(run, tmp_path, ["info", "no_such_example"], "neither a model file nor a built-in example")
    _assert_refused(run, tmp_path, ["inverse-dynamics", "slider_crank"], "2 degrees of freedom but only 1 input")
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--trajectory", "nope"], "no trajectory 'nope'")
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--motion", "q1=__import__('os')"], "not allowed")
    _assert_refused(run, tmp_path, ["plot", "missing.csv", "--out", "x.png"], "no such file")


def test_help_shows_an_example(capsys):
    for cmd in ("info", "equations", "ik", "inverse-dynamics", "simulate", "plot", "animate", "demo", "examples"):
        with pytest.raises(SystemExit) as exc:
            main([cmd, "--help"])
        assert exc.value.code == 0
        assert "example:\n  loopdyn " in capsys.readouterr().out


@pytest.fixture
def no_work(monkeypatch):
    """The solvers and the animation fail the test if called: a refusal must come before the work."""
    import loopdyn.plot
    import loopdyn.solve

    def forbidden(*args, **kw):
        raise AssertionError("the work started before the arguments were checked")
    for module, name in [(loopdyn.solve, "inverse_kinematics"), (loopdyn.solve, "inverse_dynamics"),
                         (loopdyn.solve, "simulate"), (loopdyn.solve, "mobility"), (loopdyn.plot, "animate")]:
        monkeypatch.setattr(module, name, forbidden)


def test_binary_model_file_is_refused(run, tmp_path):
    # bytes that are not UTF-8 (0xff never is), with and without the .yaml suffix
    for name in ("binary.yaml", "binary"):
        (tmp_path / name).write_bytes(b"\xff\xfe\x00\x01frames:\x80\x81" * 20)
        _assert_refused(run, tmp_path, ["info", name], name)
        _assert_refused(run, tmp_path, ["simulate", name, "--out", "x.csv"], name)


def test_sample_count_is_bounded_before_allocating(run, tmp_path, no_work):
    from loopdyn.cli import MAX_SAMPLES
    # 1e9 samples of 11 coordinates were a 7 GiB allocation (and a 60 GiB CSV)
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--dt", "1e-9"], f"the limit is {MAX_SAMPLES:,}")
    _assert_refused(run, tmp_path, ["simulate", "slider_crank", "--dt", "1e-9"], "samples")
    _assert_refused(run, tmp_path, ["inverse-dynamics", "slider_crank_rigid", "--dt", "nan"], "--dt nan")
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--dt", "0"], "--dt 0")


@pytest.mark.parametrize("value", ["0", "-1", "inf"])
def test_duration_zero_or_negative_is_refused(run, tmp_path, no_work, value):
    # `args.duration or default` took 0 as missing and ran the default duration
    _assert_refused(run, tmp_path, ["simulate", "slider_crank", "--duration", value], f"--duration {value}")
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--duration", value], "positive number of seconds")
    _assert_refused(run, tmp_path, ["inverse-dynamics", "slider_crank_rigid", "--motion", "q2=t",
                                    "--duration", value], "--duration")


def test_output_folders_are_checked_before_the_work(run, tmp_path, no_work):
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--out", "missing/x.csv"], "no folder missing")
    _assert_refused(run, tmp_path, ["simulate", "slider_crank", "--out", "missing/x.csv"], "no folder")
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--npz", "missing/x.npz"], "--npz")
    (tmp_path / "sub.csv").mkdir()
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--out", "sub.csv"], "is a folder")
    if os.geteuid() == 0:           # root writes through permission bits: sysfs refuses new files to root too
        locked = "/sys"
    else:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o555)
    _assert_refused(run, tmp_path, ["inverse-dynamics", "slider_crank_rigid", "--out", f"{locked}/x.csv"],
                    "cannot write in")
    _assert_refused(run, tmp_path, ["inverse-dynamics", "slider_crank_rigid", "--plot", "missing/tau.png"],
                    "--plot missing/tau.png")


def test_plot_suffix_is_checked_before_the_csv_is_written(run, tmp_path, no_work):
    # the CSV was written, then savefig raised on the unknown format
    _assert_refused(run, tmp_path, ["inverse-dynamics", "slider_crank_rigid", "--plot", "tau.xyz"], ".png")
    _assert_refused(run, tmp_path, ["ik", "rss_ppap", "--out", "ik.txt"], ".csv")
    _assert_refused(run, tmp_path, ["plot", "missing.csv", "--out", "x.xyz"], ".png")


def test_equations_with_a_singular_choice_of_independent_speeds(run, tmp_path):
    # slider_crank_rigid: q4 is held at 0 by a constraint, so its column is not independent of J's rows
    _assert_refused(run, tmp_path, ["equations", "slider_crank_rigid", "--independent", "q4", "--only", "B"],
                    "is singular", code=1)
    sym = ld.derive(ld.examples.slider_crank(rigid=True))
    with pytest.raises(ld.SingularConfigurationError, match="dependent speeds q1, q2, q3"):
        sym.B(["q4"])


def test_animation_arguments_are_checked_before_the_work(run, tmp_path, monkeypatch):
    import matplotlib
    run("ik", "slider_crank_rigid", "--dt", "0.1", "--out", "ik.csv")
    import loopdyn.plot
    monkeypatch.setattr(loopdyn.plot, "animate", lambda *a, **k: pytest.fail("animate called"))
    _assert_refused(run, tmp_path, ["animate", "slider_crank_rigid", "ik.csv", "--out", "a.gif", "--fps", "0"],
                    "fps = 0")
    _assert_refused(run, tmp_path, ["animate", "slider_crank_rigid", "ik.csv", "--out", "a.gif", "--every", "0"],
                    "every = 0")
    _assert_refused(run, tmp_path, ["animate", "slider_crank_rigid", "ik.csv", "--out", "a.avi"], ".gif or .mp4")
    monkeypatch.setitem(matplotlib.rcParams, "animation.ffmpeg_path", str(tmp_path / "no-ffmpeg-here"))
    _assert_refused(run, tmp_path, ["animate", "slider_crank_rigid", "ik.csv", "--out", "a.mp4"], "needs ffmpeg")


def test_demo_out_naming_a_file_is_refused(run, tmp_path, no_work):
    (tmp_path / "taken").write_text("not a folder\n")
    _assert_refused(run, tmp_path, ["demo", "--out", "taken"], "not a folder")
    _assert_refused(run, tmp_path, ["demo", "--out", "taken/inner"], "not a folder")


def test_input_on_an_eliminated_coordinate(run, tmp_path):
    # rss_ppap eliminates zL1 by the trivial constraint zL1 = q3, so u_zL1 = u_q3 (exactly)
    code, out, err = run("simulate", "rss_ppap", "--input", "tau1=zL1", "--input", "tau2=-u_zL1",
                         "--input", "tau3=5", "--duration", "0.1", "--dt", "0.01", "--out", "s.csv")
    assert code == 0, err
    names, _, table = read_csv(tmp_path / "s.csv")
    col = {n: table[:, i] for i, n in enumerate(names)}
    assert np.array_equal(col["tau1"], col["q3"]) and np.array_equal(col["tau2"], -col["u_q3"])
    assert np.ptp(col["q3"]) > 1e-3 and np.ptp(col["u_q3"]) > 1e-2      # measured 0.010 m, 0.18 m/s: not trivially 0
    _assert_refused(run, tmp_path, ["simulate", "rss_ppap", "--input", "tau1=u_nope"], "unknown symbol 'u_nope'")
    _assert_refused(run, tmp_path, ["simulate", "rss_ppap", "--initial", "zL1=0.1"], "eliminated by a trivial")


def test_build_error_is_a_message(run, tmp_path, tmp_path_factory, monkeypatch):
    # a compiler that fails: the model's C source cannot be built
    cc = tmp_path_factory.mktemp("cc") / "failing-cc"
    cc.write_text("#!/bin/sh\necho 'cc: internal error' >&2\nexit 1\n")
    cc.chmod(0o755)
    monkeypatch.setenv("CC", str(cc))
    monkeypatch.setenv("LOOPDYN_NATIVE", "1")
    _assert_refused(run, tmp_path, ["ik", "slider_crank_rigid", "--dt", "0.1", "--out", "ik.csv"],
                    "failed on the generated source: cc: internal error", code=1)


def test_animating_a_result_of_another_model_is_refused(run, tmp_path):
    run("ik", "slider_crank_rigid", "--dt", "0.1", "--out", "ik.csv")
    # same coordinate names and order, another crank length: the CSV's configurations do not close its loop
    text = ld.examples.path("slider_crank_rigid").read_text()
    assert "a2: {value: 0.1," in text
    (tmp_path / "longer.yaml").write_text(text.replace("a2: {value: 0.1,", "a2: {value: 0.12,"))
    _assert_refused(run, tmp_path, ["animate", "longer.yaml", "ik.csv", "--out", "a.gif"],
                    "does not satisfy the constraints")
    _assert_refused(run, tmp_path, ["animate", "pendulum", "ik.csv", "--out", "a.gif"], "are not those of")
    (tmp_path / "junk.csv").write_text("t,a,u_a\ns,m,m/s\n0,1,2\n")
    _assert_refused(run, tmp_path, ["animate", "slider_crank_rigid", "junk.csv", "--out", "a.gif"], "not those")
    (tmp_path / "text.csv").write_text("t,q1\ns,m\nzero,one\n")
    _assert_refused(run, tmp_path, ["plot", "text.csv", "--out", "p.png"], "not a loopdyn results CSV")


def test_symbolic_B_is_bounded_and_reports_progress(run, tmp_path, capsys):
    import time
    t0 = time.perf_counter()
    # the delta's B: 62 974 operations before simplification; simplifying ran for 10+ minutes
    _assert_refused(run, tmp_path, ["equations", "delta"], "numeric B")
    assert time.perf_counter() - t0 < 120          # measured: 5 s with the derivation
    code, out, _ = run("equations", "delta", "--only", "J,M")
    assert code == 0 and "J (9, 12)" in out and "M (12, 12)" in out
    assert main(["equations", "slider_crank", "--only", "B"]) == 0
    err = capsys.readouterr().err
    assert "B: simplifying entry 1/4" in err and "B: simplifying entry 4/4" in err


def test_simulate_prints_the_initial_state(run, tmp_path):
    code, out, _ = run("simulate", "slider_crank", "--initial", "q2=0.5", "--speed", "q2=1.5", "--duration", "0.1",
                       "--out", "s.csv")
    names, _, table = read_csv(tmp_path / "s.csv")
    line = next(ln for ln in out.splitlines() if ln.startswith("  initial state: "))
    printed = dict(item.split("=") for item in line.split(": ", 1)[1].replace(";", ",").split(", "))
    assert code == 0 and list(printed) == names[1:9]
    assert np.allclose([float(v) for v in printed.values()], table[0, 1:9], rtol=1e-8, atol=1e-12)  # %.9g
    assert float(printed["q2"]) == 0.5 and float(printed["u_q2"]) == 1.5


def test_allow_singular_is_passed_to_the_solvers(run, monkeypatch):
    import inspect

    import loopdyn.solve
    calls = {}

    def spy(name):
        real = getattr(loopdyn.solve, name)

        def call(*args, **kw):
            calls[name] = kw.get("allow_singular")
            if "allow_singular" not in inspect.signature(real).parameters:    # until the solvers take it
                kw.pop("allow_singular", None)
            return real(*args, **kw)
        monkeypatch.setattr(loopdyn.solve, name, call)
    spy("inverse_kinematics")
    spy("inverse_dynamics")
    code, _, err = run("inverse-dynamics", "slider_crank_rigid", "--dt", "0.1", "--out", "id.csv")
    assert code == 0 and calls == {"inverse_kinematics": None, "inverse_dynamics": None}, err
    code, _, err = run("inverse-dynamics", "slider_crank_rigid", "--dt", "0.1", "--out", "id.csv", "--allow-singular")
    assert code == 0 and calls == {"inverse_kinematics": True, "inverse_dynamics": True}, err


@pytest.mark.parametrize("args, message", [
    (["simulate", "slider_crank", "--speed", "q2=q1"], "unknown symbol 'q1'"),           # a value, not a function
    (["simulate", "slider_crank", "--initial", "q2=1/0"], "not finite"),
    (["simulate", "slider_crank", "--initial", "q2=sqrt(-1)"], "finite real number"),
    (["ik", "slider_crank_rigid", "--motion", "q2=u_q1"], "unknown symbol 'u_q1'"),       # of t alone
    (["ik", "slider_crank_rigid", "--motion", "q2=1/(t-t)"], "not finite"),
])
def test_values_and_motions_on_the_command_line_are_checked(run, tmp_path, no_work, args, message):
    # each was a TypeError, NameError or KeyError traceback
    _assert_refused(run, tmp_path, args, message)


def test_parameters_in_command_line_values(run, tmp_path):
    code, out, _ = run("simulate", "slider_crank", "--initial", "q2=2*a2", "--duration", "0.01", "--out", "s.csv")
    names, _, table = read_csv(tmp_path / "s.csv")
    assert code == 0 and table[0, names.index("q2")] == 0.2 and "q2=0.2," in out       # a2 = 0.1 m


@pytest.mark.parametrize("name, ind", [("slider_crank", ["q1", "q4"]), ("rss_ppap", ["q1", "q2", "q3"])])
def test_symbolic_B_equals_the_numeric_B(name, ind, tmp_path_factory, monkeypatch):
    # reference: the numeric LU of Ĵ (loopdyn.partition), evaluated at an assembled configuration
    import sympy as sp
    from loopdyn.cache import cached_model
    monkeypatch.setenv("LOOPDYN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))
    model = cached_model(ld.load(ld.examples.path(name)))[0]
    q = ld.assemble(model)
    sym = model.symbolic
    values = {**{s: sp.Float(v) for s, v in model.params.items()}, **dict(zip(sym.coordinates, q)), sym.t: 0}
    B = np.array(sym.B(ind).xreplace(values).evalf(), dtype=float)
    assert np.allclose(B, ld.partition(model, q, ind).B, rtol=1e-12, atol=1e-12)     # measured ~1e-16


def test_inconsistent_initial_speed_is_refused_or_projected(run, tmp_path):
    # slider_crank_rigid holds q4 = 0, so u_q4 = 1 violates J u = 0 (residual 1.41 measured)
    _assert_refused(run, tmp_path, ["simulate", "slider_crank_rigid", "--speed", "q4=1", "--out", "p.csv"],
                    "u_q4 from 1")
    _assert_refused(run, tmp_path, ["simulate", "slider_crank_rigid", "--speed", "q4=1"], "--project")
    code, out, _ = run("simulate", "slider_crank_rigid", "--speed", "q4=1", "--project", "--duration", "0.1",
                       "--out", "p.csv")
    names, _, table = read_csv(tmp_path / "p.csv")
    assert code == 0 and "max |Δu| = 1" in out and abs(table[0, names.index("u_q4")]) < 1e-12


def test_inverse_dynamics_across_a_singular_configuration(run, tmp_path):
    # the five-bar's end-effector down its symmetry axis from y = 0.3 to 0.1 m crosses the type II
    # position y = 0.15612 m (distal links collinear; geometry as in tests/test_singular.py)
    args = ["inverse-dynamics", "five_bar", "--motion", "x=0", "--motion", "y=0.3 - 0.2*(10*t**3 - 15*t**4 + 6*t**5)",
            "--dt", "0.01", "--out", "id.csv"]
    _assert_refused(run, tmp_path, args, "crosses a singular configuration between", code=1)
    assert "pass --allow-singular" in run(*args)[2]                     # the advice names the flag
    code, out, err = run(*args, "--allow-singular")
    names, _, table = read_csv(tmp_path / "id.csv")
    assert code == 0 and "1 sample(s) at or across a singular configuration, the first at t = " in out, err
    t_flag = float(out.split("the first at t = ")[1].split(" s")[0])
    y = np.interp([t_flag - 0.01, t_flag], table[:, 0], table[:, names.index("y")])
    assert y[1] < 0.15612 < y[0]


def test_ik_to_the_workspace_boundary(run, tmp_path):
    # the five-bar's legs stretched at y = sqrt(0.45² - 0.125²) = 0.43229 m (type I), reached at t = 1 s
    args = ["ik", "five_bar", "--motion", "x=0", "--motion", "y=0.3 + (sqrt(0.45**2 - 0.125**2) - 0.3)*t",
            "--dt", "0.05", "--out", "ik.csv"]
    _assert_refused(run, tmp_path, args, "t = 1 s", code=1)
    code, out, err = run(*args, "--allow-singular")
    assert code == 0 and "1 sample(s) at or across a singular configuration, the first at t = 1 s" in out, err


def test_exploding_simulation_gives_up(run, tmp_path):
    # an input growing like exp(100 t) spins the crank ever faster: steps shrink without end, so
    # only the evaluation budget stops the run (before it had no end); the samples before are kept
    code, out, err = run("simulate", "slider_crank", "--input", "tau=exp(100*t)", "--max-nfev", "2000",
                         "--out", "x.csv")
    assert code == 1 and "gave up" in out and "max_nfev" in out and "Traceback" not in err
    names, _, table = read_csv(tmp_path / "x.csv")
    assert 0 < table[-1, 0] < 1.0 and len(table) >= 2


def test_workspace_command_writes_the_figure_and_the_grid(run, tmp_path):
    code, out, err = run("workspace", "five_bar", "--grid", "x=-0.3:0.3:61", "--grid", "y=0:0.5:51",
                         "--out", "ws.png", "--npz", "ws.npz")
    assert code == 0, err
    data = np.load(tmp_path / "ws.npz")
    ws = ld.workspace(ld.compile(ld.derive(ld.examples.five_bar())), {"x": (-0.3, 0.3, 61), "y": (0, 0.5, 51)})
    assert np.array_equal(data["reachable"], ws.reachable) and np.array_equal(data["free"], ws.free)
    assert (tmp_path / "ws.png").stat().st_size > 10_000 and f"{int(ws.reachable.sum())} of 3111 points" in out
    _assert_refused(run, tmp_path, ["workspace", "five_bar", "--grid", "x=0:1"], "COORD=LO:HI:COUNT")
    _assert_refused(run, tmp_path, ["workspace", "five_bar", "--grid", "x=-0.3:0.3:11", "--out", "ws.png"],
                    "two or three --grid axes")


def _printed_rows(out, header, count):
    """The ``count`` numeric rows printed under the line starting with ``header``."""
    lines = out.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith(header))
    return np.array([[float(v) for v in ln.split()[1:]] for ln in lines[k + 1:k + 1 + count]])


def test_jacobians_command_prints_the_api_values(run, tmp_path):
    code, out, err = run("jacobians", "five_bar", "--at", "x=0.05, y=0.3")
    assert code == 0, err
    model = ld.compile(ld.derive(ld.examples.five_bar()))
    q0 = ld.assemble(model)
    q0[:2] = 0.05, 0.3
    q = ld.assemble(model, q0, fixed=["x", "y"])
    jac, rep, dex = ld.jacobians(model, q), ld.singularity(model, q), ld.dexterity(model, q)
    # printed with 9 significant digits
    assert np.allclose(_printed_rows(out, "J_inv", 2), jac.J_inv, rtol=1e-8, atol=0)
    assert np.allclose(_printed_rows(out, "J_fwd", 2), jac.J_fwd, rtol=1e-8, atol=0)
    assert f"type I {float(rep.type1):.6g}, type II {float(rep.type2):.6g}" in out
    assert f"κ (homogenised J_inv) {float(dex.kappa):.6g}" in out and "rows theta1, theta2; columns x, y" in out
    code, out, _ = run("jacobians", "five_bar")
    assert code == 0 and "at the reference assembly" in out
    assert np.allclose(_printed_rows(out, "J_inv", 2), ld.jacobians(model, ld.assemble(model)).J_inv, rtol=1e-8)
    _assert_refused(run, tmp_path, ["jacobians", "five_bar", "--at", "theta1=0.3"],
                    "theta1 not an end-effector coordinate of 'five_bar' (end-effector coordinates: x, y)")
    _assert_refused(run, tmp_path, ["jacobians", "five_bar", "--at", "x"], "expected NAME=VALUE")
    _assert_refused(run, tmp_path, ["jacobians", "five_bar", "--at", "x=2"], "assembly did not converge", code=1)


def test_singularities_command_reports_the_crossing_and_plots(run, tmp_path):
    # down the symmetry axis from y = 0.3 to 0.1 m: the type II position y = 0.15612 m is crossed
    # (distal links collinear; geometry as in tests/test_singular.py), at t = 0.7194 s
    motion = ["--motion", "x=0", "--motion", "y=0.3 - 0.2*t", "--dt", "0.01"]
    code, out, err = run("singularities", "five_bar", *motion, "--plot", "closeness.png")
    assert code == 0, err
    model, mech = ld.compile(ld.derive(ld.examples.five_bar())), ld.examples.five_bar()
    traj = ld.Trajectory.from_expressions({"x": 0 * mech.t, "y": 0.3 - 0.2 * mech.t}, mech.t, 1.0)
    sing = ld.singularities(model, ld.inverse_kinematics(model, traj, np.round(np.arange(101) * 0.01, 12),
                                                         allow_singular=True))
    assert f"type II    closest {sing.type2.closest:.6g} at t = {sing.type2.t:.6g} s; crossings: 0.71-0.72 s" in out
    assert f"type I     closest {sing.type1.closest:.6g}" in out and "crossings: none" in out
    assert (tmp_path / "closeness.png").stat().st_size > 10_000
    _assert_refused(run, tmp_path, ["singularities", "five_bar", "--plot", "c.txt"], "give a .png or .svg or .pdf")
    _assert_refused(run, tmp_path, ["singularities", "five_bar", "--trajectory", "nope"], "no trajectory 'nope'")


def test_inverse_dynamics_reactions_columns_equal_the_api(run, tmp_path):
    code, out, err = run("inverse-dynamics", "five_bar", "--dt", "0.02", "--reactions", "--out", "r.csv",
                         "--npz", "r.npz")
    assert code == 0 and "loop chain1: max |F|" in out, err
    names, units, table = read_csv(tmp_path / "r.csv")
    model, mech = ld.compile(ld.derive(ld.examples.five_bar())), ld.examples.five_bar()
    traj = ld.Trajectory.from_spec(mech.trajectories["circle"], mech.t)
    kin = ld.inverse_kinematics(model, traj, np.round(np.arange(51) * 0.02, 12))
    reac = ld.inverse_dynamics(model, kin, reactions=True).reactions
    for loop in ("chain1", "chain2"):
        for kind, unit, value in (("F", "N", reac.force[loop]), ("M", "N m", reac.moment[loop])):
            cols = [names.index(f"{kind}_{loop}_{c}") for c in "xyz"]
            assert [units[c] for c in cols] == [unit] * 3
            assert np.allclose(table[:, cols], value, rtol=0, atol=1e-12)
    assert np.abs(table[:, [names.index(f"F_chain1_{c}") for c in "xy"]]).max() > 1.0     # not all zeros
    data = np.load(tmp_path / "r.npz")
    assert list(data["names"]) == names and np.array_equal(data["data"], table)
    code, _, _ = run("inverse-dynamics", "five_bar", "--dt", "0.02", "--out", "plain.csv")
    assert code == 0 and not any(n.startswith("F_") for n in read_csv(tmp_path / "plain.csv")[0])
    _assert_refused(run, tmp_path, ["inverse-dynamics", "five_bar", "--reactions", "--out", "r.txt"], "give a .csv")


def test_workspace_command_draws_a_3d_cloud(run, tmp_path):
    code, out, err = run("workspace", "delta", "--grid", "x=-0.2:0.2:5", "--grid", "y=-0.2:0.2:5",
                         "--grid", "z=-0.7:-0.35:4", "--out", "ws3.png")
    ws = ld.workspace(ld.compile(ld.derive(ld.examples.delta())), {"x": (-0.2, 0.2, 5), "y": (-0.2, 0.2, 5),
                                                                     "z": (-0.7, -0.35, 4)})
    assert code == 0 and f"{int(ws.reachable.sum())} of 100 points" in out, err
    assert (tmp_path / "ws3.png").stat().st_size > 10_000


def test_reaction_moment_columns_equal_the_api(run, tmp_path):
    # the four-bar closed in full pose: its rotation row R10 carries a moment about z
    code, _, err = run("inverse-dynamics", "four_bar_pose", "--motion", "theta1=1+2*t", "--dt", "0.05",
                       "--reactions", "--out", "r.csv")
    assert code == 0, err
    names, units, table = read_csv(tmp_path / "r.csv")
    model, mech = ld.compile(ld.derive(ld.examples.four_bar_pose())), ld.examples.four_bar_pose()
    traj = ld.Trajectory.from_expressions({"theta1": 1 + 2 * mech.t}, mech.t, 1.0)
    reac = ld.inverse_dynamics(model, ld.inverse_kinematics(model, traj, np.round(np.arange(21) * 0.05, 12)),
                               reactions=True).reactions
    cols = [names.index(f"M_ground_{c}") for c in "xyz"]
    assert [units[c] for c in cols] == ["N m"] * 3 and np.abs(table[:, cols[2]]).max() > 1.0
    assert np.allclose(table[:, cols], reac.moment["ground"], rtol=0, atol=1e-12)
    cols = [names.index(f"F_ground_{c}") for c in "xyz"]
    assert np.allclose(table[:, cols], reac.force["ground"], rtol=0, atol=1e-12)


def test_workspace_with_a_wrench_on_the_end_effector(run, tmp_path):
    # the static inputs balance gravity and the wrench: the NPZ equals the API's with the same wrench
    code, out, err = run("workspace", "five_bar", "--grid", "x=-0.1:0.1:5", "--grid", "y=0.25:0.35:5",
                         "--wrench", "0,0,0,0.3,-2,0", "--npz", "ws.npz")
    assert code == 0 and "static tau1 under the model's loads and the wrench" in out, err
    model = ld.compile(ld.derive(ld.examples.five_bar()))
    ws = ld.workspace(model, {"x": (-0.1, 0.1, 5), "y": (0.25, 0.35, 5)}, wrench=[0, 0, 0, 0.3, -2, 0])
    assert np.allclose(np.load(tmp_path / "ws.npz")["tau"], ws.tau, rtol=1e-12, atol=1e-12, equal_nan=True)
    _assert_refused(run, tmp_path, ["workspace", "five_bar", "--grid", "x=-0.1:0.1:5", "--wrench", "1,2"], "six numbers")

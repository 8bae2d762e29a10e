"""Model files: round trips on every built-in example, the whitelist, and located errors."""
import textwrap

import pytest
import sympy as sp

import loopdyn as ld
from loopdyn.examples import CATALOGUE
from loopdyn.io import ExpressionError, ModelFileError, dumps, loads, parse

FIELDS = ("f", "Phi_q", "J", "w", "bias", "M", "h", "Q", "U", "dissipation")


def same_equations(a, b):
    assert a.coordinates == b.coordinates and a.inputs == b.inputs
    for name in FIELDS:
        assert getattr(a, name) == getattr(b, name), name


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_load_save_round_trip(name, tmp_path):
    m = CATALOGUE[name]()
    m2 = ld.load(ld.save(m, tmp_path / f"{name}.yaml"))
    same_equations(ld.derive(m), ld.derive(m2))
    assert m2.trajectories.keys() == m.trajectories.keys() and m2.simulations.keys() == m.simulations.keys()


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_packaged_file_is_current(name):
    path = ld.examples.path(name)
    assert path.read_text().split("\n", 1)[1] == dumps(CATALOGUE[name]()), \
        "packaged model file is stale: run `python -m loopdyn.examples`"


def test_whitelist_parses_arithmetic_and_transforms():
    q, a = sp.symbols("q a", real=True)
    syms = {"q": q, "a": a}
    assert parse("-a*sin(q)**2 + 3/4", syms) == -a * sp.sin(q) ** 2 + sp.Rational(3, 4)
    T = parse("rot_z(q) * trans(a, 0, 0)", syms, transforms=True)
    assert T.matrix == (ld.rot_z(q) * ld.trans(a, 0, 0)).matrix
    assert parse("rot([0, 0, 2], q)", syms, transforms=True).matrix == ld.rot_z(q).matrix


@pytest.mark.parametrize("text, message", [
    ("__import__('os').system('touch {sentinel}')", "only plain function names"),
    ("os.system('ls')", "only plain function names"),
    ("eval('1')", "function 'eval' is not allowed"),
    ("q.__class__", "Attribute is not allowed"),
    ("[x for x in q]", "ListComp is not allowed"),
    ("lambda: 1", "Lambda is not allowed"),
    ("'text'", "only numbers"),
    ("q[0]", "Subscript is not allowed"),
    ("zz + 1", "unknown symbol 'zz'"),
    ("sin(q, a=1)", "keyword"),
    ("q if q else a", "IfExp is not allowed"),
    ("1 +", "not a valid expression"),
])
def test_whitelist_refuses_everything_else(text, message, tmp_path):
    sentinel = tmp_path / "ran"
    with pytest.raises(ExpressionError, match=message):
        parse(text.format(sentinel=sentinel), {"q": sp.Symbol("q"), "a": sp.Symbol("a")})
    assert not sentinel.exists()


BASE = """\
loopdyn: 1
name: pendulum
parameters:
  L: {value: 1.0, unit: m}
coordinates:
  th: {role: actuator, guess: 0.1, unit: rad}
frames:
  link: {parent: N, transform: 'rot_z(th)'}
bodies:
- {name: bob, frame: link, mass: 1.0, com: [L, 0, 0]}
loads:
- {type: gravity, vector: [0, -9.81, 0]}
actuators:
- {name: tau, joint: th}
"""


def test_minimal_file_loads():
    m = loads(BASE, "pendulum.yaml")
    assert m.coordinate_names() == ["th"] and ld.derive(m).M[0, 0] == 1.0 * sp.Symbol("L", real=True) ** 2


@pytest.mark.parametrize("old, new, path, line, message", [
    ("mass: 1.0", "mass: -1.0", "bodies[0].mass", 10, "non-negative"),
    ("com: [L, 0, 0]}", "com: [L, 0, 0], inertia: [[1, 2, 0], [0, 1, 0], [0, 0, 1]]}", "bodies[0].inertia", 10,
     "symmetric"),
    ("com: [L, 0, 0]}", "com: [L, 0, 0], inertia: [1, -1, 1]}", "bodies[0].inertia", 10, "semi-definite"),
    ("{name: bob,", "{name: bob, colour: red,", "bodies[0].colour", 10, "unknown key 'colour'"),
    ("parent: N", "parent: ground", "frames.link", 8, "does not exist"),
    ("'rot_z(th)'", "'rot_z(phi)'", "frames.link", 8, "unknown symbol 'phi'"),
    ("'rot_z(th)'", "'spin(th)'", "frames.link", 8, "function 'spin' is not allowed"),
    ("'rot_z(th)'", "\"__import__('os').system('echo hacked')\"", "frames.link", 8, "only plain function names"),
    ("{value: 1.0, unit: m}", "{value: .nan, unit: m}", "parameters.L", 4, "finite"),
    ("role: actuator, ", "", "coordinates.th", 6, "needs key 'role'"),
    ("{type: gravity", "{type: magnetism", "loads[0].type", 12, "load type 'magnetism'"),
])
def test_errors_name_file_key_and_line(old, new, path, line, message):
    text = BASE.replace(old, new)
    assert text != BASE
    with pytest.raises(ModelFileError, match=message) as info:
        loads(text, "pendulum.yaml")
    err = info.value
    assert (err.file, err.path, err.line) == ("pendulum.yaml", path, line)
    assert str(err).startswith(f"pendulum.yaml:{line}: {path}: ")


def test_structural_errors():
    with pytest.raises(ModelFileError, match=r"pendulum.yaml:3: YAML syntax error"):
        loads("name: x\nparameters: {a: 1\ncoordinates: [", "pendulum.yaml")
    with pytest.raises(ModelFileError, match="unknown key 'bodys'"):
        loads(BASE + "bodys: []\n", "pendulum.yaml")
    loop = BASE + "loops:\n- {a: link, b: link}\n"
    with pytest.raises(ModelFileError, match=r"loops\[0\]: loop closure between frame 'link' and itself"):
        loads(loop, "pendulum.yaml")
    traj = BASE + "trajectories:\n  swing: {duration: 1.0, motion: {psi: 'sin(t)'}}\n"
    with pytest.raises(ModelFileError, match=r"trajectories.swing: .*'psi' is not a coordinate"):
        loads(traj, "pendulum.yaml")
    with pytest.raises(ModelFileError, match="no such file"):
        ld.load("/nonexistent/model.yaml")


def test_file_expresses_everything(tmp_path):
    """Custom speeds, non-holonomic constraints, point loads, springs and force actuators survive."""
    m = ld.Mechanism("everything")
    x = m.coordinate("x", "end_effector", guess=0.6, unit="m")
    y = m.coordinate("y", "end_effector", guess=-0.8, unit="m")
    th = m.coordinate("th", "auxiliary", unit="rad")
    c = m.parameter("c", 0.3, "N s/m")
    m.frame("bob", "N", ld.trans(x, y, 0) * ld.rot_z(th))
    m.frame("anchor", "N", ld.trans(1.0, 0.5, 0))
    m.body("bob", "bob", 1.5, inertia=[[0.2, 0.01, 0], [0.01, 0.2, 0], [0, 0, 0.3]])
    m.constraint(x**2 + y**2 - 1.0, name="rod")
    m.nonholonomic_constraint({"th": 1, "x": sp.sin(th)}, rhs=0, name="odd")
    m.set_speeds(X=[[1, 0, 0], [0, 2, 0], [0, 1, 1]])
    m.spring("bob", (0, 0, 0), "anchor", (0, 0, 0), stiffness=40.0, free_length=0.5)
    m.force("bob", (-c * m.speed_symbol("x"), 0, 0), point=(0.1, 0, 0), reaction="anchor")
    m.torque("bob", (0, 0, -c * m.speed_symbol("th")))
    m.actuator("F", frame="bob", direction=(1, 0, 0), point=(0.1, 0, 0))
    m.actuator("T", frame="bob", direction=(0, 0, 1), torque=True, reaction="N")
    m.trajectory("go", {"x": 0.6 + 0.1 * sp.sin(m.t)}, 2.0)
    m.simulation("drop", 1.0, initial={"x": 0.6}, inputs={"F": sp.cos(m.t) * m.speed_symbol("y")})
    same_equations(ld.derive(m), ld.derive(ld.load(ld.save(m, tmp_path / "e.yaml"))))


def test_documented_example_loads():
    """docs/model-format.md's worked example is the packaged slider-crank file."""
    from pathlib import Path
    doc = (Path(__file__).resolve().parents[1] / "src" / "loopdyn" / "model-format.md").read_text()
    block = doc.split("```yaml\n", 1)[1].split("```", 1)[0]
    same_equations(ld.derive(loads(textwrap.dedent(block), "doc.yaml")), ld.derive(ld.examples.slider_crank()))


@pytest.mark.parametrize("old, new, path, line, first", [
    # a parameter given twice (YAML alone keeps the last value without a word)
    ("  L: {value: 1.0, unit: m}\n", "  L: {value: 1.0, unit: m}\n  L: {value: 2.0, unit: m}\n",
     "parameters.L", 5, 4),
    # a coordinate given twice
    ("  th: {role: actuator, guess: 0.1, unit: rad}\n",
     "  th: {role: actuator, guess: 0.1, unit: rad}\n  th: {role: auxiliary}\n", "coordinates.th", 7, 6),
    # a key repeated inside a flow mapping, and a top-level section repeated
    ("{value: 1.0, unit: m}", "{value: 1.0, unit: m, value: 3.0}", "parameters.L.value", 4, 4),
    ("loads:\n", "frames: {}\nloads:\n", "frames", 11, 7),
    # 1 and 1.0 are the same key once read
    ("  L: {value: 1.0, unit: m}\n", "  L: {value: 1.0, unit: m}\n  1: 2\n  1.0: 3\n", "parameters.1.0", 6, 5),
    # and so are true and yes (YAML 1.1)
    ("  L: {value: 1.0, unit: m}\n", "  L: {value: 1.0, unit: m}\n  true: 2\n  yes: 3\n", "parameters.True", 6, 5),
])
def test_duplicate_keys_are_refused(old, new, path, line, first):
    text = BASE.replace(old, new)
    assert text != BASE
    with pytest.raises(ModelFileError, match=f"duplicate key .* \\(first given on line {first}\\)") as info:
        loads(text, "pendulum.yaml")
    assert (info.value.file, info.value.path, info.value.line) == ("pendulum.yaml", path, line)


@pytest.mark.parametrize("expr, message", [
    ("L**1000", "exponent 1000 is out of range"),      # a symbol base: the format's limit is 64 whatever the base
    ("L**-65", "exponent -65 is out of range"),
    ("2**1000", "exponent 1000 is out of range"),
    ("(2**64)**64", "out of floating-point range"),    # nested powers multiply exponents
    ("L/0", "not finite or not real"),
    ("acos(2)*L", "not finite or not real"),
    ("L*1e999", "not finite"),
])
def test_expressions_out_of_range_are_refused(expr, message):
    text = BASE.replace("com: [L, 0, 0]", f"com: ['{expr}', 0, 0]")
    with pytest.raises(ModelFileError, match=message) as info:
        loads(text, "pendulum.yaml")
    assert info.value.path.startswith("bodies[0]") and info.value.line == 10
    assert str(loads(BASE.replace("com: [L, 0, 0]", "com: ['L**64/L**63', 0, 0]")).bodies[0].com[0]) == "L"


def test_binary_file_is_refused(tmp_path):
    path = tmp_path / "model.yaml"
    path.write_bytes(b"loopdyn: 1\nname: \xff\xfe\x00binary\n")
    with pytest.raises(ModelFileError, match="not a text file: byte 0xff at offset 17 is not UTF-8"):
        ld.load(path)
    path.write_bytes(b"loopdyn: 1\nname: x\x00\n")        # valid UTF-8, but not YAML text
    with pytest.raises(ModelFileError, match="YAML syntax error"):
        ld.load(path)


def test_a_new_load_type_is_one_class(tmp_path):
    """A load type defined as one class is read, written and derived with no other change: here a
    generalised force along a joint variable, which on the pendulum's angle must give the same
    equations as the equivalent base torque (0, 0, f) on the link (rot_z(th): ∂ω_z/∂u_th = 1)."""
    from dataclasses import dataclass
    from typing import ClassVar
    from loopdyn.mechanism import LOAD_TYPES, Load

    @dataclass(frozen=True)
    class JointForce(Load):
        name: str
        variable: sp.Expr
        force: sp.Expr
        KIND: ClassVar[str] = "joint_force"
        REQUIRED: ClassVar[tuple] = ("variable", "force")
        OPTIONAL: ClassVar[tuple] = ("name",)

        def generalised(self, kin):
            x = kin.sub(self.variable)
            return -kin.sub(self.force) * kin.gradient_in_u(x).T, sp.Integer(0), sp.Integer(0)

        def to_data(self, text):
            return {"name": self.name, "variable": text(self.variable), "force": text(self.force)}

        @classmethod
        def from_data(cls, spec, read):
            return cls(read.name("name", "push"), read.expr("variable"), read.expr("force"))

        def check(self, mech):
            mech._check_symbols([self.variable, self.force], f"joint force {self.name}")

    try:
        assert LOAD_TYPES["joint_force"] is JointForce
        pushed = loads(BASE.replace("loads:\n", "loads:\n- {type: joint_force, variable: th, force: '2*L'}\n"))
        assert "joint_force" in dumps(pushed)
        again = ld.load(ld.save(pushed, tmp_path / "p.yaml"))
        torqued = loads(BASE.replace("loads:\n", "loads:\n- {type: torque, frame: link, vector: [0, 0, '2*L']}\n"))
        same_equations(ld.derive(again), ld.derive(torqued))
        with pytest.raises(ModelFileError, match="unknown key 'rest' in joint_force"):
            loads(BASE.replace("loads:\n", "loads:\n- {type: joint_force, variable: th, force: 1, rest: 0}\n"))
    finally:
        del LOAD_TYPES["joint_force"]
    assert set(LOAD_TYPES) == {"gravity", "force", "torque", "spring", "joint_spring", "joint_damper", "rotary_damper",
                               "armature"}
    with pytest.raises(ld.errors.ModelError, match="expected a Load"):
        ld.Mechanism().add_load("gravity")


def test_derived_mechanism_is_a_frozen_snapshot():
    """The model keeps a deep copy of the mechanism it was derived from: editing the user's object
    afterwards leaves the model's description alone, and the snapshot itself refuses every change."""
    m = loads(BASE + "simulations:\n  drop: {duration: 1.0, initial: {th: 0.2}}\n", "pendulum.yaml")
    model = ld.derive(m)
    m.parameter("extra", 2.0)                      # the user's object stays editable
    m.body("second", "link", 3.0)
    snap = model.mechanism
    assert snap is not m and [p.name for p in snap.parameters] == ["L"] and len(snap.bodies) == 1
    assert dumps(snap) == dumps(loads(BASE + "simulations:\n  drop: {duration: 1.0, initial: {th: 0.2}}\n"))
    for edit in (lambda: snap.parameter("zz", 1.0), lambda: snap.gravity([0, 0, -1]),
                 lambda: snap.frame("f2", "N"), lambda: setattr(snap, "end_effector", "link"),
                 lambda: snap.frames.pop("link"), lambda: snap.trajectories.update(a=1),
                 lambda: snap.simulations["drop"].initial.update(th=0.0)):
        with pytest.raises(ld.errors.ModelError, match=r"was derived.*model\.mechanism\.copy\(\)"):
            edit()
    with pytest.raises(AttributeError):            # the lists are tuples
        snap.loads.append(None)
    editable = snap.copy()
    editable.parameter("zz", 1.0)
    editable.simulations["drop"].initial["th"] = 0.3
    assert snap.simulations["drop"].initial["th"] == 0.2
    assert len(editable.parameters) == 2 and len(snap.parameters) == 1
    same_equations(ld.derive(editable), model)


BOMB = "a: &a [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n" + "".join(
    f"{k}: &{k} [{', '.join([f'*{p}'] * 10)}]\n" for p, k in zip("abcdefg", "bcdefgh"))


@pytest.mark.parametrize("text, message", [
    (BASE + "speeds:\n  X: [[1, 0], [1]]\n", r"speeds.X: expected a vector or a matrix \(rows of equal length\)"),
    (BASE.replace("  th: {role: actuator, guess: 0.1, unit: rad}\n",
                  "  th: {role: actuator, guess: 0.1, unit: rad}\n  ph: {role: auxiliary}\n")
     + "speeds:\n  X: [[1, 1], [2, 2]]\n", "X is singular"),
    (BASE.replace("{name: tau, joint: th}", "{name: tau, frame: link, direction: [0, 0, 1], torque: 'no'}"),
     r"actuators\[0\].torque: expected true or false, got 'no'"),
    (BASE + "loops:\n- {a: link, b: N, components: 3}\n", "components must be 'pose', 'position' or a list"),
    (BASE + "loops:\n- {a: link, b: N, components: xy}\n", r"unknown components \['xy'\]"),
    (BASE.replace("com: [L, 0, 0]}", "com: [L, 0, 0], inertia: [1.0e+300, 1.0e+300, 1.0e+300]}"), "must be finite"),
    (BASE.replace("mass: 1.0", "mass: 'sqrt(L - 2)'"), "mass: .* is not real"),
    (BASE.replace("name: pendulum", "name: [pendulum]"), "name: expected a name, got \\[.pendulum.\\]"),
    (BASE.replace("frame: link,", "frame: [link],"),
     r"bodies\[0\].frame: expected a name, got \['link'\]"),
    (BASE + "simulations:\n  s: {duration: 1, inputs: {tau: null}}\n", r"simulations.s.inputs.tau: expected an expr"),
    (BASE + "true: 1\n", r"pendulum.yaml:15: True: unknown key True"),
    # ten values, then nine levels of ten aliases each: 10**8 values from a 400-byte file
    (BOMB, "more than 100000 values"),
])
def test_malformed_structures_are_refused(text, message):
    with pytest.raises(ModelFileError, match=message):
        loads(text, "pendulum.yaml")


def test_exponent_numbers_without_a_dot_are_numbers():
    """YAML 1.1 reads ``1e-3`` (no dot) as text; a number field takes it as the number meant."""
    m = loads(BASE.replace("guess: 0.1", "guess: 1e-3").replace("value: 1.0", "value: 2E+0"))
    assert m.coordinates[0].guess == 1e-3 and m.parameters[0].value == 2.0
    with pytest.raises(ModelFileError, match="coordinates.th.guess: expected a number, got '1e-3x'"):
        loads(BASE.replace("guess: 0.1", "guess: 1e-3x"))


def test_parse_warns_nothing():
    """Python's SyntaxWarning for '1if' or '1e' would print a stray line on the user's console."""
    import warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for text in ("1if 2 else 3", "2in [1]"):
            with pytest.raises(ExpressionError):
                parse(text, {})
    assert not caught, [str(w.message) for w in caught]

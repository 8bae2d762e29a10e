"""Joints: chain joints equal their frames written out, loops closed by a joint have the joint's
mobility and transmit the joint's loads, and the two built-in robots made of joints against
computations written here (statics by line geometry and by virtual work, inverse dynamics by
Newton–Euler)."""
import importlib
import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import loopdyn as ld
from loopdyn.examples import rpr3, stewart_gough
from loopdyn.io import ModelFileError, loads
from test_modelfile import same_equations

rpr3_module = importlib.import_module("loopdyn.examples.rpr3")      # the package's names are the functions
sg_module = importlib.import_module("loopdyn.examples.stewart_gough")


@pytest.fixture(scope="module")
def platform():
    return ld.compile(ld.derive(stewart_gough()))


@pytest.fixture(scope="module")
def planar3():
    return ld.compile(ld.derive(rpr3()))


# -- chain joints ------------------------------------------------------------------------------

def _pose(m, frame, values):
    subs = {m.symbol(k): v for k, v in values.items()}
    return np.array(m.pose(frame).matrix.xreplace(subs).evalf(), dtype=float)


def _explicit(*factors):
    T = np.eye(4)
    for kind, axis, value in factors:
        F = np.eye(4)
        a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        if kind == "R":        # Rodrigues
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            F[:3, :3] = np.eye(3) + math.sin(value) * K + (1 - math.cos(value)) * K @ K
        else:
            F[:3, 3] = value * a
        T = T @ F
    return T


X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)


@pytest.mark.parametrize("kind, kw, factors", [
    ("revolute", {"axis": (1, 2, 2)}, [("R", (1, 2, 2))]),
    ("prismatic", {"axis": "y"}, [("P", Y)]),
    ("cylindrical", {"axis": "x"}, [("P", X), ("R", X)]),
    ("planar", {"axis": "x"}, [("P", Y), ("P", Z), ("R", X)]),
    ("universal", {"axes": ("z", "x")}, [("R", Z), ("R", X)]),
    ("spherical", {}, [("R", Z), ("R", Y), ("R", X)]),
    ("free", {}, [("P", X), ("P", Y), ("P", Z), ("R", Z), ("R", Y), ("R", X)]),
])
def test_chain_joint_is_its_frame_written_out(kind, kw, factors):
    m = ld.Mechanism()
    m.frame("base", "N", ld.trans(0.1, 0, 0))
    syms = m.joint(kind, "j", "base", placement=ld.rot_z(0.3) * ld.trans(0, 0.2, 0), **kw)
    syms = syms if isinstance(syms, tuple) else (syms,)
    values = dict(zip((str(s) for s in syms), (0.4, -0.7, 1.1, 0.25, -0.35, 0.6)))
    expected = _explicit(("P", X, 0.1), ("R", Z, 0.3), ("P", Y, 0.2),
                         *((k, a, values[str(s)]) for (k, a), s in zip(factors, syms)))
    assert np.allclose(_pose(m, "j", values), expected, atol=1e-14)
    units = [c.unit for c in m.coordinates]
    assert units == ["rad" if k == "R" else "m" for k, _ in factors]
    assert [c.name for c in m.coordinates] == (["j"] if len(factors) == 1 else [f"j_{i + 1}" for i in range(len(factors))])


def test_joint_methods_and_coordinates():
    m = ld.Mechanism()
    th = m.revolute("crank", "N", "z", coordinates=["th"], role="actuator", guess=0.3, limits=(-1, 1))
    assert th == m.symbol("th") and m.coordinates[0].role == "actuator" and m.coordinates[0].limits == (-1, 1)
    a, b = m.universal("U", "crank", ("x", "y"), role=["auxiliary", "end_effector"], guess=[0.1, 0.2])
    assert [c.guess for c in m.coordinates[1:]] == [0.1, 0.2] and m.coordinates[2].role == "end_effector"
    m.coordinate("s", "auxiliary", guess=0.5, unit="m")
    assert m.prismatic("P", "U", "z", coordinates=["s"]) == m.symbol("s") and len(m.coordinates) == 4  # reused
    before = len(m.coordinates)
    for call, message in [
        (lambda: m.joint("hinge", "h"), "joint type 'hinge' is not one of"),
        (lambda: m.universal("V", "N", ("x",)), "takes 2 axes"),
        (lambda: m.revolute("R2", "N", "w"), "axis must be 'x', 'y', 'z' or a 3-vector"),
        (lambda: m.revolute("R3", "N", (0, 0, 0)), "not all zero"),
        (lambda: m.spherical("S", "N", coordinates=["p", "q"]), "has 3 coordinate"),
        (lambda: m.prismatic("P2", "N", coordinates=["s"], role="actuator"), "'s' is already declared"),
        (lambda: m.universal("W", "N", guess=[1, 2, 3]), "expected one value or a list of 2"),
        (lambda: m.revolute("R4", "nowhere"), "does not exist"),
        (lambda: m.loop("crank", "U", joint="revolute", axis=(0, 0, 1)), "axes of its frames"),
        (lambda: m.loop("crank", "U", components="position", joint="spherical"), "not both"),
        (lambda: m.loop("crank", "U", joint="gear"), "joint type 'gear' is not one of"),
    ]:
        with pytest.raises(ld.ModelError, match=message):
            call()
    assert len(m.coordinates) == before          # a refused joint declares nothing


# -- loops closed by a joint -------------------------------------------------------------------

@pytest.mark.parametrize("joint, p, rotations, translations", [
    ("spherical", 3, 3, 0), ("universal", 2, 2, 0), ("revolute", 1, 1, 0), ("cylindrical", 2, 1, 1),
    ("prismatic", 1, 0, 1), ("planar", 3, 1, 2),
])
def test_loop_joint_leaves_the_joints_freedom(joint, p, rotations, translations):
    """A free body closed on a frame of the base by a joint keeps exactly that joint's motions."""
    m = ld.Mechanism(joint)
    m.free("body", "N", coordinates=["x", "y", "z", "a", "b", "c"], role="end_effector")
    m.body("body", "body", 1.0, com=(0.1, 0.2, 0.3), inertia=(0.1, 0.2, 0.3))
    m.frame("seat", "N", ld.rot_x(0.4))
    m.frame("pin", "body", ld.rot_x(0.4))
    m.loop("seat", "pin", joint=joint)
    m.end_effector = "body"
    report = ld.mobility(ld.compile(ld.derive(m)))
    assert (report.p, report.ee_rotations, report.ee_translations) == (p, rotations, translations)


def test_prismatic_and_fixed_loops_transmit_the_load():
    """A block on a tilted rail (a prismatic loop along the rail's x), held at rest under gravity by a
    push along the rail: the rail carries the rest of the weight and the moment about its origin of
    the weight and the push.  Welded to it ('fixed'), the rail carries all of the weight's wrench."""
    weight = np.array([1.0, 0.5, -9.81]) * 2.0                    # m g [N]
    o = np.array([0.1, 0.0, 0.0])                                 # the rail's origin and orientation
    R = np.array([[1, 0, 0], [0, math.cos(0.3), -math.sin(0.3)], [0, math.sin(0.3), math.cos(0.3)]]) @ \
        np.array([[math.cos(0.2), -math.sin(0.2), 0], [math.sin(0.2), math.cos(0.2), 0], [0, 0, 1]])
    e = R[:, 0]                                                   # the rail's direction in the base
    for joint in ("prismatic", "fixed"):
        m = ld.Mechanism("rail")
        m.free("block", "N", coordinates=["x", "y", "z", "a", "b", "c"], role="end_effector")
        m.body("block", "block", 2.0, com=(0.1, 0.05, 0.2), inertia=(0.1, 0.2, 0.3))
        m.frame("rail", "N", ld.trans(*o) * ld.rot_x(0.3) * ld.rot_z(0.2))
        m.loop("rail", "block", joint=joint, axis="x" if joint == "prismatic" else None, name="guide")
        if joint == "prismatic":
            m.actuator("push", frame="block", direction=tuple(sp.Float(c, 17) for c in e))
        m.gravity(weight / 2.0)
        model = ld.compile(ld.derive(m))
        q = ld.assemble(model)
        zero = np.zeros((1, model.n))
        result = ld.inverse_dynamics(model, [0.0], q[None], zero, zero, reactions=True)
        push = result.tau[0, 0] * e if joint == "prismatic" else np.zeros(3)
        assert np.abs(push + (weight @ e) * e if joint == "prismatic" else 0).max() < 1e-12   # holds the slope
        com = q[:3] + _rotation(*q[3:6]) @ np.array([0.1, 0.05, 0.2])
        F, M = result.reactions.force["guide"][0], result.reactions.moment["guide"][0]
        assert np.abs(F - (weight + push)).max() < 1e-12, (joint, F)   # on the rail: what it holds up
        assert np.abs(M - np.cross(com - o, weight) - np.cross(q[:3] - o, push)).max() < 1e-12, (joint, M)
        assert result.reactions.residual[0] < 1e-12


# -- 6-UPS Stewart–Gough platform ---------------------------------------------------------------

def _rotation(alpha, beta, gamma):
    ca, sa, cb, sb, cg, sg = (f(v) for v in (alpha, beta, gamma) for f in (math.cos, math.sin))
    Rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    Ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    Rx = np.array([[1, 0, 0], [0, cg, -sg], [0, sg, cg]])
    return Rz @ Ry @ Rx


def _legs(pose, Rb=0.5, Rp=0.3):
    """Base points B (6, 3), platform points P (6, 3) in the base for a pose (x, y, z, α, β, γ)."""
    ring = lambda r, deg: np.array([[r * math.cos(math.radians(a)), r * math.sin(math.radians(a)), 0] for a in deg])  # noqa: E731
    B = ring(Rb, sg_module.BASE_ANGLES)
    P = pose[:3] + ring(Rp, sg_module.PLATFORM_ANGLES) @ _rotation(*pose[3:]).T
    return B, P


def _potential(pose, m_p=10.0, m_c=1.5, l_c=0.2, m_r=0.8, l_r=0.2, g=9.81):
    B, P = _legs(pose)
    s = (P - B) / np.linalg.norm(P - B, axis=1)[:, None]
    z = m_p * pose[2] + m_c * (B + l_c * s)[:, 2].sum() + m_r * (P - l_r * s)[:, 2].sum()
    return g * z


def _static(model, pose, params=None):
    """loopdyn's static inputs at a platform pose (u = u̇ = 0)."""
    q = ld.assemble(model, np.r_[pose, model.guess[6:]], fixed=list(range(6)), params=params)
    zero = np.zeros((1, model.n))
    return q, ld.inverse_dynamics(model, [0.0], q[None], zero, zero, params=params).tau[0]


POSES = [np.zeros(6) + [0, 0, 0.6, 0, 0, 0], np.array([0.05, -0.03, 0.62, 0.1, -0.08, 0.05]),
         np.array([-0.08, 0.06, 0.55, -0.2, 0.1, -0.1])]


@pytest.mark.parametrize("pose", POSES)
def test_stewart_static_forces_by_line_geometry(platform, pose):
    """Massless legs are two-force members along their lines: the 6x6 line-geometry (Plücker)
    Jacobian balances the platform's weight, Σ f_k (s_k, P_k × s_k) = (0, 0, m g, P_0 × m g e_z)."""
    massless = {"m_c": 0.0, "m_r": 0.0}
    q, tau = _static(platform, pose, massless)
    B, P = _legs(pose)
    s = (P - B) / np.linalg.norm(P - B, axis=1)[:, None]
    lines = np.vstack([s.T, np.cross(P, s).T])                   # (6, 6): column k is leg k's line
    weight = np.r_[0, 0, -10.0 * 9.81]
    f = np.linalg.solve(lines, -np.r_[weight, np.cross(pose[:3], weight)])
    assert np.abs(tau - f).max() < 1e-12                           # measured 3e-14 N of 33 N
    assert abs((tau * s[:, 2]).sum() - 10.0 * 9.81) < 1e-12       # the vertical parts carry the weight
    assert np.allclose(q[np.r_[8:24:3]], np.linalg.norm(P - B, axis=1), atol=1e-12)   # leg lengths


@pytest.mark.parametrize("pose", POSES)
def test_stewart_static_forces_by_virtual_work(platform, pose):
    """With massive legs: τᵀ δd = δU for every motion, so τ = (∂d/∂x)⁻ᵀ ∂U/∂x, with the leg lengths
    d(x) and the potential U(x) written here from the geometry (central differences)."""
    _, tau = _static(platform, pose)
    h = 1e-6
    steps = np.eye(6) * h
    lengths = lambda x: np.linalg.norm(np.subtract(*_legs(x)[::-1]), axis=1)  # noqa: E731
    dd = np.array([(lengths(pose + e) - lengths(pose - e)) / (2 * h) for e in steps]).T    # (6 legs, 6 pose)
    dU = np.array([(_potential(pose + e) - _potential(pose - e)) / (2 * h) for e in steps])
    assert np.abs(tau - np.linalg.solve(dd.T, dU)).max() < 3e-7   # the differences' error: 3e-8 N of 51 N


def test_stewart_mobility(platform):
    report = ld.mobility(platform)
    assert (report.n, report.m, report.p, report.ee_rotations, report.ee_translations) == (24, 18, 6, 3, 3)


# -- planar 3-RPR ------------------------------------------------------------------------------

def _newton_euler(par, t):
    """Leg forces τ (N, 3) and pin forces F (N, 3, 2) on the platform at times ``t`` from Newton–Euler,
    with the kinematics of every body written here from the platform's motion ('wobble') alone."""
    mp, Ip, m1, c1, I1, m2, c2, I2, g = (par[k] for k in ("m_p", "I_p", "m1", "c1", "I1", "m2", "c2", "I2", "g"))
    w = 2 * np.pi
    x, y, phi = 0.05 * np.sin(w * t), 0.03 * (1 - np.cos(w * t)), 0.2 * np.sin(w * t)
    v = np.stack([0.05 * w * np.cos(w * t), 0.03 * w * np.sin(w * t)], -1)
    a = np.stack([-0.05 * w**2 * np.sin(w * t), 0.03 * w**2 * np.cos(w * t)], -1)
    dphi, ddphi = 0.2 * w * np.cos(w * t), -0.2 * w**2 * np.sin(w * t)
    cross = lambda p, f: p[..., 0] * f[..., 1] - p[..., 1] * f[..., 0]  # noqa: E731
    perp = lambda p: np.stack([-p[..., 1], p[..., 0]], -1)  # noqa: E731
    gvec = np.array([0.0, -g])
    N = len(t)
    A = np.zeros((N, 9, 9))
    rhs = np.zeros((N, 9))
    # unknowns: F_1x F_1y F_2x F_2y F_3x F_3y (on the platform, at B_i) and τ_1..τ_3
    A[:, 0, 0:6:2] = 1
    A[:, 1, 1:6:2] = 1
    rhs[:, :2] = mp * a - mp * gvec
    rhs[:, 2] = Ip * ddphi
    for i in range(3):
        ang_a, ang_b = (math.radians(rpr3_module.BASE_ANGLES[i] + s) for s in (0, rpr3_module.OFFSET))
        A_i = rpr3_module.RA * np.array([math.cos(ang_a), math.sin(ang_a)])
        b = rpr3_module.RP * np.stack([np.cos(ang_b + phi), np.sin(ang_b + phi)], -1)   # P -> B_i
        B_i, vB = np.stack([x, y], -1) + b, v + dphi[:, None] * perp(b)
        aB = a + ddphi[:, None] * perp(b) - dphi[:, None] ** 2 * b
        e = B_i - A_i
        rho = np.linalg.norm(e, axis=-1)
        s = e / rho[:, None]
        n = perp(s)
        drho, dth = (s * vB).sum(-1), (n * vB).sum(-1) / rho
        ddrho = (s * aB).sum(-1) + rho * dth**2
        ddth = ((n * aB).sum(-1) - 2 * drho * dth) / rho
        A[:, 2, 2 * i], A[:, 2, 2 * i + 1] = -b[:, 1], b[:, 0]                 # Σ b × F = I φ̈
        r1, r2 = c1, rho - c2                                                  # centres from A_i
        a1 = r1 * (ddth[:, None] * n - dth[:, None] ** 2 * s)
        a2 = (ddrho - r2 * dth**2)[:, None] * s + (r2 * ddth + 2 * drho * dth)[:, None] * n
        # leg about A_i: the platform pushes it with -F at B_i; Σ moments = Σ (r × m a + I θ̈)
        row = 3 + 2 * i
        A[:, row, 2 * i], A[:, row, 2 * i + 1] = e[:, 1], -e[:, 0]            # (B - A) × (-F)
        p1, p2 = r1 * s, r2[:, None] * s
        rhs[:, row] = (cross(p1, m1 * (a1 - gvec)) + cross(p2, m2 * (a2 - gvec)) + (I1 + I2) * ddth)
        # piston along the leg: τ - F·s + m2 g·s = m2 a2·s
        A[:, row + 1, 2 * i], A[:, row + 1, 2 * i + 1] = -s[:, 0], -s[:, 1]
        A[:, row + 1, 6 + i] = 1
        rhs[:, row + 1] = m2 * (a2 * s).sum(-1) - m2 * (gvec * s).sum(-1)
    sol = np.linalg.solve(A, rhs[..., None])[..., 0]
    return sol[:, 6:], sol[:, :6].reshape(N, 3, 2)


def test_rpr3_inverse_dynamics_equals_newton_euler(planar3):
    spec = planar3.symbolic.mechanism.trajectories["wobble"]
    kin = ld.inverse_kinematics(planar3, ld.Trajectory.from_spec(spec, planar3.symbolic.t), np.linspace(0, 1, 201))
    result = ld.inverse_dynamics(planar3, kin, reactions=True)
    tau, F = _newton_euler({p.name: p.value for p in planar3.symbolic.mechanism.parameters}, kin.t)
    scale = np.abs(tau).max()
    assert np.abs(result.tau - tau).max() < 1e-12 * scale          # measured 1e-13 of 26 N
    for i in range(3):     # the loop's reaction on the leg (frame a) is minus the pin force on the platform
        assert np.abs(result.reactions.force[f"leg{i + 1}"][:, :2] + F[:, i]).max() < 1e-12 * scale
    assert np.abs(result.tau).max() > 1.0       # the motion and gravity load the legs


def test_rpr3_command_line_inputs_equal_newton_euler(tmp_path, monkeypatch, capsys):
    """``loopdyn inverse-dynamics rpr3`` writes the inputs Newton–Euler gives at the CSV's times."""
    from loopdyn.cli import main
    from loopdyn.io import read_csv
    monkeypatch.chdir(tmp_path)
    assert main(["inverse-dynamics", "rpr3", "--out", "id.csv", "--quiet"]) == 0
    names, units, rows = read_csv(tmp_path / "id.csv")
    col = {n: rows[:, i] for i, n in enumerate(names)}
    tau, _ = _newton_euler({p.name: p.value for p in rpr3().parameters}, col["t"])
    assert units[names.index("f1")] == "N" and len(col["t"]) == 1001
    assert np.abs(np.stack([col[f"f{i}"] for i in (1, 2, 3)], -1) - tau).max() < 1e-11 * np.abs(tau).max()


def test_rpr3_mobility(planar3):
    report = ld.mobility(planar3)
    assert (report.n, report.m, report.p, report.ee_rotations, report.ee_translations) == (9, 6, 3, 1, 2)
    assert len(report.vanishing) == 9          # z and the two axis rows of each planar revolute loop


# -- model files: joints and repeat ------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[1]


def _block(path, heading):
    """The first YAML block after ``heading`` in a document."""
    text = path.read_text().split(heading, 1)[1]
    return text.split("```yaml\n", 1)[1].split("```", 1)[0]


@pytest.mark.parametrize("document, heading, build", [
    ("README.md", "## Joints", stewart_gough), ("docs/model-format.md", "## Repetition", rpr3)])
def test_documented_joint_files_are_the_examples(document, heading, build):
    """The screens of YAML in the README and the format document derive the examples' equations."""
    text = _block(ROOT / document, heading)
    assert len(text.splitlines()) < 60
    m = loads(text, "doc.yaml")
    same_equations(ld.derive(m), ld.derive(build()))
    assert [c.guess for c in m.coordinates] == [c.guess for c in build().coordinates]


JOINTS = """\
loopdyn: 1
name: arm
parameters:
  L: 0.5
joints:
- {type: revolute, name: elbow, parent: upper_end, coordinates: [b]}
- {type: revolute, name: shoulder, parent: N, coordinates: [a], role: actuator, guess: 0.1}
frames:
  upper_end: {parent: shoulder, transform: 'trans(L, 0, 0)'}
  hand: {parent: elbow, transform: 'trans(L + 0*b, 0, 0)'}
bodies:
- {name: hand, frame: hand, mass: 1.0}
"""


def test_frames_and_joints_in_any_order():
    m = loads(JOINTS, "arm.yaml")
    assert m.coordinate_names() == ["b", "a"]                           # the joints' coordinates first
    assert list(m.frames) == ["shoulder", "upper_end", "elbow", "hand"]  # each as soon as its parent exists
    a, b = m.symbol("a"), m.symbol("b")
    L = m.symbol("L")
    expected = ld.rot_z(a) * ld.trans(L, 0, 0) * ld.rot_z(b) * ld.trans(L, 0, 0)
    assert sp.simplify(m.pose("hand").matrix - expected.matrix) == sp.zeros(4, 4)
    assert m.coordinates[1].role == "actuator" and m.coordinates[0].role == "auxiliary"


REPEAT = """\
loopdyn: 1
name: fan
parameters:
  L: 0.5
repeat:
- for: {k: [1, 2, 3], ang: [0, 2*pi/3, 4*pi/3]}
  joints:
  - {type: revolute, name: 'blade{k}', parent: N, placement: 'rot_z({ang})', coordinates: ['q{k}']}
  frames:
    'tip{k}': {parent: 'blade{k}', transform: 'trans(L, 0, 0)'}
  bodies:
  - {name: 'm{k}', frame: 'tip{k}', mass: 1.0}
  actuators:
  - {name: 'tau{k}', joint: 'q{k}'}
"""


def test_repeat_makes_one_entry_per_value():
    m = loads(REPEAT, "fan.yaml")
    assert m.coordinate_names() == ["q1", "q2", "q3"] and [a.name for a in m.actuators] == ["tau1", "tau2", "tau3"]
    q2 = m.symbol("q2")
    assert m.frames["blade2"].transform.matrix == (ld.rot_z(2 * sp.pi / 3) * ld.rot_z(q2)).matrix


@pytest.mark.parametrize("old, new, path, line, message", [
    ("'q{k}'", "'q{j}'", "repeat[0].joints[0]", 8, r"\{j\} is not one of the repeat's values \(k, ang\)"),
    ("ang: [0, 2*pi/3, 4*pi/3]", "ang: [0, 2*pi/3]", "repeat[0].for", 6, "one value per repetition"),
    ("ang: [0, 2*pi/3, 4*pi/3]", "ang: [0, [1], 2]", "repeat[0].for.ang", 6, "numbers or expressions"),
    ("  bodies:", "  colour: red\n  bodies:", "repeat[0].colour", 11, "unknown key 'colour' in repeat"),
    ("placement: 'rot_z({ang})'", "placement: 'rot_z({ang}) * os.system(1)'", "repeat[0].joints[0]", 8,
     "only plain function names"),
    ("type: revolute", "type: hinge", "repeat[0].joints[0]", 8, "joint type 'hinge'"),
])
def test_repeat_errors_name_the_block(old, new, path, line, message):
    text = REPEAT.replace(old, new)
    assert text != REPEAT
    with pytest.raises(ModelFileError, match=message) as info:
        loads(text, "fan.yaml")
    assert (info.value.path, info.value.line) == (path, line)



def _rsur():
    """A spatial R-S-U-R four-bar: a crank (revolute about z), a coupler on a ball joint at its tip,
    closed on a rocker (revolute about a tilted axis) by a universal joint: n = 5, m = 4, p = 1."""
    m = ld.Mechanism("rsur")
    m.revolute("crank", "N", "z", coordinates=["th"], role="actuator", guess=0.3)
    m.frame("crank_tip", "crank", ld.trans(0.1, 0, 0))
    m.spherical("coupler", "crank_tip", guess=[0.65, -0.32, -2.32])
    m.frame("coupler_end", "coupler", ld.trans(0.35, 0, 0))
    m.revolute("rocker", "N", "z", ld.trans(0.3, 0.1, 0.1) * ld.rot_y(sp.pi / 4), coordinates=["psi"], guess=1.65)
    m.frame("rocker_end", "rocker", ld.trans(0.2, 0, 0))
    m.loop("coupler_end", "rocker_end", joint="universal", axes=("y", "z"), name="U")   # y of a ⊥ z of b
    for body, length in (("crank", 0.1), ("coupler", 0.35)):
        m.body(body, body, 1.0, com=(length / 2, 0, 0), inertia=(1e-4, length**2 / 12, length**2 / 12))
    m.body("rocker", "rocker", 0.5, com=(0.1, 0, 0), inertia=(5e-5, 0.2**2 / 24, 0.2**2 / 24))
    m.gravity((0, 0, -9.81))
    return m


def test_universal_loop_joint_in_motion():
    """Free motion of the R-S-U-R under gravity: energy is conserved, and along the run the two
    frames keep coincident origins and perpendicular axes (y of a, z of b), read from their
    rotations and positions (not from the loop's rows)."""
    model = ld.compile(ld.derive(_rsur()))
    report = ld.mobility(model)
    assert (report.n, report.m, report.p) == (5, 4, 1)
    q0 = ld.assemble(model, fixed=["th"])
    u0 = ld.velocities(model, q0, [6.0], ["th"])
    r = ld.simulate(model, (0, 1), q0, u0, t_eval=np.linspace(0, 1, 201))
    assert r.success, r.message
    T, U, _ = model.energy(r.q, r.u)
    E = T + U
    assert np.abs(E - E[0]).max() < 5e-10 * np.abs(E).max()            # measured 4e-11
    R = model.rotations(r.q)
    Ra, Rb = (R[:, model.rotation_frames.index(f)] for f in ("coupler_end", "rocker_end"))
    assert np.abs(np.einsum("ni,ni->n", Ra[:, :, 1], Rb[:, :, 2])).max() < 1e-13   # measured 3e-16
    P = model.points(r.q)
    pa, pb = (P[:, model.point_names.index(f)] for f in ("coupler_end", "rocker_end"))
    assert np.abs(pa - pb).max() < 1e-13
    assert np.ptp(r.q[:, 0]) > 1.0                                      # it moved

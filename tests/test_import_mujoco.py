"""MJCF through MuJoCo's own parser (``loopdyn.from_mujoco``), checked against MuJoCo as an
independent engine and against the import through Pinocchio's parser.

* tests/data/features.xml, a tree (free root, a body with three joints at anchors, a skew axis,
  a reference angle, springs, dampers, rotors, a ball with damping, full and turned inertials,
  motors, tilted gravity): the centres of mass where MuJoCo's kinematics puts them, and loopdyn's
  ``M`` and ``h`` equal MuJoCo's ``mj_fullM`` and ``qfrc_bias - qfrc_spring - qfrc_damper`` mapped
  to loopdyn's speeds, at random states;
* tests/data/loops.xml (a connect, a weld, a joint equality): the same, and configurations
  loopdyn assembles satisfy MuJoCo's equality constraints, whose Jacobian spans loopdyn's rows;
* the RSSR: the same equations as through Pinocchio; Cassie: the same description (frames,
  inertias, closures) as through Pinocchio, plus what only MuJoCo's parser keeps (springs, the
  achilles rods' damping, the motors).
"""
from pathlib import Path

import numpy as np
import pytest

import loopdyn as ld

from import_reference import mujoco_dynamics, mujoco_state

mujoco = pytest.importorskip("mujoco")   # in the test extra: never skipped in CI
DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module", params=["features", "loops"])
def imported(request):
    path = DATA / f"{request.param}.xml"
    mech = ld.from_mujoco(path)
    return request.param, mech, ld.compile(ld.derive(mech)), mujoco.MjModel.from_xml_path(str(path))


def _random_states(model, rng, count=4):
    for _ in range(count):
        q = model.guess + 0.6 * rng.normal(size=model.n)
        yield q, rng.normal(size=model.n)


def test_structure():
    f = ld.from_mujoco(DATA / "features.xml")
    assert [c.name for c in f.coordinates] == [*(f"root_{k}" for k in range(1, 7)), "turn", "reach", "tilt",
                                               "wrist_1", "wrist_2", "wrist_3", "wag"]
    assert [a.name for a in f.actuators] == ["tau_wag_motor", "tau_tilt_motor"]
    kinds = sorted(type(x).__name__ for x in f.loads)
    assert kinds == ["Armature", "Armature", "Gravity", "JointDamper", "JointDamper", "JointDamper", "JointSpring",
                     "JointSpring", "RotaryDamper"]
    loops = ld.from_mujoco(DATA / "loops.xml")
    assert [(lp.name, lp.joint) for lp in loops.loops] == [("four_bar", None), ("weld", "fixed")]
    assert [c.name for c in loops.constraints] == ["coupling"]
    assert ld.mobility(ld.compile(ld.derive(loops))).p == 2


def test_centres_of_mass_where_mujoco_puts_them(imported):
    _, mech, model, mj = imported
    d = mujoco.MjData(mj)
    bodies = {mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, b): b for b in range(1, mj.nbody)}
    rng = np.random.default_rng(5)
    worst = 0.0
    for q, u in _random_states(model, rng):
        d.qpos[:] = mujoco_state(mj, q, u)[0]
        mujoco.mj_kinematics(mj, d)
        P = model.points(q)
        for body in mech.bodies:
            worst = max(worst, abs(P[model.point_names.index(f"{body.name}*")] - d.xipos[bodies[body.name]]).max())
    assert worst < 1e-14, worst


def test_dynamics_equal_mujoco(imported):
    _, _, model, mj = imported
    rng = np.random.default_rng(6)
    worst = {"M": 0.0, "h": 0.0}
    for q, u in _random_states(model, rng):
        qpos, qvel, S, Sd, _ = mujoco_state(mj, q, u)
        Mm, bias, passive, _ = mujoco_dynamics(mj, qpos, qvel)
        M, h = model.dynamics(q, u)[:2]
        worst["M"] = max(worst["M"], abs(M - S.T @ Mm @ S).max())
        worst["h"] = max(worst["h"], abs(h - S.T @ (Mm @ Sd + bias - passive)).max())
    assert worst["M"] < 1e-13 and worst["h"] < 1e-12, worst


def test_assembled_configurations_satisfy_mujocos_equalities():
    """loops.xml: configurations loopdyn assembles (the crank moved) leave MuJoCo's equality
    residuals at rounding, and MuJoCo's equality Jacobian (mapped) has loopdyn's rows' span."""
    path = DATA / "loops.xml"
    model, mj = ld.compile(ld.derive(ld.from_mujoco(path))), mujoco.MjModel.from_xml_path(str(path))
    worst_pos = worst_span = 0.0
    for crank, hinge in ((0.9, 0.0), (1.1, 0.3), (0.6, -0.4)):
        q0 = model.guess.copy()
        q0[model.index(["a1", "b2"])] = crank, hinge
        q = ld.assemble(model, q0, fixed=["a1", "b2"])
        qpos, _, S, _, _ = mujoco_state(mj, q, np.zeros(model.n))
        d = mujoco_dynamics(mj, qpos, np.zeros(mj.nv))[3]
        rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        worst_pos = max(worst_pos, abs(d.efc_pos[rows]).max())
        J, Jm = model.velocity(q)[0], d.efc_J.reshape(d.nefc, mj.nv)[rows] @ S
        P = np.eye(model.n) - np.linalg.pinv(J) @ J            # projector on loopdyn's null space
        worst_span = max(worst_span, abs(Jm @ P).max())
    assert worst_pos < 1e-12 and worst_span < 1e-12, (worst_pos, worst_span)


def test_rssr_equals_the_import_through_pinocchio():
    a = ld.compile(ld.derive(ld.from_mujoco(DATA / "rssr.xml")))
    b = ld.compile(ld.derive(ld.load_mjcf(DATA / "rssr.xml")))
    assert a.coordinate_names == b.coordinate_names
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(4):
        q, u = rng.normal(size=5), rng.normal(size=5)
        for x, y in zip(a.dynamics(q, u)[:2], b.dynamics(q, u)[:2]):
            worst = max(worst, abs(x - y).max())
        worst = max(worst, abs(a.position(q)[0] - b.position(q)[0]).max())
    assert worst < 1e-14, worst


def _moving(mech, frame):
    """The frame ``frame`` moves with: itself if its placement holds a coordinate, else its parent's."""
    while frame != "N" and not mech.frames[frame].transform.free_symbols:
        frame = mech.frames[frame].parent
    return frame


def _poses(mech, qv) -> dict:
    """Base poses (4, 4) of every frame at coordinates ``qv``: each local transform evaluated, then
    composed down the chains (numbers, nothing derived)."""
    values = {c.symbol: float(x) for c, x in zip(mech.coordinates, qv)}
    poses = {"N": np.eye(4)}
    for name, frame in mech.frames.items():       # parents are declared first
        local = np.array(frame.transform.matrix.xreplace(values).evalf(), dtype=float)
        poses[name] = poses[frame.parent] @ local
    return poses


def _inertials(mech, q_values):
    """Per moving frame (its bodies merged, as a parser merges bodies welded to their parents):
    mass, base position of the centre of mass and base-frame central inertia, at each configuration."""
    out = []
    for qv in q_values:
        poses, groups = _poses(mech, qv), {}
        for b in mech.bodies:
            T = poses[b.frame]
            c = T[:3, :3] @ np.array(b.com, dtype=float).ravel() + T[:3, 3]
            I = T[:3, :3] @ np.array(b.inertia, dtype=float) @ T[:3, :3].T
            groups.setdefault(_moving(mech, b.frame), []).append((float(b.mass), c, I))
        merged = {}
        for key, parts in groups.items():
            m = sum(p[0] for p in parts)
            c = sum(p[0] * p[1] for p in parts) / m
            I = sum(p[2] + p[0] * ((p[1] - c) @ (p[1] - c) * np.eye(3) - np.outer(p[1] - c, p[1] - c)) for p in parts)
            merged[key] = np.r_[m, c, I.ravel()]
        out.append(merged)
    return out


def test_cassie_description_equals_the_import_through_pinocchio():
    """Cassie (pelvis held): the same coordinates, bodies (mass, centre and inertia in the base at
    random configurations) and closure anchors; MuJoCo's parser adds the knee and heel springs,
    the achilles rods' damping and the ten motors."""
    cassie = DATA / "cassie" / "cassie.xml"
    a, b = ld.from_mujoco(cassie, fix_base=True), ld.load_mjcf(cassie, fix_base=True)
    assert [c.name for c in a.coordinates] == [c.name for c in b.coordinates]
    rng = np.random.default_rng(8)
    qs = [rng.normal(size=len(a.coordinates)) for _ in range(3)]
    worst = 0.0
    for x, y in zip(_inertials(a, qs), _inertials(b, qs)):
        assert sorted(x) == sorted(y)
        worst = max(worst, max(abs(x[k] - y[k]).max() for k in x))
    assert worst < 1e-12, worst
    anchors = [np.array(sorted(tuple(_poses(m, qs[0])[f][:3, 3]) for lp in m.loops for f in (lp.frame_a, lp.frame_b)))
               for m in (a, b)]
    assert abs(anchors[0] - anchors[1]).max() < 1e-12
    extra = sorted(type(x).__name__ for x in a.loads if type(x).__name__ in ("JointSpring", "RotaryDamper"))
    assert extra == ["JointSpring"] * 4 + ["RotaryDamper"] * 2 and len(a.actuators) == 10 and not b.actuators


REFUSED = {
    "tendon": ("""<mujoco><worldbody><body><joint name="j1"/><geom size=".1"/></body><body pos="1 0 0">
                <joint name="j2"/><geom size=".1"/></body></worldbody><tendon><fixed name="t"><joint joint="j1" coef="1"/>
                </fixed></tendon><equality><tendon tendon1="t"/></equality></mujoco>""", "tendon equality is not imported"),
    "servo": ("""<mujoco><worldbody><body><joint name="j"/><geom size=".1"/></body></worldbody>
               <actuator><position name="servo" joint="j" kp="10"/></actuator></mujoco>""", "actuator 'servo': only motors"),
    "friction": ("""<mujoco><worldbody><body><joint name="j" frictionloss="0.1"/><geom size=".1"/></body></worldbody>
                  </mujoco>""", "joint 'j': friction loss"),
    "mesh_inertia": ("""<mujoco><asset><mesh name="m" file="missing.stl"/></asset><worldbody><body><joint/>
                      <geom type="mesh" mesh="m"/></body></worldbody></mujoco>""", "missing.stl"),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_what_is_not_imported_is_refused_by_name(case, tmp_path):
    text, message = REFUSED[case]
    path = tmp_path / f"{case}.xml"
    path.write_text(text)
    with pytest.raises(ld.ModelError, match=message):
        ld.from_mujoco(path)


def test_actuators_false_leaves_them_out(tmp_path):
    path = tmp_path / "servo.xml"
    path.write_text(REFUSED["servo"][0])
    assert not ld.from_mujoco(path, actuators=False).actuators


@pytest.mark.parametrize("name", ["five_bar", "rssr"])
def test_saved_mjcf_compiles_with_loopdyns_dynamics(name, tmp_path):
    """``save_mjcf``: MuJoCo compiles the file; at tree states its ``M`` and bias, mapped by the
    joints' linear map ``qpos = A q``, equal loopdyn's; at the keyframe (an assembled ``q``) its
    equality residuals are rounding."""
    mech = ld.examples.five_bar() if name == "five_bar" else ld.load_mjcf(DATA / "rssr.xml")
    model = ld.compile(ld.derive(mech))
    q0 = ld.assemble(model)
    path = ld.save_mjcf(mech, tmp_path / f"{name}.xml", q=q0)
    mj = mujoco.MjModel.from_xml_path(str(path))
    assert mj.neq == len(mech.loops) and mj.nkey == 1
    A = ld.io.mujoco_model.joint_map(mech)
    assert A.shape == (mj.nv, model.n)
    rng = np.random.default_rng(9)
    worst = 0.0
    for _ in range(4):
        q, u = model.guess + rng.normal(size=model.n), rng.normal(size=model.n)
        Mm, bias, passive, _ = mujoco_dynamics(mj, A @ q, A @ u)
        M, h = model.dynamics(q, u)[:2]
        worst = max(worst, abs(M - A.T @ Mm @ A).max(), abs(h - A.T @ (bias - passive)).max())
    assert worst < 1e-12, worst                 # measured 5e-14 (boundmass 1e-14 kg on the massless frames)
    d = mujoco_dynamics(mj, mj.key_qpos[0], np.zeros(mj.nv))[3]
    assert abs(d.efc_pos[d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY]).max() < 1e-12


def test_model_file_keeps_what_mujoco_read(tmp_path):
    """Springs, dampers (a ball's rotary damper too), rotors, motors and the free root survive a
    model file: it reads back as the same description (equal cache keys)."""
    mech = ld.from_mujoco(DATA / "features.xml")
    assert ld.cache.key(ld.load(ld.save(mech, tmp_path / "features.yaml"))) == ld.cache.key(mech)

"""MJCF import through Pinocchio's parser, checked against Pinocchio's own dynamics.

The spatial RSSR (tests/data/rssr.xml: a crank with damping and armature, a rod on a ball joint,
a rocker, closed by a ``connect`` equality) is read by Pinocchio; loopdyn's mass matrix, ``h``
and constraint Jacobian at random states equal Pinocchio's CRBA, RNEA and point-anchor Jacobian
mapped to loopdyn's speeds (Euler-angle rates ``θ̇`` of the ball: ``ω_body = E(θ) θ̇``), and its
closed-loop inverse dynamics equals Pinocchio's balance solved for the inputs.  The CLI reads an
MJCF file as a model and reports what it cannot read in one line.
"""
from pathlib import Path

import numpy as np
import pytest

import loopdyn as ld

from import_reference import E_ZYX, EDOT_ZYX, R_ZYX, closed_loop_inputs, closure_jacobian, quaternion_xyzw, symmetric

pin = pytest.importorskip("pinocchio")   # in the test extra: never skipped in CI
RSSR = Path(__file__).parent / "data" / "rssr.xml"


@pytest.fixture(scope="module")
def rssr():
    mech = ld.load_mjcf(RSSR, actuated=["crank"])
    mech.actuator("spin", joint=mech.symbol("rod_3"))      # the rod's spin about its own axis (x)
    model = ld.compile(ld.derive(mech))
    pmodel, points, _ = pin.buildModelAndConstraintsFromMJCF(str(RSSR))
    return mech, model, pmodel, list(points)


def _pinocchio_state(th, thd):
    """Pinocchio's ``q`` (quaternion for the ball), ``v``, the map ``S`` (v = S q̇) and ``Ṡ q̇``."""
    ball, ballrate = th[1:4], thd[1:4]
    q = np.r_[th[0], quaternion_xyzw(R_ZYX(ball)), th[4]]
    S = np.eye(5)
    S[1:4, 1:4] = E_ZYX(ball)
    Sd = np.zeros(5)
    Sd[1:4] = np.ravel(EDOT_ZYX(ball, ballrate))
    return q, S @ thd, S, Sd


def test_rssr_structure(rssr):
    mech, model, _, _ = rssr
    assert model.coordinate_names == ["crank", "rod_1", "rod_2", "rod_3", "rocker"]
    assert len(mech.loops) == 1 and mech.loops[0].components == ("a.x", "a.y", "a.z")
    assert ld.mobility(model).p == 2          # the crank and the rod's spin about its own axis


def test_rssr_dynamics_equal_pinocchio(rssr):
    _, model, pmodel, _ = rssr
    data = pmodel.createData()
    rng = np.random.default_rng(4)
    D = np.asarray(pmodel.damping)
    worst = 0.0
    for _ in range(5):
        th, thd, thdd = rng.normal(size=5) * 0.7, rng.normal(size=5), rng.normal(size=5)
        q, v, S, Sd = _pinocchio_state(th, thd)
        Mp = symmetric(pin.crba(pmodel, data, q))
        nle = pin.nonLinearEffects(pmodel, data, q, v)
        M, h = model.dynamics(th, thd)[:2]
        M_ref = S.T @ Mp @ S                              # kinetic energy in θ̇: ½ θ̇ᵀ Sᵀ M S θ̇
        h_ref = S.T @ (Mp @ Sd + nle + D * v)             # rotor and damping forces on v
        worst = max(worst, abs(M - M_ref).max(), abs(h - h_ref).max())
    assert worst < 1e-14, worst                          # measured 3e-16


def test_rssr_inverse_dynamics_equal_pinocchio(rssr):
    """τ of the crank and the rod's spin for a consistent state, from loopdyn's eq. (19) and from
    Pinocchio's ``Sᵀ(M v̇ + nle + D v) = Q τ + (J_c S)ᵀ λ`` solved for τ and λ together."""
    _, model, pmodel, points = rssr
    data = pmodel.createData()
    ind = ["crank", "rod_3"]
    q0 = ld.assemble(model, np.array([0.4, 0.1, -0.1, 0.3, 0.0]), fixed=ind)
    u = ld.velocities(model, q0, [1.3, -0.4], ind)
    ud = ld.accelerations(model, q0, u, [0.5, 2.0], ind)
    tau = ld.inverse_dynamics(model, np.zeros(1), q0[None], u[None], ud[None]).tau[0]
    q, v, S, Sd = _pinocchio_state(q0, u)
    Mp = symmetric(pin.crba(pmodel, data, q))
    nle = pin.nonLinearEffects(pmodel, data, q, v)
    Jc = closure_jacobian(pmodel, data, points, q) @ S
    J = model.velocity(q0)[0]
    assert np.linalg.matrix_rank(np.vstack([J, Jc]), 1e-9) == np.linalg.matrix_rank(J, 1e-9) == 3
    assert abs(Jc @ u).max() < 1e-12                      # loopdyn's speeds close Pinocchio's loop
    Q = np.zeros((5, 2))
    Q[0, 0] = Q[3, 1] = 1.0                               # τ along the crank and along rod_3
    ref = closed_loop_inputs(S.T @ (Mp @ (S @ ud + Sd) + nle + np.asarray(pmodel.damping) * v), Q, Jc)
    assert abs(tau - ref).max() < 1e-13 * max(1.0, abs(ref).max())


def test_cli_info_and_convert(tmp_path, capsys, monkeypatch):
    """``loopdyn info robot.xml`` reports the mobility; ``convert`` writes a model file that reads
    back as the same description (the rotor and the dampers kept; equal cache keys)."""
    from loopdyn.cli import main
    monkeypatch.setenv("LOOPDYN_CACHE", str(tmp_path / "cache"))
    assert main(["info", str(RSSR), "--quiet"]) == 0
    assert "degrees of freedom p = 2" in capsys.readouterr().out
    out = tmp_path / "rssr.yaml"
    assert main(["convert", str(RSSR), str(out)]) == 0
    text = out.read_text()
    assert "type: armature" in text and text.count("type: joint_damper") == 2
    assert ld.cache.key(ld.load(out)) == ld.cache.key(ld.load_mjcf(RSSR))


BROKEN = {
    "missing.xml": None,
    "broken.xml": "<mujoco><worldbody><body name='a'><joint type='hinge'/></worldbody>",
    "planar.urdf": """<robot name="p"><link name="a"/><link name="b"><inertial><mass value="1"/>
        <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
        <joint name="slide_turn" type="planar"><parent link="a"/><child link="b"/></joint></robot>""",
    "two_hinges.xml": """<mujoco><worldbody><body name="a"><joint name="h1" axis="0 0 1"/>
        <joint name="h2" axis="0 1 0"/><geom size="0.1"/></body></worldbody></mujoco>""",
}


@pytest.mark.parametrize("name", sorted(BROKEN))
@pytest.mark.parametrize("command", ["info", "convert"])
def test_cli_bad_files_one_line(name, command, tmp_path, capsys):
    """A missing file, XML that does not parse and a joint loopdyn has no word for: exit 2 (bad
    input), one line on stderr naming the file or the joint, no traceback, nothing written."""
    from loopdyn.cli import main
    path = tmp_path / name
    if BROKEN[name] is not None:
        path.write_text(BROKEN[name])
    out = tmp_path / "out.yaml"
    assert main([command, str(path), *([str(out)] if command == "convert" else []), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err
    assert name in err or "slide_turn" in err or "h1" in err
    assert not out.exists()

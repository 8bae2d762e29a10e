"""MJCF import through Pinocchio's parser, checked against Pinocchio's own dynamics.

The spatial RSSR (tests/data/rssr.xml: a crank with damping and armature, a rod on a ball joint,
a rocker, closed by a ``connect`` equality) is read by Pinocchio; loopdyn's mass matrix, ``h``
and constraint Jacobian at random states equal Pinocchio's CRBA, RNEA and point-anchor Jacobian
mapped to loopdyn's speeds (Euler-angle rates ``θ̇`` of the ball: ``ω_body = E(θ) θ̇``).
"""
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import loopdyn as ld

pin = pytest.importorskip("pinocchio")   # in the test extra: never skipped in CI
RSSR = Path(__file__).parent / "data" / "rssr.xml"
CASSIE = Path(__file__).parent / "data" / "cassie" / "cassie.xml"   # MuJoCo Menagerie, MIT (SOURCE.md)


def _euler_maps():
    """``R(a, b, c) = R_z R_y R_x``, ``E`` with ``ω_body = E θ̇`` and ``Ė θ̇``, from ``Rᵀ Ṙ``."""
    th, thd = sp.symbols("a b c", real=True), sp.symbols("ad bd cd", real=True)
    R = sp.rot_axis3(-th[0]) * sp.rot_axis2(-th[1]) * sp.rot_axis1(-th[2])   # sympy's rot_axis is passive
    Rd = sum((R.diff(x) * xd for x, xd in zip(th, thd)), sp.zeros(3, 3))
    W = R.T * Rd
    w = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
    E = w.jacobian(thd)
    Edot_thd = sum((w.diff(x) * xd for x, xd in zip(th, thd)), sp.zeros(3, 1))
    return (sp.lambdify([th], R), sp.lambdify([th], E), sp.lambdify([th, thd], Edot_thd))


@pytest.fixture(scope="module")
def rssr():
    mech = ld.load_mjcf(RSSR, actuated=["crank"])
    mech.actuator("spin", joint=mech.symbol("rod_3"))      # the rod's spin about its own axis (x)
    model = ld.compile(ld.derive(mech))
    pmodel, points, frames = pin.buildModelAndConstraintsFromMJCF(str(RSSR))
    return mech, model, pmodel, list(points)


def _pinocchio_state(th, thd):
    """Pinocchio's ``q`` (quaternion for the ball), ``v``, the map ``S`` (v = S q̇) and ``Ṡ q̇``."""
    Rf, Ef, Edf = _euler_maps()
    ball, ballrate = th[1:4], thd[1:4]
    quat = pin.Quaternion(np.asarray(Rf(ball), float)).coeffs()       # x, y, z, w
    q = np.r_[th[0], quat, th[4]]
    S = np.eye(5)
    S[1:4, 1:4] = Ef(ball)
    Sd = np.zeros(5)
    Sd[1:4] = np.ravel(Edf(ball, ballrate))
    return q, S @ thd, S, Sd


def test_cassie_imports():
    """Cassie (MJCF, MuJoCo Menagerie; meshes absent): the tree, inertias, armature, damping and
    the four ``connect`` closures as Pinocchio reads them."""
    pmodel, points, _ = pin.buildModelAndConstraintsFromMJCF(str(CASSIE))
    floating = ld.load_mjcf(CASSIE)
    fixed = ld.load_mjcf(CASSIE, fix_base=True)
    assert len(floating.coordinates) == pmodel.nv == 32 and len(fixed.coordinates) == 26
    assert [lp.components for lp in floating.loops] == [("a.x", "a.y", "a.z")] * 4
    mass = sum(float(b.mass) for b in floating.bodies)
    assert abs(mass - sum(Y.mass for Y in pmodel.inertias)) < 1e-12
    rotors = {str(a.variable): float(a.inertia_value) for a in floating.loads if isinstance(a, ld.mechanism.Armature)}
    assert rotors["left_knee"] == 0.09344 and rotors["right_foot"] == 0.01225 and len(rotors) == 10
    leg = ld.load_mjcf(CASSIE, fix_base=True, exclude=["right-hip-roll"])
    assert len(leg.coordinates) == 13 and len(leg.loops) == 2


def test_rssr_structure(rssr):
    mech, model, _, _ = rssr
    assert model.coordinate_names == ["crank", "rod_1", "rod_2", "rod_3", "rocker"]
    assert len(mech.loops) == 1 and mech.loops[0].components == ("a.x", "a.y", "a.z")
    assert ld.mobility(model).p == 2          # the crank and the rod's spin about its own axis


def test_rssr_dynamics_equal_pinocchio(rssr):
    _, model, pmodel, points = rssr
    data = pmodel.createData()
    rng = np.random.default_rng(4)
    D = np.asarray(pmodel.damping)
    worst = 0.0
    for _ in range(5):
        th, thd, thdd = rng.normal(size=5) * 0.7, rng.normal(size=5), rng.normal(size=5)
        q, v, S, Sd = _pinocchio_state(th, thd)
        a = S @ thdd + Sd
        Mp = pin.crba(pmodel, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        nle = pin.nonLinearEffects(pmodel, data, q, v)
        M, h = model.dynamics(th, thd)[:2]
        M_ref = S.T @ Mp @ S                              # kinetic energy in θ̇: ½ θ̇ᵀ Sᵀ M S θ̇
        h_ref = S.T @ (Mp @ Sd + nle + D * v)             # rotor and damping forces on v
        worst = max(worst, abs(M - M_ref).max(), abs(h - h_ref).max(),
                    abs(M @ thdd + h - S.T @ (Mp @ a + nle + D * v)).max())
    assert worst < 1e-14, worst                          # measured 3e-16


def test_rssr_inverse_dynamics_equal_pinocchio(rssr):
    """τ of the crank for a consistent state, from loopdyn's eq. (19) and from Pinocchio's
    ``Sᵀ(M v̇ + nle + D v) = Q τ + (J_c S)ᵀ λ`` solved for τ and λ together."""
    _, model, pmodel, points = rssr
    data = pmodel.createData()
    ind = ["crank", "rod_3"]
    q0 = ld.assemble(model, np.array([0.4, 0.1, -0.1, 0.3, 0.0]), fixed=ind)
    u = ld.velocities(model, q0, [1.3, -0.4], ind)
    ud = ld.accelerations(model, q0, u, [0.5, 2.0], ind)
    tau = ld.inverse_dynamics(model, np.zeros(1), q0[None], u[None], ud[None]).tau[0]
    q, v, S, Sd = _pinocchio_state(q0, u)
    Mp = pin.crba(pmodel, data, q)
    Mp = np.triu(Mp) + np.triu(Mp, 1).T
    nle = pin.nonLinearEffects(pmodel, data, q, v)
    pin.computeJointJacobians(pmodel, data, q)             # and the placements, for calc
    cdata = points[0].createData()
    points[0].calc(pmodel, data, cdata)
    Jc = points[0].jacobian(pmodel, data, cdata) @ S
    J = model.velocity(q0)[0]
    assert np.linalg.matrix_rank(np.vstack([J, Jc]), 1e-9) == np.linalg.matrix_rank(J, 1e-9) == 3
    assert abs(Jc @ u).max() < 1e-12                      # loopdyn's speeds close Pinocchio's loop
    lhs = S.T @ (Mp @ (S @ ud + Sd) + nle + np.asarray(pmodel.damping) * v)
    Q = np.zeros((5, 2))
    Q[0, 0] = Q[3, 1] = 1.0                               # τ along the crank and along rod_3
    x = np.linalg.lstsq(np.hstack([Q, Jc.T]), lhs, rcond=None)[0]
    assert abs(np.hstack([Q, Jc.T]) @ x - lhs).max() < 1e-12
    assert abs(tau - x[:2]).max() < 1e-13 * max(1.0, abs(x[:2]).max())


def test_cli_info_and_convert(tmp_path, capsys):
    """``loopdyn info robot.xml`` reports the mobility; ``convert`` writes a model file that
    derives the same M and h (the rotor and the dampers kept)."""
    from loopdyn.cli import main
    assert main(["info", str(RSSR), "--quiet"]) == 0
    assert "degrees of freedom p = 2" in capsys.readouterr().out
    out = tmp_path / "rssr.yaml"
    assert main(["convert", str(RSSR), str(out)]) == 0
    text = out.read_text()
    assert "type: armature" in text and text.count("type: joint_damper") == 2
    a = ld.compile(ld.derive(ld.load_mjcf(RSSR)))
    b = ld.compile(ld.derive(ld.load(out)))
    rng = np.random.default_rng(1)
    q, u = rng.normal(size=5), rng.normal(size=5)
    for x, y in zip(a.dynamics(q, u)[:2], b.dynamics(q, u)[:2]):
        assert abs(x - y).max() < 1e-14
    assert main(["info", str(tmp_path / "missing.xml")]) == 2   # bad input: one line, no traceback
    assert "does not exist" in capsys.readouterr().err


LEG = ["left-hip-roll", "left-hip-yaw", "left-hip-pitch", "left-achilles-rod", "left-knee", "left-shin",
       "left-tarsus", "left-heel-spring", "left-foot-crank", "left-plantar-rod", "left-foot"]


def test_cassie_leg_equals_pinocchio():
    """Cassie's left leg, pelvis fixed (13 coordinates, 2 ``connect`` closures): at random consistent
    states loopdyn's M and h equal Pinocchio's CRBA and RNEA of the whole floating robot restricted
    to the leg (base and right leg at rest), and eq. (19) equals Pinocchio's closed-loop balance
    ``Sᵀ(M v̇ + nle + D v) = J_cᵀ λ + τ`` solved for the independent inputs."""
    from scipy.linalg import null_space
    mech = ld.load_mjcf(CASSIE, fix_base=True, exclude=["right-hip-roll"])
    model = ld.compile(ld.derive(mech))
    pmodel, points, _ = pin.buildModelAndConstraintsFromMJCF(str(CASSIE))
    data = pmodel.createData()
    leg = [pmodel.getJointId(n) for n in LEG]
    iv = np.concatenate([np.arange(pmodel.joints[j].idx_v, pmodel.joints[j].idx_v + pmodel.joints[j].nv) for j in leg])
    closures = [c for c in points if c.joint1_id in leg]
    assert len(closures) == 2 and len(iv) == model.n == 13
    Rf, Ef, Edf = _euler_maps()
    D = np.asarray(pmodel.damping)[iv]
    rng = np.random.default_rng(7)
    worst_M = worst_tau = 0.0
    for _ in range(3):
        q = ld.assemble(model, model.guess + 0.05 * rng.normal(size=model.n))
        J, bias = model.velocity(q)[0], model.bias(q, np.zeros(model.n))
        N = null_space(J)
        u = N @ rng.normal(size=N.shape[1])
        bias = model.bias(q, u)
        ud = N @ rng.normal(size=N.shape[1]) - np.linalg.pinv(J) @ bias
        # Pinocchio's state: base at the origin at rest, right leg at zero, the ball as a quaternion
        qp, v, a, S, Sd = pin.neutral(pmodel), np.zeros(pmodel.nv), np.zeros(pmodel.nv), np.eye(13), np.zeros(13)
        k = 0
        for j in leg:
            jm = pmodel.joints[j]
            if jm.nq == 4:
                qp[jm.idx_q:jm.idx_q + 4] = pin.Quaternion(np.asarray(Rf(q[k:k + 3]), float)).coeffs()
                S[k:k + 3, k:k + 3] = Ef(q[k:k + 3])
                Sd[k:k + 3] = np.ravel(Edf(q[k:k + 3], u[k:k + 3]))
            else:
                qp[jm.idx_q] = q[k]
            k += jm.nv
        v[iv], a[iv] = S @ u, S @ ud + Sd
        Mp = pin.crba(pmodel, data, qp)
        Mp = (np.triu(Mp) + np.triu(Mp, 1).T)[np.ix_(iv, iv)]
        nle = pin.nonLinearEffects(pmodel, data, qp, v)[iv]
        M, h = model.dynamics(q, u)[:2]
        worst_M = max(worst_M, abs(M - S.T @ Mp @ S).max(), abs(h - S.T @ (Mp @ Sd + nle + D * v[iv])).max())
        # the closures: Pinocchio's anchors coincide and its Jacobians span loopdyn's rows
        pin.computeJointJacobians(pmodel, data, qp)
        Jc = []
        for c in closures:
            cd = c.createData()
            c.calc(pmodel, data, cd)
            Jc.append(c.jacobian(pmodel, data, cd)[:, iv] @ S)
        Jc = np.vstack(Jc)
        assert np.linalg.matrix_rank(np.vstack([J, Jc]), 1e-8) == np.linalg.matrix_rank(J, 1e-8)
        assert abs(Jc @ u).max() < 1e-10
        # closed-loop inverse dynamics with inputs along an independent set
        ind = ld.choose_independent(model, q)
        Q = np.eye(13)[:, list(ind)]
        lhs = S.T @ (Mp @ (S @ ud + Sd) + nle + D * v[iv])
        x = np.linalg.lstsq(np.hstack([Q, Jc.T]), lhs, rcond=None)[0]
        Bq = ld.partition(model, q, ind).B
        tau = np.linalg.solve(Bq.T @ Q, Bq.T @ (M @ ud + h))            # eq. (19)
        worst_tau = max(worst_tau, abs(tau - x[:len(ind)]).max() / max(1.0, abs(x[:len(ind)]).max()))
    print(f"Cassie leg: M, h {worst_M:.1e}; tau {worst_tau:.1e}")
    assert worst_M < 1e-9 and worst_tau < 1e-9

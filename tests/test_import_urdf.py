"""URDF import through Pinocchio's parser, with the loop closure a URDF cannot hold.

tests/data/four_bar.urdf is a four-bar in the vertical x-z plane cut open at the coupler-rocker
pin, where two marker links (fixed joints) coincide; ``closures=`` closes it by a revolute joint
about y.  It is checked against the same four-bar written in loopdyn's joint vocabulary (the same
equations) and against Pinocchio's own closed-loop balance ``M v̇ + nle = Q τ + J_cᵀ λ``, its
constraint a point anchor between the two marker frames.
"""
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import loopdyn as ld
from loopdyn.transforms import rot_x, rot_y, rot_z, trans

from import_reference import closed_loop_inputs, closure_jacobian, symmetric

pin = pytest.importorskip("pinocchio")   # in the test extra: never skipped in CI
URDF = Path(__file__).parent / "data" / "four_bar.urdf"
CLOSURE = {"a": "coupler_end", "b": "rocker_end", "joint": "revolute", "axis": "y"}
GUESS = {"crank_joint": 1.0, "coupler_joint": -0.5, "rocker_joint": 1.3}


def _written_in_loopdyn() -> ld.Mechanism:
    """The four-bar of four_bar.urdf in loopdyn's own vocabulary (numbers from the file)."""
    m = ld.Mechanism("four_bar_api")
    m.revolute("crank_joint", "N", "y", role="actuator", guess=1.0)
    m.revolute("coupler_joint", "crank_joint", "y", placement=trans(0.1, 0, 0), guess=-0.5)
    m.revolute("rocker_joint", "N", "y", placement=trans(0.3, 0, 0), guess=1.3)
    m.frame("coupler_end", "coupler_joint", trans(0.35, 0, 0))
    m.frame("rocker_end", "rocker_joint", trans(0.25, 0, 0))
    m.body("crank", "crank_joint", 0.4, (0.05, 0, 0), sp.diag(0.0001, 0.00035, 0.00035))
    R = (rot_z(0.3) * rot_y(-0.2) * rot_x(0.1)).R            # URDF rpy: R = Rz(y) Ry(p) Rx(r)
    Ic = sp.Matrix([[0.0004, 0.00001, -0.00002], [0.00001, 0.007, 0.00003], [-0.00002, 0.00003, 0.0072]])
    m.body("coupler", "coupler_joint", 0.7, (0.17, 0.01, -0.005), R * Ic * R.T)
    m.body("rocker", "rocker_joint", 0.5, (0.12, 0, 0.01), sp.diag(0.0001, 0.0026, 0.0026))
    m.loop("coupler_end", "rocker_end", joint="revolute", axis="y")
    m.actuator("tau_crank_joint", joint=m.symbol("crank_joint"))
    m.gravity((0, 0, -9.81))
    return m


@pytest.fixture(scope="module")
def four_bar():
    mech = ld.load_urdf(URDF, closures=[CLOSURE], guess=GUESS, actuated=["crank_joint"])
    return mech, ld.compile(ld.derive(mech))


def test_structure(four_bar):
    mech, model = four_bar
    assert model.coordinate_names == ["crank_joint", "coupler_joint", "rocker_joint"]
    assert model.input_names == ["tau_crank_joint"]
    assert [lp.name for lp in mech.loops] == ["coupler_end_rocker_end"]
    assert ld.mobility(model).p == 1
    # the in-plane position rows are kept; y and the axis rows vanish identically in this plane
    assert model.symbolic.constraints.selected == ["coupler_end_rocker_end:x", "coupler_end_rocker_end:z"]


def test_equals_the_four_bar_written_in_loopdyn(four_bar):
    _, model = four_bar
    ref = ld.compile(ld.derive(_written_in_loopdyn()))
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(5):
        q, u = rng.normal(size=3), rng.normal(size=3)
        for a, b in zip(model.dynamics(q, u)[:3], ref.dynamics(q, u)[:3]):   # M, h, Q
            worst = max(worst, abs(a - b).max())
        worst = max(worst, abs(model.position(q)[0] - ref.position(q)[0]).max())
    assert worst < 1e-14, worst


def test_inverse_dynamics_equals_pinocchio(four_bar):
    """τ of the crank at consistent states: loopdyn's eq. (19) and Pinocchio's closed-loop balance
    (CRBA, RNEA and a point anchor between the marker frames), solved for τ and λ."""
    _, model = four_bar
    pmodel = pin.buildModelFromUrdf(str(URDF))
    data = pmodel.createData()
    ends = [pmodel.frames[pmodel.getFrameId(n)] for n in ("coupler_end", "rocker_end")]
    anchor = pin.PointAnchorConstraintModel(pmodel, ends[0].parentJoint, ends[0].placement,
                                            ends[1].parentJoint, ends[1].placement)
    ind = ["crank_joint"]
    worst = 0.0
    for crank, rate, accel in ((1.0, 2.0, -3.0), (0.4, -1.5, 5.0), (1.6, 0.7, 0.2)):
        q = ld.assemble(model, np.array([crank, -0.5, 1.3]), fixed=ind)
        u = ld.velocities(model, q, [rate], ind)
        ud = ld.accelerations(model, q, u, [accel], ind)
        tau = ld.inverse_dynamics(model, np.zeros(1), q[None], u[None], ud[None]).tau[0]
        Jc = closure_jacobian(pmodel, data, [anchor], q)
        assert abs(Jc @ u).max() < 1e-12                 # loopdyn's speeds close Pinocchio's loop
        lhs = symmetric(pin.crba(pmodel, data, q)) @ ud + pin.nonLinearEffects(pmodel, data, q, u)
        ref = closed_loop_inputs(lhs, np.eye(3)[:, :1], Jc)
        worst = max(worst, abs(tau - ref).max() / max(1.0, abs(ref).max()))
    assert worst < 1e-12, worst                          # measured 9e-14


def test_closure_errors_name_the_frame():
    with pytest.raises(ld.ModelError, match="frame 'nowhere' is not in model"):
        ld.load_urdf(URDF, closures=[("coupler_end", "nowhere", "revolute")])
    with pytest.raises(ld.ModelError, match="joint 'hinge' is not one of spherical"):
        ld.load_urdf(URDF, closures=[("coupler_end", "rocker_end", "hinge")])
    with pytest.raises(ld.ModelError, match="URDF file .* does not exist"):
        ld.load_urdf(URDF.with_name("missing.urdf"))

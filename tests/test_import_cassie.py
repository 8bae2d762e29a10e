"""Cassie, a model nobody here wrote (MuJoCo Menagerie, MIT: tests/data/cassie/SOURCE.md), read
from MJCF through Pinocchio's parser and checked against Pinocchio's own dynamics.

Cassie has a free-floating pelvis, 20 hinges and 2 ball joints (the achilles rods), joint damping
and armature, and four ``connect`` equalities closing the leg loops.  With the pelvis held
(``fix_base=True``: 26 coordinates, 12 closure rows of rank 10, 16 dof) loopdyn's ``M`` and ``h``
at random consistent states equal Pinocchio's CRBA and RNEA of the floating robot at rest on its
base, mapped to loopdyn's speeds, its closure Jacobians span the same rows, and the closed-loop
inverse dynamics (eq. 19) equals Pinocchio's ``Sᵀ(M v̇ + nle + D v) = Q τ + J_cᵀ λ`` solved for
``τ`` and ``λ``.  One derivation serves the module (and the CLI, through the cache).

Run as a script, it checks the floating robot the same way (32 coordinates, about a minute more)
and prints the measured agreement.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

import loopdyn as ld
from loopdyn.cache import cached_model

from import_reference import (E_ZYX, EDOT_ZYX, R_ZYX, closed_loop_inputs, closure_jacobian, mujoco_dynamics, mujoco_state,
                              quaternion_xyzw, symmetric)

pin = pytest.importorskip("pinocchio")   # in the test extra: never skipped in CI
CASSIE = Path(__file__).parent / "data" / "cassie" / "cassie.xml"


@pytest.fixture(scope="module")
def pinned(tmp_path_factory):
    """Cassie with the pelvis held, derived and compiled once into a cache folder of its own;
    no C build (the model's C source, 1 MB, takes gcc -O2 about 40 s: not what is tested here)."""
    cache = tmp_path_factory.mktemp("loopdyn-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("LOOPDYN_CACHE", str(cache))
        mp.setenv("LOOPDYN_NATIVE", "0")
        mech = ld.load_mjcf(CASSIE, fix_base=True)
        model, _ = cached_model(mech)
        yield mech, model, cache


def _reference():
    pmodel, points, _ = pin.buildModelAndConstraintsFromMJCF(str(CASSIE))
    return pmodel, pmodel.createData(), list(points)


def _pinocchio_state(pmodel, model, q, u, ud):
    """Pinocchio's ``q, v, v̇`` for loopdyn's (``q``, ``u``, ``u̇``) and the map ``S`` (v = S u) on the
    joints loopdyn has; a held pelvis sits at the origin at rest."""
    joints = range(1 if model.n == pmodel.nv else 2, pmodel.njoints)     # without the free joint when held
    qp, v, a = pin.neutral(pmodel), np.zeros(pmodel.nv), np.zeros(pmodel.nv)
    iv, S, Sd, k = [], np.eye(model.n), np.zeros(model.n), 0
    for j in joints:
        jm = pmodel.joints[j]
        iv += list(range(jm.idx_v, jm.idx_v + jm.nv))
        if jm.nq == 7:                                  # free: base translation, then z, y, x angles
            qp[jm.idx_q:jm.idx_q + 3] = q[k:k + 3]
            qp[jm.idx_q + 3:jm.idx_q + 7] = quaternion_xyzw(R_ZYX(q[k + 3:k + 6]))
            R = R_ZYX(q[k + 3:k + 6])
            S[k:k + 3, k:k + 3] = R.T                  # Pinocchio's linear speed is in the body frame
            S[k + 3:k + 6, k + 3:k + 6] = E_ZYX(q[k + 3:k + 6])
            Sd[k + 3:k + 6] = np.ravel(EDOT_ZYX(q[k + 3:k + 6], u[k + 3:k + 6]))
            W = R.T @ _skew(R @ E_ZYX(q[k + 3:k + 6]) @ u[k + 3:k + 6])   # d(Rᵀ)/dt = -Rᵀ [ω]×
            Sd[k:k + 3] = -W @ u[k:k + 3]
        elif jm.nq == 4:                                # ball: z, y, x angles
            qp[jm.idx_q:jm.idx_q + 4] = quaternion_xyzw(R_ZYX(q[k:k + 3]))
            S[k:k + 3, k:k + 3] = E_ZYX(q[k:k + 3])
            Sd[k:k + 3] = np.ravel(EDOT_ZYX(q[k:k + 3], u[k:k + 3]))
        else:
            qp[jm.idx_q] = q[k]
        k += jm.nv
    iv = np.array(iv)
    v[iv], a[iv] = S @ u, S @ ud + Sd
    return qp, v, a, iv, S, Sd


def _skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _consistent_states(model, rng, count):
    """Assembled ``q`` near the reference, ``u`` in the null space of ``J``, ``u̇`` with
    ``J u̇ + J̇u = 0``."""
    from scipy.linalg import null_space
    for _ in range(count):
        q = ld.assemble(model, model.guess + 0.05 * rng.normal(size=model.n))
        N = null_space(model.velocity(q)[0])
        u = N @ rng.normal(size=N.shape[1])
        ud = N @ rng.normal(size=N.shape[1]) - np.linalg.pinv(model.velocity(q)[0]) @ model.bias(q, u)
        yield q, u, ud


def compare(model, count=3, seed=7):
    """Largest differences from Pinocchio at ``count`` random consistent states: ``M`` and ``h``
    (absolute, N m, kg m²), the inputs of eq. (19) along an independent set (relative to the
    largest input), and the closures (``J_c u`` of loopdyn's speeds, rank of ``[J; J_c]``)."""
    pmodel, data, points = _reference()
    D = np.asarray(pmodel.damping)
    rng = np.random.default_rng(seed)
    worst = {"M": 0.0, "h": 0.0, "tau": 0.0, "Jc u": 0.0}
    for q, u, ud in _consistent_states(model, rng, count):
        qp, v, a, iv, S, Sd = _pinocchio_state(pmodel, model, q, u, ud)
        Mp = symmetric(pin.crba(pmodel, data, qp))[np.ix_(iv, iv)]
        nle = pin.nonLinearEffects(pmodel, data, qp, v)[iv]
        M, h = model.dynamics(q, u)[:2]
        worst["M"] = max(worst["M"], abs(M - S.T @ Mp @ S).max())
        worst["h"] = max(worst["h"], abs(h - S.T @ (Mp @ Sd + nle + D[iv] * v[iv])).max())
        J = model.velocity(q)[0]
        Jc = closure_jacobian(pmodel, data, points, qp)[:, iv] @ S
        assert np.linalg.matrix_rank(np.vstack([J, Jc]), 1e-8) == np.linalg.matrix_rank(J, 1e-8) == model.m
        worst["Jc u"] = max(worst["Jc u"], abs(Jc @ u).max())
        ind = ld.choose_independent(model, q)
        Q = np.eye(model.n)[:, list(ind)]
        B = ld.partition(model, q, ind).B
        tau = np.linalg.solve(B.T @ Q, B.T @ (M @ ud + h))                       # eq. (19)
        ref = closed_loop_inputs(S.T @ (Mp @ (S @ ud + Sd) + nle + D[iv] * v[iv]), Q, Jc)
        worst["tau"] = max(worst["tau"], abs(tau - ref).max() / max(1.0, abs(ref).max()))
    return worst


def test_floating_and_pinned_imports():
    """The floating robot and the pinned one, as Pinocchio reads them (nothing derived)."""
    pmodel, points, _ = pin.buildModelAndConstraintsFromMJCF(str(CASSIE))
    floating, fixed = ld.load_mjcf(CASSIE), ld.load_mjcf(CASSIE, fix_base=True)
    assert len(floating.coordinates) == pmodel.nv == 32 and len(fixed.coordinates) == 26
    assert [c.name for c in floating.coordinates[:6]] == [f"cassie_pelvis_free_{k}" for k in range(1, 7)]
    assert [lp.components for lp in floating.loops] == [("a.x", "a.y", "a.z")] * 4 == [lp.components for lp in
                                                                                       fixed.loops]
    assert abs(sum(float(b.mass) for b in floating.bodies) - sum(Y.mass for Y in pmodel.inertias)) < 1e-12
    rotors = {str(a.variable): float(a.inertia_value) for a in floating.loads if isinstance(a, ld.mechanism.Armature)}
    assert len(rotors) == 10 and rotors["left_knee"] == 0.09344 and rotors["right_foot"] == 0.01225


def test_cli_info_reports_the_mobility(pinned, capsys, monkeypatch):
    """``loopdyn info cassie.xml --fix-base``: 26 coordinates, 10 independent closure rows, 16 dof
    (per leg: hip 3, knee, shin and heel springs, foot, the achilles rod's spin about its axis);
    the model comes from the cache the fixture filled (a derivation would fail here)."""
    from loopdyn.cli import main
    monkeypatch.setenv("LOOPDYN_CACHE", str(pinned[2]))
    monkeypatch.setattr(sys.modules["loopdyn.derive"], "derive", lambda *a, **k: pytest.fail("derived again"))
    assert main(["info", str(CASSIE), "--fix-base", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "coordinates n = 26, independent constraints m = 10, degrees of freedom p = 16" in out


def test_pinned_dynamics_equal_pinocchio(pinned):
    worst = compare(pinned[1])
    assert worst["M"] < 1e-9 and worst["h"] < 1e-9 and worst["tau"] < 1e-9, worst
    assert worst["Jc u"] < 1e-10, worst


def test_pinned_dynamics_equal_mujoco(pinned):
    """The same model against MuJoCo as a second engine: ``mj_fullM`` and ``qfrc_bias - qfrc_damper``
    of MuJoCo's compiled Cassie without what Pinocchio's parser does not read (joint stiffness, the
    achilles rods' damping), and MuJoCo's equality residuals at the configurations loopdyn assembles."""
    mujoco = pytest.importorskip("mujoco")
    mj = ld.io.mujoco_model.compiled(CASSIE)
    mj.jnt_stiffness[:] = 0
    for j in np.flatnonzero(mj.jnt_type == mujoco.mjtJoint.mjJNT_BALL):
        mj.dof_damping[mj.jnt_dofadr[j]:mj.jnt_dofadr[j] + 3] = 0
    model = pinned[1]
    worst = {"M": 0.0, "h": 0.0, "equality": 0.0}
    for q, u, _ in _consistent_states(model, np.random.default_rng(11), 3):
        qpos, qvel, S, Sd, iv = mujoco_state(mj, q, u, held=True)
        Mm, bias, passive, d = mujoco_dynamics(mj, qpos, qvel)
        Mm = Mm[np.ix_(iv, iv)]
        M, h = model.dynamics(q, u)[:2]
        worst["M"] = max(worst["M"], abs(M - S.T @ Mm @ S).max())
        worst["h"] = max(worst["h"], abs(h - S.T @ (Mm @ Sd + bias[iv] - passive[iv])).max())
        worst["equality"] = max(worst["equality"], abs(d.efc_pos[d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY]).max())
    assert worst["M"] < 1e-9 and worst["h"] < 1e-9 and worst["equality"] < 1e-10, worst


def test_convert_writes_the_same_description(pinned, tmp_path):
    """``loopdyn convert cassie.xml cassie.yaml --fix-base`` writes a model file that reads back as
    the description the fixture derived (the cache key, a digest of every field, is equal)."""
    from loopdyn.cli import main
    out = tmp_path / "cassie.yaml"
    assert main(["convert", str(CASSIE), str(out), "--fix-base"]) == 0
    assert ld.cache.key(ld.load(out)) == ld.cache.key(pinned[0])


if __name__ == "__main__":      # the floating robot too, with the figures
    import os
    import time
    os.environ.setdefault("LOOPDYN_NATIVE", "0")
    for fix in (True, False):
        t0 = time.perf_counter()
        model, hit = cached_model(ld.load_mjcf(CASSIE, fix_base=fix))
        print(f"Cassie {'pinned' if fix else 'floating'}: n = {model.n}, p = {ld.mobility(model).p}, "
              f"derive + compile {time.perf_counter() - t0:.1f} s{' (cache)' if hit else ''}", flush=True)
        print("  largest differences from Pinocchio:", {k: f"{v:.1e}" for k, v in compare(model, 5).items()})
    sys.exit(0)

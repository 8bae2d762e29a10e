"""References for the import tests: Pinocchio's and MuJoCo's dynamics mapped to loopdyn's coordinates.

An imported ball joint has the angles z, y, x as coordinates and their rates as speeds; Pinocchio
(a quaternion and the body angular velocity) and MuJoCo (the same) have ``v = S θ̇`` with
``S = E(θ)``, ``ω_body = E(θ) θ̇``, and ``v̇ = S θ̈ + Ṡ θ̇``.  With ``M_ref``, ``nle`` their mass
matrix and bias forces, loopdyn's ``M = Sᵀ M_ref S`` and ``h = Sᵀ (M_ref Ṡ θ̇ + nle + D v)``.
"""
import numpy as np
import sympy as sp


def euler_maps():
    """``R(a, b, c) = R_z R_y R_x``, ``E`` with ``ω_body = E θ̇`` and ``Ė θ̇``, from ``Rᵀ Ṙ``."""
    th, thd = sp.symbols("a b c", real=True), sp.symbols("ad bd cd", real=True)
    R = sp.rot_axis3(-th[0]) * sp.rot_axis2(-th[1]) * sp.rot_axis1(-th[2])   # sympy's rot_axis is passive
    Rd = sum((R.diff(x) * xd for x, xd in zip(th, thd)), sp.zeros(3, 3))
    W = R.T * Rd
    w = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
    E = w.jacobian(thd)
    Edot_thd = sum((w.diff(x) * xd for x, xd in zip(th, thd)), sp.zeros(3, 1))
    return (sp.lambdify([th], R), sp.lambdify([th], E), sp.lambdify([th, thd], Edot_thd))


R_ZYX, E_ZYX, EDOT_ZYX = euler_maps()


def quaternion_xyzw(R) -> np.ndarray:
    """The unit quaternion (x, y, z, w) of a rotation matrix (Pinocchio's order)."""
    import pinocchio as pin
    return pin.Quaternion(np.asarray(R, dtype=float)).coeffs()


def symmetric(M) -> np.ndarray:
    """The full matrix of Pinocchio's CRBA (it fills the upper triangle)."""
    M = np.asarray(M)
    return np.triu(M) + np.triu(M, 1).T


def closure_jacobian(pmodel, data, constraints, q) -> np.ndarray:
    """The stacked Jacobians (rows, nv) of Pinocchio constraint models at ``q``."""
    import pinocchio as pin
    pin.computeJointJacobians(pmodel, data, q)           # and the placements, for calc
    rows = []
    for c in constraints:
        cd = c.createData()
        c.calc(pmodel, data, cd)
        rows.append(c.jacobian(pmodel, data, cd))
    return np.vstack(rows)


def closed_loop_inputs(lhs, Q, Jc) -> np.ndarray:
    """``τ`` of ``lhs = Q τ + Jcᵀ λ`` (the balance of the speeds, Pinocchio's side), solved for ``τ``
    and ``λ`` together by least squares; the residual is checked to be rounding."""
    A = np.hstack([Q, Jc.T])
    x = np.linalg.lstsq(A, lhs, rcond=None)[0]
    assert abs(A @ x - lhs).max() < 1e-9 * max(1.0, abs(lhs).max())
    return x[:Q.shape[1]]


def mujoco_state(mj, q, u, held=False):
    """MuJoCo's ``qpos``, ``qvel`` for loopdyn's ``q``, ``u`` (coordinates in MuJoCo's joint order),
    the map ``S`` (``qvel = S u``), ``Ṡ u`` and the dof indices loopdyn has (``held``: the free root
    joint is held at the origin, at rest, and has no coordinates).  A free joint's linear speed is
    in the world frame, its angular one and a ball's in the body frame."""
    import mujoco
    qpos, qvel, iv = mj.qpos0.copy(), np.zeros(mj.nv), []
    n = len(q)
    S, Sd, k = np.eye(n), np.zeros(n), 0
    for j in range(mj.njnt):
        kind, qa, va = int(mj.jnt_type[j]), mj.jnt_qposadr[j], mj.jnt_dofadr[j]
        if kind == 0 and held:
            qpos[qa:qa + 7] = [0, 0, 0, 1, 0, 0, 0]
            continue
        if kind in (0, 1):
            lin = 3 if kind == 0 else 0
            qpos[qa:qa + lin] = q[k:k + lin]
            ang = q[k + lin:k + lin + 3]
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, np.asarray(R_ZYX(ang), dtype=float).ravel())
            qpos[qa + lin:qa + lin + 4] = quat
            S[k + lin:k + lin + 3, k + lin:k + lin + 3] = E_ZYX(ang)
            Sd[k + lin:k + lin + 3] = np.ravel(EDOT_ZYX(ang, u[k + lin:k + lin + 3]))
            width = lin + 3
        else:
            qpos[qa], width = q[k], 1
        iv += range(va, va + width)
        k += width
    iv = np.array(iv, dtype=int)
    qvel[iv] = S @ u
    return qpos, qvel, S, Sd, iv


def mujoco_dynamics(mj, qpos, qvel):
    """MuJoCo's mass matrix (nv, nv), bias ``C(q, v) v + g`` and passive (spring + damper) forces."""
    import mujoco
    d = mujoco.MjData(mj)
    d.qpos[:], d.qvel[:] = qpos, qvel
    mujoco.mj_forward(mj, d)
    M = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, d, M)
    return M, d.qfrc_bias.copy(), d.qfrc_spring + d.qfrc_damper, d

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

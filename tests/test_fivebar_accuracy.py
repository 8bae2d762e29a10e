"""Accuracy of both direct-dynamics paths on the free five-bar, and one partition rule for both.

The five-bar falls from its guess (no inputs) for 1.5 s; from 0.13 s on each pair of independent
coordinates in turn nears a singular position of its partition (Ĵ ill conditioned, J itself
stays full rank: σ_min(J) ≥ 0.09), so the run changes partition eight times.  The motion is
chaotic: an error of 1e-10 at t = 0 is 1e-4 at t = 1.5 s.

Reference (independent of loopdyn's derivation, partitioning and Newton): the same mechanism
in the four absolute link angles with the two loop-closure rows as Lagrange multipliers,
written by hand below, integrated with SciPy's DOP853 at rtol 2.3e-14 (the smallest SciPy
accepts).  It agrees with itself at rtol 1e-13 to 6e-10 at t = 1.5 s, ten times below the
smallest error it judges here (5e-8).  (loopdyn's own paths at rtol 1e-13 are 1e-7 off: Newton's
tolerance, 1e-13·max(1, |q|), leaves that much; run to rounding, 2e-9.)
`python benchmarks/fivebar_accuracy.py` prints the whole table.
"""
import functools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import loopdyn as ld
from loopdyn.solve.partition import complement

T_END = 1.5
D, L1, L2, M1, M2, MP, G = 0.25, 0.2, 0.25, 0.3, 0.2, 0.1, 9.81       # five_bar.py's parameters
# each point mass: (mass, [(angle index, length)]), its position A_i + Σ length·e(angle)
POINTS = ((M1, ((0, L1 / 2),)), (M2, ((0, L1), (1, L2 / 2))), (MP, ((0, L1), (1, L2))),
          (M1, ((2, L1 / 2),)), (M2, ((2, L1), (3, L2 / 2))))
INERTIA = np.diag([M1 * L1**2 / 12, M2 * L2**2 / 12, M1 * L1**2 / 12, M2 * L2**2 / 12])
CLOSURE = ((0, L1, 1.0), (1, L2, 1.0), (2, L1, -1.0), (3, L2, -1.0))     # chain 1 minus chain 2


def _e(a):
    return np.array([np.cos(a), np.sin(a)])


def _e_perp(a):
    return np.array([-np.sin(a), np.cos(a)])


def angles_rhs(t, s):
    """The five-bar in z = (θ1, β1, θ2, β2) [rad]: [M Φᵀ; Φ 0] [z̈; λ] = [Q; -Φ̇ ż]; s = [z, ż]."""
    z, zd = s[:4], s[4:]
    M, Q = INERTIA.copy(), np.zeros(4)
    for m, terms in POINTS:
        Jc, centripetal = np.zeros((2, 4)), np.zeros(2)
        for k, length in terms:
            Jc[:, k] += length * _e_perp(z[k])
            centripetal -= length * _e(z[k]) * zd[k] ** 2
        M += m * Jc.T @ Jc
        Q += m * Jc.T @ (np.array([0.0, -G]) - centripetal)
    Phi, rate = np.zeros((2, 4)), np.zeros(2)
    for k, length, sign in CLOSURE:
        Phi[:, k] = sign * length * _e_perp(z[k])
        rate += sign * length * _e(z[k]) * zd[k] ** 2            # Φ z̈ = Σ sign·length·e·ż²
    K = np.block([[M, Phi.T], [Phi, np.zeros((2, 2))]])
    return np.concatenate([zd, np.linalg.solve(K, np.concatenate([Q, rate]))[:4]])


def angles_to_q(z):
    """loopdyn's coordinates (x, y, θ1, θ2, β1, β2) from z (…, 4)."""
    x = -D / 2 + L1 * np.cos(z[..., 0]) + L2 * np.cos(z[..., 1])
    y = L1 * np.sin(z[..., 0]) + L2 * np.sin(z[..., 1])
    return np.stack([x, y, z[..., 0], z[..., 2], z[..., 1], z[..., 3]], axis=-1)


@functools.lru_cache(maxsize=None)
def model():
    return ld.compile(ld.derive(ld.examples.five_bar()))


@functools.lru_cache(maxsize=None)
def reference():
    """Dense reference ``q(t)`` (…, 6) from the assembled start loopdyn begins at."""
    q0 = ld.simulate(model(), (0, 1e-3), None, backend="python").q[0]
    s0 = np.concatenate([q0[[2, 4, 3, 5]], np.zeros(4)])
    sol = solve_ivp(angles_rhs, (0, T_END), s0, method="DOP853", rtol=2.3e-14, atol=1e-16, dense_output=True)
    return lambda t: angles_to_q(sol.sol(t)[:4].T)


def run(backend, rtol):
    """The free fall on one path, every accepted step recorded, and its errors against the
    reference: (result, |Δq| at T_END, max |Δq| over the steps)."""
    r = ld.simulate(model(), (0, T_END), None, rtol=rtol, backend=backend)
    err = np.abs(r.q - reference()(r.t)).max(axis=1)
    return r, float(err[-1]), float(err.max())


def test_reference_is_the_same_mechanism():
    """The hand-written equations give loopdyn's accelerations at the start (eq. 20)."""
    q0 = ld.simulate(model(), (0, 1e-3), None, backend="python").q[0]
    zdd = angles_rhs(0, np.concatenate([q0[[2, 4, 3, 5]], np.zeros(4)]))[4:]
    assert np.abs(zdd - ld.forward_dynamics(model(), q0, np.zeros(6))[[2, 4, 3, 5]]).max() < 1e-11


# max |Δq| over the steps of the reference path, measured: 7.4e-4, 1.6e-5, 1.8e-5, 6.6e-7, 3.0e-9
# (ten times here; the motion is chaotic, so rtol 1e-9 and 1e-10 land alike)
REFERENCE_PATH_ERROR = {1e-8: 7e-3, 1e-9: 2e-4, 1e-10: 2e-4, 1e-11: 7e-6, 1e-12: 3e-8}


@pytest.mark.parametrize("rtol", [1e-8, 1e-9, 1e-10, 1e-11, 1e-12])
def test_compiled_path_as_accurate_as_reference_path(rtol):
    ref, ref_end, ref_max = run("python", rtol)
    nat, nat_end, nat_max = run("native", rtol)
    assert ref.success and nat.success
    assert ref_max < REFERENCE_PATH_ERROR[rtol]
    assert nat_max < 10 * ref_max and nat_end < 10 * ref_end
    # the same steps but for the first few from rest, whose error estimates are rounding (the
    # speeds' scale is atol there), rounded otherwise by NumPy than by the compiled code:
    # 192 and 193 steps at rtol 1e-8, equal from 1e-9 on (before one measure: 15-20% apart)
    assert abs(len(nat.t) - len(ref.t)) <= 0.02 * len(ref.t)


def _switches(r):
    """Each change of partition: (index of the accepted step, time [s], independent names)."""
    return [(int(np.searchsorted(r.t, t)), t, names) for t, names in r.partitions]


def _tied(model, r, i, a, b) -> bool:
    """Whether the independent sets ``a`` and ``b`` (names) are equally good at step ``i`` of ``r``:
    their dependent blocks Ĵ of J within 2 % in |det| (pivoted QR then picks either by rounding)."""
    J = model.velocity(r.q[i], r.t[i])[0]
    dets = [abs(np.linalg.det(J[:, complement(model.n, [model.coordinate_names.index(c) for c in names])]))
            for names in (a, b)]
    return abs(dets[0] - dets[1]) <= 0.02 * max(dets)


@pytest.mark.parametrize("case", ["pendulum", "five_bar"])
def test_both_paths_switch_partitions_at_the_same_steps(case):
    """One conditioning measure and limit on both paths: the same partitions, changed at the same
    accepted step.  The step times themselves agree only to ~1e-5 s (pendulum 3e-4 s): from rest
    the first error estimates are rounding, which differs between NumPy and the compiled code.
    The five-bar is symmetric: where its two chains' angles are equally good independent speeds,
    rounding picks one; the paths then go on from different partitions and are compared up to there."""
    if case == "pendulum":
        m = ld.compile(ld.derive(ld.examples.pendulum()))
        runs = [ld.simulate(m, (0, 20), np.array([1.0, 0.0]), backend=b) for b in ("python", "native")]
    else:
        m = model()
        runs = [run(b, 1e-10)[0] for b in ("python", "native")]
    ref, nat = map(_switches, runs)
    assert len(ref) > 3 and len(nat) > 3
    for k, ((i_ref, t_ref, n_ref), (i_nat, t_nat, n_nat)) in enumerate(zip(ref, nat)):
        assert i_nat == i_ref and abs(t_nat - t_ref) < 1e-3
        if n_nat != n_ref:
            assert case == "five_bar" and k > 3 and _tied(m, runs[0], i_ref, n_ref, n_nat), (k, n_ref, n_nat)
            break
    else:
        assert len(nat) == len(ref) and len(runs[0].t) == len(runs[1].t)
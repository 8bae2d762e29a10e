"""The sparse path of the compiled runtime (banded Ĵ, eq. (20) in null-space form, J and M read
by their patterns) against the dense path compiled from the same source with the one line that
chooses the path flipped (`#define LD_SPARSE`), on the N four-bar: u̇, q̇, τ, the growth proxy and
the signs at random consistent states and near the flat singular position, inverse kinematics, a
whole A02 run, computed torque, the threads bit for bit and the exported library under -Werror;
on nonholonomic sleds too.  Independent references beside: J u̇ + J̇u = 0, τ back from u̇, the
published A02 solution, the designed error dynamics, exact circles, NumPy's eq. (19) and (20)
from the Python groups."""
from __future__ import annotations

import copy
import ctypes
import subprocess

import numpy as np
import pytest
import sympy as sp

import loopdyn as ld
from loopdyn import control
from loopdyn.cache import cached_model
from loopdyn.io.export_c import export_c
from loopdyn.native.library import Library, build, compiler, native
from loopdyn.numerics import solve
from loopdyn.solve.partition import choose_independent, complement, default_independent
from test_control import designed_error
from test_export_c import FAST, _c, _numpy_eq19_20
from test_validation import FOUR_BAR, four_bar_b0, simulate_four_bar

TOL = 1e-12             # relative to each vector's largest entry (the figure)


def with_path(model, sparse: bool):
    """A copy of ``model`` whose library is built from its source on the sparse or the dense path."""
    src = model.c_source
    for flag in (0, 1):
        src = src.replace(f"#define LD_SPARSE {flag}", f"#define LD_SPARSE {int(sparse)}")
    twin = copy.copy(model)
    twin._native = Library(model, build(src)).bind(model._p)
    return twin


@pytest.fixture(scope="module", params=[10, 40])
def paths(request):
    """The actuated N four-bar (its own library: the sparse path) and its dense twin."""
    model = cached_model(ld.examples.n_four_bar(request.param, actuated=True))[0]
    return model, native(model), native(with_path(model, False))


def rel(got, want):
    return np.abs(got - want).max() / np.abs(want).max()


def states(model, ind, rng, count, spread=0.3):
    """``count`` random consistent (q, u) near the reference assembly, the independent ``ind`` moved."""
    q0 = ld.assemble(model)
    qs, us = [], []
    for _ in range(count):
        guess = q0.copy()
        guess[ind] += spread * rng.uniform(-1, 1, len(ind))
        q = ld.assemble(model, guess, fixed=ind)
        qs.append(q)
        us.append(ld.velocities(model, q, rng.uniform(-2, 2, len(ind)), ind))
    return np.array(qs), np.array(us)


def test_the_path_is_chosen_by_size_and_sparsity():
    """Loop-structured models with sparse J and M take the sparse path, the small or dense ones
    keep the dense one; the derivation's estimate of J's nonzeros (which decides whether the
    runtime compiles early) is the count of the compiled pattern."""
    for mech, sparse in [(ld.examples.n_four_bar(10), True), (ld.examples.n_four_bar(5), True),
                         (ld.examples.n_four_bar(3), False), (ld.examples.rss_ppap(), True),
                         (ld.examples.delta(), True), (ld.examples.rrr3(), False), (ld.examples.five_bar(), False)]:
        model = cached_model(mech)[0]
        assert ("#define LD_SPARSE 1" in model.c_source) == sparse, mech.name
        seen = []
        ld.derive(mech, dimensions=lambda *dims: seen.append(dims))
        nnz = model.c_source.split("static const int ld_J_ptr[")[1].split("}")[0].rsplit(",", 1)[-1]
        assert seen[0][:2] == (model.n, model.m) and seen[0][4] == int(nnz), mech.name


@pytest.mark.parametrize("which", ["chosen", "middle crank"])
def test_forward_and_inverse_dynamics_equal_the_dense_path(paths, which):
    """u̇ and q̇ of eq. (20), τ, the growth proxy, cond and the sign of eq. (19), 40 random states, for
    the partition the library would choose and for the crank in the middle of the chain (another
    band); measured u̇ 2.0e-14, τ 3.9e-16 (N = 40)."""
    model, sparse, dense = paths
    q0 = ld.assemble(model)
    ind = choose_independent(model, q0) if which == "chosen" else [model.n // 4]
    dep = complement(model.n, ind)
    rng = np.random.default_rng(3)
    q, u = states(model, ind, rng, 40)
    t, tau = np.zeros(len(q)), rng.normal(size=(len(q), model.k))
    code_s, qd_s, ud_s, _ = sparse.forward_dynamics(t, q, u, tau, ind, dep)
    code_d, qd_d, ud_d, _ = dense.forward_dynamics(t, q, u, tau, ind, dep)
    assert code_s == code_d == "ok"
    assert rel(ud_s, ud_d) < TOL and rel(qd_s, qd_d) < TOL
    # the forward dynamics satisfies the constraints' rates (an independent check): J u̇ + J̇u = 0
    J, bias = model.dynamics(q[0], u[0])[3:5]
    assert np.abs(J @ ud_s[0] + bias).max() < 1e-13 * (np.abs(J) @ np.abs(ud_s[0])).max()
    out_s = sparse.inverse_dynamics(t, q, u, ud_d, ind, dep, 1e12)
    out_d = dense.inverse_dynamics(t, q, u, ud_d, ind, dep, 1e12)
    assert out_s[0] == out_d[0] == "ok"
    assert rel(out_s[1], out_d[1]) < TOL and rel(out_s[1], tau) < 1e-10       # τ back from u̇
    assert rel(out_s[4], out_d[4]) < TOL and rel(out_s[2], out_d[2]) < TOL   # growth, cond
    assert np.array_equal(out_s[5], out_d[5])                                # sign of det Ĵ · det BᵀQ


def test_near_the_flat_position(paths):
    """States within 1e-3 … 1e-6 rad of the flat (singular) position, where Ĵ's rows shrink
    together (the row scaling keeps them apart): both paths still agree (measured u̇ 2.7e-14
    relative at most, τ equal)."""
    model, sparse, dense = paths
    q0 = ld.assemble(model)
    ind = choose_independent(model, q0)
    dep = complement(model.n, ind)
    flat = np.zeros(model.n)                          # every crank along +x, every coupler too
    for eps in (1e-3, 1e-4, 1e-5, 1e-6):
        guess = flat.copy()
        guess[:model.n // 2 + 1] = eps
        q = ld.assemble(model, guess, fixed=[0])
        ind = choose_independent(model, q)
        dep = complement(model.n, ind)
        u = ld.velocities(model, q, np.ones(len(ind)), ind)
        fs = sparse.forward_dynamics([0.0], q, u, [0.3], ind, dep)
        fd = dense.forward_dynamics([0.0], q, u, [0.3], ind, dep)
        assert fs[0] == fd[0] == "ok"
        assert abs(q[0] - eps) < 1e-15 and rel(fs[2], fd[2]) < TOL, eps
        ids = sparse.inverse_dynamics([0.0], q, u, fd[2], ind, dep, 1e12)
        idd = dense.inverse_dynamics([0.0], q, u, fd[2], ind, dep, 1e12)
        assert rel(ids[1], idd[1]) < TOL and np.array_equal(ids[5], idd[5]), eps


def _extended_ud(model, q, u, tau):
    """u̇ of eq. (20) from the groups in extended precision (long double) and the KKT system
    [[M, Jᵀ], [J, 0]] solved by Gaussian elimination with partial pivoting in that precision
    (``loopdyn.numerics.solve``): a reference independent of both compiled paths."""
    M, h, Q, J, bias = model.extended("dynamics", q, u)[:5]
    n, m = model.n, len(J)
    K = np.zeros((n + m, n + m), dtype=np.longdouble)
    K[:n, :n], K[:n, n:], K[n:, :n] = M, J.T, J
    return solve(K, np.concatenate([Q @ np.asarray(tau, dtype=np.longdouble) - h, -bias]))[:n]


def test_near_singular_positions_against_extended_precision():
    """The 2RSS+PPaP (the sparse path) toward the edge of its workspace along rays of its
    actuated coordinates, where Ĵ becomes singular (growth 1e4 … 1e9): u̇ of both paths against
    the extended-precision reference, within ε · growth (the state's own rounding, amplified).
    The null-space form alone lost digits as growth² (5e-7 … 1.6e-5 relative at growth 1e7 …
    1e8, 60-600 times that bound); refined it measured within 8e-4 of the bound (a floor of 1e-14
    beside; asserted within 5e-3), the dense path's stacked LU within 1.5e-3."""
    model = cached_model(ld.examples.rss_ppap())[0]
    sparse, dense = native(model), native(with_path(model, False))
    assert "#define LD_SPARSE 1" in model.c_source
    q0 = ld.assemble(model)
    ind = default_independent(model, q0, 0.0)
    dep = complement(model.n, ind)
    rng = np.random.default_rng(5)
    growths = []
    for _ in range(3):
        d = rng.normal(size=len(ind))
        d /= np.linalg.norm(d)
        lo, hi, q = 0.0, 3.0, q0.copy()
        for _ in range(52):                     # bisect to where assembly stops
            mid, guess = 0.5 * (lo + hi), q.copy()
            guess[ind] = q0[ind] + mid * d
            try:
                q, lo = ld.assemble(model, guess, fixed=ind), mid
            except ld.AssemblyError:
                hi = mid
                continue
            u = np.linalg.svd(model.velocity(q)[0])[2][-len(ind):].T @ rng.normal(size=len(ind))
            tau = rng.normal(size=model.k)
            out = [lib.forward_dynamics([0.0], q[None], u[None], tau[None], ind, dep) for lib in (sparse, dense)]
            growth = sparse.inverse_dynamics([0.0], q[None], u[None], out[0][2], ind, dep, 1e16)[4][0]
            if not 1e4 < growth < 1e9:
                continue
            assert out[0][0] == out[1][0] == "ok"
            ref = _extended_ud(model, q, u, tau)
            err = [float(np.abs(ud[0] - ref).max() / np.abs(ref).max()) for _, _, ud, _ in out]
            bound = 1e-14 + np.finfo(float).eps * growth                     # the rounding of q and J amplified
            assert err[1] < bound and err[0] < 1e-14 + 5e-3 * (bound - 1e-14), (growth, err)
            growths.append(growth)
    assert len(growths) >= 10 and max(growths) > 1e7


def test_inverse_kinematics_equals_the_dense_path(paths):
    """Inverse kinematics by continuation (Newton on the banded Φ_dep, eq. (12) and its rate on the
    banded Ĵ) along a swing of the chosen crank through 0.6 rad: q, u, u̇ as on the dense path
    (measured 6e-22, 5e-16, 3e-15 relative, N = 40) and |f| at Newton's tolerance."""
    model, sparse, dense = paths
    q0 = ld.assemble(model)
    ind = choose_independent(model, q0)
    dep = complement(model.n, ind)
    t = np.linspace(0.0, 2.0, 400)
    qi = (q0[ind][0] + 0.3 * np.sin(t))[:, None]
    ui, udi = (0.3 * np.cos(t))[:, None], (-0.3 * np.sin(t))[:, None]
    out_s = sparse.inverse_kinematics(t, qi, ui, udi, ind, dep, q0)
    out_d = dense.inverse_kinematics(t, qi, ui, udi, ind, dep, q0)
    assert out_s[0] == out_d[0] == "ok"
    for a, b in zip(out_s[1:4], out_d[1:4]):
        assert rel(a, b) < TOL
    assert out_s[4].max() < 1e-12 and np.array_equal(out_s[7], out_d[7])


def test_computed_torque_on_the_sparse_path():
    """The computed-torque law in C (eq. (19) on the banded Ĵ at each evaluation) drives the
    first crank of the N = 10 four-bar along its reference as ë + kd ė + kp e = 0 prescribes
    (measured 2.0e-12), and as on the dense path (q 4e-16, τ 6e-13)."""
    model = cached_model(ld.examples.n_four_bar(10, actuated=True))[0]
    traj = ld.Trajectory.from_waypoints([0.0, 1.0], {"phi0": [np.pi / 2, np.pi / 2 - 0.6]})
    law = control.computed_torque(model, traj, 100.0, 20.0)
    runs = [ld.simulate(m, (0.0, 1.0), {"phi0": np.pi / 2 + 0.02}, None, tau=law, t_eval=np.linspace(0, 1, 101),
                        backend="native") for m in (model, with_path(model, False))]
    for r in runs:
        assert r.status == "finished", r.message
        e, ed = law.error(r.t, r.q, r.u)
        assert np.abs(e - designed_error(r.t, e[0], ed[0], [100.0], [20.0])).max() < 2e-11
    assert np.abs(runs[0].q - runs[1].q).max() < 1e-12 and np.abs(runs[0].tau - runs[1].tau).max() < 1e-11


def sleds(count):
    """``count`` free knife-edge sleds: 3 count coordinates, one nonholonomic constraint each (no
    holonomic one), sparse J and diagonal M."""
    m = ld.Mechanism("sleds")
    for i in range(count):
        x, y = m.coordinate(f"x{i}", "auxiliary", unit="m"), m.coordinate(f"y{i}", "auxiliary", unit="m")
        th = m.coordinate(f"th{i}", "auxiliary", unit="rad")
        m.frame(f"sled{i}", "N", ld.trans(x, y, 0) * ld.rot_z(th))
        m.body(f"sled{i}", f"sled{i}", 2.0, inertia=sp.diag(0.2, 0.2, 0.3))
        m.nonholonomic_constraint({f"x{i}": -sp.sin(th), f"y{i}": sp.cos(th)}, name=f"no side slip {i}")
    return m


def test_nonholonomic_constraints_on_the_sparse_path():
    """Six knife-edge sleds (n = 18, m = 6, m_h = 0) on both paths follow their exact circles
    (measured 2.5e-10 at rtol 1e-8, the same steps)."""
    model = ld.compile(ld.derive(sleds(6)))
    assert (model.n, model.m, model.m_h) == (18, 6, 0) and "#define LD_SPARSE 1" in model.c_source
    v, w, th0 = np.linspace(0.5, 1.0, 6), np.linspace(1.0, 2.0, 6), np.linspace(0.1, 0.6, 6)
    u0 = np.ravel(np.column_stack([v * np.cos(th0), v * np.sin(th0), w]))
    q0 = np.ravel(np.column_stack([np.zeros(6), np.zeros(6), th0]))
    t = np.linspace(0, 3, 31)
    th = th0 + w * t[:, None]
    exact = np.stack([v / w * (np.sin(th) - np.sin(th0)), -v / w * (np.cos(th) - np.cos(th0)), th], axis=2)
    runs = [ld.simulate(m, (0, 3), q0, u0, t_eval=t) for m in (model, with_path(model, False))]
    for r in runs:
        assert r.success, r.message
        assert np.abs(r.q - exact.reshape(len(t), -1)).max() < 3e-9
    assert runs[0].nfev == runs[1].nfev and np.abs(runs[0].q - runs[1].q).max() < 1e-12


def test_threads_bit_for_bit(paths):
    """Two threads give the one thread's numbers bit for bit on the sparse path too."""
    model, sparse, _ = paths
    ind = choose_independent(model, ld.assemble(model))
    dep = complement(model.n, ind)
    q, u = states(model, ind, np.random.default_rng(5), 12)
    q, u = np.repeat(q, 50, axis=0), np.repeat(u, 50, axis=0)
    t = np.zeros(len(q))
    one = sparse.forward_dynamics(t, q, u, [0.1], ind, dep, threads=1)
    two = sparse.forward_dynamics(t, q, u, [0.1], ind, dep, threads=2)
    assert np.array_equal(one[2], two[2]) and np.array_equal(one[1], two[1])
    one = sparse.inverse_dynamics(t, q, u, one[2], ind, dep, 1e12, threads=1)
    two = sparse.inverse_dynamics(t, q, u, two[2], ind, dep, 1e12, threads=2)
    assert all(np.array_equal(a, b) for a, b in zip(one[1:], two[1:]) if isinstance(a, np.ndarray))


def test_a02_n40_through_the_flat_position_on_both_paths():
    """The A02 run (N = 40, 2 s: through the flat position near t = 1.6 s) on the sparse path
    against the published solution and against the dense path (measured: 1.7e-9 and 1e-11)."""
    model = cached_model(ld.examples.n_four_bar(40))[0]
    assert "#define LD_SPARSE 1" in model.c_source
    runs = [simulate_four_bar(40, 2.0, model=m)[1:] for m in (model, with_path(model, False))]
    for r, times in runs:
        assert r.success and r.max_residual < 1e-12, r.message
        err = np.abs(four_bar_b0(r)[1:] - np.array([FOUR_BAR[40][t] for t in times])).max()
        assert err < 2e-8
    (rs, _), (rd, _) = runs
    assert np.abs(rs.q - rd.q).max() < 1e-9 and np.abs(rs.u - rd.u).max() < 1e-9
    # the same steps, the long double repetition near the flat position included (measured 434, 8)
    assert rs.nfev == rd.nfev and rs.nfev_extended == rd.nfev_extended > 0


def test_exported_sparse_library_builds_strict_and_matches(tmp_path):
    """The exported C of a sparse model compiles under -Wall -Wextra -pedantic -Werror and gives
    eq. (20) and eq. (19) as NumPy does from the Python groups (measured 3e-15)."""
    model = cached_model(ld.examples.n_four_bar(10, actuated=True))[0]
    assert "#define LD_SPARSE 1" in model.c_source
    export_c(model, tmp_path)
    name = model.name
    lib_path = tmp_path / f"lib{name}.so"
    run = subprocess.run([compiler(), *FAST, "-fPIC", "-shared", "-o", str(lib_path), str(tmp_path / f"{name}.c"),
                          "-lm"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    lib = ctypes.CDLL(str(lib_path))
    ind = choose_independent(model, ld.assemble(model))
    q, u = states(model, ind, np.random.default_rng(9), 3)
    p = np.ascontiguousarray(model._p)
    for qs, us in zip(q, u):
        tau = np.array([0.4])
        qd, ud = np.zeros(model.n), np.zeros(model.n)
        ind_c = np.array(ind, dtype=np.int32)
        assert lib[f"{name}_forward_dynamics"](_c(p), ctypes.c_double(0.0), _c(qs), _c(us), _c(tau),
                                               _c(ind_c, ctypes.POINTER(ctypes.c_int)), _c(qd), _c(ud)) == 0
        tau19, ud20 = _numpy_eq19_20(model, qs, us, ud, tau, ind)
        assert rel(ud, ud20) < 1e-13
        V, wk = model.velocity(qs)[2:]
        assert rel(qd, V @ us + wk) < 1e-13
        tau_c, cond = np.zeros(1), np.zeros(1)
        assert lib[f"{name}_inverse_dynamics"](_c(p), ctypes.c_double(0.0), _c(qs), _c(us), _c(ud),
                                               _c(ind_c, ctypes.POINTER(ctypes.c_int)), _c(tau_c), _c(cond)) == 0
        assert rel(tau_c, tau) < 1e-12
        q_off, res = qs.copy(), np.zeros(1)
        q_off[complement(model.n, ind)] += 1e-4
        assert lib[f"{name}_assemble"](None, ctypes.c_double(0.0), _c(q_off), _c(ind_c, ctypes.POINTER(ctypes.c_int)),
                                       ctypes.c_double(1e-13), 30, _c(res)) == 0
        assert np.abs(q_off - qs).max() < 1e-11


def test_non_finite_inputs_and_a_singular_partition_are_refused_on_both_paths(paths):
    """No "ok" with NaN inside: a NaN or inf in u, u̇ or τ is 'singular' on both paths (a bare max
    never took a NaN), and so is a partition whose Ĵ is singular to rounding although the growth
    proxy reads 1: the coupler angle ψ1 as the independent speed of the parallel N four-bar, whose
    couplers stay level (its row-scaled pivots: min/max 0 against 1 for a crank)."""
    model, sparse, dense = paths
    ind = choose_independent(model, ld.assemble(model))
    dep = complement(model.n, ind)
    q, u = states(model, ind, np.random.default_rng(3), 1)
    cases = {"u": (u.copy(), np.zeros_like(u), [[0.3]]), "u̇": (u, np.zeros_like(u), [[0.3]]), "τ": (u, np.zeros_like(u), [[np.nan]])}
    cases["u"][0][0, dep[2]] = np.nan
    cases["u̇"][1][0, dep[2]] = np.inf
    for lib in (sparse, dense):
        for what, (uu, ud, tau) in cases.items():
            if what != "u̇":
                assert lib.forward_dynamics([0.0], q, uu, tau, ind, dep)[0] == "singular", what
            if what != "τ":
                assert lib.inverse_dynamics([0.0], q, uu, ud, ind, dep, 1e12)[0] == "singular", what
        psi = [model.coordinate_names.index("psi1")]
        rest = complement(model.n, psi)
        ud = lib.forward_dynamics([0.0], q, u, [[0.3]], ind, dep)[2]
        assert lib.forward_dynamics([0.0], q, u, [[0.3]], psi, rest)[0] == "singular"
        assert lib.inverse_dynamics([0.0], q, u, ud, psi, rest, 1e12)[0] == "singular"
        assert lib.forward_dynamics([0.0], q, u, [[0.3]], ind, dep)[0] == "ok"      # the crank: well posed

"""The compiled path against the NumPy reference path: same equations, same steps, same numbers."""
import subprocess
import sys

import numpy as np
import pytest

import loopdyn as ld
from loopdyn.cache import cached_model
from loopdyn.native.library import build, native
from loopdyn.solve.partition import choose_independent, complement, default_independent, partition


@pytest.fixture(scope="module")
def rss():
    mech = ld.examples.rss_ppap()
    return mech, ld.compile(ld.derive(mech))


def _random_states(model, count, seed=0):
    """Consistent (q, u) near the reference assembly, and random inputs."""
    rng = np.random.default_rng(seed)
    q0 = ld.assemble(model)
    ind = choose_independent(model, q0)
    out = []
    for _ in range(count):
        guess = q0.copy()
        guess[ind] += 0.05 * rng.normal(size=len(ind))
        q = ld.assemble(model, guess, fixed=[model.coordinate_names[i] for i in ind])
        u = partition(model, q, ind).B @ rng.normal(size=len(ind))
        out.append((q, u, rng.normal(size=model.k)))
    return ind, out


def test_native_library_is_built_and_cached(rss, tmp_path):
    _, model = rss
    lib = native(model)
    assert lib is not None and lib.n == model.n
    first = build(model.c_source, tmp_path)
    mtime = first.stat().st_mtime_ns
    assert build(model.c_source, tmp_path) == first and first.stat().st_mtime_ns == mtime


@pytest.mark.parametrize("name", ["rss_ppap", "slider_crank"])
def test_forward_dynamics_matches_numpy(name):
    model = ld.compile(ld.derive(getattr(ld.examples, name)()))
    ind, states = _random_states(model, 5)
    lib = native(model)
    for q, u, tau in states:
        ref = ld.forward_dynamics(model, q, u, tau)
        code, qd, ud, _ = lib.forward_dynamics([0.0], q[None], u[None], tau, ind, complement(model.n, ind))
        assert code == "ok"
        assert np.abs(ud[0] - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())
        # and eq. (20) holds: the acceleration constraint J u̇ + bias = 0
        J = model.velocity(q)[0]
        assert np.abs(J @ ud[0] + model.bias(q, u)).max() < 1e-10


def test_the_compiled_residual_is_the_constraints_largest(rss):
    _, model = rss
    rng = np.random.default_rng(3)
    q = ld.assemble(model) + 0.1 * rng.normal(size=(40, model.n))
    t = np.linspace(0, 1, 40)
    ref = np.abs(model.position(q, t)[0]).max()
    lib = native(model)
    assert ref > 1e-3 and abs(lib.residual(t, q) - ref) <= 1e-14 * ref
    assert lib.residual(t[:1], ld.assemble(model)[None]) < 1e-12
    q[7, 0] = np.nan
    assert np.isnan(lib.residual(t, q))
    with pytest.raises(ValueError, match="shape"):
        lib.residual(t, q[:, :-1])


def _one_at_a_time(lib, t, q, u, ud, ind, dep, limit):
    """The compiled ID sample by sample (the one-sample code): outputs, and the first failure."""
    out, first = [], None
    for i in range(len(t)):
        r = lib.inverse_dynamics(t[i:i + 1], q[i:i + 1], u[i:i + 1], ud[i:i + 1], ind, dep, limit, threads=1)
        if r[0] != "ok" and first is None:
            first = (r[0], i)
        out.append(r)
    return [np.concatenate([o[k] for o in out]) for k in (1, 2, 4, 5)], first


def test_inverse_dynamics_in_lanes_is_the_one_sample_code_bit_for_bit(rss, monkeypatch):
    """On the sparse path (the 2RSS+PPaP) batches of four samples share vector lanes: the outputs
    must be those of one sample at a time to the bit, and a failure in a group must come out as
    the one-sample code reports it (the first failing sample, its code).  ``$LOOPDYN_LANES=0``
    turns the lanes off: the same bytes, one sample at a time."""
    mech, model = rss
    traj = ld.Trajectory.from_spec(mech.trajectories["reference"], mech.t)
    t = np.linspace(0, 1, 1003)                     # not a multiple of four: the last ones alone
    kin = ld.inverse_kinematics(model, traj, t)
    lib = native(model)
    ind = choose_independent(model, kin.q[0])
    dep = complement(model.n, ind)
    ref, first = _one_at_a_time(lib, t, kin.q, kin.u, kin.ud, ind, dep, 1e6)
    assert first is None
    for threads, lanes in ((1, None), (2, None), (1, "0")):
        if lanes is not None:
            monkeypatch.setenv("LOOPDYN_LANES", lanes)
            assert lib.lib.ld_lanes() == 1
        code, tau, cond, bad, growth, sign = lib.inverse_dynamics(t, kin.q, kin.u, kin.ud, ind, dep, 1e6, threads=threads)
        assert code == "ok" and bad == -1
        for a, b in zip((tau, cond, growth, sign), ref):
            assert a.tobytes() == b.tobytes()
    monkeypatch.delenv("LOOPDYN_LANES")
    ud = kin.ud.copy()
    ud[402, 3] = np.nan                             # inside a group of four: a non-finite τ there
    limit = float(np.median(np.maximum(ref[1], ref[2])))    # ... or a limit half the samples pass
    for case in ((ud, 1e6), (kin.ud, limit)):
        want = _one_at_a_time(lib, t, kin.q, kin.u, case[0], ind, dep, case[1])[1]
        got = lib.inverse_dynamics(t, kin.q, kin.u, case[0], ind, dep, case[1], threads=1)
        assert want is not None and (got[0], got[3]) == want


def test_forward_dynamics_in_lanes_is_the_one_sample_code_bit_for_bit(rss):
    """The batched RHS in lanes (the 2RSS+PPaP): along the motion, where B's growth passes the
    refinement's threshold at every sample (each lane refines on its own), and at one state under
    random inputs, the outputs of one sample at a time to the bit; a NaN in one sample of a group
    fails as the one-sample code does."""
    mech, model = rss
    traj = ld.Trajectory.from_spec(mech.trajectories["reference"], mech.t)
    t = np.linspace(0, 1, 403)
    kin = ld.inverse_kinematics(model, traj, t)
    lib = native(model)
    ind = default_independent(model, kin.q[0])          # the actuators: growth 6.8-7.9, refined (chain.c)
    dep = complement(model.n, ind)
    assert lib.inverse_dynamics(t, kin.q, kin.u, kin.ud, ind, dep, 1e9)[4].min() > 4.0
    rng = np.random.default_rng(5)
    tau = rng.normal(size=(len(t), model.k))
    one = (np.zeros(len(t)), np.tile(kin.q[7], (len(t), 1)), np.tile(kin.u[7], (len(t), 1)))
    for T, Q, U in ((t, kin.q, kin.u), one):
        assert _lanes_agree(lib, lambda *a, **k: lib.forward_dynamics(*a, ind, dep, **k), (T, Q, U, tau)) == len(t)
    U = kin.u.copy()
    U[201, 4] = np.nan
    assert lib.forward_dynamics(t, kin.q, U, tau, ind, dep, threads=1)[::3] == ("singular", 201)


def test_the_groups_in_the_lanes_and_the_groups_per_sample_give_the_same_bytes(rss, monkeypatch):
    """The lanes run the dynamics' groups as a copy on vectors (codegen.lanes_function); a group
    it cannot copy (another function than sin, cos, sqrt) gets a stub, and the lanes then call
    the group sample by sample.  Both ways, and one sample at a time, must give the same bytes:
    the 2RSS+PPaP's library against one built with the stubs in place of its copies."""
    from loopdyn.native import codegen
    from loopdyn.native.library import Library
    mech, model = rss
    source = model.c_source
    for name in codegen.LANE_GROUPS:
        start, end = _lanes_copy(source, name)
        assert "return 1;" in source[start:end]                   # the model's groups are copied
        source = source[:start] + codegen.lanes_stub(name) + source[end:]
    stubs = Library(model, build(source)).bind(model._p)
    traj = ld.Trajectory.from_spec(mech.trajectories["reference"], mech.t)
    t = np.linspace(0, 1, 203)
    kin = ld.inverse_kinematics(model, traj, t)
    ind = default_independent(model, kin.q[0])
    dep = complement(model.n, ind)
    tau = np.random.default_rng(2).normal(size=(len(t), model.k))
    batch = (t, kin.q, kin.u, kin.ud, tau, ind, dep, 1e6)
    runs = [_batch_bytes(lib, monkeypatch, lanes, *batch)
            for lib, lanes in ((native(model), "1"), (stubs, "1"), (native(model), "0"))]
    assert runs[0] == runs[1] == runs[2]


def _lanes_copy(source, name) -> tuple:
    """Where the group ``name``'s copy in the lanes is in ``source``: (start, end), its guard included."""
    start = source.rindex("\n#if ", 0, source.index(f"int ld_{name}_v(")) + 1
    return start, source.index("\n#endif\n", start) + len("\n#endif\n")


def _batch_bytes(lib, monkeypatch, lanes, t, q, u, ud, tau, ind, dep, limit) -> list:
    """The bytes of a batched ID and RHS on one thread, with ``$LOOPDYN_LANES`` = ``lanes``."""
    monkeypatch.setenv("LOOPDYN_LANES", lanes)
    ID = lib.inverse_dynamics(t, q, u, ud, ind, dep, limit, threads=1)
    FD = lib.forward_dynamics(t, q, u, tau, ind, dep, threads=1)
    assert ID[0] == FD[0] == "ok"
    return [a.tobytes() for a in (*ID[1:3], *ID[4:], *FD[1:3])]


@pytest.mark.parametrize("whole", [2, 2 ** 53 + 1])
def test_the_groups_in_the_lanes_with_calls_constants_and_time(whole, monkeypatch):
    """An N four-bar (the sparse path) under a force with what the copies in the lanes must map
    lane by lane: sqrt and sin of constants inside expressions, sin of a multiple of an angle, a
    time-dependent cos, a sqrt of a sum; and a whole number no double holds (2^53 + 1, which
    the vector types refuse to round: the group gets a stub).  The same bytes with the lanes as
    one sample at a time, for the ID and the RHS."""
    import sympy as sp
    mech = ld.examples.n_four_bar(7, actuated=True).copy()
    q = {c.name: c.symbol for c in mech.coordinates}
    u = {c.name: mech.speed_symbol(c.name) for c in mech.coordinates}
    mech.force("tip3", (sp.sqrt(2) * q["phi1"] + sp.sin(2 * q["phi1"]) + sp.sqrt(1 + u["phi1"] ** 2)
                        + sp.Integer(whole) * q["phi2"],
                        sp.sin(1) * u["phi2"] + sp.cos(q["phi1"] + mech.t) * sp.sqrt(sp.sin(q["phi3"]) ** 2 + 1), 0))
    model = ld.compile(ld.derive(mech))
    copy = model.c_source[slice(*_lanes_copy(model.c_source, "dynamics"))]
    assert ("V_MAP(sqrt, " in copy and "return 1;" in copy) if whole == 2 else "return 0;" in copy
    ind, states = _random_states(model, 11)
    dep = complement(model.n, ind)
    t = np.linspace(0.0, 1.0, len(states))
    Q, U, tau = (np.array([s[i] for s in states]) for i in range(3))
    ud = np.random.default_rng(4).normal(size=Q.shape)
    runs = [_batch_bytes(native(model), monkeypatch, lanes, t, Q, U, ud, tau, ind, dep, 1e9) for lanes in ("1", "0")]
    assert runs[0] == runs[1]


def _avx2() -> bool:
    try:
        return " avx2 " in open("/proc/cpuinfo").read().replace("\n", " ")
    except OSError:
        return False


def _lanes_agree(lib, call, args):
    """A batch against one-sample calls, on one thread and two: the same code and first failing
    sample; and the batch of the samples that pass alone, whose outputs must match to the byte."""
    N = len(args[0])
    single = [call(*(a[i:i + 1] for a in args)) for i in range(N)]
    first = next((i for i, r in enumerate(single) if r[0] != "ok"), N)
    ok = [i for i, r in enumerate(single) if r[0] == "ok"]
    for threads in (1, 2):
        got = call(*args, threads=threads)
        assert (got[0], got[3]) == ((single[first][0], first) if first < N else ("ok", -1))
        if not ok:
            continue
        got = call(*(a[ok] for a in args), threads=threads)
        assert got[0] == "ok"
        for k in (1, 2, 4, 5) if len(got) > 4 else (1, 2):
            assert got[k].tobytes() == np.concatenate([single[i][k] for i in ok]).tobytes()
    return len(ok)


# The lanes' kernels (runtime.c) on LD_W inputs at once, beside the one-sample kernels they repeat
# lane by lane: BᵀQ's LU and solve (lanes_lu, lanes_lu_solve against lu, lu_solve) and the banded
# elimination of Ĵ (lanes_eliminate against eliminate), outputs and failures per lane.
_KERNELS = r"""
#ifdef LD_LANES
LD_LANE_CODE static void probe_lanes(const double *A, const double *b, const double *const *J, ld_factor_t *F,
                                     double *x, long long *bad, double *X, long long *bad_X)
{
    static ld_lanes_t L;
    ld_v Av[LD_P * LD_P], bv[LD_P];
    ld_vm piv[LD_P];
    for (int l = 0; l < LD_W; l++) {
        for (int e = 0; e < LD_P * LD_P; e++) Av[e][l] = A[l * LD_P * LD_P + e];
        for (int i = 0; i < LD_P; i++) bv[i][l] = b[l * LD_P + i];
    }
    const ld_vm m = lanes_lu(Av, piv);
    lanes_lu_solve(Av, piv, bv);
    ld_v g, Jv[LD_M * LD_N];
    for (int e = 0; e < LD_M * LD_N; e++) Jv[e] = V_GATHER(J, e);
    const ld_vm mX = lanes_eliminate(&L, &F->plan, LD_PATTERN(J), Jv, &g);
    for (int l = 0; l < LD_W; l++) {
        bad[l] = m[l], bad_X[l] = mX[l];
        for (int i = 0; i < LD_P; i++) x[l * LD_P + i] = bv[i][l];
        for (int i = 0; i < LD_M * (LD_P + 1); i++) X[l * LD_M * (LD_P + 1) + i] = L.X[i][l];
    }
}
#endif

/* A: LD_W matrices LD_P x LD_P, b: LD_W vectors; J: LD_W matrices LD_M x LD_N, on the partition
 * ind, dep.  The lanes' outputs in x, bad, X, bad_X and the one-sample code's in x1 .. bad_X1;
 * returns LD_W, or 0 where there are no lanes. */
int probe(const double *A, const double *b, const double *J, const int *ind, const int *dep, double *x, int *bad,
          double *X, int *bad_X, double *x1, int *bad1, double *X1, int *bad_X1)
{
#ifdef LD_LANES
    static ld_factor_t F;
    if (!lanes_available()) return 0;
    plan_make(&F.plan, LD_PATTERN(J), LD_M, ind, dep);
    const double *Js[LD_W];
    long long m[LD_W], mX[LD_W];
    for (int l = 0; l < LD_W; l++) Js[l] = J + l * LD_M * LD_N;
    probe_lanes(A, b, Js, &F, x, m, X, mX);
    for (int l = 0; l < LD_W; l++) {
        double a[LD_P * LD_P], growth;
        int piv[LD_P];
        bad[l] = m[l] != 0, bad_X[l] = mX[l] != 0;
        memcpy(a, A + l * LD_P * LD_P, sizeof a);
        memcpy(x1 + l * LD_P, b + l * LD_P, sizeof(double) * LD_P);
        bad1[l] = lu(LD_P, a, piv) != 0;
        if (!bad1[l]) lu_solve(LD_P, a, piv, x1 + l * LD_P, 1, 1);
        bad_X1[l] = eliminate(LD_PATTERN(J), LD_M, Js[l], NULL, ind, dep, X1 + l * LD_M * (LD_P + 1), &growth, &F) != 0;
    }
    return LD_W;
#else
    (void)A, (void)b, (void)J, (void)ind, (void)dep, (void)x, (void)bad, (void)X, (void)bad_X;
    (void)x1, (void)bad1, (void)X1, (void)bad_X1;
    return 0;
#endif
}
"""


def test_the_lanes_kernels_are_the_one_sample_kernels_lane_by_lane(rss, tmp_path):
    """The kernels the lanes repeat, fed inputs no state reaches: exact zeros of both signs in
    BᵀQ and its right-hand side (a term the one-sample solve skips at a zero multiplier would turn
    -0 into +0), singular and non-finite matrices in some lanes only, and a Ĵ singular to rounding
    in one lane (the degenerate test, which the row-scaled LU's pivots pass).  Every lane must
    fail where the one-sample kernel fails, pass where it passes, and where both pass give its
    numbers to the byte."""
    import ctypes
    if not _avx2():
        pytest.skip("no AVX2 here: the lanes are not built to run (ld_lanes() is 1)")
    _, model = rss
    lib = ctypes.CDLL(str(build(model.c_source + _KERNELS, tmp_path)))
    lib.probe.argtypes = [ctypes.c_void_p] * 13
    W, P, M, N = 4, model.n - model.m, model.m, model.n
    ind = np.array(default_independent(model, ld.assemble(model)), np.int32)
    dep = np.array(complement(N, ind), np.int32)
    J0 = model.velocity(np.array([q for q, _, _ in _random_states(model, 2 * W)[1]]), np.zeros(2 * W))[0]  # (2W, M, N)
    rng = np.random.default_rng(3)
    zero = lambda a, share: np.where(rng.random(a.shape) < share, rng.choice([0.0, -0.0], a.shape), a)  # noqa: E731
    failed = passed = 0
    for trial in range(300):
        A = zero(rng.normal(size=(W, P, P)) * 10.0 ** rng.integers(-3, 4, (W, 1, 1)), 0.3)
        A[:, 0, 1:] = 0.0 if trial % 2 else A[:, 0, 1:]            # zero multipliers in every lane
        b = zero(rng.normal(size=(W, P)), 0.4)
        if trial % 5 == 1:
            A[trial % W, :, trial % P] = 0.0                       # singular in one lane
        if trial % 7 == 2:
            A[(trial + 1) % W, 1, 1] = [np.inf, np.nan][trial % 2]
        J = J0[rng.integers(0, 2 * W, W)].copy()
        J[rng.random(J.shape) < 0.1] *= 0.0                        # exact zeros (of either sign) in Ĵ
        if trial % 3 == 0:
            J[trial % W][:, dep[trial % M]] *= [1e-15, 1e-11, 0.0][trial % 9 // 3]   # degenerate, not, singular
        if trial % 11 == 4:
            J[(trial + 2) % W, trial % M, ind[0]] = np.nan
        A, b, J = (np.ascontiguousarray(a, float) for a in (A, b, J))
        out = [np.zeros((W, P)), np.zeros(W, np.int32), np.zeros((W, M, P + 1)), np.zeros(W, np.int32)]
        one = [np.zeros_like(a) for a in out]
        assert lib.probe(*(a.ctypes.data for a in (A, b, J, ind, dep, *out, *one))) == W
        for l in range(W):
            for k in (0, 2):                                      # x and bad, X and bad_X
                assert out[k + 1][l] == one[k + 1][l], (trial, l, k)
                if not one[k + 1][l]:
                    assert out[k][l].tobytes() == one[k][l].tobytes(), (trial, l, k)
            failed += one[3][l]
            passed += not one[3][l]
    assert failed > 50 and passed > 500          # both ways, many times


@pytest.mark.parametrize("seed", range(4))
def test_lanes_on_far_states_exact_zeros_and_other_partitions(seed):
    """The lanes against the one-sample code where their paths part: states far from the
    reference, exact zeros of either sign (a term the one-sample code skips at a zero multiplier
    changes a zero's sign if computed), partitions chosen at random (some singular somewhere),
    limits that stop the batch inside a group."""
    rng = np.random.default_rng(seed)
    for mech in (ld.examples.rss_ppap(), ld.examples.n_four_bar(6)):
        model = cached_model(mech)[0]
        lib = native(model)
        if _avx2() and model.n >= 7:
            assert lib.lib.ld_lanes() == 4            # the lanes are built and run here
        N = 21
        q = np.array([ld.assemble(model, ld.assemble(model) + 0.3 * rng.normal(size=model.n),
                                  fixed=[model.coordinate_names[i] for i in choose_independent(model, ld.assemble(model))])
                      for _ in range(N)])
        q[[1, 6, 11]] = 0.0                           # sines of 0: exact zeros in J, M, B (in some lanes only)
        q[9, ::2] = 0.0
        q[13:] = q[13] * np.logspace(-1, -8, 8)[:, None]   # towards the flat position: growth, degenerate Ĵ
        u, ud = rng.normal(size=(N, model.n)), rng.normal(size=(N, model.n))
        u[:5], ud[2:6] = 0.0, -0.0                    # exact zeros, both signs
        tau = rng.normal(size=(N, model.k))
        t = np.zeros(N)
        best = choose_independent(model, q[0])
        for ind in (best, sorted(rng.choice(model.n, model.n - model.m, replace=False))):
            dep = complement(model.n, ind)
            passed = _lanes_agree(lib, lambda *a, **k: lib.forward_dynamics(*a, ind, dep, **k), (t, q, u, tau))
            assert passed >= 8 or ind is not best
            if model.k == model.n - model.m:
                for limit in (1e6, 10.0):
                    _lanes_agree(lib, lambda *a, **k: lib.inverse_dynamics(*a, ind, dep, limit, **k), (t, q, u, ud))


def test_inverse_kinematics_and_dynamics_match_numpy(rss, monkeypatch):
    mech, model = rss
    traj = ld.Trajectory.from_spec(mech.trajectories["reference"], mech.t)
    t = np.linspace(0.0, 1.0, 201)
    kin = ld.inverse_kinematics(model, traj, t)
    idr = ld.inverse_dynamics(model, kin)
    monkeypatch.setenv("LOOPDYN_NATIVE", "0")
    plain = ld.compile(ld.derive(mech))
    assert native(plain) is None
    kin_ref = ld.inverse_kinematics(plain, traj, t)
    idr_ref = ld.inverse_dynamics(plain, kin_ref)
    assert np.abs(kin.q - kin_ref.q).max() < 1e-12
    assert np.abs(kin.ud - kin_ref.ud).max() < 1e-9
    assert np.abs(idr.tau - idr_ref.tau).max() < 1e-10
    assert np.allclose(idr.cond, idr_ref.cond, rtol=1e-9)


def test_native_simulation_agrees_with_the_reference_path():
    """Driven motion of the elastic slider-crank: the compiled DOP853 (SciPy's tables and step
    control) and SciPy's own agree at the output times to the tolerance; constraints to 1e-9."""
    model = ld.compile(ld.derive(ld.examples.slider_crank(gravity=True)))
    t_eval = np.linspace(0.0, 0.5, 11)
    for rtol, bound in ((1e-9, 1e-10), (1e-12, 1e-13)):
        nat, ref = (ld.simulate(model, (0, 0.5), {"q1": 0.4, "q2": 0.3}, tau=[0.2], t_eval=t_eval, backend=b, rtol=rtol,
                                atol=rtol / 100) for b in ("native", "python"))
        assert nat.success and ref.success
        assert np.abs(nat.q - ref.q).max() < bound
        assert abs(nat.nfev - ref.nfev) < 0.1 * ref.nfev
        assert nat.max_residual < 1e-9


def test_native_can_be_refused(monkeypatch):
    monkeypatch.setenv("LOOPDYN_NATIVE", "0")
    model = ld.compile(ld.derive(ld.examples.pendulum()))
    with pytest.raises(ld.LoopdynError, match="not available"):
        ld.simulate(model, (0, 0.1), [1.0, 0.0], backend="native")
    assert ld.simulate(model, (0, 0.1), [1.0, 0.0]).success       # 'auto' falls back to NumPy


def test_auto_backend_hands_over_when_the_compiled_run_fails(monkeypatch):
    """A compiled run that fails (here made to fail at t = 2 s) is carried on by the reference
    path from its last output sample, and the result still meets the A02 reference at 5 s."""
    model = ld.compile(ld.derive(ld.examples.n_four_bar(2)))
    lib = native(model)
    real = lib.simulate

    def fails_at_2s(rhs, sim):
        if sim.t >= 2.0:
            return "failed"
        sim.t_end = min(sim.t_end, 2.0)
        return real(rhs, sim)

    monkeypatch.setattr(lib, "simulate", fails_at_2s)
    u0 = np.zeros(model.n)
    u0[:3] = -1.0
    auto = ld.simulate(model, (0, 5), model.guess, u0, t_eval=[0.0, 1.0, 2.0, 5.0])
    assert auto.success and "reference path went on from t = 2 s" in auto.message, auto.message
    alone = ld.simulate(model, (0, 5), model.guess, u0, backend="native")     # reports the failure
    assert alone.status == "failed" and alone.t[-1] == 2.0
    phi, w = auto.q[-1, 0], auto.u[-1, 0]
    b0 = np.array([np.cos(phi), np.sin(phi), -np.sin(phi) * w, np.cos(phi) * w])
    assert np.abs(b0 - [-0.811310461, -0.584615545, -3.569117397, 4.953105171]).max() < 1e-5


def test_a_run_paused_and_resumed_takes_the_same_steps(monkeypatch):
    """The compiled loop returns to Python every PAUSE_NFEV evaluations (here 100: about ten
    times over the run's 1154) and goes on from the accepted state: the same samples, bit for bit."""
    from loopdyn.native import integrate
    model = ld.compile(ld.derive(ld.examples.n_four_bar(2)))
    u0 = np.zeros(model.n)
    u0[:3] = -1.0
    plain = ld.simulate(model, (0, 5), model.guess, u0, backend="native")
    lib, codes = native(model), []
    real = lib.simulate

    def counted(rhs, sim):
        codes.append(real(rhs, sim))
        return codes[-1]

    monkeypatch.setattr(lib, "simulate", counted)
    monkeypatch.setattr(integrate, "PAUSE_NFEV", 100)
    paused = ld.simulate(model, (0, 5), model.guess, u0, backend="native")
    assert codes.count("pause") >= 5, codes
    assert paused.success and plain.success and paused.nfev == plain.nfev
    assert np.array_equal(paused.t, plain.t) and np.array_equal(paused.q, plain.q)


def test_library_refuses_wrong_shapes_and_indices(rss):
    """Every array handed to C is checked: a wrong one is a ValueError naming it, never a read
    past a buffer."""
    _, model = rss
    lib = native(model)
    ind, states = _random_states(model, 2)
    dep = complement(model.n, ind)
    q = np.array([s[0] for s in states])
    u = np.array([s[1] for s in states])
    tau = np.zeros(model.k)
    t = [0.0, 0.0]
    assert lib.forward_dynamics(t, q, u, tau, ind, dep)[0] == "ok"
    bad_calls = {
        "q has shape": lambda: lib.forward_dynamics(t, q[:, :-1], u, tau, ind, dep),
        "u has shape": lambda: lib.forward_dynamics(t, q, u[:1], tau, ind, dep),
        "tau has shape": lambda: lib.forward_dynamics(t, q, u, np.zeros(model.k + 1), ind, dep),
        "independent speeds has": lambda: lib.forward_dynamics(t, q, u, tau, ind[:-1], dep),
        "must be indices in": lambda: lib.forward_dynamics(t, q, u, tau, [*ind[:-1], model.n], dep),
        "each of the 11 coordinates once": lambda: lib.forward_dynamics(t, q, u, tau, ind, [*dep[:-1], ind[0]]),
        "must be distinct": lambda: lib.context(0.0, q[0], [0] * len(ind), ind, tau, 1e-12),
        "ud has shape": lambda: lib.inverse_dynamics(t, q, u, u[:, :2], ind, dep, 1e10),
        "t must be": lambda: lib.inverse_dynamics([], q[:0], u[:0], u[:0], ind, dep, 1e10),
        "qi has shape": lambda: lib.inverse_kinematics(t, q, u[:, ind], u[:, ind], ind, dep, q[0]),
        "q0 has shape": lambda: lib.inverse_kinematics(t, q[:, ind], u[:, ind], u[:, ind], ind, dep, q[0, :3]),
        "integer indices": lambda: lib.context(0.0, q[0], np.asarray(ind, float), ind, tau, 1e-12),
    }
    for message, call in bad_calls.items():
        with pytest.raises(ValueError, match=message):
            call()


_LARGE = """
import sys, threading
import numpy as np
import loopdyn as ld
from loopdyn.native.library import native
from loopdyn.solve.partition import choose_independent, complement, partition

N = 150                      # point masses in a planar chain from the origin to an anchor: n = 300
m = ld.Mechanism("chain")
L, prev = m.parameter("L", 1.0, "m"), (0, 0)
for i in range(1, N + 1):    # a zigzag of links 0.8 along x and 0.6 across: assembled as guessed
    x = m.coordinate(f"x{i}", "actuator" if i < N else "auxiliary", guess=0.8 * i)
    y = m.coordinate(f"y{i}", "auxiliary", guess=0.6 * (i % 2))
    m.frame(f"p{i}", "N", ld.trans(x, y, 0))
    m.point_mass(f"m{i}", f"p{i}", 1.0)
    m.constraint((x - prev[0])**2 + (y - prev[1])**2 - L**2, name=f"link{i}")
    if i < N:
        m.actuator(f"f{i}", joint=x)
    prev = (x, y)
m.constraint((0.8 * (N + 1) - prev[0])**2 + (0.6 * ((N + 1) % 2) - prev[1])**2 - L**2, name="anchor")
m.gravity((0, -9.81, 0))
model = ld.compile(ld.derive(m))
lib = native(model)
q = ld.assemble(model)
ind = choose_independent(model, q)
dep = complement(model.n, ind)
u = partition(model, q, ind).B @ np.linspace(0.1, 0.2, len(ind))
out = {}

def run():                   # in a thread of 1 MiB of stack: the old runtime needed about 3 MiB here
    out["fd"] = lib.forward_dynamics([0.0], q[None], u[None], np.zeros(model.k), ind, dep)
    out["id"] = lib.inverse_dynamics([0.0], q[None], u[None], out["fd"][2], ind, dep, 1e12)

threading.stack_size(1 << 20)
worker = threading.Thread(target=run)
worker.start()
worker.join()
ud, tau = out["fd"][2][0], out["id"][1][0]
out["fd"] = out["fd"][0], float(np.abs(model.velocity(q)[0] @ ud + model.bias(q, u)).max())
out["id"] = out["id"][0], float(np.abs(tau).max())
res = ld.simulate(model, (0, 0.01), q, u, backend="native")
out["sim"] = res.status, res.max_residual
print(model.n, out)
"""


def test_a_model_of_300_coordinates_runs_in_compiled_code():
    """n = 300 (m = 151): forward and inverse dynamics and a short simulation in C, in a
    subprocess (a stack overflow is a segfault, failing this test instead of pytest) and in a
    thread of 1 MiB of stack, where the old runtime's n x n arrays on the stack overflowed.
    Checks: eq. (20)'s acceleration constraint J u̇ + bias = 0 at rounding (1e-9 with |u̇| ~ 10),
    inverse dynamics of u̇ under zero inputs gives zero inputs back (1e-9), |f| after the run
    at Newton's tolerance (1e-9)."""
    run = subprocess.run([sys.executable, "-c", _LARGE], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    n, out = run.stdout.strip().split(" ", 1)
    out = eval(out)                                        # the dict printed by the script
    assert int(n) == 300
    assert out["fd"][0] == "ok" and out["fd"][1] < 1e-9
    assert out["id"][0] == "ok" and out["id"][1] < 1e-9
    assert out["sim"][0] == "finished" and out["sim"][1] < 1e-9


def _single_unit(model, folder):
    """``model``'s library compiled as the one translation unit its source also is (the export's
    build), with the flags of the two-unit build."""
    from loopdyn.native import library
    out = folder / "single.so"
    src = folder / "single.c"
    src.write_text(model.c_source)
    subprocess.run([library.compiler(), *library.FLAGS, "-o", str(out), str(src), "-lm"], check=True)
    return library.Library(model, out)


def _both_builds(symbolic, folder):
    """Two compiled models of ``symbolic``: one on the library built as two units, one on the same
    source built as one."""
    from loopdyn.native import library
    from loopdyn.native.codegen import UNITS_END
    split, single = ld.compile(symbolic), ld.compile(symbolic)
    assert split.c_source.rstrip().endswith(UNITS_END)
    path = build(split.c_source, folder / "split")
    runtime = sorted(p.name for p in (folder / "split").iterdir() if p != path)     # and nothing half-made
    sparse = "#define LD_SPARSE 1" in split.c_source                                # unit 3, the lanes
    assert [n.split("_")[0] for n in runtime] == ["lanes", "runtime"][not sparse:] and all(n.endswith(".o") for n in runtime)
    lib = library.Library(split, path)
    with pytest.raises(AttributeError):         # what the units share is hidden in the library
        lib.lib.ld_evaluate_x_ext
    split._shared.library, single._shared.library = lib, _single_unit(single, folder)
    assert native(single).lib is not native(split).lib
    return single, split


def test_the_two_unit_build_computes_what_one_unit_does(rss, tmp_path):
    """The library built as two translation units at once against the same source compiled
    as one: bit-for-bit equal forward and inverse dynamics of the 2RSS+PPaP at random states,
    and equal steps and states of a run of the A02 four-bar across its flat position (long
    double evaluations: unit 1's code)."""
    single, split = _both_builds(rss[1].symbolic, tmp_path / "rss")
    ind, states = _random_states(split, 20)
    dep = complement(split.n, ind)
    q, u, tau = (np.array([s[k] for s in states]) for k in range(3))
    t = np.zeros(len(q))
    fd = [native(m).forward_dynamics(t, q, u, tau, ind, dep) for m in (single, split)]
    assert fd[0][0] == "ok" and all(np.array_equal(a, b) for a, b in zip(fd[0][1:3], fd[1][1:3]))
    inv = [native(m).inverse_dynamics(t, q, u, fd[0][2], ind, dep, 1e10) for m in (single, split)]
    assert inv[0][0] == "ok" and np.array_equal(inv[0][1], inv[1][1]) and np.array_equal(inv[0][2], inv[1][2])
    assert np.abs(inv[0][1] - tau).max() < 1e-9 * max(1.0, np.abs(tau).max())     # and it is the inverse

    single, split = _both_builds(ld.derive(ld.examples.n_four_bar(2)), tmp_path / "four_bar")
    u0 = np.zeros(split.n)
    u0[:3] = -1.0
    runs = [ld.simulate(m, (0, 2.0), m.guess, u0, backend="native") for m in (single, split)]
    assert runs[0].success and runs[0].nfev_extended > 0        # the long double copy was used
    assert runs[0].nfev == runs[1].nfev and runs[0].nfev_extended == runs[1].nfev_extended
    assert np.array_equal(runs[0].q, runs[1].q) and np.array_equal(runs[0].u, runs[1].u)


def _children() -> set:
    """The process ids of this process's living children (Linux)."""
    from pathlib import Path
    out = set()
    for task in Path("/proc/self/task").iterdir():
        out |= {int(x) for x in (task / "children").read_text().split()}
    return {pid for pid in out if Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"}


def test_the_runtime_object_is_cached_per_dimensions_and_checked(rss, tmp_path, monkeypatch):
    """Unit 2 compiles from the runtime text of the model's dimensions alone, cached: a second
    model of the same dimensions (here the same model under another name) links the same object
    without compiling it; a source whose runtime digest does not match compiles its own unit 2;
    a damaged cached object is compiled again; a failing runtime build falls back to the
    model's own unit 2.  Each library computes eq. (20) bit for bit as the first."""
    from loopdyn.native import codegen, library
    _, model = rss
    ind, states = _random_states(model, 3)
    q, u, tau = (np.array([s[k] for s in states]) for k in range(3))
    dep, t = complement(model.n, ind), np.zeros(len(q))

    def ud(source, folder):
        path = build(source, folder)
        out = library.Library(model, path).bind(model._p).forward_dynamics(t, q, u, tau, ind, dep)
        assert out[0] == "ok"
        return out[2]

    first = ud(model.c_source, tmp_path)
    [obj] = tmp_path.glob("runtime_*.o")
    mtime = obj.stat().st_mtime_ns
    renamed = model.c_source.replace("for model", "for the renamed model", 1)
    assert codegen.runtime_of(renamed) == codegen.runtime_of(model.c_source) is not None
    assert np.array_equal(ud(renamed, tmp_path), first) and obj.stat().st_mtime_ns == mtime
    digest = codegen.runtime_of.__globals__["_digest"](codegen.runtime_of(model.c_source))
    assert codegen.runtime_of(model.c_source.replace(digest, "0" * len(digest))) is None
    assert np.array_equal(ud(model.c_source.replace(digest, "0" * len(digest)), tmp_path / "own"), first)
    assert not list((tmp_path / "own").glob("runtime_*.o"))          # the model's own unit 2
    obj.write_bytes(b"not an object")
    assert np.array_equal(ud(renamed.replace("renamed", "third"), tmp_path), first)
    assert obj.read_bytes().startswith(b"\x7fELF")

    broken = lambda cc, text, folder, k=2: library._Unit(cc, None, k, folder / f"runtime_{k}.o", "#error broken\n")  # noqa: E731
    monkeypatch.setattr(library, "_runtime", broken)
    assert np.array_equal(ud(renamed.replace("renamed", "fourth"), tmp_path / "fallback"), first)
    assert [p.name for p in (tmp_path / "fallback").iterdir() if not p.name.endswith(".so")] == []


def test_the_runtime_compiles_while_deriving_and_stops_with_it(tmp_path, monkeypatch):
    """``cached_model`` on an empty cache starts unit 2's compiler once the dimensions are known
    (its object is there once the library is built, with no second compiler); a derivation
    failing after that leaves no compiler running and no file behind."""
    import importlib

    from loopdyn.cache import cached_model
    from loopdyn.native import library
    monkeypatch.setenv("LOOPDYN_CACHE", str(tmp_path))
    monkeypatch.setattr(library, "_core_free", lambda: True)         # whatever the machine's load
    started = []
    real = library.prepare
    monkeypatch.setattr(library, "prepare", lambda *dims: started.append(real(*dims)) or started[-1])
    mech = ld.examples.slider_crank()
    before = _children()

    def fail(*args, **kwargs):
        assert started[0].target in library._PENDING and _children() - before        # the compiler is at work
        raise ld.ModelError("stop here")
    monkeypatch.setattr(importlib.import_module("loopdyn.derive.model"), "kane", fail)
    with pytest.raises(ld.ModelError, match="stop here"):
        cached_model(mech, directory=tmp_path)
    assert len(started) == 1 and started[0].target not in library._PENDING and not _children() - before
    assert not [p for p in (tmp_path / "native").iterdir() if not p.name.startswith("runtime_")]
    monkeypatch.undo()
    started.clear()
    monkeypatch.setattr(library, "_core_free", lambda: True)
    monkeypatch.setattr(library, "prepare", lambda *dims: started.append(real(*dims)) or started[-1])
    monkeypatch.setenv("LOOPDYN_CACHE", str(tmp_path / "second"))
    model, hit = cached_model(mech, directory=tmp_path / "second")
    assert not hit and started[0].target in library._PENDING
    lib = native(model)
    assert started[0].target not in library._PENDING and lib is not None
    assert list((tmp_path / "second" / "native").glob("runtime_*.o")) == [started[0].target]


def test_another_compiler_or_runtime_never_reuses_an_object(rss, tmp_path, monkeypatch):
    """The cached runtime object is keyed by the compiler's program (path, size, time) and by the
    runtime's text: another of either builds its own object and library."""
    from loopdyn.native import codegen, library
    _, model = rss
    first = build(model.c_source, tmp_path)
    monkeypatch.setattr(library, "_compiler_id", lambda cc: "an upgraded compiler")
    second = build(model.c_source, tmp_path)
    assert second != first and len(list(tmp_path.glob("runtime_*.o"))) == 2
    monkeypatch.undo()
    runtime = codegen.runtime_of(model.c_source)
    assert library._runtime(library.compiler(), runtime, tmp_path) in set(tmp_path.glob("runtime_*.o"))
    other = library._runtime(library.compiler(), runtime.replace("LD_NEWTON_AIM 1e-3", "LD_NEWTON_AIM 1e-4"), tmp_path)
    assert isinstance(other, library._Unit)           # an edited runtime: compiled, not the cached object
    other.cancel()
    assert len(list(tmp_path.glob("runtime_*.o"))) <= 3 and not list(tmp_path.glob(".unit-*"))


def _live_code(obj) -> list:
    """The machine code of an object's functions but the long double groups (dead code in unit 2),
    function by function, without addresses and with the vector registers unnumbered: the two
    units' constant pools differ (the long double groups' bodies in the model's own unit), and GCC
    may then load two constants into each other's register (seen in the sparse path's eq. 20),
    the same instructions otherwise."""
    import re
    import shutil
    objdump = shutil.which("objdump")
    assert objdump, "objdump (binutils, installed with the compiler) is needed to read the objects"
    out, name = [], None
    for line in subprocess.run([objdump, "-d", "--no-show-raw-insn", str(obj)], capture_output=True, text=True,
                               check=True).stdout.splitlines():
        head = re.match(r"^[0-9a-f]+ <(.*)>:$", line)
        if head:
            name = head.group(1)
        elif name and "\t" in line and not re.fullmatch(r"ld_\w+_x", name):
            code = re.sub(r"[0-9a-f]+ <[^>]*>", "X", line.split("\t", 1)[1])
            code = re.sub(r"%([xyz])mm[0-9]+", r"%\1mm", re.sub(r"0x[0-9a-f]+\(%rip\)", "R", code))
            out.append((name, code))
    return sorted(out, key=lambda x: x[0])             # stable: each function's order kept


def test_a_source_from_before_unit_3_builds_as_two_units(rss, tmp_path):
    """A sparse source generated before the lanes had a unit of their own (a model pickled by an
    older loopdyn: its runtime has no unit-3 guards, unit 2 holds the lanes) is built as two
    units, not given a unit 3 that would define everything again; it computes the same bytes."""
    from loopdyn.native import codegen, library
    _, model = rss
    old = model.c_source
    for guard in ("#if LD_UNIT >= 2\n", "#if LD_UNIT != 2\n", "#if LD_UNIT != 3 "):
        assert old.count(guard) == 1
    old = old.replace("#if LD_UNIT >= 2\n", "#if 0\n").replace("#if LD_UNIT != 2\n", "#if 1\n")
    old = old.replace("#if LD_UNIT != 3 ", "#if 1 ")
    digest = codegen.runtime_of.__globals__["_digest"](codegen.runtime_of(model.c_source))
    old = old.replace(digest, "0" * len(digest))            # its runtime text, not today's
    assert codegen.has_lanes(model.c_source) and not codegen.has_lanes(old) and codegen.runtime_of(old) is None
    lib = library.Library(model, build(old, tmp_path)).bind(model._p)
    assert not list(tmp_path.glob("*.o"))                   # its own two units: nothing cached
    ind, states = _random_states(model, 8)
    q, u, tau = (np.array([s[k] for s in states]) for k in range(3))
    dep, t = complement(model.n, ind), np.zeros(len(q))
    got, want = (x.forward_dynamics(t, q, u, tau, ind, dep) for x in (lib, native(model)))
    assert got[0] == want[0] == "ok" and got[2].tobytes() == want[2].tobytes()


def test_the_runtime_unit_is_the_models_own_unit_2(rss, tmp_path):
    """Units 2 and 3 compiled from the runtime text of the dimensions are, instruction for
    instruction, those units compiled from the model's own source (its stand-ins of the groups
    never called, the rest the same code), so the cached objects change no result: the 2RSS+PPaP
    (the sparse path, whose unit 3 holds the lanes) and the five-bar (the dense one, no unit 3)."""
    from loopdyn.native import codegen, library
    models = {"rss_ppap": rss[1], "five_bar": cached_model(ld.examples.five_bar())[0]}
    assert [codegen.has_lanes(m.c_source) for m in models.values()] == [True, False]
    for label, model in models.items():
        for unit in (2, 3)[:1 + codegen.has_lanes(model.c_source)]:
            objects = []
            for name, text in (("own", model.c_source), ("runtime", codegen.runtime_of(model.c_source))):
                (tmp_path / label / name).mkdir(parents=True, exist_ok=True)
                (tmp_path / label / name / "model.c").write_text(text)
                objects.append(library._Unit(library.compiler(), tmp_path / label / name / "model.c", unit,
                                             tmp_path / label / name / f"u{unit}.o"))
            own, runtime = (_live_code(u.wait()) for u in objects)
            assert len(own) > (1000 if unit == 2 else 500) and own == runtime, (label, unit)
            assert any(name == "lanes_forward" for name, _ in own) == (unit == 3), (label, unit)


def test_no_early_compile_on_a_busy_machine_or_a_large_model(tmp_path, monkeypatch):
    """The early compile waits for build() when no core is free (load average at the cores) or
    when the model may take the sparse path (its patterns unknown at the dimensions)."""
    from loopdyn.native import library
    monkeypatch.setenv("LOOPDYN_CACHE", str(tmp_path))
    monkeypatch.setattr(library.os, "getloadavg", lambda: (float(library.cores()),) * 3)
    assert library.prepare(11, 8, 8, 3, 60) is None
    monkeypatch.setattr(library.os, "getloadavg", lambda: (0.0,) * 3)
    assert library.prepare(library.SPARSE_MIN_N, 8, 8, 3) is None        # J's nonzeros not given
    assert library.prepare(11, 8, 8, 3, 25) is None                      # J 28 % nonzero: sparse
    unit = library.prepare(11, 8, 8, 3, 60)                              # J 68 %: the dense path
    assert isinstance(unit, library._Unit)
    with library._PENDING_LOCK:
        library._PENDING.pop(unit.target)
    unit.cancel()

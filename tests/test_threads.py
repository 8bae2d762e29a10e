"""The batched compiled drivers over several threads: the same numbers bit for bit, the same
failures at the same samples, and the thread count from the keyword or the environment."""
import numpy as np
import pytest

import loopdyn as ld
from loopdyn.native.library import native
from loopdyn.native.threads import MIN_SAMPLES, cores, one_thread, thread_count
from loopdyn.solve.partition import complement, default_independent, resolve_indices

N = 3000                     # 11 segments of the inverse kinematics' path; 16 chunks of 188 samples on two threads


@pytest.fixture(scope="module")
def rss():
    mech = ld.examples.rss_ppap()
    model = ld.compile(ld.derive(mech))
    traj = ld.Trajectory.from_spec(mech.trajectories["reference"], mech.t)
    return mech, model, traj, np.linspace(0.0, 1.0, N)


def _same(a, b):
    return all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b))


def test_results_are_bit_for_bit_those_of_one_thread(rss):
    _, model, traj, t = rss
    kin = {T: ld.inverse_kinematics(model, traj, t, threads=T) for T in (1, 2, 3)}
    ID = {T: ld.inverse_dynamics(model, kin[1], threads=T) for T in (1, 2, 3)}
    lib = native(model)
    ind = default_independent(model, kin[1].q[0], t[0])
    tau = ID[1].tau
    fd = {T: lib.forward_dynamics(t, kin[1].q, kin[1].u, tau, ind, complement(model.n, ind), threads=T)
          for T in (1, 2, 3)}
    for T in (2, 3):
        assert _same((kin[1].q, kin[1].u, kin[1].ud, kin[1].residual), (kin[T].q, kin[T].u, kin[T].ud, kin[T].residual))
        assert _same((ID[1].tau, ID[1].cond), (ID[T].tau, ID[T].cond))
        assert fd[T][0] == "ok" and _same(fd[1][1:3], fd[T][1:3])
    # the forward dynamics under the computed inputs gives back the prescribed accelerations
    assert np.abs(fd[2][2] - kin[1].ud).max() < 1e-8 * max(1.0, np.abs(kin[1].ud).max())


def test_calls_from_several_python_threads_at_once_are_those_made_one_after_the_other(rss):
    """The compiled calls release the GIL (ctypes), so Python threads run them at once, here four,
    each call on two threads of its own: per call its own work arrays and outputs, no shared
    state, so each result is bit for bit the same call's made alone (a race would show only when
    the calls overlap, which is likely over 12 calls of 1,500-3,000 samples, not certain)."""
    from concurrent.futures import ThreadPoolExecutor
    _, model, traj, t = rss
    kin = ld.inverse_kinematics(model, traj, t)
    halves = [slice(0, N // 2), slice(N // 2, N)]
    parts = [ld.inverse_kinematics(model, traj, t[h]) for h in halves]

    def work(k):         # the two halves, and the whole on two threads and on one
        return [ld.inverse_dynamics(model, parts[k] if k < 2 else kin, threads=2 if k < 3 else 1).tau for _ in range(3)]

    alone = [work(k) for k in range(4)]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(work, range(4)))
    for a, b in zip(alone, together):
        assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(alone[0][0], alone[1][0])           # the threads did different work


def test_the_segmented_path_is_the_continuation_of_the_reference_path(rss, monkeypatch):
    mech, model, traj, _ = rss
    t = np.linspace(0.0, 1.0, 1200)            # 4 segments
    kin = ld.inverse_kinematics(model, traj, t, threads=2)
    monkeypatch.setenv("LOOPDYN_NATIVE", "0")
    plain = ld.compile(ld.derive(mech))
    assert native(plain) is None
    ref = ld.inverse_kinematics(plain, traj, t)
    assert np.abs(kin.q - ref.q).max() < 1e-11
    assert np.abs(kin.ud - ref.ud).max() < 1e-8


def test_the_first_failing_sample_in_sample_order_is_reported(rss):
    _, model, traj, t = rss
    kin = ld.inverse_kinematics(model, traj, t)
    lib = native(model)
    ind = default_independent(model, kin.q[0], t[0])
    dep = complement(model.n, ind)
    q = kin.q.copy()
    q[[700, 2600]] = np.nan                    # in an early chunk and in one of the last
    many, late = kin.q.copy(), kin.q.copy()
    many[1234::97] = np.nan                    # in every chunk from the 7th on (chunks of 188 on two threads)
    late[[1129, *range(1503, N, 188)]] = np.nan     # early in the 7th, at the end of every one after it:
    for T in (1, 2, 3, 8) * 5:                      # those fail after the 7th, the lowest is still the first
        for Q, first in ((q, 700), (many, 1234), (late, 1129)):
            code, *_, bad, _, _ = lib.inverse_dynamics(t, Q, kin.u, kin.ud, ind, dep, 1e10, threads=T)
            assert (code, bad) == ("singular", first)
            assert lib.forward_dynamics(t, Q, kin.u, np.zeros(model.k), ind, dep, threads=T)[3] == first
    # inverse kinematics: an input out of reach in the middle of a later segment
    free, ind_q = complement(model.n, resolve_indices(model, traj.names)), resolve_indices(model, traj.names)
    qi, ui, udi = traj.sample(t)
    qi = qi.copy()
    qi[1900:1950] += 10.0                      # no assembly there
    outs = [lib.inverse_kinematics(t, qi, ui, udi, ind_q, free, kin.q[0], threads=T) for T in (1, 2, 3)]
    assert [(o[0], o[5]) for o in outs] == [("newton", 1900)] * 3
    assert all(np.array_equal(outs[0][1][:1900], o[1][:1900]) for o in outs)
    assert np.abs(outs[0][1][:1900] - kin.q[:1900]).max() < 1e-11


def test_thread_count_from_keyword_environment_and_cores(monkeypatch):
    monkeypatch.delenv("LOOPDYN_THREADS", raising=False)
    assert thread_count(10 ** 6) == cores()
    assert thread_count(MIN_SAMPLES - 1) == 1                  # a small batch: one thread
    assert thread_count(5, threads=3) == 3 and thread_count(2, threads=8) == 2
    monkeypatch.setenv("LOOPDYN_THREADS", "3")
    assert thread_count(10 ** 6) == 3
    for wrong in ("0", "two"):
        monkeypatch.setenv("LOOPDYN_THREADS", wrong)
        with pytest.raises(ld.ModelError, match="LOOPDYN_THREADS"):
            thread_count(10 ** 6)
    with pytest.raises(ld.ModelError, match="threads"):
        thread_count(100, threads=0)
    monkeypatch.setenv("LOOPDYN_THREADS", "3")
    with one_thread():                            # a sweep's chunk: the designs take the cores
        assert thread_count(10 ** 6) == 1 and thread_count(10 ** 6, threads=2) == 2
    assert thread_count(10 ** 6) == 3

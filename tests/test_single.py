"""One evaluation from Python (Library.single): the C extension module against the batched calls."""
import subprocess
import sys

import numpy as np
import pytest

import loopdyn as ld
from loopdyn.native import library
from loopdyn.native.library import native
from loopdyn.solve.partition import choose_independent, complement, partition


@pytest.fixture(scope="module")
def rss():
    model = ld.compile(ld.derive(ld.examples.rss_ppap()))
    q0 = ld.assemble(model)
    ind = choose_independent(model, q0)
    rng = np.random.default_rng(1)
    states = []
    for _ in range(8):
        guess = q0.copy()
        guess[ind] += 0.05 * rng.normal(size=len(ind))
        q = ld.assemble(model, guess, fixed=[model.coordinate_names[i] for i in ind])
        states.append((q, partition(model, q, ind).B @ rng.normal(size=len(ind)), rng.normal(size=model.k)))
    return model, ind, states


def _batched(lib, ind, states):
    """q̇, u̇ and the τ that gives back u̇, of the batched calls (one thread) at ``states``."""
    q, u, tau = (np.array([s[k] for s in states]) for k in range(3))
    t = np.linspace(0.0, 1.0, len(q))
    dep = complement(lib.n, ind)
    code, qd, ud, _ = lib.forward_dynamics(t, q, u, tau, ind, dep, threads=1)
    assert code == "ok"
    if lib.k != lib.p:
        return t, qd, ud, None
    code, tau_back = lib.inverse_dynamics(t, q, u, ud, ind, dep, 1e6, threads=1)[:2]
    assert code == "ok"
    return t, qd, ud, tau_back


@pytest.mark.parametrize("example", ["rss_ppap", "five_bar", "n_four_bar", "stewart_gough"])
def test_single_calls_equal_the_batched_calls_bit_for_bit(rss, example):
    """``forward_dynamics`` and ``inverse_dynamics`` of the extension module give, state by state,
    exactly the batched call's numbers (the same C functions; all but the five-bar on the sparse
    path, whose work arrays are zeroed once), which eq. (20)
    and its inverse check: u̇ against the NumPy path to 1e-12, τ back from u̇ to 1e-9."""
    if example == "rss_ppap":
        model, ind, states = rss
    else:
        mech = ld.examples.n_four_bar(10) if example == "n_four_bar" else getattr(ld.examples, example)()
        model = ld.compile(ld.derive(mech))
        q = ld.assemble(model)
        ind = choose_independent(model, q)
        rng = np.random.default_rng(2)
        states = [(q, partition(model, q, ind).B @ rng.normal(size=len(ind)), rng.normal(size=model.k))
                  for _ in range(3)]
    lib = native(model)
    single = lib.single(ind, complement(model.n, ind))
    assert type(single).__module__ == "_ldcall"                 # the extension, not the ctypes path
    t, qd, ud, tau_back = _batched(lib, ind, states)
    for s, (q, u, tau) in enumerate(states):
        one_qd, one_ud = single.forward_dynamics(t[s], q, u, tau)
        assert np.array_equal(one_qd, qd[s]) and np.array_equal(one_ud, ud[s])
        ref = ld.forward_dynamics(model, q, u, tau, t=t[s])
        assert np.abs(one_ud - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())
        if tau_back is not None:
            assert np.array_equal(single.inverse_dynamics(t[s], q, u, ud[s]), tau_back[s])
            assert np.abs(tau_back[s] - tau).max() <= 1e-9 * max(1.0, np.abs(tau).max())
    assert (example != "five_bar") == ("#define LD_SPARSE 1" in model.c_source)    # the paths meant


def test_single_checks_its_arguments(rss):
    """A wrong shape or dtype is a ValueError naming the argument; integers, lists and strided
    views are converted and give the same numbers."""
    model, ind, states = rss
    q, u, tau = states[0]
    n = model.n
    single = native(model).single(ind, complement(n, ind))
    qd, ud = single.forward_dynamics(0.0, q, u, tau)
    for args, match in [((0.0, q[:-1], u, tau), r"q has shape \(%d,\), expected \(%d,\)" % (n - 1, n)),
                        ((0.0, q[None], u, tau), r"q has shape \(1, %d\)" % n),
                        ((0.0, q, u.astype(complex), tau), "u must hold real numbers, got dtype complex128"),
                        ((0.0, q, u, tau[:1]), r"tau has shape \(1,\), expected \(%d,\)" % model.k),
                        ((0.0, q, u, "x"), "tau must be an array"),
                        (("now", q, u, tau), "t must be a real number")]:
        with pytest.raises(ValueError, match=match):
            single.forward_dynamics(*args)
    with pytest.raises(ValueError, match=r"ud has shape \(%d,\)" % (n + 1)):
        single.inverse_dynamics(0.0, q, u, np.zeros(n + 1))
    with pytest.raises(TypeError, match="takes 4 arguments"):
        single.forward_dynamics(0.0, q, u)
    wide = np.zeros((n, 2))
    wide[:, 0] = u
    same = single.forward_dynamics(0, q.tolist(), wide[:, 0], tau)        # a list, a strided view
    assert np.array_equal(same[0], qd) and np.array_equal(same[1], ud)
    assert np.array_equal(single.forward_dynamics(0.0, q, np.zeros(n, int), tau)[1],
                          single.forward_dynamics(0.0, q, np.zeros(n), tau)[1])
    with pytest.raises(ValueError, match="independent speeds has"):
        native(model).single(ind[:-1], complement(n, ind))


def test_single_raises_at_a_singular_state(rss):
    """Without masses (every parameter 0) BᵀMB is singular: SingularConfigurationError at the
    time asked; an inverse dynamics whose condition limit is below 1 fails its limit."""
    model, ind, states = rss
    q, u, tau = states[0]
    dep = complement(model.n, ind)
    massless = native(model).bind(np.zeros(len(model._p))).single(ind, dep)
    with pytest.raises(ld.SingularConfigurationError, match="t = 0.25 s"):
        massless.forward_dynamics(0.25, q, u, tau)
    strict = native(model).single(ind, dep, cond_limit=0.5)
    with pytest.raises(ld.SingularConfigurationError, match="BᵀQ"):
        strict.inverse_dynamics(0.0, q, u, np.zeros(model.n))


def test_without_python_headers_the_ctypes_path_serves(rss, monkeypatch):
    """No Python.h: no error, :class:`loopdyn.native.library.Single` over ctypes, the same numbers."""
    import sysconfig
    model, ind, states = rss
    lib, dep = native(model), complement(model.n, ind)
    fast = lib.single(ind, dep)
    monkeypatch.setattr(library, "_EXTENSION", [])
    monkeypatch.setattr(sysconfig, "get_paths", lambda: {"include": "/nonexistent"})
    slow = lib.single(ind, dep)
    assert isinstance(slow, library.Single)
    for q, u, tau in states[:3]:
        a, b = fast.forward_dynamics(0.1, q, u, tau), slow.forward_dynamics(0.1, q, u, tau)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
        assert np.array_equal(fast.inverse_dynamics(0.1, q, u, a[1]), slow.inverse_dynamics(0.1, q, u, a[1]))
    massless = lib.bind(np.zeros(len(model._p))).single(ind, dep)
    with pytest.raises(ld.SingularConfigurationError):
        massless.forward_dynamics(0.0, *states[0])


_SECOND = """
import loopdyn as ld
from loopdyn.native import library
assert library.extension() is not None
print(library.builds)
"""


def test_the_extension_module_is_cached(tmp_path):
    """A second process finds the module built by the first: no compiler run, file untouched."""
    env = {**__import__("os").environ, "LOOPDYN_CACHE": str(tmp_path)}
    runs = [subprocess.run([sys.executable, "-c", _SECOND], capture_output=True, text=True, env=env, timeout=120)
            for _ in range(2)]
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr[-2000:]
    assert [r.stdout.split() for r in runs] == [["1"], ["0"]]
    assert len(list((tmp_path / "native").glob("ldcall_*"))) == 1

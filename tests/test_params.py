"""Parameters at run time: ``with_params`` shares the generated code and the C library, and
evaluates like a model compiled with the same values (both checked against SymPy's own
evaluation of the derived equations); the reference assembly keeps its branch."""
import numpy as np
import pytest
import sympy as sp

import loopdyn as ld
from loopdyn import examples
from loopdyn.cache import cached_model
from loopdyn.native import library
from loopdyn.native.library import native

EXAMPLES = sorted(examples.CATALOGUE)


def _model(name):
    return cached_model(examples.CATALOGUE[name]())[0]


def _perturbed(model, seed=0):
    """Every parameter moved by 2-6 % (zero ones to 0.01): values no test here was tuned to."""
    rng = np.random.default_rng(seed)
    p = model.parameter_vector()
    return dict(zip(model.parameter_names, np.where(p != 0, p * (1 + rng.uniform(0.02, 0.06, p.shape)), 0.01)))


def _sympy(model, values, q, u):
    """M, h, Q, f, J of the symbolic model evaluated by SymPy with ``values`` substituted."""
    sym = model.symbolic
    subs = {s: sp.Float(values[str(s)]) for s in sym.parameters} | dict(zip(sym.coordinates, map(sp.Float, q)))
    subs |= dict(zip(sym.speeds, map(sp.Float, u))) | {sym.t: sp.Float(0.1)}
    def ev(mat):
        return np.array(sp.Matrix(mat).xreplace(subs).evalf(), dtype=float)
    return [ev(sym.M), ev(sym.h).ravel(), ev(sym.Q), ev(sym.f).ravel(), ev(sym.J)]


@pytest.mark.parametrize("name", EXAMPLES)
def test_with_params_evaluates_like_a_model_compiled_with_the_values(name):
    nominal = _model(name)
    values = _perturbed(nominal)
    shared = nominal.with_params(values, guess=nominal.guess)
    compiled = ld.compile(nominal.symbolic, values)
    rng = np.random.default_rng(1)
    q, u = nominal.guess + 0.05 * rng.standard_normal(nominal.n), rng.standard_normal(nominal.n)
    a = shared.dynamics(q, u, 0.1)
    b = compiled.dynamics(q, u, 0.1)
    ref = _sympy(nominal, values, q, u)
    mine = [a[0], a[1], a[2], shared.position(q, 0.1)[0], a[3]]
    for x, y, r in zip(mine, [b[0], b[1], b[2], compiled.position(q, 0.1)[0], b[3]], ref):
        scale = max(1.0, np.abs(r).max(initial=0))
        assert np.abs(x - y).max(initial=0) <= 1e-12 * scale          # the same code with the same values
        assert np.abs(x - r).max(initial=0) <= 1e-11 * scale          # SymPy's evaluation: independent of the code
    base = nominal.dynamics(q, u, 0.1)
    assert not nominal.parameter_names or any(np.abs(x - y).max(initial=0) > 1e-6 for x, y in zip(base[:4], a[:4]))


def test_no_build_for_a_new_design(monkeypatch):
    nominal = _model("rss_ppap")
    lib = native(nominal)
    builds = []
    monkeypatch.setattr(library, "build", lambda *a, **k: builds.append(a) or pytest.fail("built again"))
    other = nominal.with_params(l=0.32, m_B=0.6)
    assert native(other).lib is lib.lib and builds == []
    # the C path reads the new values: against the NumPy path of a model compiled with them
    t = np.linspace(0, 1, 201)
    traj = examples.rss_ppap_trajectory()
    run = ld.inverse_dynamics(other, ld.inverse_kinematics(other, traj, t))
    compiled = ld.compile(nominal.symbolic, {"l": 0.32, "m_B": 0.6})
    compiled._shared.library = False                    # no native library: NumPy throughout
    ref = ld.inverse_dynamics(compiled, ld.inverse_kinematics(compiled, traj, t))
    assert np.abs(run.tau - ref.tau).max() <= 1e-9 * np.abs(ref.tau).max()
    base = ld.inverse_dynamics(nominal, ld.inverse_kinematics(nominal, traj, t))
    assert np.abs(run.tau[:, 0] - base.tau[:, 0]).max() > 0.1 * np.abs(base.tau[:, 0]).max()


def test_params_keyword_on_the_algorithms():
    nominal = _model("five_bar")
    q = ld.assemble(nominal, params={"L2": 0.27})
    assert np.abs(nominal.with_params(L2=0.27).position(q)[0]).max() < 1e-10
    assert np.abs(nominal.position(q)[0]).max() > 1e-3
    with pytest.raises(ld.ModelError, match="unknown parameter 'L9'"):
        ld.assemble(nominal, params={"L9": 1.0})
    with pytest.raises(ld.ModelError, match="finite"):
        nominal.with_params(L2=float("nan"))


def _elbows(q, names):
    """sin(beta_i - theta_i) of the five-bar: < 0 for chain 1 and > 0 for chain 2 outwards."""
    i = {n: k for k, n in enumerate(names)}
    return np.sin(q[..., i["beta1"]] - q[..., i["theta1"]]), np.sin(q[..., i["beta2"]] - q[..., i["theta2"]])


def test_a_sweep_of_L2_keeps_the_elbows_outwards():
    nominal = _model("five_bar")
    L2 = np.linspace(0.18, 0.40, 12)
    P = nominal.parameter_vector({"L2": L2})
    q, ok, _ = ld.assemble_designs(nominal, P)
    assert ok.all()
    e1, e2 = _elbows(q, nominal.coordinate_names)
    assert (e1 < 0).all() and (e2 > 0).all()
    for k, L in enumerate(L2):                       # each design's assembly closes its own loops
        f = nominal.position(q[k], params=P[k])[0]
        assert np.abs(f).max() < 1e-10
        # and the distal links have the design's length (the loop equations' own content)
        x, y, th1, b1 = (q[k][nominal.coordinate_names.index(n)] for n in ("x", "y", "theta1", "beta1"))
        elbow = np.array([-0.125 + 0.2 * np.cos(th1), 0.2 * np.sin(th1)])
        assert abs(np.hypot(*(np.array([x, y]) - elbow)) - L) < 1e-10
    single = nominal.with_params(L2=L2[-1])
    assert np.abs(single.guess - q[-1]).max() < 1e-9


def test_a_design_off_the_branch_is_refused():
    nominal = _model("five_bar")
    # bases 1 m apart, legs 0.9 m long in all: no assembly at all
    q, ok, messages = ld.assemble_designs(nominal, nominal.parameter_vector({"d": np.array([0.25, 1.0])}))
    assert ok.tolist() == [True, False] and np.isnan(q[1]).all() and messages[1]
    with pytest.raises(ld.AssemblyError, match="'d': 1.0"):
        nominal.with_params(d=1.0)


def test_per_design_arrays_broadcast_against_samples():
    nominal = _model("five_bar")
    P = nominal.parameter_vector({"L2": np.array([0.24, 0.25, 0.26])})     # (3, npar)
    q = np.tile(nominal.guess, (3, 5, 1))                                  # 3 designs x 5 samples
    M = nominal.dynamics(q, np.zeros_like(q), 0.0, params=P[:, None, :])[0]
    assert M.shape == (3, 5, 6, 6)
    for k in range(3):
        one = nominal.with_params(P[k], guess=nominal.guess).dynamics(nominal.guess, np.zeros(6))[0]
        assert np.array_equal(M[k, 2], one)
    by_name = nominal.position(q[:, 0], params={"L2": np.array([0.24, 0.25, 0.26])})[0]
    assert np.array_equal(by_name, nominal.position(q[:, 0], params=P)[0])

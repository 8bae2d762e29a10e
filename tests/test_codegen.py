"""The code generator: the functions it supports give the same numbers on every path (scalar
Python, batched NumPy, C) and equal a hand computation; the others are refused at compile time;
the generated code does not depend on the hash seed."""
import ctypes
import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import loopdyn as ld
from loopdyn.io import dumps, loads
from loopdyn.native.library import BuildError, build, native

P = dict(m=2.0, m2=0.5, g=9.81, mu=0.3, k=50.0, xmax=0.5, k1=10.0, k2=20.0, F0=1.5, a=0.1, c=0.4, v0=0.05, d=0.7)

# A block x on a line with Coulomb friction, two one-sided limit springs, a stiffness that
# changes sign with x, a step force, smooth (tanh) and quadratic friction; a follower y rides a
# cam y = x²/2 for x > 0 (flat for x <= 0) under gravity, so J and the bias hold Piecewise too.
MODEL_FILE = f"""
loopdyn: 1
name: block
parameters: {json.dumps(P)}
coordinates:
  x: {{role: actuator, guess: 0.3, unit: m}}
  y: {{role: auxiliary, guess: 0.045, unit: m}}
frames:
  block: {{parent: N, transform: 'trans(x, 0, 0)'}}
  follower: {{parent: N, transform: 'trans(0, y, 0)'}}
bodies:
- {{name: block, frame: block, mass: m}}
- {{name: follower, frame: follower, mass: m2}}
constraints:
- {{name: cam, expr: 'y - where(x > 0, x**2/2, 0)'}}
loads:
- {{type: gravity, vector: [0, -g, 0]}}
- type: force
  frame: block
  vector: ['-mu*m*g*sign(u_x) - k*max(x - xmax, 0) - k*min(x + xmax, 0) - where(x > 0, k1, k2)*x
            - F0*heaviside(x - a) - c*tanh(u_x/v0) - d*abs(u_x)*u_x', 0, 0]
actuators:
- {{name: tau, joint: x}}
"""


def block(force=None, cam=None):
    """The same mechanism from the Python API (``force``, ``cam``: replacements for tests)."""
    mech = ld.Mechanism("block")
    x = mech.coordinate("x", "actuator", guess=0.3, unit="m")
    y = mech.coordinate("y", "auxiliary", guess=0.045, unit="m")
    s = {name: mech.parameter(name, value) for name, value in P.items()}
    ux = mech.speed_symbol("x")
    mech.frame("block", transform=ld.trans(x, 0, 0))
    mech.frame("follower", transform=ld.trans(0, y, 0))
    mech.point_mass("block", "block", s["m"])
    mech.point_mass("follower", "follower", s["m2"])
    mech.constraint(y - (sp.Piecewise((x**2 / 2, x > 0), (0, True)) if cam is None else cam(x)), name="cam")
    F = (-s["mu"] * s["m"] * s["g"] * sp.sign(ux) - s["k"] * sp.Max(x - s["xmax"], 0)
         - s["k"] * sp.Min(x + s["xmax"], 0) - sp.Piecewise((s["k1"], x > 0), (s["k2"], True)) * x
         - s["F0"] * sp.Heaviside(x - s["a"]) - s["c"] * sp.tanh(ux / s["v0"]) - s["d"] * sp.Abs(ux) * ux)
    mech.gravity([0, -s["g"], 0])
    mech.force("block", [F if force is None else force(x, ux, s), 0, 0])
    mech.actuator("tau", joint=x)
    return mech


def force_by_hand(x, u):
    """The block's force [N], written out with math (Heaviside(0) = 1/2, SymPy's convention)."""
    sign = (u > 0) - (u < 0)
    step = 1.0 if x > P["a"] else 0.5 if x == P["a"] else 0.0
    return (-P["mu"] * P["m"] * P["g"] * sign - P["k"] * max(x - P["xmax"], 0.0) - P["k"] * min(x + P["xmax"], 0.0)
            - (P["k1"] if x > 0 else P["k2"]) * x - P["F0"] * step - P["c"] * math.tanh(u / P["v0"])
            - P["d"] * abs(u) * u)


def state_by_hand(x, u, tau, force=force_by_hand):
    """``q, u, u̇`` with the cam's slope s' and curvature s'': (m + m2 s'²) ẍ = F + τ - m2 (g + s'' u²) s'."""
    s1, s2 = (x, 1.0) if x > 0 else (0.0, 0.0)
    xdd = (force(x, u) + tau - P["m2"] * (P["g"] + s2 * u * u) * s1) / (P["m"] + P["m2"] * s1 * s1)
    y = x * x / 2 if x > 0 else 0.0
    return np.array([x, y]), np.array([u, s1 * u]), np.array([xdd, s1 * xdd + s2 * u * u])


# every branch: cam and flat side, both friction signs and zero speed, each limit spring, and
# x - a = 0 exactly (the step's value at 0)
STATES = [(0.3, 0.2, 0.5), (-0.2, -0.1, -1.0), (0.7, 0.03, 2.0), (-0.8, 0.0, 0.0), (0.1, -0.05, 0.3)]


@pytest.fixture(scope="module")
def symbolic():
    return ld.derive(loads(MODEL_FILE))


def test_model_file_and_python_api_give_the_same_equations(symbolic):
    api = ld.derive(block())
    for name in ("M", "h", "Q", "J", "bias", "f"):
        assert sp.simplify(getattr(api, name) - getattr(symbolic, name)) == sp.zeros(*getattr(api, name).shape), name


def _every_path(symbolic, force, monkeypatch, states=STATES):
    """Forward dynamics (eq. 20) on the scalar Python and the C paths, inverse dynamics (eq. 19) on
    the batched NumPy and the C paths, each against the hand computation with ``force``."""
    monkeypatch.setenv("LOOPDYN_NATIVE", "0")
    plain = ld.compile(symbolic)
    assert native(plain) is None
    monkeypatch.delenv("LOOPDYN_NATIVE")
    compiled = ld.compile(symbolic)
    lib = native(compiled)
    assert lib is not None
    ind, dep = compiled.index(["x"]), compiled.index(["y"])
    qs, us, uds, taus = (np.array(c) for c in zip(*[(*state_by_hand(x, u, tau, force), [tau])
                                                     for x, u, tau in states]))
    for q, u, ud, tau in zip(qs, us, uds, taus):
        scale = max(1.0, np.abs(ud).max())
        assert np.abs(ld.forward_dynamics(plain, q, u, tau) - ud).max() < 5e-15 * scale          # scalar Python
        code, _, ud_c, _ = lib.forward_dynamics([0.0], q[None], u[None], tau, ind, dep)         # C
        assert code == "ok" and np.abs(ud_c[0] - ud).max() < 5e-15 * scale
    t = np.zeros(len(states))
    for model in (plain, compiled):                                   # batched NumPy, then C
        result = ld.inverse_dynamics(model, t, qs, us, uds, independent=["x"])
        assert np.abs(result.tau - taus).max() < 1.5e-14 * np.abs(taus).max()


def test_every_path_gives_the_hand_computed_numbers(symbolic, monkeypatch):
    """sign, abs, max, min, where, heaviside and tanh (rounding only: measured 4.2e-16 relative
    for u̇, 1.2e-15 for τ)."""
    _every_path(symbolic, force_by_hand, monkeypatch)


def test_conditions_combined_by_and_or_not(monkeypatch):
    """Piecewise conditions from the Python API: And, Or, Not, and Eq/Ne relations."""
    def force(x, ux, s):
        return sp.Piecewise((1.0, sp.And(x > 0, ux < 0)), (2.0, sp.Or(x < -0.5, sp.Not(ux > 0))),
                            (3.0, sp.Eq(ux, 0.03)), (4.0, sp.Ne(x, 0.3)), (5.0, True))

    def by_hand(x, u):
        return (1.0 if x > 0 and u < 0 else 2.0 if x < -0.5 or not u > 0 else 3.0 if u == 0.03
                else 4.0 if x != 0.3 else 5.0)
    states = STATES + [(0.2, 0.1, 0.0)]
    assert sorted({by_hand(x, u) for x, u, _ in states}) == [1.0, 2.0, 3.0, 4.0, 5.0]     # every clause
    _every_path(ld.derive(block(force=force)), by_hand, monkeypatch, states)


def test_the_elementary_functions_on_every_path(monkeypatch):
    """Every other function of the whitelist, against math."""
    names = ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp")

    def force(x, ux, s):
        return (sum(getattr(sp, f)(x / 2) for f in names) + sp.atan2(x, 2) + sp.log(x + 2) + sp.sqrt(x + 2)
                + sp.Abs(ux) ** sp.Rational(3, 2))

    def by_hand(x, u):
        return (sum(getattr(math, f)(x / 2) for f in names) + math.atan2(x, 2) + math.log(x + 2) + math.sqrt(x + 2)
                + abs(u) ** 1.5)
    _every_path(ld.derive(block(force=force)), by_hand, monkeypatch)


def test_scalar_batched_and_extended_variants_agree(symbolic):
    """Every group's three Python variants: float scalar (math), float batch and long double
    (NumPy); they differ by the last bits only (measured: float batch equal, long double 1.8e-16)."""
    model = ld.compile(symbolic)
    qs, us = (np.array(c) for c in zip(*[state_by_hand(x, u, tau)[:2] for x, u, tau in STATES]))
    groups = {"position": lambda q, u: model.position(q), "velocity": lambda q, u: model.velocity(q),
              "bias": lambda q, u: (model.bias(q, u),), "dynamics": model.dynamics}
    for name, call in groups.items():
        batch = call(qs, us)
        for i, (q, u) in enumerate(zip(qs, us)):
            one = call(q, u)
            extended = model.extended(name, q, u if name in ("bias", "dynamics") else None)
            for a, b, c in zip(one, batch, extended):
                scale = max(1.0, np.abs(a).max())
                assert np.abs(b[i] - a).max() <= 2e-15 * scale, name
                assert np.abs(np.asarray(c, dtype=float) - a).max() <= 2e-15 * scale, name


# Calls the generated dynamics group in double and in long double (the copy the runtime uses
# near singular positions), both static in the library, after the table of its angles (ld_trig),
# and writes the 7 outputs one after another; the outputs start zeroed, as the runtime's work
# arrays (on the sparse path the groups write only their matrices' nonzeros).
_PROBE = """
void probe(const double *q, const double *u, double t, const double *p, double *out, double *out_x)
{
    enum { S = 64 };
    double o[7][S];
    long double ox[7][S], qx[LD_N], ux[LD_N], trx[2 * LD_N];
    double tr[2 * LD_N];
    memset(o, 0, sizeof o);
    memset(ox, 0, sizeof ox);
    const int size[7] = {LD_N * LD_N, LD_N, LD_N * LD_K, LD_M * LD_N, LD_M, LD_N * LD_N, LD_N};
    for (int i = 0; i < LD_N; i++) { qx[i] = q[i]; ux[i] = u[i]; }
    ld_trig(q, tr);
    ld_trig_x(qx, trx);
    ld_dynamics(tr, q, u, t, p, o[0], o[1], o[2], o[3], o[4], o[5], o[6]);
    ld_dynamics_x(trx, qx, ux, t, p, ox[0], ox[1], ox[2], ox[3], ox[4], ox[5], ox[6]);
    for (int k = 0, n = 0; k < 7; n += size[k++])
        for (int i = 0; i < size[k]; i++) { out[n + i] = o[k][i]; out_x[n + i] = (double)ox[k][i]; }
}
"""


def test_the_long_double_c_copy_gives_the_same_numbers(symbolic, tmp_path):
    """The dynamics group in C, double and long double, against the scalar Python variant
    (measured: double equal, long double 1.8e-16 relative)."""
    model = ld.compile(symbolic)
    lib = ctypes.CDLL(str(build(model.c_source + _PROBE, tmp_path)))
    lib.probe.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p,
                          ctypes.c_void_p]
    p = np.append(model.parameter_vector(), 0.0)
    for x, u, tau in STATES:
        q, u, _ = state_by_hand(x, u, tau)
        ref = np.concatenate([np.ravel(a) for a in model.dynamics(q, u)])
        out, out_x = np.zeros(ref.size), np.zeros(ref.size)
        lib.probe(q.ctypes.data, u.ctypes.data, 0.0, p.ctypes.data, out.ctypes.data, out_x.ctypes.data)
        scale = np.abs(ref).max()
        assert np.abs(out - ref).max() <= 2e-15 * scale and np.abs(out_x - ref).max() <= 2e-15 * scale


def test_an_eager_branch_that_raises_in_math_falls_back_to_nan_like_numpy_and_c(monkeypatch):
    """``where(x > 0, k*sqrt(x), 0)`` at x < 0: the scalar variant evaluates sqrt(x) and math
    raises; the state is evaluated like the batched variant and C (the branch not taken does
    not matter).  A Piecewise with no default is NaN outside its conditions on every path."""
    def force(x, ux, s):
        return -s["k"] * sp.Piecewise((sp.sqrt(x), x > 0), (0, True)) + sp.Piecewise((1 / x, x > 0.25))
    model = ld.compile(ld.derive(block(force=force)))
    q, u = np.array([-0.2, 0.0]), np.array([0.1, 0.0])
    h = model.dynamics(q, u)[1]
    assert np.isnan(h[0]) and h[1] == pytest.approx(P["m2"] * P["g"], rel=1e-15)
    q2 = np.array([0.36, 0.36**2 / 2])
    h2 = model.dynamics(q2, u)[1]
    assert h2[0] == pytest.approx(P["k"] * 0.6 - 1 / 0.36, rel=1e-14)
    assert np.array_equal(model.dynamics(np.stack([q, q2]), np.stack([u, u]))[1], np.stack([h, h2]), equal_nan=True)
    ok = ld.compile(ld.derive(block(force=lambda x, ux, s: -s["k"] * sp.Piecewise((sp.sqrt(x), x > 0), (0, True)))))
    assert ok.dynamics(q, u)[1][0] == 0.0
    code, _, ud, _ = native(ok).forward_dynamics([0.0], q[None], u[None], [0.0], [0], [1])
    assert code == "ok" and ud[0, 0] == 0.0


@pytest.mark.parametrize("force, name", [
    (lambda x, ux, s: -s["k"] * sp.floor(x), "floor"),
    (lambda x, ux, s: -s["k"] * sp.ceiling(x), "ceiling"),
    (lambda x, ux, s: sp.gamma(x), "gamma"),
    (lambda x, ux, s: sp.Function("friction")(ux), "friction"),
    (lambda x, ux, s: sp.DiracDelta(x), "DiracDelta"),
    (lambda x, ux, s: sp.Derivative(sp.Function("g")(x), x), "Derivative"),
])
def test_functions_without_a_compiled_form_are_refused_at_compile(force, name):
    symbolic = ld.derive(block(force=force))
    with pytest.raises(ld.ModelError, match=rf"group 'dynamics' \(h\): {name} cannot be compiled.*supported: sin, .*Piecewise"):
        ld.compile(symbolic)


def test_a_constraint_differentiated_into_diracdelta_is_refused_with_the_reason():
    """abs in a constraint: J holds sign(x), its rate 2 DiracDelta(x) (the bias)."""
    symbolic = ld.derive(block(cam=lambda x: sp.Abs(x) / 4))
    assert symbolic.J.has(sp.sign)
    with pytest.raises(ld.ModelError, match=r"group 'bias' \(bias\): DiracDelta cannot be compiled \(DiracDelta "
                                            r"is the derivative of sign"):
        ld.compile(symbolic)


def test_max_in_a_joint_spring_is_differentiated_into_heaviside():
    """A one-sided spring on max(x - xmax, 0): its force needs ∂/∂x = Heaviside(x - xmax)."""
    mech = block(force=lambda x, ux, s: 0)
    mech.joint_spring(sp.Max(mech.symbol("x") - mech.symbol("xmax"), 0), 80.0, name="stop")
    symbolic = ld.derive(mech)
    assert symbolic.h.has(sp.Heaviside)
    model = ld.compile(symbolic)
    for x in (0.3, 0.7):
        q, u, _ = state_by_hand(x, 0.0, 0.0)
        assert model.dynamics(q, u)[1][0] == pytest.approx(80.0 * max(x - P["xmax"], 0.0), abs=1e-13)


def test_where_min_max_sign_heaviside_round_trip_through_a_model_file(symbolic):
    mech = loads(MODEL_FILE)
    text = dumps(mech)
    for spelling in ("where(x > 0", "max(", "min(", "sign(u_x)", "heaviside(-a + x)", "abs(u_x)", "tanh("):
        assert spelling in text, spelling
    again = loads(text)
    assert dumps(again) == text
    assert again.loads[1].vector == mech.loads[1].vector and again.constraints[0].expr == mech.constraints[0].expr
    assert ld.derive(again).h == symbolic.h


def test_a_piecewise_a_model_file_cannot_write_is_refused_by_save():
    mech = block(cam=lambda x: sp.Piecewise((x**2 / 2, sp.And(x > 0, x < 1)), (0, True)))
    with pytest.raises(ld.ModelError, match="where"):
        dumps(mech)


_DIGESTS = """
import hashlib, json, sys, loopdyn as ld
from loopdyn.cache import key
mechanisms = {name: getattr(ld.examples, name)() for name in ("rss_ppap", "five_bar")}
mechanisms["block"] = ld.load(sys.argv[1])
out = {}
for name, mech in mechanisms.items():
    model = ld.compile(ld.derive(mech))
    out[name] = [key(mech), hashlib.sha256(model.c_source.encode()).hexdigest()]
    out[name] += [hashlib.sha256(model.source(g).encode()).hexdigest()
                  for g in ("position", "velocity", "bias", "dynamics", "energy", "points", "ee_partials")
                  if g != "ee_partials" or model.has_end_effector]
print(json.dumps(out))
"""


def test_generated_code_does_not_depend_on_the_hash_seed(tmp_path):
    """Two processes with other hash seeds generate byte-identical Python and C and the same cache
    key, so a new process loads the cached library instead of building it again (the block
    holds Max, Min and Piecewise, whose arguments SymPy keeps as sets)."""
    src = str(Path(ld.__file__).resolve().parents[1])
    model_file = tmp_path / "block.yaml"
    model_file.write_text(MODEL_FILE)
    runs = []
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed, PYTHONPATH=src, LOOPDYN_CACHE=str(tmp_path))
        done = subprocess.run([sys.executable, "-c", _DIGESTS, str(model_file)], env=env, capture_output=True,
                              text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        runs.append(json.loads(done.stdout))
    assert runs[0] == runs[1]
    assert [len(v) for v in runs[0].values()] == [9, 9, 8]     # key, C and each group (the block has no end-effector)


def test_c_is_built_refusing_undeclared_functions(tmp_path):
    """A name the C header does not declare fails the build (it would otherwise fail at load)."""
    with pytest.raises(BuildError, match="ld_floor"):
        build("double f(double x) { return ld_floor(x); }\n", tmp_path)


@pytest.mark.parametrize("text", ["where(x, 1, 2)", "where(0 < x < 1, 1, 2)", "where(x == 1, 1, 2)",
                                  "where(x > 1, 2)", "x > 1", "1 + (x < 2)", "max()", "max(x, 1/0)",
                                  "floor(x)", "Heaviside(x)", "where(x > 0, [1], 2)"])
def test_model_file_expressions_outside_the_function_language_are_refused(text):
    with pytest.raises(ld.ExpressionError):
        ld.io.parse(text, {"x": sp.Symbol("x", real=True)})

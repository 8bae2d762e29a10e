"""The exported C library of every built-in example, compiled with -std=c99 -Wall -Wextra -pedantic
-Werror and called through ctypes, against loopdyn's own results and the NumPy evaluation of
eq. (19), (20) and Newton's step from the model's Python groups (compiled another way), at
random consistent states with parameters away from their defaults."""
from __future__ import annotations

import ctypes
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import loopdyn
from loopdyn.cache import cached_model
from loopdyn.io.export_c import export_c, partitions
from loopdyn.native.library import compiler
from loopdyn.solve.partition import complement, partition

STRICT = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2"]
FAST = STRICT[:-1] + ["-O1"]      # the warnings that need optimisation, in 60 % of -O2's build time
NAMES = sorted(loopdyn.examples.CATALOGUE)
TOL = 1e-13             # relative to each vector's largest entry (measured: 4e-15; the issue asks 1e-12)
D, I = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)


def _designed(name):
    """The example with every parameter moved by up to ±5 % (seeded), reassembled on its branch."""
    model = cached_model(loopdyn.examples.CATALOGUE[name]())[0]
    rng = np.random.default_rng(sum(map(ord, name)))
    return model.with_params(model._p * (1 + 0.05 * rng.uniform(-1, 1, len(model._p))))


def _build(name, root: Path):
    model = _designed(name)
    folder = root / name
    export_c(model, folder)
    lib = folder / f"lib{name}.so"
    run = subprocess.run([compiler(), *FAST, "-fPIC", "-shared", "-o", str(lib), str(folder / f"{name}.c"), "-lm"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    return model, ctypes.CDLL(str(lib))


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("export")
    with ThreadPoolExecutor(2) as pool:          # the compiler runs outside the GIL
        jobs = {name: pool.submit(_build, name, root) for name in NAMES}
        return {name: job.result() for name, job in jobs.items()}, root


def _c(a, kind=D):
    return None if a is None else a.ctypes.data_as(kind)


ERRORS: dict = {}          # the largest relative error of each comparison, for the figures below


def _close(got, want, what):
    scale = max(np.abs(want).max(initial=0.0), 1e-300)
    err = np.abs(got - want).max(initial=0.0) / scale
    ERRORS[what] = max(ERRORS.get(what, 0.0), err)
    assert err <= TOL, f"{what}: relative error {err:.2e}"


def _state(model, rng):
    """A random consistent (q, u, ud) near the reference assembly, and its independent set."""
    ind = partitions(model)[0]
    q0 = loopdyn.assemble(model)
    q0[ind] += 0.02 * rng.uniform(-1, 1, len(ind))
    q = loopdyn.assemble(model, q0, fixed=ind)
    u = loopdyn.velocities(model, q, rng.uniform(-1, 1, len(ind)), ind)
    ud = loopdyn.accelerations(model, q, u, rng.uniform(-1, 1, len(ind)), ind)
    return q, u, ud, ind


def _numpy_eq19_20(model, q, u, ud, tau, ind):
    """τ of eq. (19) for ud, and u̇ of eq. (20) under tau, from the Python groups and NumPy."""
    M, h, Q, J, bias = model.dynamics(q, u)[:5]
    B = partition(model, q, ind).B
    tau19 = np.linalg.solve(B.T @ Q, B.T @ (M @ ud + h)) if model.k == len(ind) else None
    ud20 = np.linalg.solve(np.vstack([B.T @ M, J]), np.concatenate([B.T @ (Q @ tau - h), -bias]))
    return tau19, ud20


@pytest.mark.parametrize("name", NAMES)
def test_export_matches_loopdyn(built, name):
    model, lib = built[0][name]
    rng = np.random.default_rng(7)
    p = np.ascontiguousarray(model._p if len(model._p) else np.zeros(1))
    n, k, dof = model.n, model.k, model.n - model.m
    for _ in range(3):
        q, u, ud, ind = _state(model, rng)
        ind_c = np.array(ind, dtype=np.int32)
        tau = rng.uniform(-1, 1, max(k, 1))
        # forward dynamics, eq. (20), against loopdyn's (NumPy) and the stacked system here
        qd_c, ud_c = np.zeros(n), np.zeros(n)
        assert lib[f"{name}_forward_dynamics"](_c(p), ctypes.c_double(0.0), _c(q), _c(u), _c(tau), _c(ind_c, I),
                                               _c(qd_c), _c(ud_c)) == 0
        tau19, ud20 = _numpy_eq19_20(model, q, u, ud, tau[:k], ind)
        _close(ud_c, loopdyn.forward_dynamics(model, q, u, tau[:k], independent=ind), "u̇ (eq. 20) vs loopdyn")
        _close(ud_c, ud20, "u̇ (eq. 20) vs NumPy")
        V, wk = model.velocity(q)[2:]
        _close(qd_c, V @ u + wk, "q̇ = V u + w")
        # inverse dynamics, eq. (19)
        tau_c, cond = np.zeros(max(k, 1)), np.zeros(1)
        code = lib[f"{name}_inverse_dynamics"](_c(p), ctypes.c_double(0.0), _c(q), _c(u), _c(ud), None,
                                               _c(tau_c), _c(cond))
        if k != dof:
            assert code == 1                    # FAILED: eq. (19) needs as many inputs as dof
        else:
            assert code == 0
            _close(tau_c[:k], loopdyn.inverse_dynamics(model, 0.0, q, u, ud).tau[0], "τ (eq. 19) vs loopdyn")
            _close(tau_c[:k], tau19, "τ (eq. 19) vs NumPy")
        # one Newton step from the dependent coordinates moved off the assembly
        dep = complement(n, partitions(model)[1])
        q_off = q.copy()
        q_off[dep] += 1e-3 * rng.uniform(-1, 1, len(dep))
        f, Phi = model.position(q_off)
        want = q_off.copy()
        want[dep] -= np.linalg.solve(Phi[:, dep], f)
        got, res = q_off.copy(), np.zeros(1)
        assert lib[f"{name}_newton_step"](_c(p), ctypes.c_double(0.0), _c(got), None, _c(res)) == 0
        _close(got - q_off, want - q_off, "Newton's step")
        assert res[0] == pytest.approx(np.linalg.norm(model.position(got)[0]), rel=1e-6, abs=1e-15)
        # the assembly to 1e-13 lands on loopdyn's (its residual, 1e-13, bounds the difference)
        assert lib[f"{name}_assemble"](None, ctypes.c_double(0.0), _c(got), None, ctypes.c_double(1e-13), 30,
                                       _c(res)) == 0
        _close(got, loopdyn.assemble(model, q_off, fixed=partitions(model)[1], tol=1e-13), "assembly")


def test_test_program_and_two_models_in_one_program(built):
    """`make test` runs the test program; its static inputs at rest are loopdyn's (gravity
    compensation), and two exported models link into one program."""
    models, root = built
    folder = root / "rss_ppap"
    run = subprocess.run(["make", "-s", "-C", str(folder), "test", f"CFLAGS={' '.join(STRICT)}"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    lines = {ln.split()[0]: np.array(ln.split()[1:], dtype=float) for ln in run.stdout.splitlines()}
    model = models["rss_ppap"][0]
    q = loopdyn.assemble(model)
    zero = np.zeros(model.n)
    _close(lines["inverse_dynamics"], loopdyn.inverse_dynamics(model, 0.0, q, zero, zero).tau[0], "static τ")
    _close(lines["forward_dynamics_ud"], loopdyn.forward_dynamics(model, q, zero, np.zeros(model.k)), "free u̇")
    main = root / "two.c"
    main.write_text('#include "five_bar/five_bar.h"\n#include "slider_crank/slider_crank.h"\n'
                    "int main(void) { double r1 = 1, r2 = 1, q1[FIVE_BAR_N], q2[SLIDER_CRANK_N];\n"
                    "  for (int i = 0; i < FIVE_BAR_N; i++) q1[i] = five_bar_q_reference[i];\n"
                    "  for (int i = 0; i < SLIDER_CRANK_N; i++) q2[i] = slider_crank_q_reference[i];\n"
                    "  return five_bar_newton_step(0, 0.0, q1, 0, &r1) | slider_crank_newton_step(0, 0.0, q2, 0, &r2)"
                    " | (r1 > 1e-12) | (r2 > 1e-12); }\n")
    exe = root / "two"
    run = subprocess.run([compiler(), *STRICT, "-o", str(exe), str(main), str(root / "five_bar/five_bar.c"),
                          str(root / "slider_crank/slider_crank.c"), "-lm"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    assert subprocess.run([str(exe)]).returncode == 0


def test_bad_index_and_prefix(built, tmp_path):
    model, lib = built[0]["five_bar"]
    q, bad = loopdyn.assemble(model), np.array([0, 0], dtype=np.int32)       # repeated index
    out = np.zeros(model.n)
    assert lib["five_bar_forward_dynamics"](None, ctypes.c_double(0.0), _c(q), _c(np.zeros(model.n)),
                                            _c(np.zeros(model.k)), _c(bad, I), _c(out), _c(out.copy())) == 9
    with pytest.raises(loopdyn.ModelError, match="not a C identifier"):
        export_c(model, tmp_path, prefix="5bar")


def test_cli_export(tmp_path, capsys):
    from loopdyn.cli import main
    assert main(["export", "five_bar", "--c", str(tmp_path / "lib"), "--prefix", "fb", "--quiet"]) == 0
    assert sorted(p.name for p in (tmp_path / "lib").iterdir()) == ["CMakeLists.txt", "Makefile", "fb.c", "fb.h",
                                                                     "fb_test.c"]
    assert "wrote" in capsys.readouterr().out
    assert main(["export", "five_bar", "--c", str(tmp_path / "x"), "--prefix", "a-b", "--quiet"]) == 2
    assert "not a C identifier" in capsys.readouterr().err
    assert main(["export", "five_bar", "--c", str(tmp_path / "no" / "such"), "--quiet"]) == 2


if __name__ == "__main__":       # the figures: build time per example and the largest errors
    import tempfile
    import time
    root = Path(tempfile.mkdtemp())
    for name in NAMES:
        t0 = time.perf_counter()
        built_one = _build(name, root)
        print(f"{name:20s} n = {built_one[0].n:2d}  build {time.perf_counter() - t0:4.1f} s", flush=True)
        test_export_matches_loopdyn(({name: built_one}, root), name)
    for what, err in ERRORS.items():
        print(f"{what:28s} {err:.1e}")

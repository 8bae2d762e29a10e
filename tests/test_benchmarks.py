"""The benchmark runs end to end (``--quick``): it asserts nothing about time, only that every
route computed and agreed where the numbers must agree."""
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import pin_five_bar  # noqa: E402
import pin_rss_ppap  # noqa: E402


@pytest.mark.parametrize("tree", [pin_five_bar, pin_rss_ppap])
def test_pinocchio_tree_mass_matrix(tree):
    """The benchmark's trees are in the order Pinocchio's crba needs: its M equals the columns of
    rnea's response to unit accelerations (rnea is linear in a and does not need that order).
    The 2RSS+PPaP tree with bar 2 added before bar 1's subtree was off by 0.036 here."""
    model = tree.build()[0]
    data = model.createData()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, v = rng.uniform(-2, 2, model.nv), rng.uniform(-2, 2, model.nv)
        bias = pin.rnea(model, data, q, v, np.zeros(model.nv))
        columns = np.column_stack([pin.rnea(model, data, q, v, e) - bias for e in np.eye(model.nv)])
        M = pin.crba(model, data, q)
        assert np.abs(M - columns).max() < 1e-14 * max(1.0, np.abs(M).max())   # measured 6e-16


def test_benchmark_quick_run(tmp_path):
    out = tmp_path / "bench.json"
    run = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick", "--json", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "SymPy CRAMER" in run.stdout and "Pinocchio" in run.stdout and "counted-flop limit" in run.stdout
    figures = json.loads(out.read_text())
    control = [r for r in figures["threads"]["rows"] if r["algorithm"] == "C kernel"]
    assert len(control) == 1 and control[0]["ratio_2"] > 0 and "C kernel" in run.stdout
    for name in ("five_bar", "rss_ppap"):
        fig = figures["mechanisms"][name]
        assert fig["rhs_error"] < 1e-10                          # compiled eq. (20) = NumPy eq. (20)
        assert fig["sympy_CRAMER"]["rhs_error"] < 1e-9           # = SymPy's KanesMethod
        assert fig["sim_residual"] <= 1e-9 and fig["sim_status"] == "finished"
        assert fig["sympy_CRAMER"]["sim_agreement"] < 1e-3       # the same motion, integrated two ways
        # no evaluation beats the machine: the counted-flop limit lies below what each one takes
        lim = fig["limits"]
        assert 0 < lim["id_limit_us"] < fig["id_us"] and 0 < lim["rhs_limit_us"] < fig["rhs_batch_us"]
    # Pinocchio's lean loop on its own spanning tree (an independent engine): the same τ as
    # loopdyn's eq. (19), and its KKT forward dynamics under that τ gives back loopdyn's u̇
    # (measured 4e-16 / 5e-15 on τ up to 1 / 15; 7e-14 / 1.5e-13 on u̇ up to 22 / 56)
    for name in ("five_bar", "rss_ppap_friction"):
        peer = figures["peers"][name]
        tau, ud = max(1.0, peer["tau_scale"]), max(1.0, peer["ud_scale"])
        assert peer["pin_py"]["tau_error"] < 1e-14 * tau
        assert peer["pin_py"]["fd_error"] < 3e-14 * ud
        assert peer["fd_error"] < 1e-14 * ud                              # loopdyn's eq. (20) round trip
        if isinstance(peer["pin_cpp"], dict):                             # the optional C++ build
            assert peer["pin_cpp"]["tau_error"] < 1e-14 * tau
            assert peer["pin_cpp"]["kkt_error"] < 3e-14 * ud
            assert peer["pin_cpp"]["cd_error"] < 1e-13 * ud               # measured 7e-14 / 7e-13
        else:
            assert "not built" in peer["pin_cpp"] and "not built" in run.stdout
    mj = figures["peers"]["five_bar"].get("mujoco")
    if mj is not None:              # MuJoCo is optional (the bench extra); it prints why it is left out
        # the MJCF five-bar is the same mechanism: mj_forward's u̇ = loopdyn's eq. (20) up to
        # MuJoCo's soft equality constraint (measured 9.2e-5 on |u̇| 41.6)
        assert mj["forward_error"] < 2.5e-5 * mj["ud_scale"]
        assert mj["loopdyn_sim_error"] < 1e-3              # rtol 1e-8 against rtol 1e-13: measured 7.7e-5
    else:
        assert "MuJoCo is not installed" in run.stderr
    assert [r["N"] for r in figures["growth"]] == [2, 5]


def test_targets_quick_run():
    """``benchmarks/targets.py --quick`` runs end to end and prints every figure (no timing asserted
    but that the IK + ID pipeline, which contains the ID, takes longer than the ID alone)."""
    run = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "targets.py"), "--quick"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    rows = {cells[0]: cells[1:] for cells in (re.split(r"\s{2,}", line.strip()) for line in run.stdout.splitlines()[2:])}
    for key in ("ID [µs]", "IK + ID [µs]", "RHS, one state [µs]", "RHS, the motion [µs]", "1 s of simulation [ms]"):
        values = [float(x) for x in rows[key]]
        assert len(values) == 2 and all(np.isfinite(values) & (np.array(values) > 0)), key
    assert all(float(a) > float(b) for a, b in zip(rows["IK + ID [µs]"], rows["ID [µs]"]))
    import targets
    for control in targets.CONTROLS:
        assert all(float(x.rstrip("x")) > 0 for x in rows[f"{control}: 1 / 2 threads"]), control


def test_thread_control_kernel_splits_its_work_in_two():
    """``benchmarks/machine.py``'s kernel on two threads does the work of one thread, halved between
    them (so its ratio is the machine's, not a smaller job's): n rounds on two threads are n / 2
    on one, twice, to the last bit."""
    import machine
    spin = machine.kernel()
    assert spin is not None, "no C compiler"
    n = machine.sized(spin, 2e-3) // 2 * 2
    assert spin(n, 2) == 2 * spin(n // 2, 1) != spin(n, 1)


def test_flop_count_of_printed_expressions():
    """The counter behind the counted-flop limit (benchmarks/flops.py): binary operators, not signs;
    sin and cos of one argument one sincos; other calls apart."""
    import flops
    pairs = {"sin": set(), "cos": set()}
    assert flops.expression_flops(" -_x1*_q2 + (-_x3)/(0.5) - sqrt(_x4);", pairs) == (5, 0)
    assert flops.expression_flops(" sin(_q3 - _q5)*cos(_q3 - _q5) + pow(_x2, 3)*exp(-_x1);", pairs) == (5, 2)
    assert pairs == {"sin": {"_q3 - _q5"}, "cos": {"_q3 - _q5"}}
    assert flops.expression_flops(" (0.25)*_p1*_x0 + 1e-3*_x2 - 2.5E+10*_x12;", pairs) == (6, 0)


def test_flop_count_of_a_group_counts_the_sines_it_reads_from_the_table():
    """The dynamics group reads the sines and cosines of the coordinates from ld_trig's table:
    the count is still one sincos per distinct argument of the derived expressions (five-bar),
    and ``tr[LD_N + i]``'s index arithmetic is no flop."""
    import sympy as sp

    import flops
    import loopdyn as ld
    symbolic = ld.derive(ld.examples.five_bar())
    model = ld.compile(symbolic)
    body = flops.group_body(model)
    assert "tr[LD_N + " in body and "sin(_q" not in body
    exprs = [symbolic.M, symbolic.h, symbolic.Q, symbolic.J, symbolic.bias, symbolic.V, symbolic.wk]
    arguments = {f.args[0] for e in exprs for f in sp.Matrix(e).atoms(sp.sin, sp.cos)}
    flops_, calls = flops.generated_flops(model)
    assert calls == len(arguments)
    table_free = body.replace("tr[LD_N + ", "tr[")         # the same expressions without the index sums
    assert flops_ == sum(flops.expression_flops(line.split("=", 1)[1], {"sin": set(), "cos": set()})[0]
                         for line in table_free.splitlines()
                         if "=" in line and not line.strip().startswith(("memset", "(void)", "const real _q",
                                                                          "const real _u", "const real _p")))

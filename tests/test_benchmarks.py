"""The benchmark runs end to end (``--quick``): it asserts nothing about time, only that every
route computed and agreed where the numbers must agree."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmark_quick_run(tmp_path):
    out = tmp_path / "bench.json"
    run = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick", "--json", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "SymPy CRAMER" in run.stdout and "Pinocchio" in run.stdout
    figures = json.loads(out.read_text())
    for name in ("five_bar", "rss_ppap"):
        fig = figures["mechanisms"][name]
        assert fig["rhs_error"] < 1e-10                          # compiled eq. (20) = NumPy eq. (20)
        assert fig["sympy_CRAMER"]["rhs_error"] < 1e-9           # = SymPy's KanesMethod
        assert fig["sim_residual"] <= 1e-9 and fig["sim_status"] == "finished"
        assert fig["sympy_CRAMER"]["sim_agreement"] < 1e-3       # the same motion, integrated two ways
    assert figures["mechanisms"]["five_bar"]["pin_tau_error"] < 1e-10
    assert figures["mechanisms"]["rss_ppap_friction"]["pin_tau_error"] < 1e-10
    assert [r["N"] for r in figures["growth"]] == [2, 5]

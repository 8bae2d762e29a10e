"""LaTeX for a paper: names upright where they are words, one bmatrix per matrix, sin² + cos²
folded (the value of every entry unchanged), and a standalone document."""
import re

import numpy as np
import pytest
import sympy as sp

import loopdyn as ld
from loopdyn.cli import main
from loopdyn.derive.latex import latex, simplify, symbol_name


def test_names():
    assert [symbol_name(n) for n in ("mp", "m_B", "m_crank", "m_L1", "u_theta1", "a2", "zL1", "delta", "L")] == \
        [r"\mathrm{mp}", "m_{B}", r"m_{\mathrm{crank}}", "m_{L_{1}}", r"u_{\theta_{1}}", "a_{2}", r"\mathrm{zL}_{1}",
         r"\delta", "L"]
    mp, x = sp.symbols("mp x")
    assert latex(mp * sp.cos(x) ** 2 + mp * sp.sin(x) ** 2) == r"\mathrm{mp}"
    assert latex(sp.Matrix([[mp * x, 0], [0, 1]])) == r"\begin{bmatrix}\mathrm{mp} x & 0\\0 & 1\end{bmatrix}"


@pytest.mark.parametrize("name", ["slider_crank", "rss_ppap", "five_bar"])
def test_simplified_entries_keep_their_values_and_shrink(name):
    sym = ld.derive(getattr(ld.examples, name)())
    rng = np.random.default_rng(1)
    for key in ("M", "h", "J"):
        mat = getattr(sym, key)
        short = mat.applyfunc(simplify)
        symbols = sorted(mat.free_symbols | short.free_symbols, key=str)
        f, g = (sp.lambdify(symbols, m, "numpy") for m in (mat, short))
        for _ in range(5):
            values = rng.uniform(-2, 2, len(symbols))
            assert np.allclose(f(*values), g(*values), rtol=1e-12, atol=1e-12)
        before, after = (sum(sp.count_ops(e) for e in m) for m in (mat, short))
        assert after <= before
    if name == "rss_ppap":           # its h shrinks from 584 operations to about 210 (trigsimp: 188, 40x slower)
        assert sum(sp.count_ops(e) for e in sym.h.applyfunc(simplify)) < 0.5 * sum(sp.count_ops(e) for e in sym.h)


def test_equations_latex_and_standalone(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["equations", "five_bar", "--only", "f,J,M", "--latex", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert out.count(r"\begin{bmatrix}") == out.count(r"\end{bmatrix}") == 3 and out.count(r"\[") == 3
    assert r"\mathrm{mP}" in out and r"\theta_{1}" in out and "matrix}" not in out.replace("bmatrix}", "")
    assert main(["equations", "rss_ppap", "--standalone", "--quiet"]) == 0
    doc = capsys.readouterr().out
    assert doc.startswith(r"\documentclass") and doc.rstrip().endswith(r"\end{document}")
    cols = int(re.search(r"\\setcounter\{MaxMatrixCols\}\{(\d+)\}", doc).group(1))
    assert cols >= 11 and doc.count(r"\begin{bmatrix}") == doc.count(r"\end{bmatrix}") == 6    # f J M h Q B
    assert r"m_{B}" in doc and r"\section*{rss\_ppap: equations of motion}" in doc
    assert doc.count("{") == doc.count("}")

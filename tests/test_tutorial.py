"""docs/tutorial.ipynb runs in a fresh kernel (nbclient) and shows what it says: the model's
summary, eq. (22), the torque, its table, the power balance and a figure."""
import re
from pathlib import Path

import nbformat
import pytest
import sympy as sp
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "tutorial.ipynb"


@pytest.fixture(scope="module")
def cells(tmp_path_factory):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path_factory.mktemp("nb"))}}).execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    for c in code:
        assert not [o for o in c.outputs if o.output_type == "error"], c.source
    return code


def _text(cell) -> str:
    return "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")


def _data(cell, mime) -> str:
    return "".join(o.get("data", {}).get(mime, "") for o in cell.outputs if o.output_type in ("execute_result",
                                                                                                 "display_data"))


def test_model_summary_and_eq_22(cells):
    assert "SymbolicModel slider_crank_rigid" in _data(cells[0], "text/html")
    assert r"\begin{bmatrix}" in _data(cells[0], "text/latex")
    J = sp.sympify(_text(cells[1]).strip().removeprefix("Matrix(").removesuffix(")"))
    J = sp.Matrix(J)
    q1, q2, q3, q4, a2, a3 = sp.symbols("q1 q2 q3 q4 a2 a3")
    l3 = a3 + q4
    paper = sp.Matrix([[1, a2 * sp.sin(q2), l3 * sp.sin(q3), -sp.cos(q3)],          # eq. (22)
                       [0, a2 * sp.cos(q2), -l3 * sp.cos(q3), -sp.sin(q3)]])
    assert J.shape == (3, 4) and list(J.row(2)) == [0, 0, 0, 1]                      # the rigid rod: q4 = 0
    for row in range(2):
        assert any(sp.simplify(J[r, :] - s * paper[row, :]) == sp.zeros(1, 4) for r in range(2) for s in (1, -1))


def test_inverse_dynamics_table_power_and_figure(cells):
    view = _data(cells[2], "text/html")
    assert "InverseDynamicsResult" in view and "1001 over 0 … 1 s" in view and "tau [N m]" in view
    assert "<table" in _data(cells[3], "text/html") and "tau" in _data(cells[3], "text/html")
    gap, peak = (float(x) for x in re.findall(r"= ([0-9.e+-]+) W", _text(cells[4])))
    # central differences of T + U at 1 ms: O(dt²) of a 1 W power, measured 4.1e-5 W
    assert 0.5 < peak < 2 and gap < 4e-4 * peak
    assert len(_data(cells[5], "image/png")) > 10_000

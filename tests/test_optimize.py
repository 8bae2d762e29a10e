"""optimize: differential evolution over sweeps, then a local polish.  The worked example of the
README: the 2RSS+PPaP's crank r and rod l minimising the peak |τ3| along the reference motion,
subject to a type II closeness of at least 0.22 along it."""
import numpy as np
import pytest

import loopdyn as ld
from loopdyn.cache import cached_model
from loopdyn.examples import rss_ppap, rss_ppap_trajectory

BOUNDS = {"r": (0.10, 0.26), "l": (0.26, 0.36)}
TASK = dict(trajectory="reference", samples=201, closeness_stride=10)


@pytest.fixture(scope="module")
def model():
    return cached_model(rss_ppap())[0]


@pytest.fixture(scope="module")
def best(model):
    return ld.optimize(model, BOUNDS, "tau3_peak", ["type2_min >= 0.22"], popsize=6, maxiter=12, tol=1e-8, **TASK)


def test_the_optimum_is_feasible_and_rerun_on_a_model_compiled_with_it(model, best):
    assert best.feasible and best.metrics["status"] == "ok" and best.metrics["type2_min"] >= 0.22
    compiled = ld.compile(model.symbolic, best.x)            # the optimal values baked in
    t = np.linspace(0, 1, 201)
    tau = ld.inverse_dynamics(compiled, ld.inverse_kinematics(compiled, rss_ppap_trajectory(), t)).tau
    assert abs(np.abs(tau[:, 2]).max() - best.objective) <= 1e-9 * best.objective


def test_the_optimum_beats_every_feasible_design_of_a_grid(model, best):
    table = ld.sweep(model, ld.grid({"r": (*BOUNDS["r"], 7), "l": (*BOUNDS["l"], 7)}), "inverse_dynamics", **TASK)
    feasible = table[(table["status"] == "ok") & (table["type2_min"] >= 0.22)]
    assert len(feasible) >= 10 and len(feasible) < len(table)      # the constraint bites
    assert best.objective <= feasible["tau3_peak"].min() + 1e-6
    # the constraint is active: the optimum lies on its boundary (the peak falls towards r, l large)
    assert best.metrics["type2_min"] < 0.225
    assert best.history["generation"].max() >= 1 and best.evaluations == len(best.history)


def test_bad_specifications_are_refused_before_any_work(model):
    with pytest.raises(ld.ModelError, match="unknown parameter 'r9'"):
        ld.optimize(model, {"r9": (0, 1)}, "tau3_peak", **TASK)
    with pytest.raises(ld.ModelError, match="lo < hi"):
        ld.optimize(model, {"r": (0.2, 0.1)}, "tau3_peak", **TASK)
    with pytest.raises(ld.ModelError, match="not 'metric >= number'"):
        ld.optimize(model, BOUNDS, "tau3_peak", ["type2_min > 0.2"], **TASK)
    with pytest.raises(ld.ModelError, match="not a metric"):
        ld.optimize(model, BOUNDS, "tau9_peak", maxiter=1, popsize=2, polish=False, **TASK)

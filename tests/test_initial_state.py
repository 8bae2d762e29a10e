"""Initial states are honoured (consistent values kept, inconsistent ones refused or projected
on request) and non-holonomic runs integrate every coordinate whatever the independent speeds.

References: the slider-crank's loop closure (eq. 21) and J (eq. 22) by hand, and the free knife edge's
exact motion (constant speed along the blade and constant turn rate: a circle)."""
import math

import numpy as np
import pytest
import sympy as sp

import loopdyn as ld
from test_description import knife_edge


@pytest.fixture(scope="module")
def crank():
    return ld.compile(ld.derive(ld.examples.slider_crank(rigid=True)))


def piston(q2, a2=0.1, a3=0.3):
    """Eq. (21) of the rigid slider-crank solved for the piston: q1 = a2 cos q2 + √(a3² - a2² sin² q2)."""
    return a2 * math.cos(q2) + math.sqrt(a3**2 - (a2 * math.sin(q2)) ** 2)


def test_given_coordinate_is_held_and_the_rest_assembled(crank):
    r = ld.simulate(crank, (0, 0.01), {"q2": 0.7})
    assert r.q[0, 1] == 0.7
    assert r.q[0, 0] == pytest.approx(piston(0.7), abs=1e-12)       # eq. (21) by hand: measured 1.5e-15
    assert r.initial.given_q == ("q2",) and not r.initial.projected


def test_speed_on_a_dependent_coordinate_is_honoured(crank):
    """u0 given on the piston (dependent in the best partition): it is kept, not zeroed."""
    q0 = ld.assemble(crank, fixed=["q2"])
    r = ld.simulate(crank, (0, 0.01), q0, {"q1": -0.5}, backend="python")
    assert r.u[0, 0] == pytest.approx(-0.5, abs=1e-12)             # measured 0
    J, w = crank.velocity(r.q[0])[:2]
    assert np.abs(J @ r.u[0] + w).max() < 1e-12                     # eq. (10) at rounding: measured 5.6e-17


def loop_residual(q1, q2, q3, q4, a2=0.1, a3=0.3):
    """|f(q)| of the slider-crank's loop (eq. 21) by hand: K - L along x and y."""
    l3 = a3 + q4
    return math.hypot(q1 - a2 * math.cos(q2) - l3 * math.cos(q3), a2 * math.sin(q2) - l3 * math.sin(q3))


def speed_residual(u, q, a2=0.1, a3=0.3):
    """|J u| with J of eq. (22) by hand (scleronomic: w = 0)."""
    l3 = a3 + q[3]
    return math.hypot(u[0] + a2 * math.sin(q[1]) * u[1] + l3 * math.sin(q[2]) * u[2] - math.cos(q[2]) * u[3],
                      a2 * math.cos(q[1]) * u[1] - l3 * math.cos(q[2]) * u[2] - math.sin(q[2]) * u[3])


def test_inconsistent_values_are_refused_or_projected(crank):
    q = np.array([0.45, 0.7, 0.1, 0.0])              # piston 0.45 m: not where the crank at 0.7 rad puts it
    with pytest.raises(ld.InconsistentStateError, match="project=True") as err:
        ld.simulate(crank, (0, 0.01), q)
    assert err.value.coordinate in crank.coordinate_names
    assert err.value.residual == pytest.approx(loop_residual(*q), rel=1e-12)       # measured 0 (0.0826 m)
    r = ld.simulate(crank, (0, 0.01), q, project=True)
    assert r.initial.projected and np.abs(crank.position(r.q[0])[0]).max() < 1e-12   # measured 5.6e-17
    q0 = ld.assemble(crank, fixed=["q2"])
    u = [1.0, 1.0, 1.0, 0.0]
    with pytest.raises(ld.InconsistentStateError, match="u_q") as err:
        ld.simulate(crank, (0, 0.01), q0, u)
    assert err.value.residual == pytest.approx(speed_residual(u, q0), rel=1e-12)   # measured 0 (1.08 m/s)
    with pytest.raises(ld.ModelError, match="shape"):
        ld.simulate(crank, (0, 0.01), q0[:2])
    with pytest.raises(ld.ModelError, match="not a coordinate"):
        ld.simulate(crank, (0, 0.01), {"q9": 1.0})


def test_consistent_full_vectors_are_kept(crank):
    q0 = ld.assemble(crank, fixed=["q2"])
    u0 = ld.velocities(crank, q0, [3.0], ["q2"])
    r = ld.simulate(crank, (0, 0.01), q0, u0)
    # bit for bit: consistent values are not moved by a minimum-norm correction of their rounding
    assert np.array_equal(r.q[0], q0) and np.array_equal(r.u[0], u0) and not r.initial.projected
    off = u0 + 1e-6
    with pytest.raises(ld.InconsistentStateError):
        ld.simulate(crank, (0, 0.01), q0, off)


def test_output_times_and_span_are_checked(crank):
    for bad in ([0.2, 0.1], [-1.0, 0.5], [0.0, float("nan")]):
        with pytest.raises(ld.ModelError, match="t_eval"):
            ld.simulate(crank, (0, 1), t_eval=bad)
    with pytest.raises(ld.ModelError, match="t_span"):
        ld.simulate(crank, (1, 1))


@pytest.mark.parametrize("backend", ["native", "python"])
def test_knife_edge_with_chosen_independent_speeds(backend):
    """No holonomic constraint, one non-holonomic row: all three coordinates are integrated while
    only two speeds are independent (reported wrong before: y(1 s) 0.6216 against 0.6637)."""
    model = ld.compile(ld.derive(knife_edge()))
    v, w, th0 = 0.8, 1.5, 0.4
    u0 = np.array([v * math.cos(th0), v * math.sin(th0), w])
    t = np.linspace(0, 1, 11)
    r = ld.simulate(model, (0, 1), np.array([0.0, 0.0, th0]), u0, t_eval=t, independent=["x", "th"],
                    backend=backend)
    assert r.success, r.message
    th = th0 + w * t
    exact = np.stack([v / w * (np.sin(th) - math.sin(th0)), -v / w * (np.cos(th) - math.cos(th0)), th], axis=1)
    assert np.abs(r.q - exact).max() < 2e-10                # rtol 1e-10: measured 1.3e-11 native, 1.7e-11 python
    with pytest.raises(ld.ModelError, match="independent speeds"):
        ld.simulate(model, (0, 1), np.array([0.0, 0.0, th0]), u0, independent=["x"])

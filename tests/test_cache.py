"""The disk cache: a second request skips derivation and gives the same numbers."""
import numpy as np

import loopdyn as ld
from loopdyn.io.cache import cached_model, key


def test_second_request_is_a_hit_with_identical_numbers(tmp_path):
    m1, hit1 = cached_model(ld.examples.slider_crank(), directory=tmp_path)
    m2, hit2 = cached_model(ld.examples.slider_crank(), directory=tmp_path)
    assert (hit1, hit2) == (False, True)
    q, u = m1.guess, np.arange(4.0)
    assert all(np.array_equal(a, b) for a, b in zip(m1.dynamics(q, u), m2.dynamics(q, u)))
    assert m2.coordinate_names == m1.coordinate_names and m2.symbolic.J == m1.symbolic.J


def test_key_follows_the_description_and_parameters(tmp_path):
    a = ld.examples.slider_crank()
    b = ld.examples.slider_crank(gravity=True)
    assert key(a) != key(b) and key(a) != key(a, {"a2": 0.2}) and key(a) == key(ld.examples.slider_crank())


def test_damaged_entry_is_rebuilt(tmp_path):
    cached_model(ld.examples.slider_crank(), directory=tmp_path)
    (entry,) = tmp_path.glob("*.pkl")
    entry.write_bytes(b"not a pickle")
    model, hit = cached_model(ld.examples.slider_crank(), directory=tmp_path)
    assert not hit and model.n == 4

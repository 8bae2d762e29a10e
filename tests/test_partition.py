"""The partition's choice and measure against the routines they call LAPACK in place of: the
pivots of ``scipy.linalg.qr`` and the growth and sign from ``slogdet`` and ``solve``."""
import numpy as np
import scipy.linalg

from loopdyn.solve.partition import best_dependent, complement, growth_and_sign


def _matrices(rng):
    """Random blocks, with ties, zero and repeated columns, rows scaled apart, and two past
    LAPACK's blocking size (geqp3 pivots otherwise there when given less workspace)."""
    for m, n in [(1, 3), (2, 5), (3, 3), (8, 11), (6, 12), (160, 180), (250, 300)]:
        for kind in range(4):
            J = rng.integers(-1, 2, size=(m, n)).astype(float) if kind == 0 else rng.standard_normal((m, n))
            if kind == 2 and n > m:
                J[:, rng.integers(n)] = 0.0
            if kind == 3:
                J *= 10.0 ** rng.integers(-8, 8, size=(m, 1))
                if m > 1:
                    J[1] = 2 * J[0]
            yield J


def test_best_dependent_takes_the_pivots_of_scipys_pivoted_qr():
    for J in _matrices(np.random.default_rng(7)):
        m = J.shape[0]
        expected = sorted(int(i) for i in scipy.linalg.qr(J, pivoting=True, mode="r")[1][:m])
        assert best_dependent(J, m) == expected
        assert best_dependent(np.asfortranarray(J), m) == expected


def test_growth_and_sign_of_one_matrix_is_the_batched_one():
    rng = np.random.default_rng(8)
    for J in _matrices(rng):
        m, n = J.shape
        if m > 12:
            continue
        for dep in (best_dependent(J, m), sorted(rng.choice(n, m, replace=False).tolist())):
            ind = complement(n, dep)
            g, s = growth_and_sign(J, ind, dep)             # one matrix: LAPACK directly
            gb, sb = growth_and_sign(J[None], ind, dep)     # batched: slogdet and solve
            assert g.shape == () and s.shape == ()
            assert s == sb[0]
            assert (np.isinf(g) and np.isinf(gb[0])) or abs(g - gb[0]) <= 1e-12 * gb[0]


def test_a_singular_or_nan_block_has_infinite_growth_and_no_sign():
    singular = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 1.0]])         # columns 0 and 1 parallel
    g, s = growth_and_sign(singular, [2], [0, 1])
    assert np.isinf(g) and s == 0.0
    nan = singular.copy()
    nan[0, 0] = np.nan
    g, s = growth_and_sign(nan, [1], [0, 2])
    assert np.isinf(g) and s == 0.0

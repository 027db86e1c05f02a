import numpy as np

from pintrack.robust import MAD_TO_SIGMA, residual_scale


def test_residual_scale_is_numpys_median_to_the_bit():
    rng = np.random.default_rng(5)
    for n in [1, 2, 3, 4, 7, 10, 101, 1000]:
        for spread in (0.3, 40.0):
            residual = rng.standard_normal(n) * spread
            seen = rng.random(n) < 0.8
            want = max(MAD_TO_SIGMA * float(np.median(np.abs(residual[seen]))), 1.0) if seen.any() else 1.0
            assert residual_scale(residual, seen) == want


def test_residual_scale_floors_at_one_and_keeps_a_nan():
    assert residual_scale(np.zeros(5), np.ones(5, dtype=bool)) == 1.0
    assert residual_scale(np.ones(3) * 9.0, np.zeros(3, dtype=bool)) == 1.0
    assert np.isnan(residual_scale(np.array([1.0, np.nan, 30.0, 2.0]), np.ones(4, dtype=bool)))

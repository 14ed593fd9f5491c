"""Student-t quantiles and confidence intervals over trials (aj_analysis.stats)."""

import math

import numpy as np
import pytest

from aj_analysis.stats import MeanCI, T975, curve_ci, mean_ci, t_cdf, t_quantile


@pytest.mark.parametrize('df', range(1, 31))
def test_quantile_matches_printed_table(df):
    assert t_quantile(0.975, df) == pytest.approx(T975[df - 1], abs=5.1e-4)


def test_quantile_closed_forms():
    # df = 1 is the Cauchy distribution: t = tan(pi (p - 1/2)).
    assert t_quantile(0.975, 1) == pytest.approx(math.tan(math.pi * 0.475), rel=1e-9)
    # df = 2: t = (2p - 1) / sqrt(2 p (1 - p)).
    p = 0.975
    assert t_quantile(p, 2) == pytest.approx((2 * p - 1) / math.sqrt(2 * p * (1 - p)), rel=1e-9)
    assert t_quantile(0.995, 4) == pytest.approx(4.604, abs=1e-3)
    assert t_quantile(0.975, 10 ** 6) == pytest.approx(1.95996, abs=1e-4)


def test_quantile_symmetric_and_inverse_of_cdf():
    assert t_quantile(0.025, 3) == pytest.approx(-t_quantile(0.975, 3))
    assert t_quantile(0.5, 7) == pytest.approx(0.0, abs=1e-9)
    for p in (0.6, 0.9, 0.99):
        assert t_cdf(t_quantile(p, 5), 5) == pytest.approx(p, abs=1e-10)
    assert t_cdf(1.0, 1) == pytest.approx(0.5 + math.atan(1.0) / math.pi)


@pytest.mark.parametrize('p, df', [(0.0, 3), (1.0, 3), (0.5, 0)])
def test_quantile_rejects_bad_arguments(p, df):
    with pytest.raises(ValueError, match='t_quantile'):
        t_quantile(p, df)


def test_ci_of_one_two_three():
    ci = mean_ci([1, 2, 3])
    # s = 1, n = 3: half-width t(0.975, 2) / sqrt(3) = 4.303 * 0.5774 = 2.484.
    assert ci.mean == 2.0 and ci.n == 3
    assert ci.half_width == pytest.approx(4.302653 / math.sqrt(3), abs=1e-5)
    assert ci.half_width == pytest.approx(2.484, abs=1e-3)
    assert (ci.low, ci.high) == pytest.approx((2 - 2.48414, 2 + 2.48414), abs=1e-4)
    assert ci.format(2) == '2.00 ± 2.48'


def test_ci_leaves_nan_out():
    ci = mean_ci([1.0, math.nan, 3.0])
    # n = 2, s = sqrt(2): half = 12.706 * sqrt(2) / sqrt(2).
    assert ci.n == 2 and ci.mean == 2.0
    assert ci.half_width == pytest.approx(12.7062, abs=1e-4)


def test_ci_of_one_and_no_sample():
    one = mean_ci([5.0])
    assert one.mean == 5.0 and one.n == 1 and math.isnan(one.half_width)
    assert one.format(1) == '5.0'
    none = mean_ci([math.nan])
    assert none.n == 0 and math.isnan(none.mean) and none.format() == 'n/a'


def test_other_confidence_level():
    ci = mean_ci([1, 2, 3], confidence=0.90)
    assert ci.half_width == pytest.approx(2.919986 / math.sqrt(3), abs=1e-5)


def test_overlaps():
    assert MeanCI(1.0, 0.5, 3).overlaps(MeanCI(2.0, 0.6, 3))
    assert not MeanCI(1.0, 0.4, 3).overlaps(MeanCI(2.0, 0.5, 3))
    assert MeanCI(1.0, math.nan, 1).overlaps(MeanCI(9.0, 0.1, 3))


def test_curve_ci_per_episode_with_ragged_trials():
    mean, half, n = curve_ci([[1, 10, 7], [2, 20], [3, 30]])
    np.testing.assert_allclose(mean, [2.0, 20.0, 7.0])
    np.testing.assert_array_equal(n, [3, 3, 1])
    assert half[0] == pytest.approx(4.302653 / math.sqrt(3), abs=1e-5)
    assert half[1] == pytest.approx(10 * 4.302653 / math.sqrt(3), abs=1e-4)
    assert math.isnan(half[2])

import numpy as np
import pytest
from scipy import stats as sps

from benchmark import stats


def test_mean_ci_known_values():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    ci = stats.mean_ci(x)
    # t_{0.975, 4} = 2.7764451, s = sqrt(2.5), half = t * s / sqrt(5)
    assert ci.value == 3.0
    assert ci.half_width == pytest.approx(2.7764451 * np.sqrt(2.5) / np.sqrt(5), rel=1e-6)
    assert ci.half_width == pytest.approx(1.9632432, rel=1e-6)


def test_mean_ci_matches_scipy_t_interval():
    x = np.random.default_rng(0).random(6)
    low, high = sps.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=sps.sem(x))
    ci = stats.mean_ci(x)
    assert (ci.low, ci.high) == pytest.approx((low, high))


def test_mean_ci_single_seed_has_no_interval():
    ci = stats.mean_ci([0.4])
    assert ci.value == 0.4 and np.isnan(ci.low) and np.isnan(ci.half_width)
    assert ci.text() == "0.40 (no interval)" and not ci.bounded


def test_interval_text():
    assert stats.Interval(3.25, -1.0, 7.5).text(signed=True, digits=1) == "+3.2 [-1.0, +7.5]"
    assert stats.Interval(0.5, 0.25, 0.75).text() == "0.50 [0.25, 0.75]"


def test_iqm_is_rliable_trimmed_mean_with_ci():
    x = np.random.default_rng(1).random((6, 4))
    q = stats.iqm(x, reps=300)
    assert q.value == pytest.approx(sps.trim_mean(x.ravel(), 0.25))
    assert q.low <= q.value <= q.high
    assert stats.iqm(x, reps=300) == q  # seeded bootstrap


def test_probability_of_improvement():
    rng = np.random.default_rng(2)
    x, y = rng.random((5, 3)) + 2.0, rng.random((5, 3))
    assert stats.probability_of_improvement(x, y, reps=200).value == 1.0
    assert stats.probability_of_improvement(y, x, reps=200).value == 0.0
    assert stats.probability_of_improvement(x, x, reps=200).value == pytest.approx(0.5)


def test_probability_of_improvement_is_rliables_statistic():
    from rliable import metrics

    rng = np.random.default_rng(3)
    for shape_x, shape_y in (((3, 4), (3, 4)), ((5, 2), (2, 2)), ((3, 1), (4, 1))):
        x = rng.integers(0, 4, size=shape_x) / 4  # ties, as success rates have
        y = rng.integers(0, 4, size=shape_y) / 4
        p = stats.probability_of_improvement(x, y, reps=500)
        assert p.value == pytest.approx(metrics.probability_of_improvement(x, y))
        assert 0 <= p.low <= p.value <= p.high <= 1
        assert stats.probability_of_improvement(x, y, reps=500) == p  # seeded


def test_hierarchical_intervals_stay_within_what_their_quantity_can_be():
    from benchmark.stats import Counts, difference, interval, mean_ci, versus_level

    door_close = Counts.from_rates(np.array([[0.0], [0.0], [1.0]]), 50)  # one seed of three
    t, h = mean_ci(door_close.rates.ravel()), interval(door_close)
    assert t.low < 0 and t.high > 1  # the t-interval leaves [0, 1]
    assert 0 <= h.low <= h.value <= h.high <= 1 and h.value == pytest.approx(1 / 3)
    assert interval(door_close) == h  # seeded: tables re-render identically
    one, zero = Counts.from_rates(np.ones((3, 2)), 50), Counts.from_rates(np.zeros((3, 2)), 50)
    d = difference(one, zero)
    assert -1 <= d.low <= d.value == 1.0 <= d.high <= 1
    lv = versus_level(zero, 0.1)
    assert lv.value == pytest.approx(-0.1) and -0.1 <= lv.low <= lv.value <= lv.high <= 0.9
    assert not interval(Counts.from_rates(np.array([[0.4]]), 50)).bounded  # one seed


def test_equal_seeds_do_not_read_as_certainty():
    from benchmark.stats import Counts, interval

    half = interval(Counts.from_rates(np.full((3, 4), 0.5), 50))  # three identical seeds
    assert half.low < 0.5 < half.high and half.high - half.low > 0.03
    none = interval(Counts.from_rates(np.zeros((3, 4)), 50))  # never a success: [0, a little]
    assert none.low == none.value == 0.0 < none.high < 0.02
    # more episodes, narrower: the episode level is in the interval
    many = interval(Counts.from_rates(np.full((3, 4), 0.5), 5_000))
    assert many.high - many.low < (half.high - half.low) / 3


def test_seed_spread_widens_the_interval_beyond_episode_noise():
    from benchmark.stats import Counts, interval

    alike = interval(Counts.from_rates(np.array([[0.5], [0.5], [0.5]]), 150))
    apart = interval(Counts.from_rates(np.array([[0.1], [0.5], [0.9]]), 150))
    assert apart.high - apart.low > 3 * (alike.high - alike.low)


def test_counts_refuse_impossible_outcomes():
    from benchmark.stats import Counts

    with pytest.raises(ValueError, match="within episodes"):
        Counts(np.array([[5]]), np.array([[4]]))

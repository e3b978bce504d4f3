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


def test_bootstrap_interval_stays_in_the_scores_range_where_a_t_interval_does_not():
    from benchmark.stats import bootstrap_ci, mean_ci

    scores = np.array([0.0, 0.0, 1.0])  # door-close: one seed of three solved it
    t, b = mean_ci(scores), bootstrap_ci(scores)
    assert t.low < 0 and t.high > 1  # the t-interval leaves [0, 1]
    assert 0 <= b.low <= b.value <= b.high <= 1 and b.value == pytest.approx(1 / 3)
    assert bootstrap_ci(scores) == b  # seeded: tables re-render identically
    one = bootstrap_ci(np.array([0.4]))  # one seed: no interval
    assert one.value == 0.4 and np.isnan(one.low) and np.isnan(one.high)


def test_rliable_statistics_of_one_run_have_no_interval():
    """rliable resamples runs within tasks: one run would give a zero-width 'certain' interval."""
    one, many = np.array([[0.2, 0.9, 0.4, 0.6]]), np.random.default_rng(3).random((3, 4))
    q = stats.iqm(one)
    assert q.value == pytest.approx(sps.trim_mean(one.ravel(), 0.25)) and not q.bounded
    assert q.text() == f"{q.value:.2f} (no interval)"
    for x, y in ((one, many), (many, one)):
        p = stats.probability_of_improvement(x, y, reps=100)
        assert 0 <= p.value <= 1 and not p.bounded
    assert stats.probability_of_improvement(many, many + 1, reps=100).bounded

"""Aggregate statistics over seeds and episodes: one interval method, IQM, P(improvement).

Every interval the tables, the findings and the site print is `INTERVAL_METHOD`: a hierarchical
bootstrap over training seeds, then evaluation episodes (`Counts`, `interval`, `difference`,
`versus_level`). Seeds are resampled with replacement; each resampled seed's success rate on a
task is then drawn from its own scored episodes, k successes of n, as Beta(k + 1/2, n - k + 1/2)
(the Jeffreys posterior: the smooth form of resampling those n episodes, which never collapses
to a point when all n agree). So an interval reflects seed-to-seed and episode-level noise, lies
within what its quantity can be (a rate in [0, 1], a difference of two rates in [-1, 1], a rate
minus a level in [-level, 1 - level]), and three seeds that scored alike do not read as
certainty (``0.00 [0.00, 0.00]``); where all of a method's episodes agree, the draws sit just
beside the observed rate and the interval is widened to hold it. One seed gives no interval:
resampling it says nothing about seed-to-seed spread. The draws are seeded, so tables re-render
identically.

`iqm` and `probability_of_improvement` use rliable (Agarwal et al. 2021) on the per-seed rates,
with its stratified bootstrap: the aggregate figures, not the cells. `mean_ci` (Student t over
seeds, the data-sharing paper's "mean +- 95% confidence interval") is kept for the learning-curve
bands only. Score matrices are ``(seeds, tasks)``: one row per training seed, one column per task.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

from benchmark.suite import INTERVAL_METHOD

__all__ = ["INTERVAL_METHOD", "Counts", "Interval", "difference", "interval", "iqm", "mean_ci",
           "probability_of_improvement", "versus_level"]

#: Draws of every interval (`interval`, `difference`, `versus_level`).
DRAWS = 10_000


def _import_rliable():
    """The modules of rliable, imported on first use (they pull in arch and pandas)."""
    from rliable import library, metrics

    return library, metrics


@contextlib.contextmanager
def _seeded_global_numpy(seed: int):
    """Seed numpy's global RNG for the duration, then restore the caller's state.

    rliable's stratified bootstrap draws from the GLOBAL RNG (``np.random.choice``) and ignores
    its ``random_state`` argument, so this is what makes its intervals reproducible.
    """
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():  # arch deprecates the RandomState that rliable passes
            warnings.simplefilter("ignore", FutureWarning)
            yield
    finally:
        np.random.set_state(state)


@dataclass(frozen=True)
class Interval:
    """A point estimate with a confidence interval [low, high]."""

    value: float
    low: float
    high: float

    @classmethod
    def unbounded(cls, value: float) -> Interval:
        """An estimate without an interval (NaN bounds): what one seed or one run gives."""
        return cls(float(value), float("nan"), float("nan"))

    @property
    def half_width(self) -> float:
        """Half the interval width (the "+-" of a symmetric interval)."""
        return (self.high - self.low) / 2

    @property
    def bounded(self) -> bool:
        """Whether there is an interval (a single seed gives NaN bounds)."""
        return math.isfinite(self.low) and math.isfinite(self.high)

    def text(self, signed: bool = False, digits: int = 2) -> str:
        """``value [low, high]``; ``value (no interval)`` where there is none (a single seed)."""
        spec = f"{'+' if signed else ''}.{digits}f"
        if not self.bounded:
            return f"{self.value:{spec}} (no interval)"
        return f"{self.value:{spec}} [{self.low:{spec}}, {self.high:{spec}}]"


def mean_ci(samples: np.ndarray, confidence: float = 0.95) -> Interval:
    """Mean with a Student-t confidence interval over independent samples (seeds).

    With one sample the interval is undefined (nan bounds).
    """
    x = np.asarray(samples, dtype=float).ravel()
    mean = float(x.mean())
    if len(x) < 2:
        return Interval.unbounded(mean)
    half = float(sps.t.ppf((1 + confidence) / 2, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x)))
    return Interval(mean, mean - half, mean + half)


def iqm(scores: np.ndarray, reps: int = 2000, confidence: float = 0.95, seed: int = 0) -> Interval:
    """Interquartile mean of a (runs, tasks) score matrix with a stratified-bootstrap CI.

    rliable resamples runs within each task, so one run gives the same matrix every time: no
    interval (NaN bounds) rather than a zero-width one that reads as certainty.
    """
    library, metrics = _import_rliable()
    scores = np.atleast_2d(np.asarray(scores, dtype=float))
    if len(scores) < 2:
        return Interval.unbounded(metrics.aggregate_iqm(scores))
    with _seeded_global_numpy(seed):
        point, ci = library.get_interval_estimates(
            {"m": scores}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps=reps,
            confidence_interval_size=confidence, random_state=np.random.RandomState(seed),
        )
    return Interval(float(point["m"][0]), float(ci["m"][0, 0]), float(ci["m"][1, 0]))


def _improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) per leading index: x (..., runs_x, tasks), y (..., runs_y, tasks) -> (...,).

    rliable's statistic (Mann-Whitney U over runs_x * runs_y pairs, ties counted half, averaged
    over tasks), computed over every pair at once instead of one scipy call per task.
    """
    gt = (x[..., :, None, :] > y[..., None, :, :]).mean(axis=(-3, -2))
    eq = (x[..., :, None, :] == y[..., None, :, :]).mean(axis=(-3, -2))
    return (gt + 0.5 * eq).mean(axis=-1)


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = 2000,
                               confidence: float = 0.95, seed: int = 0) -> Interval:
    """P(X > Y): probability that method x beats method y on a random task (rliable's).

    Args:
        x: (runs_x, tasks) scores of method x.
        y: (runs_y, tasks) scores of method y, same tasks.
        reps: Bootstrap resamples.
        confidence: Interval size.
        seed: Bootstrap seed.

    The statistic of rliable's ``probability_of_improvement`` and its stratified bootstrap
    (runs resampled within each task, separately for x and y; percentile interval), vectorised
    in numpy: rliable calls scipy once per task per resample (10.7 s for 3 seeds x 4 tasks at
    1,000 resamples, against milliseconds here). With one run of either method every resample is
    the same: no interval (NaN bounds), as `mean_ci`.
    """
    x, y = np.atleast_2d(np.asarray(x, float)), np.atleast_2d(np.asarray(y, float))
    point = float(_improvement(x, y))
    if len(x) < 2 or len(y) < 2:
        return Interval.unbounded(point)
    rng = np.random.default_rng(seed)
    tasks = np.arange(x.shape[1])
    xs = x[rng.integers(0, len(x), size=(reps, len(x), len(tasks))), tasks]
    ys = y[rng.integers(0, len(y), size=(reps, len(y), len(tasks))), tasks]
    alpha = (1 - confidence) / 2
    low, high = np.quantile(_improvement(xs, ys), [alpha, 1 - alpha])
    return Interval(point, float(low), float(high))


@dataclass(frozen=True)
class Counts:
    """Scored evaluation outcomes of one method: successes and episodes per (seed, task).

    Attributes:
        hits: (seeds, tasks) successful scored episodes.
        episodes: (seeds, tasks) scored episodes (every entry at least 1).
    """

    hits: np.ndarray
    episodes: np.ndarray

    def __post_init__(self) -> None:
        hits, n = np.atleast_2d(self.hits).astype(float), np.atleast_2d(self.episodes).astype(float)
        if hits.shape != n.shape or (n < 1).any() or (hits < 0).any() or (hits > n).any():
            raise ValueError(f"counts: hits {hits.shape} must be within episodes {n.shape}")
        object.__setattr__(self, "hits", hits)
        object.__setattr__(self, "episodes", n)

    @classmethod
    def from_rates(cls, rates: np.ndarray, episodes: int) -> Counts:
        """Counts of (seeds, tasks) success `rates`, each over `episodes` episodes."""
        r = np.atleast_2d(np.asarray(rates, float))
        return cls(np.rint(r * episodes), np.full(r.shape, float(episodes)))

    @property
    def rates(self) -> np.ndarray:
        """(seeds, tasks) success rates."""
        return self.hits / self.episodes

    @property
    def seeds(self) -> int:
        """Number of seeds (rows)."""
        return len(self.hits)

    @property
    def mean(self) -> float:
        """Mean over seeds of each seed's mean over tasks."""
        return float(self.rates.mean())

    def draws(self, reps: int = DRAWS, seed: int = 0) -> np.ndarray:
        """(reps,) bootstrap means: seeds resampled, then each seed-task rate from its episodes."""
        rng = np.random.default_rng(seed)
        pick = rng.integers(0, self.seeds, size=(reps, self.seeds))
        k, n = self.hits[pick], self.episodes[pick]  # (reps, seeds, tasks)
        return rng.beta(k + 0.5, n - k + 0.5).mean(axis=(1, 2))


def _percentiles(value: float, draws: np.ndarray, confidence: float) -> Interval:
    alpha = (1 - confidence) / 2
    low, high = np.quantile(draws, [alpha, 1 - alpha])
    # Where every episode failed (or succeeded) the Jeffreys draws sit just beside the observed
    # rate, not on it: the interval is widened to hold it, so 0 successes read [0, 0.006].
    return Interval(value, min(float(low), value), max(float(high), value))


def interval(counts: Counts, confidence: float = 0.95, seed: int = 0) -> Interval:
    """Mean success rate of `counts` with its `INTERVAL_METHOD` interval (within [0, 1])."""
    if counts.seeds < 2:
        return Interval.unbounded(counts.mean)
    return _percentiles(counts.mean, counts.draws(seed=seed), confidence)


def difference(a: Counts, b: Counts, confidence: float = 0.95, seed: int = 0) -> Interval:
    """Mean rate of `a` minus that of `b` (independent draws), within [-1, 1]."""
    value = a.mean - b.mean
    if a.seeds < 2 or b.seeds < 2:
        return Interval.unbounded(value)
    return _percentiles(value, a.draws(seed=seed) - b.draws(seed=seed + 1), confidence)


def versus_level(a: Counts, level: float, confidence: float = 0.95, seed: int = 0) -> Interval:
    """Mean rate of `a` minus a fixed `level` (a rate), within [-level, 1 - level]."""
    if a.seeds < 2:
        return Interval.unbounded(a.mean - level)
    return _percentiles(a.mean - level, a.draws(seed=seed) - level, confidence)

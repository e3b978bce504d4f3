"""Aggregate statistics over seeds: mean +- 95% t-interval, IQM and probability of improvement.

`mean_ci` is the data-sharing paper's "mean +- 95% confidence interval" over seeds (Student t).
`iqm` and `probability_of_improvement` use rliable (Agarwal et al. 2021) with stratified bootstrap
confidence intervals - not hand-rolled. Score matrices are ``(runs, tasks)``: one row per training
seed, one column per task.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps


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


def bootstrap_ci(samples: np.ndarray, confidence: float = 0.95, reps: int = 10_000,
                 seed: int = 0) -> Interval:
    """Mean with a percentile-bootstrap interval over independent samples (seeds).

    The interval of resampled means (seeds drawn with replacement, `reps` times, a fixed seed so
    tables re-render identically) stays within the samples' range, so success rates keep their
    [0, 1] scale where a t-interval over 3 seeds does not (``36.7 +- 136.8``). One sample: no
    interval (NaN bounds), as `mean_ci`: resampling one seed says nothing about the spread.
    """
    x = np.asarray(samples, dtype=float).ravel()
    mean = float(x.mean())
    if len(x) < 2:
        return Interval.unbounded(mean)
    draws = np.random.default_rng(seed).integers(0, len(x), size=(reps, len(x)))
    means = x[draws].mean(axis=1)
    alpha = (1 - confidence) / 2
    low, high = np.quantile(means, [alpha, 1 - alpha])
    return Interval(mean, float(low), float(high))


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


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = 2000,
                               confidence: float = 0.95, seed: int = 0) -> Interval:
    """P(X > Y): probability that method x beats method y on a random task (rliable).

    Args:
        x: (runs_x, tasks) scores of method x.
        y: (runs_y, tasks) scores of method y, same tasks.
        reps: Bootstrap resamples.
        confidence: Interval size.
        seed: Bootstrap seed.

    With one run of either method the resamples are all the same (rliable resamples runs within
    each task): no interval (NaN bounds), as `mean_ci`.
    """
    library, metrics = _import_rliable()
    x, y = np.atleast_2d(np.asarray(x, float)), np.atleast_2d(np.asarray(y, float))
    if len(x) < 2 or len(y) < 2:
        return Interval.unbounded(metrics.probability_of_improvement(x, y))
    with _seeded_global_numpy(seed):
        point, ci = library.get_interval_estimates(
            {"p": (x, y)}, metrics.probability_of_improvement, reps=reps,
            confidence_interval_size=confidence, random_state=np.random.RandomState(seed),
        )
    return Interval(float(point["p"]), float(np.ravel(ci["p"])[0]), float(np.ravel(ci["p"])[1]))

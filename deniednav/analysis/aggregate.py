"""Aggregate results across training seeds, as rliable does it (Agarwal et al., 2021): mean and interquartile mean
(IQM) with stratified-bootstrap confidence intervals, probability of improvement, performance profiles.

Scores are a ``(runs, tasks)`` array: one row per training seed, one column per condition (for example per
evaluation zone size), each entry one trained policy's success rate there. The point values come from
``rliable.metrics``; the intervals from :func:`scipy.stats.bootstrap` with each task's runs passed as a separate
sample, so every task's runs are resampled with replacement independently of the others: rliable's
``StratifiedBootstrap`` (``rliable.library`` itself needs ``arch``, which does not import with pandas 3), with its
default ``percentile`` method. A single run (one seed) gets its point values and never an interval: with one seed
there is nothing to resample.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import scipy.stats
from rliable import metrics

REPS = 50_000
"""Bootstrap resamples of :func:`interval_estimates` and :func:`probability_of_improvement` (rliable's default)."""
PROFILE_REPS = 2_000
"""Bootstrap resamples of :func:`performance_profile` (rliable's default for profiles)."""
CONFIDENCE = 0.95


@dataclass(frozen=True)
class IntervalEstimates:
    """Mean and IQM of a ``(runs, tasks)`` score array, with their stratified-bootstrap confidence intervals."""

    runs: int
    """Runs (training seeds) per task."""
    tasks: int
    """Tasks (conditions)."""
    mean: float
    """Mean over tasks of the per-task mean over runs (``rliable.metrics.aggregate_mean``)."""
    iqm: float
    """Interquartile mean of all runs x tasks scores, the 25 % trimmed mean (``rliable.metrics.aggregate_iqm``)."""
    mean_ci: tuple[float, float] | None
    """``(low, high)`` of the mean; None for one run."""
    iqm_ci: tuple[float, float] | None
    """``(low, high)`` of the IQM; None for one run."""
    reps: int
    """Bootstrap resamples behind the intervals (0 for one run)."""
    confidence: float
    """Coverage of the intervals, e.g. 0.95."""


@dataclass(frozen=True)
class Improvement:
    """Probability that a run of X scores higher than a run of Y on the same task, averaged over tasks."""

    probability: float
    """``rliable.metrics.probability_of_improvement(x, y)``: P(X > Y), ties counting one half."""
    ci: tuple[float, float] | None
    """Stratified-bootstrap interval, X and Y resampled independently; None when X or Y has one run."""
    runs_x: int
    runs_y: int
    tasks: int
    reps: int
    confidence: float


@dataclass(frozen=True)
class Profile:
    """A performance profile: the fraction of all runs x tasks scores above each threshold ``tau``."""

    taus: tuple[float, ...]
    fraction: tuple[float, ...]
    low: tuple[float, ...] | None
    """Lower ends of the stratified-bootstrap interval at each tau; None for one run."""
    high: tuple[float, ...] | None
    runs: int
    tasks: int
    reps: int
    confidence: float


def check_scores(scores: Any, name: str = "scores") -> np.ndarray:
    """``scores`` as a finite float ``(runs, tasks)`` array with at least one run and one task, else a ValueError
    naming ``name`` and what is wrong."""
    array = np.asarray(scores, dtype=float)
    if array.ndim != 2:
        raise ValueError(f"{name} must be a 2-D (runs, tasks) array, got shape {array.shape}")
    if array.shape[0] < 1 or array.shape[1] < 1:
        raise ValueError(f"{name} must hold at least one run and one task, got shape {array.shape}")
    if not np.isfinite(array).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ValueError(f"{name} must be finite; (run, task) {bad} is {array[bad]}")
    return array


def group_scores(
    summary: pd.DataFrame, members: Sequence[str], metric: str = "success"
) -> tuple[np.ndarray, tuple[float, ...]]:
    """The ``(runs, tasks)`` scores of a seed group from :attr:`Results.summary` rows of one study group: one row
    per policy of ``members`` (in that order), one column per evaluation zone that every member was evaluated at
    (sorted), each entry the member's ``<metric>_mean`` there; and those zones.

    A member without rows, a member with two rows at one zone (pass one study group) or no zone common to all
    members is a ValueError.
    """
    if not members:
        raise ValueError("a seed group needs at least one policy, got none")
    column = f"{metric}_mean"
    if column not in summary.columns:
        raise ValueError(f"the summary has no column {column!r}; metrics it has: {_metrics(summary)}")
    rows = summary[summary["policy_id"].isin(list(members))]
    missing = [m for m in members if m not in set(rows["policy_id"].astype(str))]
    if missing:
        raise ValueError(f"the summary has no rows of {missing}")
    twice = rows[rows.duplicated(["policy_id", "eval_zone"], keep=False)]
    if not twice.empty:
        raise ValueError(
            f"policy {twice['policy_id'].iloc[0]!r} has several rows at eval zone {twice['eval_zone'].iloc[0]}: "
            "pass the summary of one study group"
        )
    table = rows.pivot(index="policy_id", columns="eval_zone", values=column).loc[list(members)]
    table = table.dropna(axis=1)
    if table.shape[1] == 0:
        raise ValueError(f"no evaluation zone is common to every policy of {list(members)}")
    return table.to_numpy(dtype=float), tuple(float(z) for z in table.columns)


def _metrics(summary: pd.DataFrame) -> list[str]:
    return sorted(str(c)[: -len("_mean")] for c in summary.columns if str(c).endswith("_mean"))


def interval_estimates(
    scores: Any, reps: int = REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> IntervalEstimates:
    """Mean and IQM of ``scores`` (``(runs, tasks)``) with stratified-bootstrap percentile intervals of
    ``confidence`` over ``reps`` resamples drawn from ``numpy.random.default_rng(seed)``. One run: point values,
    intervals None."""
    array = check_scores(scores)
    _check_bootstrap(reps, confidence)
    mean, iqm = float(metrics.aggregate_mean(array)), float(metrics.aggregate_iqm(array))
    if array.shape[0] < 2:
        return IntervalEstimates(1, array.shape[1], mean, iqm, None, None, 0, confidence)
    rng = np.random.default_rng(seed)
    mean_ci = _stratified_ci(array, _mean_of_columns, reps, confidence, rng)
    iqm_ci = _stratified_ci(array, _iqm_of_columns, reps, confidence, rng)
    return IntervalEstimates(
        array.shape[0],
        array.shape[1],
        mean,
        iqm,
        (float(mean_ci[0]), float(mean_ci[1])),
        (float(iqm_ci[0]), float(iqm_ci[1])),
        reps,
        confidence,
    )


def probability_of_improvement(
    scores_x: Any, scores_y: Any, reps: int = REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> Improvement:
    """P(X > Y) of ``rliable.metrics.probability_of_improvement`` for two ``(runs, tasks)`` arrays over the same
    tasks (their runs may differ in number), with a stratified-bootstrap percentile interval: the runs of X and of
    Y resampled independently, task by task. No interval when X or Y has one run."""
    x, y = check_scores(scores_x, "scores_x"), check_scores(scores_y, "scores_y")
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"scores_x and scores_y must cover the same tasks, got {x.shape[1]} and {y.shape[1]} tasks")
    _check_bootstrap(reps, confidence)
    point = float(metrics.probability_of_improvement(x, y))
    if min(x.shape[0], y.shape[0]) < 2:
        return Improvement(point, None, x.shape[0], y.shape[0], x.shape[1], 0, confidence)
    tasks = x.shape[1]

    def statistic(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
        return improvement(np.stack(samples[:tasks], axis=-1), np.stack(samples[tasks:], axis=-1))

    data = [x[:, m] for m in range(tasks)] + [y[:, m] for m in range(tasks)]
    low, high = _bootstrap(data, statistic, reps, confidence, np.random.default_rng(seed))
    return Improvement(point, (float(low), float(high)), x.shape[0], y.shape[0], tasks, reps, confidence)


def improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + P(X = Y) / 2 averaged over tasks, for ``(..., runs, tasks)`` arrays (leading axes: a batch);
    the Mann-Whitney U over ``runs_x * runs_y`` that rliable computes task by task."""
    greater = (x[..., :, None, :] > y[..., None, :, :]).mean(axis=(-3, -2))
    equal = (x[..., :, None, :] == y[..., None, :, :]).mean(axis=(-3, -2))
    return np.asarray((greater + 0.5 * equal).mean(axis=-1))


def performance_profile(
    scores: Any,
    taus: Sequence[float] | np.ndarray,
    reps: int = PROFILE_REPS,
    confidence: float = CONFIDENCE,
    seed: int = 0,
) -> Profile:
    """rliable's score distribution: the fraction of all runs x tasks scores strictly above each of ``taus``,
    with a stratified-bootstrap percentile band (None for one run)."""
    array = check_scores(scores)
    grid = np.asarray(taus, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or not np.isfinite(grid).all():
        raise ValueError(f"taus must be a non-empty 1-D sequence of finite thresholds, got {taus!r}")
    _check_bootstrap(reps, confidence)
    fraction = tuple(float(np.mean(array > t)) for t in grid)
    runs, tasks = array.shape
    if runs < 2:
        return Profile(tuple(map(float, grid)), fraction, None, None, 1, tasks, 0, confidence)

    def statistic(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
        flat = _flat(samples)
        return np.moveaxis((flat[..., None, :] > grid[:, None]).mean(axis=-1), -1, 0)

    low, high = _bootstrap(
        [array[:, m] for m in range(tasks)], statistic, reps, confidence, np.random.default_rng(seed)
    )
    return Profile(
        tuple(map(float, grid)),
        fraction,
        tuple(map(float, low)),
        tuple(map(float, high)),
        runs,
        tasks,
        reps,
        confidence,
    )


def _check_bootstrap(reps: int, confidence: float) -> None:
    if isinstance(reps, bool) or not isinstance(reps, (int, np.integer)) or reps < 1:
        raise ValueError(f"reps must be a positive whole number of resamples, got {reps!r}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie strictly between 0 and 1 (0.95 for a 95 % interval), got {confidence}")


def _flat(samples: Sequence[np.ndarray]) -> np.ndarray:
    """Resampled task columns ``(..., runs)`` each, as ``(..., runs * tasks)``."""
    stacked = np.stack(samples, axis=-1)
    return stacked.reshape(*stacked.shape[:-2], -1)


def _mean_of_columns(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    """``aggregate_mean`` over a batch: the mean over tasks of each task's mean over runs."""
    return np.mean(np.stack([s.mean(axis=-1) for s in samples], axis=-1), axis=-1)


def _iqm_of_columns(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    """``aggregate_iqm`` over a batch: the 25 % trimmed mean of all runs x tasks."""
    return np.asarray(scipy.stats.trim_mean(_flat(samples), proportiontocut=0.25, axis=-1))


def _stratified_ci(
    array: np.ndarray, statistic: Callable[..., np.ndarray], reps: int, confidence: float, rng: np.random.Generator
) -> tuple[float, float]:
    low, high = _bootstrap([array[:, m] for m in range(array.shape[1])], statistic, reps, confidence, rng)
    return float(low), float(high)


def _bootstrap(
    data: list[np.ndarray],
    statistic: Callable[..., np.ndarray],
    reps: int,
    confidence: float,
    rng: np.random.Generator,
) -> tuple[Any, Any]:
    """scipy's bootstrap with every array of ``data`` resampled independently (one stratum each), percentile
    method; ``(low, high)``."""
    result = scipy.stats.bootstrap(
        data,
        statistic,
        n_resamples=reps,
        batch=min(reps, 10_000),
        vectorized=True,
        paired=False,
        axis=-1,
        confidence_level=confidence,
        method="percentile",
        rng=rng,
    )
    return result.confidence_interval.low, result.confidence_interval.high

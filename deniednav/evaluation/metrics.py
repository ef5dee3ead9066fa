"""Metrics from episode records: SPL, rates per repeat, and their mean, spread and standard error (SPEC 6).

Everything is computed from the ``outcome`` column, never from the reward.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from deniednav.evaluation.records import CONDITION_KEYS

OUTCOMES = ("SUCCESS", "COLLISION", "TIMEOUT")
RATES = ("success", "collision", "timeout")
"""Rate columns of :func:`rates_per_repeat`, one per outcome."""
MEANS = ("return", "steps", "spl", "path_length")
"""Per-episode quantities averaged per repeat."""


def spl(success: np.ndarray, shortest: np.ndarray, path_length: np.ndarray) -> np.ndarray:
    """Success weighted by path length (Anderson et al. 2018): ``S * l / max(p, l)`` per episode.

    ``shortest`` is the shortest possible path ``l`` (here the straight line to the goal circle), ``path_length``
    the path ``p`` driven. An episode with ``l = 0`` that succeeds scores 1.
    """
    s = np.asarray(success, dtype=np.float64)
    l_ = np.maximum(np.asarray(shortest, dtype=np.float64), 0.0)
    p = np.asarray(path_length, dtype=np.float64)
    denom = np.maximum(p, l_)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(denom > 0, l_ / np.where(denom > 0, denom, 1.0), 1.0)
    return s * ratio


def rates_per_repeat(episodes: pd.DataFrame) -> pd.DataFrame:
    """One row per policy, condition and repeat: episode count, outcome rates, mean return, steps, SPL, path."""
    keys = [*CONDITION_KEYS, "repeat"]
    frame = episodes.assign(**{r: episodes["outcome"] == o for r, o in zip(RATES, OUTCOMES, strict=True)})
    grouped = frame.groupby(keys, sort=True, dropna=False)
    out = grouped.agg(
        episodes=("outcome", "size"), **{r: (r, "mean") for r in RATES}, **{m: (m, "mean") for m in MEANS}
    )
    return out.reset_index()


def summarize(per_repeat: pd.DataFrame) -> pd.DataFrame:
    """Across repeats, per policy and condition: ``<rate>_mean``, ``<rate>_std`` (ddof 1) and ``<rate>_se``
    (std / sqrt(repeats)) for every rate and mean of :func:`rates_per_repeat`; one repeat gives std = se = 0."""
    grouped = per_repeat.groupby(list(CONDITION_KEYS), sort=True, dropna=False)
    columns: dict[str, pd.Series] = {
        "repeats": grouped["repeat"].nunique(),
        "episodes": grouped["episodes"].sum(),
    }
    for name in (*RATES, *MEANS):
        mean = grouped[name].mean()
        std = grouped[name].std(ddof=1).fillna(0.0)
        columns[f"{name}_mean"] = mean
        columns[f"{name}_std"] = std
        columns[f"{name}_se"] = std / np.sqrt(columns["repeats"])
    return pd.DataFrame(columns).reset_index()

"""Robustness under denial, measured on the evaluation records: how much clean success survives a zone, where the
policy crashes, and how it drives while the zone blinds it. An evaluation that has clean and denied conditions
writes :func:`robustness_table` as ``robustness.csv``; the report shows it (:mod:`deniednav.analysis.robustness`).

Every function takes the records' frames (``episodes.parquet`` and ``steps.parquet``, or several results
directories' with a ``source`` column) and returns a frame; nothing reads files. Episode ``episode`` of repeat
``repeat`` is reset from ``(spec_seed, repeat, episode)`` alone, so at every zone size of a condition it has the
same spawn and goal: such rows are *paired* (:data:`PAIR_KEYS`). Rates are computed per repeat, then averaged
across the repeats with the standard error std (ddof 1) / sqrt(repeats), as
:func:`~deniednav.evaluation.metrics.summarize` does.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from deniednav.evaluation.metrics import rates_per_repeat
from deniednav.evaluation.records import CONDITION_KEYS, POLICY_COLUMNS, SOURCE, STEP_KEYS, steps_of

CURVE_KEYS = tuple(k for k in CONDITION_KEYS if k != "eval_zone")
"""A policy and a condition but its zone size: one success-vs-zone curve."""
PAIR_KEYS = (*CURVE_KEYS, "spec_seed", "repeat", "episode")
"""What pairs an episode under denial with its clean twin (same spawn and goal)."""
ZONE_FLAGS = {
    "lidar": ("in_lidar_zone",),
    "camera": ("in_camera_zone",),
    "both": ("in_lidar_zone", "in_camera_zone"),
    "goal": ("in_goal_zone",),
}
"""``denied`` -> the step flags of the zone that denies it (either one, for both)."""
RECOVERY_M = 0.1
"""How far [m] the distance to the goal must fall below its value at a zone exit to count as recovered."""


def _require(frame: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"the {what} lack the column(s) {missing}; use the frames of read_records or load_results")


def _across_repeats(
    per_repeat: pd.DataFrame, names: Sequence[str], keys: Sequence[str] = CONDITION_KEYS
) -> pd.DataFrame:
    """Per ``keys``: ``repeats``, ``episodes`` (their sum) and ``<name>_mean``, ``<name>_se`` for each name, over
    the repeats where it is defined (not NaN); se = std (ddof 1) / sqrt(n), 0 for one repeat, NaN for none."""
    grouped = per_repeat.groupby(list(keys), sort=True, dropna=False)
    columns = {"repeats": grouped["repeat"].nunique(), "episodes": grouped["episodes"].sum()}
    for name in names:
        n = grouped[name].count()
        columns[f"{name}_mean"] = grouped[name].mean()
        columns[f"{name}_se"] = (grouped[name].std(ddof=1).where(n > 1, 0.0) / np.sqrt(n)).where(n > 0)
    return pd.DataFrame(columns).reset_index()


def paired_episodes(episodes: pd.DataFrame) -> pd.DataFrame:
    """The episodes under denial (eval_zone > 0) that have a clean twin at eval_zone 0 (same :data:`PAIR_KEYS`),
    each with ``clean_outcome``, its twin's outcome. Raises ``ValueError`` when the keys do not tell episodes apart."""
    _require(episodes, [*PAIR_KEYS, "eval_zone", "outcome"], "episodes")
    if episodes.duplicated(subset=[*PAIR_KEYS, "eval_zone"]).any():
        raise ValueError(f"several episodes share {[*PAIR_KEYS, 'eval_zone']}: they cannot be paired")
    clean = episodes.loc[episodes["eval_zone"] == 0, [*PAIR_KEYS, "outcome"]]
    denied = episodes[episodes["eval_zone"] > 0]
    return denied.merge(clean.rename(columns={"outcome": "clean_outcome"}), on=list(PAIR_KEYS), how="inner")


def paired_success(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per policy, condition with eval_zone > 0 and repeat, over its paired episodes (:func:`paired_episodes`):

    * ``success_denied``: the share that succeeded under denial;
    * ``success_clean``: the share whose clean twin succeeded;
    * ``relative_success`` = success_denied / success_clean (NaN when success_clean is 0);
    * ``kept``: of the clean twins that succeeded, the share whose episode under denial also succeeded (NaN when
      none succeeded). Unlike the ratio, it does not let new successes under denial make up for lost ones.

    Then ``<name>_mean`` and ``<name>_se`` across the repeats where each is defined (:func:`_across_repeats`),
    with ``repeats`` and ``episodes`` (paired episodes). Conditions with no clean evaluation are left out.
    """
    pairs = paired_episodes(episodes)
    success, clean = pairs["outcome"] == "SUCCESS", pairs["clean_outcome"] == "SUCCESS"
    frame = pairs.assign(_denied=success, _clean=clean, _both=success & clean)
    per = (
        frame.groupby([*CONDITION_KEYS, "repeat"], sort=True, dropna=False)
        .agg(
            episodes=("_denied", "size"),
            success_denied=("_denied", "mean"),
            success_clean=("_clean", "mean"),
            _kept=("_both", "sum"),
            _clean_n=("_clean", "sum"),
        )
        .reset_index()
    )
    per["relative_success"] = per["success_denied"] / per["success_clean"].where(per["success_clean"] > 0)
    per["kept"] = per["_kept"] / per["_clean_n"].where(per["_clean_n"] > 0)
    return _across_repeats(per, ("success_denied", "success_clean", "relative_success", "kept"))


def success_auc(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per policy and condition (:data:`CURVE_KEYS`): the area under its success-vs-zone-side curve, normalised.

    Per repeat, with success rates ``s_i`` at the evaluated sides ``0 = z_0 < ... < z_n`` (0 included):
    ``auc = sum_i (z_i - z_{i-1}) (s_i + s_{i-1}) / 2 / z_n``, so 1 = every episode succeeds at every side and 0 =
    none does. Only repeats evaluated at every side of the condition count; conditions without a clean side or
    without a side > 0 are left out. Then ``auc_mean``, ``auc_se`` across repeats, ``repeats``, ``episodes`` and
    ``largest_zone`` (z_n) [m].
    """
    per = rates_per_repeat(episodes).sort_values([*CURVE_KEYS, "repeat", "eval_zone"], kind="stable")
    curve = per.groupby([*CURVE_KEYS, "repeat"], sort=False, dropna=False)
    area = (per["eval_zone"] - curve["eval_zone"].shift()) * (per["success"] + curve["success"].shift()) / 2
    per = per.assign(_area=area.fillna(0.0))
    curves = (
        per.groupby([*CURVE_KEYS, "repeat"], sort=True, dropna=False)
        .agg(
            episodes=("episodes", "sum"),
            low=("eval_zone", "min"),
            largest_zone=("eval_zone", "max"),
            sides=("eval_zone", "size"),
            area=("_area", "sum"),
        )
        .reset_index()
    )
    every_side = curves.groupby(list(CURVE_KEYS), dropna=False)["sides"].transform("max")
    curves = curves[(curves["low"] == 0) & (curves["largest_zone"] > 0) & (curves["sides"] == every_side)]
    curves = curves.assign(auc=curves["area"] / curves["largest_zone"])
    out = _across_repeats(curves, ("auc",), CURVE_KEYS)
    return out.merge(curves.groupby(list(CURVE_KEYS), dropna=False)["largest_zone"].max().reset_index(), on=CURVE_KEYS)


def collisions_by_place(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per policy and condition with eval_zone > 0, per repeat, over all its episodes:

    * ``crash_in_zone``: the share of episodes that ended in a collision inside a zone (``collision_in_zone``);
    * ``crash_outside``: the share that ended in a collision outside every zone;
    * ``risky``: of the episodes that failed (collision or timeout), the share that crashed; ``safe`` = the share
      that timed out = 1 - risky (both NaN in a repeat without failures).

    Then ``<name>_mean`` and ``<name>_se`` across the repeats where each is defined, ``repeats``, ``episodes``.
    """
    _require(episodes, [*CONDITION_KEYS, "repeat", "outcome", "collision_in_zone"], "episodes")
    denied = episodes[episodes["eval_zone"] > 0]
    crash, failed = denied["outcome"] == "COLLISION", denied["outcome"] != "SUCCESS"
    in_zone = denied["collision_in_zone"].astype(bool)
    frame = denied.assign(_in=crash & in_zone, _out=crash & ~in_zone, _crash=crash, _fail=failed)
    per = (
        frame.groupby([*CONDITION_KEYS, "repeat"], sort=True, dropna=False)
        .agg(
            episodes=("_in", "size"),
            crash_in_zone=("_in", "mean"),
            crash_outside=("_out", "mean"),
            _crashes=("_crash", "sum"),
            _failures=("_fail", "sum"),
        )
        .reset_index()
    )
    per["risky"] = per["_crashes"] / per["_failures"].where(per["_failures"] > 0)
    per["safe"] = 1.0 - per["risky"]
    return _across_repeats(per, ("crash_in_zone", "crash_outside", "risky", "safe"))


def _inside(joined: pd.DataFrame) -> np.ndarray:
    """Per step row: did the step end inside the zone of the sensor its episode's ``denied`` names."""
    unknown = sorted(set(joined["denied"].astype(str)) - set(ZONE_FLAGS))
    if unknown:
        raise ValueError(f"denied must be one of {list(ZONE_FLAGS)}, got {unknown}")
    inside = np.zeros(len(joined), dtype=bool)
    for denied, flags in ZONE_FLAGS.items():
        rows = (joined["denied"] == denied).to_numpy()
        if not rows.any():
            continue  # the steps need only the flags of the sensors their episodes deny
        _require(joined, flags, "steps")
        for flag in flags:
            inside |= rows & joined[flag].to_numpy(dtype=bool)
    return inside


def _recovery_steps(dist: np.ndarray, exits: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """For each exit row index ``t`` (its episode's last row ``ends[t]``): the steps ``j`` to the first later row
    with ``dist <= dist[t] - RECOVERY_M``, NaN when the episode ends first."""
    out = np.full(len(exits), np.nan)
    for k, t in enumerate(exits):
        later = np.flatnonzero(dist[t + 1 : ends[t] + 1] <= dist[t] - RECOVERY_M)
        if later.size:
            out[k] = later[0] + 1
    return out


def blind_driving_per_episode(episodes: pd.DataFrame, steps: pd.DataFrame) -> pd.DataFrame:
    """One row per episode under denial (eval_zone > 0) with step rows: its CONDITION_KEYS, repeat, episode and

    * ``blind_distance`` [m]: the sum of the displacements ``|p_t - p_{t-1}|`` of the steps ``t`` that end inside
      the denied sensor's zone (``in_lidar_zone``, ``in_camera_zone``, either for ``both``, ``in_goal_zone`` for
      ``goal``); ``p_0`` is the spawn
      (``start_x``, ``start_y``);
    * ``exits``: the steps ``t`` that end outside after step ``t - 1`` ended inside (the spawn counts as outside);
    * ``recovered``: the exits after which the distance to the goal falls to ``RECOVERY_M`` below its value at
      step ``t`` before the episode ends; ``recovery_steps``: the sum over those of ``t' - t``, ``t'`` the first
      such step.

    Steps are matched to episodes by :func:`~deniednav.evaluation.records.steps_of`.
    """
    _require(episodes, [*CONDITION_KEYS, "repeat", "episode", "start_x", "start_y"], "episodes")
    keys = [*STEP_KEYS, *([SOURCE] if SOURCE in episodes and SOURCE in steps else [])]
    denied = episodes[episodes["eval_zone"] > 0]
    extra = [c for c in CONDITION_KEYS if c not in keys]
    joined = steps_of(denied, steps).merge(denied[[*keys, *extra]], on=keys, how="inner")
    inside = _inside(joined)
    first = joined.groupby(keys, sort=False).cumcount().to_numpy() == 0
    prev_x = np.where(first, joined["start_x"], joined["x"].shift()).astype(float)
    prev_y = np.where(first, joined["start_y"], joined["y"].shift()).astype(float)
    moved = np.hypot(joined["x"].to_numpy(float) - prev_x, joined["y"].to_numpy(float) - prev_y)
    exits = np.r_[False, inside[:-1]] & ~first & ~inside
    episode = np.cumsum(first) - 1
    ends = np.r_[np.flatnonzero(first)[1:] - 1, len(joined) - 1][episode] if len(joined) else episode
    recovery = np.zeros(len(joined))
    recovery[exits] = _recovery_steps(joined["dist_to_goal"].to_numpy(float), np.flatnonzero(exits), ends)
    rows = joined[[*keys, *extra]].assign(
        blind_distance=np.where(inside, moved, 0.0),
        exits=exits.astype(int),
        recovered=(exits & ~np.isnan(recovery)).astype(int),
        recovery_steps=np.nan_to_num(recovery),
    )
    sums = ["blind_distance", "exits", "recovered", "recovery_steps"]
    return rows.groupby([*keys, *extra], sort=True, dropna=False)[sums].sum().reset_index()


def blind_driving(episodes: pd.DataFrame, steps: pd.DataFrame) -> pd.DataFrame:
    """Per policy and condition with eval_zone > 0, pooled over the episodes of
    :func:`blind_driving_per_episode`: ``blind_distance`` (its mean over the episodes, those that never entered a
    zone included) [m], ``exits`` (their number), ``recovery_steps`` (the mean over the exits that recovered) and
    ``recovered_share`` (recovered exits / exits); the last two NaN without exits or recoveries."""
    per = blind_driving_per_episode(episodes, steps)
    grouped = per.groupby(list(CONDITION_KEYS), sort=True, dropna=False)
    out = grouped.agg(
        blind_distance=("blind_distance", "mean"),
        exits=("exits", "sum"),
        _recovered=("recovered", "sum"),
        _steps=("recovery_steps", "sum"),
    ).reset_index()
    out["recovery_steps"] = out["_steps"] / out["_recovered"].where(out["_recovered"] > 0)
    out["recovered_share"] = out["_recovered"] / out["exits"].where(out["exits"] > 0)
    return out.drop(columns=["_recovered", "_steps"])


def robustness_table(episodes: pd.DataFrame, steps: pd.DataFrame) -> pd.DataFrame:
    """One row per policy, condition and eval_zone > 0 that has a clean evaluation: :func:`paired_success`, the
    condition's :func:`success_auc` (the same on each of its zones), :func:`collisions_by_place` and
    :func:`blind_driving`, with the policy's columns (POLICY_COLUMNS); sorted. Empty when no condition has both a
    clean and a denied evaluation."""
    frame = paired_success(episodes)
    auc = success_auc(episodes)[[*CURVE_KEYS, "auc_mean", "auc_se"]]
    crashes = collisions_by_place(episodes).drop(columns=["repeats", "episodes"])
    frame = frame.merge(auc, on=list(CURVE_KEYS), how="left").merge(crashes, on=list(CONDITION_KEYS), how="left")
    frame = frame.merge(blind_driving(episodes, steps), on=list(CONDITION_KEYS), how="left")
    policies = episodes[list(POLICY_COLUMNS)].drop_duplicates("policy_id")
    frame = frame.merge(policies, on="policy_id", how="left")
    return frame.sort_values(list(CONDITION_KEYS), kind="stable").reset_index(drop=True)

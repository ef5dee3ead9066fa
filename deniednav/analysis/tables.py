"""The report's tables, as formatted cells, from the policy table and the summary."""

from __future__ import annotations

import math

import pandas as pd

from deniednav.analysis.page import Table
from deniednav.analysis.studies import clean_success, regime_label
from deniednav.analysis.style import side_label


def number(value: object, digits: int = 0) -> str:
    """A cell for a number that may be unknown (NaN, -1 or empty): ``?`` then."""
    value = _plain(value)
    if value is None or value == "" or (isinstance(value, float) and math.isnan(value)):
        return "?"
    if isinstance(value, (int, float)) and value == -1:
        return "?"
    return f"{value:.{digits}f}" if isinstance(value, float) and digits else str(value)


def rate(value: object) -> str:
    """A learning rate as ``3e-04``; ``?`` when unknown."""
    value = _plain(value)
    if not isinstance(value, (int, float)) or math.isnan(value):
        return "?"
    return f"{value:.0e}"


def _plain(value: object) -> object:
    """A numpy scalar as the Python number it holds (``np.int64`` is no ``int``)."""
    item = getattr(value, "item", None)
    return item() if callable(item) else value


def mean_se(frame: pd.Series, name: str, percent: bool) -> str:
    """``62.0 ± 3.1`` (percent) or ``0.512 ± 0.020`` from ``<name>_mean`` and ``<name>_se`` of a summary row."""
    m, se = float(frame[f"{name}_mean"]), float(frame[f"{name}_se"])
    return f"{100 * m:.1f} ± {100 * se:.1f}" if percent else f"{m:.3f} ± {se:.3f}"


def overview_table(policies: pd.DataFrame) -> Table:
    """One row per policy: what it is and how many evaluation episodes it has."""
    header = (
        "policy",
        "algo",
        "modality",
        "preset",
        "train steps",
        "learning rate",
        "seed",
        "train map",
        "goal",
        "train zones (Lidar / camera) [m]",
        "episodes",
    )
    rows = []
    for p in policies.itertuples(index=False):
        zones = f"{side_label(p.train_lidar_zone)} / {side_label(p.train_camera_zone)}"
        rows.append(
            (
                str(p.policy_id),
                str(p.algo) or "?",
                str(p.modality),
                str(p.preset) or "?",
                number(p.train_steps),
                rate(p.learning_rate),
                number(p.train_seed),
                str(p.train_map),
                str(p.train_goal),
                zones,
                str(p.episodes),
            )
        )
    return Table(header, tuple(rows))


def success_table(summary: pd.DataFrame) -> Table:
    """One row per policy and evaluation zone: outcome rates [%] and SPL, each mean ± standard error."""
    header = (
        "policy",
        "algo",
        "training regime",
        "eval zone [m]",
        "success [%]",
        "collision [%]",
        "timeout [%]",
        "SPL",
        "episodes",
    )
    rows = []
    for _, row in summary.sort_values(["policy_id", "eval_zone"]).iterrows():
        rows.append(
            (
                str(row["policy_id"]),
                str(row["algo"]) or "?",
                regime_label(row),
                side_label(row["eval_zone"]),
                mean_se(row, "success", True),
                mean_se(row, "collision", True),
                mean_se(row, "timeout", True),
                mean_se(row, "spl", False),
                f"{int(row['episodes'])} ({int(row['repeats'])} repeats)",
            )
        )
    return Table(header, tuple(rows))


def lr_table(study: pd.DataFrame, summary: pd.DataFrame) -> Table:
    """One row per policy of a learning-rate study: its rate and its clean success, when evaluated."""
    success = clean_success(summary, study).set_index("policy_id")
    rows = []
    for p in study.itertuples(index=False):
        if p.policy_id in success.index:
            row = success.loc[p.policy_id]
            cell, where = mean_se(row, "success", True), f"{row['eval_map']}, {row['zone_placement']} zones"
        else:
            cell, where = "not evaluated", ""
        rows.append((str(p.policy_id), rate(p.learning_rate), number(p.train_seed), cell, where))
    return Table(("policy", "learning rate", "seed", "success at eval zone 0 [%]", "evaluated on"), tuple(rows))

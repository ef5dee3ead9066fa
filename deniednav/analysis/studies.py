"""How results split into the paper's studies (SPEC 7): evaluation groups, training regimes, learning-rate sets.

Everything here is read off the records' columns; nothing is typed in by hand.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import pandas as pd

from deniednav.analysis.style import side_label

STUDY_KEYS = ("modality", "denied", "eval_map", "zone_placement", "eval_goal", "lidar_effect", "camera_effect")
"""What one success figure holds fixed: the policies' modality and every condition column but ``eval_zone``."""

DENIED_NAMES = {"lidar": "Lidar", "camera": "camera", "both": "Lidar and camera"}
DENIED_TITLES = {"lidar": "Lidar noise study", "camera": "Camera denial study", "both": "Lidar and camera denial study"}
MAIN_MAP = "td3"


@dataclass(frozen=True)
class StudyGroup:
    """One "success vs evaluation zone size" section: the summary rows that share :data:`STUDY_KEYS`."""

    title: str
    """E.g. ``Lidar noise study`` or ``Camera denial study — empty map, static zone``."""
    key: tuple[Any, ...]
    """The values of :data:`STUDY_KEYS`."""
    summary: pd.DataFrame
    """Its summary rows, sorted by policy and zone."""


def study_groups(summary: pd.DataFrame) -> list[StudyGroup]:
    """The summary split by :data:`STUDY_KEYS`, Lidar-denied groups first, then camera, then both, each sorted by
    key; titles are unique among the groups."""
    parts = [(tuple(key), rows) for key, rows in summary.groupby(list(STUDY_KEYS), sort=True, dropna=False)]
    parts.sort(key=lambda part: _denied_rank(part[0][1]))  # the paper's order: Lidar studies, then camera
    plain = [_base_title(dict(zip(STUDY_KEYS, key, strict=True))) for key, _ in parts]
    groups = []
    for (key, rows), base in zip(parts, plain, strict=True):
        values = dict(zip(STUDY_KEYS, key, strict=True))
        title = base + _suffix(values, alone=plain.count(base) == 1)
        groups.append(StudyGroup(title, key, rows.sort_values(["policy_id", "eval_zone"]).reset_index(drop=True)))
    titles = [g.title for g in groups]
    return [
        StudyGroup(f"{g.title} ({_details(g.key)})", g.key, g.summary) if titles.count(g.title) > 1 else g
        for g in groups
    ]


def _denied_rank(denied: object) -> int:
    order = list(DENIED_TITLES)
    return order.index(str(denied)) if denied in order else len(order)


def _base_title(values: dict[str, Any]) -> str:
    title = DENIED_TITLES.get(str(values["denied"]), f"{values['denied']} denial study")
    return title if values["modality"] == values["denied"] else f"{title}, {values['modality']} policies"


def _suffix(values: dict[str, Any], alone: bool) -> str:
    """The map part of a title, left out when the group is alone and on the main map with random zones."""
    static = values["zone_placement"] == "static"
    if alone and values["eval_map"] == MAIN_MAP and not static:
        return ""
    where = "main map" if values["eval_map"] == MAIN_MAP else f"{values['eval_map']} map"
    return f" — {where}" + (", static zone" if static else "")


def _details(key: tuple[Any, ...]) -> str:
    values = dict(zip(STUDY_KEYS, key, strict=True))
    return f"{values['eval_goal']} goal, Lidar effect {values['lidar_effect']}, camera effect {values['camera_effect']}"


def regime(row: pd.Series | dict[str, Any]) -> tuple[float, ...]:
    """A policy's training regime for an evaluation: its training zone side(s) of the sensor(s) denied."""
    denied = str(row["denied"])
    if denied == "lidar":
        return (float(row["train_lidar_zone"]),)
    if denied == "camera":
        return (float(row["train_camera_zone"]),)
    return float(row["train_lidar_zone"]), float(row["train_camera_zone"])


def regime_title(sides: tuple[float, ...]) -> str:
    """``trained clean``, ``trained on 3x3 m zones`` or, for two different sides, both named."""
    if all(s == 0 for s in sides):
        return "trained clean"
    if len(set(sides)) == 1:
        return f"trained on {side_label(sides[0])} m zones"
    lidar, camera = sides
    return f"trained on {side_label(lidar)} m Lidar and {side_label(camera)} m camera zones"


def series_labels(policies: pd.DataFrame) -> dict[str, str]:
    """policy_id -> its series label in a panel: the algorithm, or the policy_id where the algorithm is ambiguous."""
    counts = policies.groupby("algo")["policy_id"].nunique()
    return {
        str(p): str(a) if a and counts[a] == 1 else str(p)
        for p, a in zip(policies["policy_id"], policies["algo"], strict=True)
    }


def train_signature(policy: pd.Series | dict[str, Any]) -> str:
    """Everything about a policy's training except its learning rate and seed, as canonical JSON.

    Built from the full training config when the record has it, else from the policy columns.
    """
    config = _parse_config(str(policy.get("train_config", "") or ""))
    if config is not None:
        params = {k: v for k, v in (config.get("params") or {}).items() if k != "learning_rate"}
        signature: dict[str, Any] = {k: config.get(k) for k in ("algo", "env", "steps", "preset")}
        signature["params"] = params
    else:
        names = ("algo", "modality", "preset", "train_steps", "train_map", "train_goal", "train_lidar_zone",
                 "train_camera_zone")  # fmt: skip
        signature = {k: _plain(policy[k]) for k in names}
    return json.dumps(signature, sort_keys=True, default=str)


def _parse_config(text: str) -> dict[str, Any] | None:
    if not text:
        return None
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        return None
    return data if isinstance(data, dict) else None


def _plain(value: Any) -> Any:
    return value.item() if hasattr(value, "item") else value


def lr_studies(policies: pd.DataFrame) -> list[pd.DataFrame]:
    """Sets of policies that differ only in learning rate (and seed), with at least two distinct known rates.

    Each set is the policy rows sorted by learning rate then policy_id; the sets are sorted by algo, modality.
    """
    rates = pd.to_numeric(policies["learning_rate"], errors="coerce")
    known = policies[rates.notna() & (rates > 0)]
    if known.empty:
        return []
    signatures = known.apply(train_signature, axis=1)
    studies = []
    for _, rows in known.groupby(signatures, sort=True):
        if rows["learning_rate"].nunique() >= 2:
            studies.append(rows.sort_values(["learning_rate", "policy_id"]).reset_index(drop=True))
    return sorted(studies, key=lambda s: (str(s["algo"].iloc[0]), str(s["modality"].iloc[0])))


def lr_title(study: pd.DataFrame, others: list[pd.DataFrame]) -> str:
    """``ppo, lidar``, with goal, zones and steps added when another study shares the algorithm and modality."""
    first = study.iloc[0]
    title = f"{first['algo']}, {first['modality']}"
    clash = sum(1 for o in others if (o["algo"].iloc[0], o["modality"].iloc[0]) == (first["algo"], first["modality"]))
    if clash <= 1:
        return title
    zones = f"{side_label(first['train_lidar_zone'])} / {side_label(first['train_camera_zone'])} m zones"
    return f"{title}, {first['train_goal']} goal, {zones}, {int(first['train_steps'])} steps"


def clean_success(summary: pd.DataFrame, policies: pd.DataFrame) -> pd.DataFrame:
    """Per policy of ``policies``: its success at eval zone 0, with ``learning_rate``; sorted by rate.

    Of several clean conditions it takes its training map with random zones first, then the first by sort order
    (at zone 0 the denied sensor and the placement change nothing but the episode set).
    """
    rows = summary[summary["policy_id"].isin(policies["policy_id"]) & (summary["eval_zone"] == 0)]
    if rows.empty:
        return rows
    preference = (rows["eval_map"] != rows["train_map"]).astype(int) * 2 + (rows["zone_placement"] != "random")
    ranked = rows.assign(_rank=preference).sort_values(["policy_id", "_rank", *STUDY_KEYS])
    best = ranked.drop_duplicates("policy_id").drop(columns="_rank")
    return best.sort_values(["learning_rate", "policy_id"]).reset_index(drop=True)

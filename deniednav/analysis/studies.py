"""How results split into the paper's studies (SPEC 7): evaluation groups, training regimes, learning-rate sets.

Everything here is read off the records' columns; nothing is typed in by hand.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import pandas as pd

from deniednav.analysis.style import side_label, zone_text
from deniednav.denial.effect_params import PRESETS
from deniednav.envs.config import EnvConfig
from deniednav.io import parse_json

STUDY_KEYS = (
    "modality",
    "denied",
    "eval_map",
    "zone_placement",
    "eval_goal",
    "lidar_effect",
    "camera_effect",
    "goal_effect",
)
"""What one success figure holds fixed: the policies' modality and every condition column but ``eval_zone``."""

DENIED_NAMES = {"lidar": "Lidar", "camera": "camera", "both": "Lidar and camera", "goal": "GNSS"}
DENIED_TITLES = {
    "lidar": "Lidar noise study",
    "camera": "Camera denial study",
    "both": "Lidar and camera denial study",
    "goal": "GNSS denial study",
}
"""The paper's study titles, for evaluations with the paper's effects (:data:`PAPER_EFFECTS`)."""
EFFECT_TITLES = {**DENIED_TITLES, "lidar": "Lidar denial study"}
"""The titles of studies whose effect is not the paper's, followed by that effect."""
DENIED_SENSORS = {"lidar": ("lidar",), "camera": ("camera",), "both": ("lidar", "camera"), "goal": ("goal",)}
"""``denied`` -> the sensors whose zones deny it."""
PAPER_EFFECTS = {"lidar": "gaussian", "camera": "blackout"}
"""The effect of each sensor's zone in the paper; the goal vector has none (the paper never denies it), so a goal
effect is always named."""
NATURAL_MODALITY = {"goal": "lidar"}
"""``denied`` -> the modality whose policies a study of it is about, when not the sensor itself: titles name any
other modality (``GNSS denial study, fusion policies: ...``)."""
DETAILS = {
    "eval_goal": "{} goal",
    "lidar_effect": "Lidar effect {}",
    "camera_effect": "camera effect {}",
    "goal_effect": "goal effect {}",
    "modality": "{} policies",
}
"""How a title names a value that tells groups of the same title apart; other keys as ``key value``."""
MAIN_MAP = "td3"
_ENV_DEFAULTS = {f.name: f.default for f in dataclasses.fields(EnvConfig)}


@dataclass(frozen=True)
class StudyGroup:
    """One "success vs evaluation zone size" section: the summary rows that share :data:`STUDY_KEYS`."""

    title: str
    """E.g. ``Lidar noise study`` or ``Camera denial study — empty map, static zone``."""
    key: tuple[Any, ...]
    """The values of :data:`STUDY_KEYS`."""
    summary: pd.DataFrame
    """Its summary rows, sorted by policy and zone."""
    about: str = ""
    """What it evaluates in the paper's words (``Lidar noise study — empty map``) when ``title`` is a suite
    study's own; empty when the title says it."""


@dataclass(frozen=True)
class UserStudy:
    """A study as a suite file names it: the report titles the evaluations of its policies by its title."""

    name: str
    title: str
    """Its ``title``; an empty one leaves the paper's titles."""
    policies: frozenset[str]
    """The ids of the policies it trains (a suite's training job names)."""


def suite_studies(studies: Sequence[Mapping[str, Any]], jobs: pd.DataFrame) -> list[UserStudy]:
    """The studies of a suite definition (``store.yaml``'s ``definition.studies``: ``name``, ``title``) with the
    policies each trains, read off a store index (``jobs.parquet``: ``kind``, ``name``, ``studies`` as
    comma-separated names)."""
    train = jobs[jobs["kind"] == "train"]
    names = train["studies"].astype(str).str.split(",")
    out = []
    for study in studies:
        mine = names.apply(lambda n, s=str(study["name"]): s in n)
        policies = frozenset(str(p) for p in train.loc[mine, "name"])
        out.append(UserStudy(str(study["name"]), str(study.get("title") or ""), policies))
    return out


def study_groups(summary: pd.DataFrame, studies: Sequence[UserStudy] = ()) -> list[StudyGroup]:
    """The summary split by :data:`STUDY_KEYS`: Lidar-denied groups first, then camera, both and goal; of each,
    those with the paper's effects first; then sorted by key. Titles are unique among the groups: groups that
    would share one get, in brackets, the values that tell them apart (:func:`_details`).

    With ``studies`` (a suite's, :func:`suite_studies`), a group's policies of a study with a title form a group
    of their own, titled by that title (followed by the paper's title when the study spans several groups), the
    paper's title kept as its ``about``; a policy of two studies is shown in both; policies of no titled study
    keep the paper's titles.
    """
    parts = [(tuple(key), rows) for key, rows in summary.groupby(list(STUDY_KEYS), sort=True, dropna=False)]
    parts.sort(key=lambda part: _rank(dict(zip(STUDY_KEYS, part[0], strict=True))))  # the paper's order
    plain = [_base_title(dict(zip(STUDY_KEYS, key, strict=True))) for key, _ in parts]
    groups = []
    for (key, rows), base in zip(parts, plain, strict=True):
        values = dict(zip(STUDY_KEYS, key, strict=True))
        title = base + _suffix(values, alone=plain.count(base) == 1)
        rows = rows.sort_values(["policy_id", "eval_zone"]).reset_index(drop=True)
        groups += _by_study(title, key, rows, [s for s in studies if s.title])
    own = [g.title for g in groups if g.about]
    groups = [
        StudyGroup(f"{g.title} — {g.about}", g.key, g.summary, g.about) if g.about and own.count(g.title) > 1 else g
        for g in groups
    ]
    titles = [g.title for g in groups]
    unique = []
    for g in groups:
        if titles.count(g.title) > 1:
            details = _details(g.key, [h.key for h in groups if h.title == g.title])
            g = StudyGroup(f"{g.title} ({details})", g.key, g.summary, g.about)
        unique.append(g)
    return unique


def _by_study(title: str, key: tuple[Any, ...], rows: pd.DataFrame, studies: Sequence[UserStudy]) -> list[StudyGroup]:
    """One group's rows as the groups of the titled ``studies`` holding its policies (in their order), then the
    rows of no such study under the paper's ``title``."""
    ids = rows["policy_id"].astype(str)
    out, claimed = [], pd.Series(False, index=rows.index)
    for study in studies:
        mine = ids.isin(study.policies)
        if mine.any():
            out.append(StudyGroup(study.title, key, rows[mine].reset_index(drop=True), about=title))
            claimed |= mine
    if not claimed.all():
        out.append(StudyGroup(title, key, rows[~claimed].reset_index(drop=True)))
    return out


def _rank(values: dict[str, Any]) -> tuple[int, bool]:
    """Sort key of a group: its denied sensor in :data:`DENIED_TITLES` order, then the paper's effects first."""
    order = list(DENIED_TITLES)
    denied = str(values["denied"])
    return (order.index(denied) if denied in order else len(order)), bool(_named_effects(values))


def _named_effects(values: Mapping[str, Any]) -> list[str]:
    """The effects of the denied sensors' zones that are not the paper's (:data:`PAPER_EFFECTS`), as a title
    names them: the effect alone for one sensor, ``Lidar dropout(...)`` and the like for both."""
    sensors = DENIED_SENSORS.get(str(values["denied"]), ())
    named = []
    for sensor in sensors:
        effect = str(values.get(f"{sensor}_effect", ""))
        if effect != PAPER_EFFECTS.get(sensor):
            named.append(effect if len(sensors) == 1 else f"{DENIED_NAMES[sensor]} {effect}")
    return named


def effect_words(values: Mapping[str, Any]) -> str:
    """The effects of the denied sensors' zones that are not the paper's, in words (``dropout(probability=0.5)``,
    ``Lidar dropout(...), camera jpeg(...)``); empty for the paper's effects. ``values`` holds ``denied`` and
    the ``<sensor>_effect`` columns."""
    return ", ".join(_named_effects(values))


def _base_title(values: dict[str, Any]) -> str:
    """``Lidar noise study`` for the paper's effects, ``Lidar denial study: dropout(probability=0.5)`` for others;
    with ``, <modality> policies`` before the effect when the policies are not the study's natural ones."""
    denied = str(values["denied"])
    effects = _named_effects(values)
    title = (EFFECT_TITLES if effects else DENIED_TITLES).get(denied, f"{denied} denial study")
    if values["modality"] != NATURAL_MODALITY.get(denied, denied):
        title = f"{title}, {values['modality']} policies"
    return f"{title}: {', '.join(effects)}" if effects else title


def _suffix(values: dict[str, Any], alone: bool) -> str:
    """The map part of a title, left out when the group is alone and on the main map with random zones."""
    static = values["zone_placement"] == "static"
    if alone and values["eval_map"] == MAIN_MAP and not static:
        return ""
    where = "main map" if values["eval_map"] == MAIN_MAP else f"{values['eval_map']} map"
    return f" — {where}" + (", static zone" if static else "")


def _details(key: tuple[Any, ...], clash: list[tuple[Any, ...]]) -> str:
    """The values of ``key`` that differ among the keys of the groups sharing its title (``clash``), as
    :data:`DETAILS` words them: ``static goal``, ``camera effect jpeg(quality=10)``; only what tells them apart."""
    values = dict(zip(STUDY_KEYS, key, strict=True))
    differ = [k for i, k in enumerate(STUDY_KEYS) if len({c[i] for c in clash}) > 1]
    return ", ".join(DETAILS.get(k, k + " {}").format(values[k]) for k in differ)


def regime(row: pd.Series | dict[str, Any]) -> tuple[float, ...]:
    """A policy's training regime for an evaluation: its training zone side(s) of the sensor(s) denied."""
    denied = str(row["denied"])
    if denied == "lidar":
        return (float(row["train_lidar_zone"]),)
    if denied == "camera":
        return (float(row["train_camera_zone"]),)
    if denied == "goal":
        return (float(row["train_goal_zone"]),)
    return float(row["train_lidar_zone"]), float(row["train_camera_zone"])


def regime_title(sides: tuple[float, ...]) -> str:
    """``trained clean``, ``trained on 3x3 m zones`` or, for two different sides, those that are zones named
    (``trained on 3x3 m camera zones`` when the Lidar trained clean)."""
    if all(s == 0 for s in sides):
        return "trained clean"
    if len(set(sides)) == 1:
        return f"trained on {side_label(sides[0])} m zones"
    parts = [f"{side_label(side)} m {name}" for side, name in zip(sides, ("Lidar", "camera"), strict=False) if side > 0]
    return f"trained on {' and '.join(parts)} zones"


def regime_label(row: pd.Series | dict[str, Any]) -> str:
    """The training regime of a row's policy for its evaluation, in words, for tables: :func:`regime_title` of
    its :func:`regime`, with the effect of its training zones where that is not the paper's and the curriculum
    that grew them, both read from the row's ``train_config`` (JSON) when it has one.

    ``trained clean``, ``trained on 7x7 m zones``, ``trained on 7x7 m dropout(probability=0.5) zones, grown over
    the first 50 % of steps``, ``trained on 3x3 m Lidar and 3x3 m jpeg(quality=10) camera zones``.
    """
    sides = regime(row)
    if all(s == 0 for s in sides):
        return "trained clean"
    config = _parse_config(str(row.get("train_config", "") or "")) or {}
    env = config.get("env") if isinstance(config.get("env"), dict) else None
    sensors = DENIED_SENSORS.get(str(row["denied"]), ("lidar", "camera"))
    effects = [
        _trained_effect(env, s) if env is not None and side > 0 else None
        for s, side in zip(sensors, sides, strict=True)
    ]
    if not any(effects):
        label = regime_title(sides)
    elif len(sides) == 1:
        label = f"trained on {side_label(sides[0])} m {effects[0]} zones"
    else:
        parts = [
            f"{side_label(side)} m {effect + ' ' if effect else ''}{DENIED_NAMES[sensor]}"
            for sensor, side, effect in zip(sensors, sides, effects, strict=True)
            if side > 0
        ]
        label = f"trained on {' and '.join(parts)} zones"
    return label + _curriculum(config)


def _trained_effect(env: Mapping[str, Any], sensor: str) -> str | None:
    """The effect of ``sensor``'s training zones from a training config's ``env``, None when it is the paper's:
    its ``denial_preset`` when that touches the sensor, else its ``<sensor>_effect`` (the Lidar's noise with
    ``lidar_effect_std`` when that is not the default), missing keys taking :class:`EnvConfig`'s defaults."""
    preset = env.get("denial_preset") or ""
    if preset in PRESETS and any(s == sensor for s, _, _ in PRESETS[preset].effects):
        return f"{preset} preset"
    effect = str(env.get(f"{sensor}_effect") or _ENV_DEFAULTS[f"{sensor}_effect"])
    std = env.get("lidar_effect_std", _ENV_DEFAULTS["lidar_effect_std"])
    if (
        sensor == "lidar"
        and effect in ("gaussian", "range_gaussian")
        and isinstance(std, (int, float))
        and std != _ENV_DEFAULTS["lidar_effect_std"]
    ):
        effect = f"{effect}(std={std:g})"
    return None if effect == PAPER_EFFECTS.get(sensor) else effect


def _curriculum(config: Mapping[str, Any]) -> str:
    """``, grown over the first 50 % of steps`` (or ``, grown from 30 % to 70 % of its steps`` for a delayed one)
    for a run trained with a zone curriculum, else empty."""
    grown, steps = config.get("curriculum_steps") or 0, config.get("steps") or 0
    start = config.get("curriculum_start") or 0
    if not all(isinstance(v, (int, float)) for v in (grown, steps, start)) or grown <= 0 or steps <= 0:
        return ""
    if start > 0:
        return f", grown from {100 * start / steps:.3g} % to {100 * min((start + grown) / steps, 1.0):.3g} % of steps"
    return f", grown over the first {100 * min(grown / steps, 1.0):.3g} % of steps"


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
        names = (
            "algo",
            "modality",
            "preset",
            "train_steps",
            "train_map",
            "train_goal",
            "train_lidar_zone",
            "train_camera_zone",
            "train_goal_zone",
        )
        signature = {k: _plain(policy[k]) for k in names if k in policy}
    return json.dumps(signature, sort_keys=True, default=str)


def _parse_config(text: str) -> dict[str, Any] | None:
    data = parse_json(text)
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
    zones = f"{zone_text(first['train_lidar_zone'])} / {zone_text(first['train_camera_zone'])} zones"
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

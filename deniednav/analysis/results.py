"""Every results directory under a root, read, checked and joined into one :class:`Results`.

A results directory is one ``deniednav evaluate`` output (see :mod:`deniednav.evaluation.records`): a folder
that holds ``episodes.parquet``. Hidden folders (names starting with ``.``, such as the temporary sibling an
evaluation writes before swapping it into place) are skipped.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from deniednav.evaluation.metrics import rates_per_repeat, summarize
from deniednav.evaluation.records import (
    CONDITION_KEYS,
    EPISODE_COLUMNS,
    POLICY_COLUMNS,
    SOURCE,
    STEP_COLUMNS,
    read_records,
)
from deniednav.validation import plain_scalar

EPISODES_FILE = "episodes.parquet"
STEPS_FILE = "steps.parquet"
EVALUATION_FILE = "evaluation.yaml"
TRAINING_FILE = "training_episodes.csv"
TRAINING_COLUMNS = ("step", "env", "return", "length", "outcome")
"""``training_episodes.csv``: one row per training episode; ``step`` = total environment steps when it ended."""


@dataclass(frozen=True)
class Results:
    """All evaluations found under one root, joined."""

    episodes: pd.DataFrame
    """Every episode row (EPISODE_COLUMNS plus ``source``)."""
    steps: pd.DataFrame
    """Every step row (STEP_COLUMNS plus ``source``)."""
    per_repeat: pd.DataFrame
    """:func:`~deniednav.evaluation.metrics.rates_per_repeat` of all episodes."""
    summary: pd.DataFrame
    """:func:`~deniednav.evaluation.metrics.summarize`, with each policy's columns (POLICY_COLUMNS)."""
    policies: pd.DataFrame
    """One row per policy (POLICY_COLUMNS plus ``episodes``), sorted by ``policy_id``."""
    evaluations: Mapping[str, tuple[dict[str, Any], ...]]
    """policy_id -> the ``evaluation.yaml`` of each of its results directories, in source order."""
    training_logs: Mapping[str, pd.DataFrame]
    """policy_id -> its ``training_episodes.csv`` (sorted by step), for the policies that have one."""
    sources: tuple[Path, ...]
    """The results directories, sorted; ``source`` columns index this."""


def find_result_dirs(root: Path) -> list[Path]:
    """Every directory at or under ``root`` that holds ``episodes.parquet``, sorted; hidden folders skipped."""
    root = Path(root)
    if not root.exists():
        raise FileNotFoundError(f"results root {root} does not exist")
    if not root.is_dir():
        raise NotADirectoryError(f"results root {root} is not a directory")
    found = sorted(
        p.parent
        for p in root.rglob(EPISODES_FILE)
        if p.is_file() and not any(part.startswith(".") for part in p.relative_to(root).parts)
    )
    if not found:
        raise FileNotFoundError(f"no results under {root}: no {EPISODES_FILE} at or below it (run deniednav evaluate)")
    return found


def load_results(root: Path, dirs: Sequence[Path] | None = None) -> Results:
    """Read every results directory at or under ``root`` (sorted, so the result is deterministic) and join them;
    or only ``dirs``, when given (a suite's report covers its own evaluations, not whatever else is in its store).

    Raises ``FileNotFoundError`` when ``root`` is missing or holds no results, ``ValueError`` naming the file when
    a records file, ``evaluation.yaml`` or ``training_episodes.csv`` is empty, corrupt or lacks columns, and
    ``ValueError`` naming both directories when two of them hold the same condition of the same policy or
    disagree about what a policy is.
    """
    sources = tuple(find_result_dirs(root)) if dirs is None else tuple(sorted(Path(d) for d in dirs))
    if not sources:
        raise FileNotFoundError(f"no results directories were given under {root}")
    episodes, steps = [], []
    evaluations: dict[str, list[dict[str, Any]]] = {}
    logs: dict[str, pd.DataFrame] = {}
    for index, folder in enumerate(sources):
        eps = read_records(folder / EPISODES_FILE, EPISODE_COLUMNS).assign(**{SOURCE: index})
        episodes.append(eps)
        steps.append(read_records(folder / STEPS_FILE, STEP_COLUMNS).assign(**{SOURCE: index}))
        evaluation = read_evaluation(folder / EVALUATION_FILE)
        for policy_id in sorted(eps["policy_id"].unique()):
            evaluations.setdefault(str(policy_id), []).append(evaluation)
            log = folder / TRAINING_FILE
            if log.is_file() and policy_id not in logs:
                logs[str(policy_id)] = read_training_log(log)
    all_episodes = pd.concat(episodes, ignore_index=True)
    _check_overlap(all_episodes, sources)
    policies = policy_table(all_episodes, sources)
    per_repeat = rates_per_repeat(all_episodes)
    summary = summarize(per_repeat).merge(policies.drop(columns=["episodes"]), on="policy_id")
    return Results(
        episodes=all_episodes,
        steps=pd.concat(steps, ignore_index=True),
        per_repeat=per_repeat,
        summary=summary,
        policies=policies,
        evaluations={k: tuple(v) for k, v in evaluations.items()},
        training_logs=logs,
        sources=sources,
    )


def read_evaluation(path: Path) -> dict[str, Any]:
    """``evaluation.yaml`` as a mapping; a missing or broken file is an error naming it."""
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: its results directory is incomplete; run deniednav evaluate again")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{path} is not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path} must hold a mapping, got {type(data).__name__}")
    return data


def read_training_log(path: Path) -> pd.DataFrame:
    """``training_episodes.csv`` sorted by step; a file without its columns is an error naming it.

    A file with the header only (a run that finished no episode) is an empty frame.
    """
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is not a readable training log ({exc})") from exc
    missing = [c for c in TRAINING_COLUMNS if c not in frame.columns]
    if missing:
        raise ValueError(f"{path} lacks the column(s) {missing}: it is not a deniednav training log")
    return frame.sort_values("step", kind="stable").reset_index(drop=True)


def policy_table(episodes: pd.DataFrame, sources: tuple[Path, ...]) -> pd.DataFrame:
    """One row per policy: its POLICY_COLUMNS and its episode count; conflicting descriptions are an error."""
    columns = list(POLICY_COLUMNS)
    unique = episodes[[*columns, SOURCE]].drop_duplicates(subset=columns)
    clash = unique[unique.duplicated(subset="policy_id", keep=False)]
    if not clash.empty:
        policy_id = clash["policy_id"].iloc[0]
        where = sorted({str(sources[i]) for i in clash.loc[clash["policy_id"] == policy_id, SOURCE]})
        raise ValueError(f"policy_id {policy_id!r} names different policies in {where}; give them distinct ids")
    counts = episodes.groupby("policy_id").size().rename("episodes")
    table = unique[columns].merge(counts, left_on="policy_id", right_index=True)
    return table.sort_values("policy_id").reset_index(drop=True)


def _check_overlap(episodes: pd.DataFrame, sources: tuple[Path, ...]) -> None:
    """Two directories may hold the same policy only for different conditions: else a bar would mix them."""
    keys = list(CONDITION_KEYS)
    owners = episodes[[*keys, SOURCE]].drop_duplicates()
    dup = owners[owners.duplicated(subset=keys, keep=False)]
    if dup.empty:
        return
    first = dup.iloc[0]
    same = dup[(dup[keys] == first[keys]).all(axis=1)]
    where = [str(sources[i]) for i in sorted(same[SOURCE])]
    condition = ", ".join(f"{k}={plain_scalar(first[k])!r}" for k in keys)
    raise ValueError(
        f"{' and '.join(where)} both hold the condition ({condition}); keep one of them"
        f"{_store_hint(sources[int(same[SOURCE].iloc[0])])}"
    )


def _store_hint(source: Path) -> str:
    """When ``source`` lies in a results store: how to report only the suite's current evaluations."""
    from deniednav.suites.store import IDENTITY_FILE

    store = next((p for p in Path(source).absolute().parents if (p / IDENTITY_FILE).is_file()), None)
    if store is None:
        return ""
    return (
        f". They are in the results store {store}, which keeps the directories of earlier definitions of an "
        f"evaluation: `deniednav report {store}` reports only the suite's current ones"
    )

"""Policies that differ only in their training seed, as one group: the mean and the spread across seeds.

A learning result needs several seeds: one seed that learns may be luck. The report draws, beside each policy's own
bars, one bar per seed group at the mean over its seeds, with the standard deviation across seeds as its error bar,
and a table of every seed's success at every zone, so that how many seeds learned is read at a glance.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator

import numpy as np
import pandas as pd

from deniednav.analysis.page import Table
from deniednav.analysis.studies import regime, series_labels, train_signature
from deniednav.analysis.style import side_label
from deniednav.io import parse_json

SEED_SUFFIX = re.compile(r"-s\d+(?=-cur|-o|$)")
"""The ``-s<seed>`` part of a suite's policy id (seeds other than 0), before any ``-cur...`` and ``-o...``."""
MEAN_SUFFIX = " (mean of {n} seeds)"
"""The policy id of a seed group's mean rows (:func:`with_seed_means`)."""
MEAN_LABEL = "{label}, mean of {n} seeds ± sd"
"""The label of a seed group's hatched bars: their error bar is the standard deviation across the seeds."""
RATES = ("success", "collision", "timeout", "return", "steps", "spl")


def seed_groups(policies: pd.DataFrame) -> dict[str, list[str]]:
    """``{group name: [policy ids, by seed]}`` for every set of two or more policies that differ only in their seed
    (same training config otherwise, learning rate included). The name is the lowest seed's policy id without its
    ``-s<seed>`` suffix."""
    if policies.empty:
        return {}
    known = policies[policies["train_seed"] >= 0]
    ids = set(policies["policy_id"].astype(str))
    groups: dict[str, list[str]] = {}
    for _, rows in known.assign(_key=known.apply(_without_seed, axis=1)).groupby("_key", sort=True):
        if rows["train_seed"].nunique() < 2 or len(rows) != rows["train_seed"].nunique():
            continue
        rows = rows.sort_values("train_seed")
        members = [str(p) for p in rows["policy_id"]]
        name = SEED_SUFFIX.sub("", members[0], count=1)
        if (name in ids and name not in members) or name in groups:  # the name is another policy's: keep its own
            name = members[0]
        groups[name] = members
    return groups


def _without_seed(policy: pd.Series) -> str:
    """What a policy's training was, but for its seed: the whole training config less ``seed`` and ``out`` when
    the records carry it (curricula and every hyper-parameter included), else the policy columns."""
    config = parse_json(str(policy.get("train_config", "") or ""))
    if isinstance(config, dict):
        return json.dumps({k: v for k, v in config.items() if k not in ("seed", "out")}, sort_keys=True, default=str)
    return f"{train_signature(policy)}|{policy.get('learning_rate')}"


def with_seed_means(summary: pd.DataFrame, groups: dict[str, list[str]]) -> pd.DataFrame:
    """A study group's summary (one row per policy and evaluation zone) with one more row per seed group and zone:
    each rate's ``_mean`` over the group's seeds and, as its ``_se`` and ``_std``, their standard deviation across
    seeds (ddof 1), so that the bars draw the spread across seeds; ``seed_mean`` marks these rows (the bars hatch
    them). Zones not evaluated for every seed get no row."""
    extra = []
    for name, members, _, cond in _complete_zones(summary, groups):
        row = cond.iloc[0].copy()
        for rate in RATES:
            if f"{rate}_mean" in cond:
                row[f"{rate}_mean"] = float(cond[f"{rate}_mean"].mean())
                row[f"{rate}_se"] = row[f"{rate}_std"] = float(cond[f"{rate}_mean"].std(ddof=1))
        row["policy_id"] = name + MEAN_SUFFIX.format(n=len(members))
        row["train_seed"] = -1
        row["seed_mean"] = True
        extra.append(row)
    if not extra:
        return summary
    return pd.concat([summary.assign(seed_mean=False), pd.DataFrame(extra)], ignore_index=True)


def _complete_zones(
    summary: pd.DataFrame, groups: dict[str, list[str]]
) -> Iterator[tuple[str, list[str], float, pd.DataFrame]]:
    """``(group name, members, eval zone, rows)`` for every zone at which every seed of a group has one row."""
    for name, members in seeded_only(groups).items():
        rows = summary[summary["policy_id"].isin(members)]
        for zone, cond in rows.groupby("eval_zone", sort=True):
            if cond["policy_id"].nunique() == len(members) == len(cond):
                yield name, members, float(zone), cond


def seeded_only(groups: dict[str, list[str]]) -> dict[str, list[str]]:
    """The groups of two or more seeds: a policy trained on one seed is never given a spread across seeds."""
    return {name: members for name, members in groups.items() if len(members) >= 2}


def seed_labels(summary: pd.DataFrame, groups: dict[str, list[str]]) -> dict[str, str]:
    """Bar labels for a summary from :func:`with_seed_means`, in the order the bars stand: a seed group's policies
    as ``<label>, seed <k>`` followed by ``<label>, mean of <n> seeds ± sd`` (:data:`MEAN_LABEL`), where
    ``<label>`` is the algorithm unless a panel holds two groups or policies of it (then the group's name), as
    :func:`success_bars` labels policies; other policies by that label alone. Groups of one policy are none."""
    groups = seeded_only(groups)
    member = {p: name for name, members in groups.items() for p in members}
    means = {name + MEAN_SUFFIX.format(n=len(members)): name for name, members in groups.items()}
    policies = summary.drop_duplicates("policy_id")
    collapsed = policies.assign(policy_id=[member.get(p, means.get(p, p)) for p in policies["policy_id"].astype(str)])
    base: dict[str, str] = {}
    for _, rows in collapsed.drop_duplicates("policy_id").groupby(collapsed.apply(regime, axis=1)):
        for p, label in series_labels(rows).items():
            base[p] = label if base.get(p, label) == label else p
    seeds = dict(zip(policies["policy_id"].astype(str), policies["train_seed"], strict=True))
    labels: dict[str, str] = {}
    for p in sorted(base, key=lambda q: (base[q], q)):
        if p in groups:
            for m in groups[p]:
                if m in seeds:
                    labels[m] = f"{base[p]}, seed {int(seeds[m])}"
            mean = p + MEAN_SUFFIX.format(n=len(groups[p]))
            if mean in seeds:
                labels[mean] = MEAN_LABEL.format(label=base[p], n=len(groups[p]))
        else:
            labels[p] = base[p]
    return labels


def seed_table(summary: pd.DataFrame, groups: dict[str, list[str]]) -> Table | None:
    """One row per seed group and evaluation zone: the success of every seed, their mean and standard deviation
    across seeds [%]; ``None`` when the summary holds no group."""
    header = ("seed group", "eval zone [m]", "success per seed [%]", "mean ± sd across seeds [%]")
    out = []
    for name, members, zone, cond in _complete_zones(summary, groups):
        ordered = cond.set_index("policy_id").loc[members, "success_mean"].to_numpy(dtype=float)
        seeds = ", ".join(f"{100 * v:.1f}" for v in ordered)
        spread = f"{100 * np.mean(ordered):.1f} ± {100 * np.std(ordered, ddof=1):.1f}"
        out.append((f"{name} ({len(members)} seeds)", side_label(float(zone)), seeds, spread))
    return Table(header, tuple(out)) if out else None

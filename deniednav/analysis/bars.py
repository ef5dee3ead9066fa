"""Success rate vs evaluation zone size: grouped bars with standard-error bars, one panel per training regime."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence

import pandas as pd
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.ticker import FixedLocator, PercentFormatter

from deniednav.analysis.studies import regime, regime_title, series_labels
from deniednav.analysis.style import (
    LEGEND_WRAP,
    new_figure,
    policy_colors,
    policy_style,
    side_label,
    styled,
    wrap_label,
)

BAR_COLUMNS = ("policy_id", "algo", "denied", "eval_zone", "train_lidar_zone", "train_camera_zone")
"""The summary columns the bars need besides ``<metric>_mean`` and ``<metric>_se`` (and ``train_goal_zone`` for
goal-denied rows)."""

GROUP_WIDTH = 0.8
"""Width of one zone's group of bars, in units of the distance between groups."""

ZERO_STUB = 0.012
"""Height (in rate units, 1.2 %) of the stub drawn where a bar is (nearly) 0, so that an untrained policy shows."""

AXES_WIDTH = 2.6
"""About the width of one panel's axes [in], for sizing the value labels."""

UPRIGHT_BELOW = 0.3
"""Bars narrower than this [in] carry their value labels upright."""

TOP = 1.14
"""The rate axis' upper limit: room above 100 % for the value labels."""


@styled
def success_bars(
    summary: pd.DataFrame,
    metric: str = "success",
    title: str | None = None,
    labels: dict[str, str] | None = None,
    colors: Mapping[str, str] | None = None,
) -> Figure:
    """Grouped bars of ``<metric>_mean`` with ``<metric>_se`` error bars, from :attr:`Results.summary` rows.

    One panel per training regime (the training zone of the sensor the evaluation denies), sorted; in each,
    one group per evaluation zone (all zones of ``summary`` on every panel, so panels line up) and one bar
    per policy present (label: its algo, or its policy_id when the algo is shared in the panel). So there is
    one bar (one ``Rectangle`` in ``ax.containers``) per summary row. Each policy must appear at most once
    per zone: pass one study group (see :func:`~deniednav.analysis.studies.study_groups`). ``labels`` (policy_id
    -> label, in the order the bars stand) replaces those labels; rows whose ``seed_mean`` is true (a mean over
    seeds, :func:`~deniednav.analysis.seeds.with_seed_means`) are hatched.

    ``colors`` (policy_id -> colour, :func:`~deniednav.analysis.style.policy_colors` of the whole page) gives each
    policy its colour; by default the figure's own policies are coloured that way. A label shared by two policies
    of different colours is replaced by their policy ids. Each bar carries its value (``62 %``, gid
    ``bar-value``); a bar below :data:`ZERO_STUB` gets a stub of that height (a ``Rectangle`` of gid
    ``zero-bar``, outside ``ax.containers``) so that 0 % reads as a bar. The legend stands below the panels,
    labels wrapped (:func:`~deniednav.analysis.style.wrap_label`).
    """
    mean, se = f"{metric}_mean", f"{metric}_se"
    goal = "denied" in summary.columns and bool((summary["denied"] == "goal").any())
    _check(summary, [*BAR_COLUMNS, *(["train_goal_zone"] if goal else []), mean, se])
    zones = sorted(summary["eval_zone"].unique())
    regimes = summary.apply(regime, axis=1)
    panels = sorted(regimes.unique())
    width_in = max(0.6 + 3.0 * len(panels), 5.0)
    fig = new_figure(width_in, 3.6)
    axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
    ordered = labels is not None
    labels = _distinct(_series(summary, regimes) if labels is None else dict(labels))
    colors = policy_colors(list(summary["policy_id"].astype(str))) if colors is None else colors
    most = int(summary.groupby(regimes)["policy_id"].nunique().max())
    width = GROUP_WIDTH / most  # one bar width on every panel
    upright = AXES_WIDTH * width / len(zones) < UPRIGHT_BELOW  # narrow bars: value labels turned upright
    for ax, panel in zip(axes, panels, strict=True):
        _panel(
            ax, summary[regimes == panel], zones, width, (mean, se), labels, colors, ordered=ordered, upright=upright
        )
        ax.set_title(regime_title(panel))
        ax.set_xlabel("evaluation zone size [m]")
    axes[0].set_ylabel(f"{metric} rate")
    axes[0].set_ylim(0.0, TOP)
    axes[0].yaxis.set_major_locator(FixedLocator([0.0, 0.25, 0.5, 0.75, 1.0]))
    axes[0].yaxis.set_major_formatter(PercentFormatter(1.0))
    handles, names = _legend(axes)
    legend_columns(fig, handles, names, width_in)
    if title:
        fig.suptitle(title)
    return fig


def legend_columns(fig: Figure, handles: Sequence[Artist], names: Sequence[str], width_in: float) -> None:
    """The figure's legend below its panels (``outside lower center``), labels wrapped, as many columns as fit
    the figure's width at about 0.07 in per character."""
    wrapped = [wrap_label(n) for n in names]
    longest = max((len(line) for n in wrapped for line in n.split("\n")), default=1)
    per_column = 0.5 + 0.068 * min(longest, LEGEND_WRAP)
    ncols = max(1, min(len(names), math.floor(width_in / per_column)))
    fig.legend(handles, wrapped, loc="outside lower center", ncols=ncols, fontsize=8)


def _distinct(labels: dict[str, str]) -> dict[str, str]:
    """``labels`` with every label that names several policies replaced by their policy ids (the legend has one
    entry, and one colour, per policy)."""
    counts = Counter(labels.values())
    return {p: (p if counts[label] > 1 else label) for p, label in labels.items()}


def _series(summary: pd.DataFrame, regimes: pd.Series) -> dict[str, str]:
    """policy_id -> label, the same on every panel: the algo, unless some panel holds two policies of that algo;
    then the policy_id (:func:`_distinct` then names by id an algo that two panels' policies share)."""
    shared = set()
    for _, rows in summary.drop_duplicates("policy_id").groupby(regimes):
        labels = series_labels(rows)
        shared |= {str(a) for p, a in zip(rows["policy_id"], rows["algo"], strict=True) if labels[str(p)] != a}
    return {
        str(p): str(p) if (a in shared or not a) else str(a)
        for p, a in zip(summary["policy_id"], summary["algo"], strict=True)
    }


def _panel(
    ax: Axes,
    rows: pd.DataFrame,
    zones: list[float],
    width: float,
    columns: tuple[str, str],
    labels: dict[str, str],
    colors: Mapping[str, str],
    ordered: bool = False,
    upright: bool = False,
) -> None:
    """One bar call per series, centred on each zone (in ``labels``' order if ``ordered``, else sorted by label),
    coloured by policy (``colors``), each bar with its value label and, near 0, a stub."""
    mean, se = columns
    present = set(rows["policy_id"].astype(str))
    series = [(p, lab) for p, lab in labels.items() if p in present]
    series += [(p, p) for p in sorted(present - set(labels))]  # never drop a policy the labels missed
    if not ordered:
        series.sort(key=lambda item: (item[1], item[0]))
    for i, (policy_id, label) in enumerate(series):
        own = rows[rows["policy_id"] == policy_id].sort_values("eval_zone")
        x = [zones.index(z) + (i + 0.5 - len(series) / 2) * width for z in own["eval_zone"]]
        style = policy_style(policy_id, colors, i)
        mean_of_seeds = "seed_mean" in own and bool(own["seed_mean"].fillna(False).astype(bool).all())
        hatch = "///" if mean_of_seeds else style["hatch"]
        heights, errors = own[mean].to_numpy(dtype=float), own[se].fillna(0.0).to_numpy(dtype=float)
        ax.bar(
            x,
            heights,
            width * 0.92,
            yerr=errors,
            label=label,
            color=style["color"],
            hatch=hatch,
            edgecolor="white" if hatch else None,
            capsize=2.5,
            error_kw={"elinewidth": 0.9, "ecolor": "#333333"},
        )
        for xi, h, e in zip(x, heights, errors, strict=True):
            if h < ZERO_STUB:
                stub = Rectangle((xi - width * 0.46, 0.0), width * 0.92, ZERO_STUB, color=style["color"], hatch=hatch)
                stub.set_edgecolor("white" if hatch else style["color"])
                stub.set_gid("zero-bar")
                ax.add_patch(stub)
            top = max(h + e, ZERO_STUB) + 0.015
            ax.text(
                xi,
                top,
                f"{100 * h:.0f} %",
                ha="center",
                va="bottom",
                fontsize=6 if upright else 7,
                rotation=90 if upright else 0,
                gid="bar-value",
                color="#222222",
            )
    ax.set_xticks(range(len(zones)), [side_label(z) for z in zones])
    ax.grid(False, axis="x")


def _legend(axes: Sequence[Axes]) -> tuple[list[Artist], list[str]]:
    """Each label once, in order of first appearance over the panels."""
    seen: dict[str, Artist] = {}
    for ax in axes:
        handles, labels = ax.get_legend_handles_labels()
        for h, label in zip(handles, labels, strict=True):
            seen.setdefault(label, h)
    return list(seen.values()), list(seen)


def _check(summary: pd.DataFrame, columns: list[str]) -> None:
    missing = [c for c in columns if c not in summary.columns]
    if missing:
        raise ValueError(f"the summary lacks the column(s) {missing}; use Results.summary from load_results")
    if summary.empty:
        raise ValueError("the summary has no rows: nothing to plot")
    dup = summary[summary.duplicated(subset=["policy_id", "eval_zone"], keep=False)]
    if not dup.empty:
        first = dup.iloc[0]
        raise ValueError(
            f"policy {first['policy_id']!r} has several conditions at eval zone {first['eval_zone']}: "
            "pass one study group (studies.study_groups) to success_bars"
        )

"""Success rate vs evaluation zone size: grouped bars with standard-error bars, one panel per training regime."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import PercentFormatter

from deniednav.analysis.studies import regime, regime_title, series_labels
from deniednav.analysis.style import new_figure, series_style, side_label, styled

BAR_COLUMNS = ("policy_id", "algo", "denied", "eval_zone", "train_lidar_zone", "train_camera_zone")
"""The summary columns the bars need besides ``<metric>_mean`` and ``<metric>_se`` (and ``train_goal_zone`` for
goal-denied rows)."""

GROUP_WIDTH = 0.8
"""Width of one zone's group of bars, in units of the distance between groups."""


@styled
def success_bars(
    summary: pd.DataFrame, metric: str = "success", title: str | None = None, labels: dict[str, str] | None = None
) -> Figure:
    """Grouped bars of ``<metric>_mean`` with ``<metric>_se`` error bars, from :attr:`Results.summary` rows.

    One panel per training regime (the training zone of the sensor the evaluation denies), sorted; in each,
    one group per evaluation zone (all zones of ``summary`` on every panel, so panels line up) and one bar
    per policy present (label: its algo, or its policy_id when the algo is shared in the panel). So there is
    one bar (one ``Rectangle`` in ``ax.containers``) per summary row. Each policy must appear at most once
    per zone: pass one study group (see :func:`~deniednav.analysis.studies.study_groups`). ``labels`` (policy_id
    -> label, in the order the bars stand) replaces those labels; rows whose ``seed_mean`` is true (a mean over
    seeds, :func:`~deniednav.analysis.seeds.with_seed_means`) are hatched.
    """
    mean, se = f"{metric}_mean", f"{metric}_se"
    goal = "denied" in summary.columns and bool((summary["denied"] == "goal").any())
    _check(summary, [*BAR_COLUMNS, *(["train_goal_zone"] if goal else []), mean, se])
    zones = sorted(summary["eval_zone"].unique())
    regimes = summary.apply(regime, axis=1)
    panels = sorted(regimes.unique())
    fig = new_figure(0.6 + 3.0 * len(panels), 3.4)
    axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
    colours: dict[str, int] = {}
    ordered = labels is not None
    labels = _series(summary, regimes) if labels is None else labels
    width = GROUP_WIDTH / int(summary.groupby(regimes)["policy_id"].nunique().max())  # one bar width on every panel
    for ax, panel in zip(axes, panels, strict=True):
        _panel(ax, summary[regimes == panel], zones, width, (mean, se), labels, colours, ordered=ordered)
        ax.set_title(regime_title(panel))
        ax.set_xlabel("evaluation zone size [m]")
    axes[0].set_ylabel(f"{metric} rate")
    axes[0].set_ylim(0.0, 1.05)
    axes[0].yaxis.set_major_formatter(PercentFormatter(1.0))
    handles, names = _legend(axes)
    fig.legend(handles, names, loc="outside lower center", ncols=min(len(names), 5))
    if title:
        fig.suptitle(title)
    return fig


def _series(summary: pd.DataFrame, regimes: pd.Series) -> dict[str, str]:
    """policy_id -> label, the same on every panel (so a colour means one thing in the whole figure): the algo,
    unless some panel holds two policies of that algo; then the policy_id."""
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
    colours: dict[str, int],
    ordered: bool = False,
) -> None:
    """One bar call per series, centred on each zone (in ``labels``' order if ``ordered``, else sorted by label);
    ``colours`` (label -> palette index) spans the panels."""
    mean, se = columns
    present = set(rows["policy_id"].astype(str))
    series = [(p, lab) for p, lab in labels.items() if p in present]
    series += [(p, p) for p in sorted(present - set(labels))]  # never drop a policy the labels missed
    if not ordered:
        series.sort(key=lambda item: (item[1], item[0]))
    for i, (policy_id, label) in enumerate(series):
        own = rows[rows["policy_id"] == policy_id].sort_values("eval_zone")
        x = [zones.index(z) + (i + 0.5 - len(series) / 2) * width for z in own["eval_zone"]]
        style = series_style(colours.setdefault(label, len(colours)))
        mean_of_seeds = "seed_mean" in own and bool(own["seed_mean"].fillna(False).astype(bool).all())
        ax.bar(
            x,
            own[mean].to_numpy(),
            width * 0.92,
            yerr=own[se].to_numpy(),
            label=label,
            color=style["color"],
            hatch="///" if mean_of_seeds else None,
            edgecolor="white" if mean_of_seeds else None,
            capsize=2.5,
            error_kw={"elinewidth": 0.9, "ecolor": "#333333"},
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

"""Training curves (episode return vs training steps, rolling mean) and the learning-rate study's figure."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import cast

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter, PercentFormatter

from deniednav.analysis.studies import clean_success, lr_title
from deniednav.analysis.style import LEGEND_WRAP, new_figure, policy_style, series_style, styled, wrap_label

MAX_POINTS = 2000
"""A curve is thinned to about this many points: 20k episodes drawn one by one only make the SVG heavy."""

Logs = Mapping[str, pd.DataFrame]
"""Run label -> its training log (``training_episodes.csv``: step, env, return, length, outcome)."""


def rolling_return(log: pd.DataFrame, window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(step, mean, std)`` of the episode return over the last ``window`` episodes, thinned to ~MAX_POINTS.

    The first episodes average over what there is so far (``min_periods=1``); ``std`` is 0 there.
    """
    if window < 1:
        raise ValueError(f"window must be >= 1 episodes, got {window}")
    log = log.sort_values("step", kind="stable")
    rolling = log["return"].astype(float).rolling(window, min_periods=1)
    mean, std = rolling.mean().to_numpy(), rolling.std(ddof=0).fillna(0.0).to_numpy()
    stride = max(1, math.ceil(len(log) / MAX_POINTS))
    keep = np.unique(np.r_[np.arange(0, len(log), stride), len(log) - 1]) if len(log) else np.arange(0)
    return log["step"].to_numpy()[keep], mean[keep], std[keep]


def draw_runs(
    ax: Axes,
    runs: Logs,
    window: int,
    styles: Mapping[str, Mapping[str, str | None]] | None = None,
    colors: Mapping[str, str] | None = None,
) -> int:
    """One rolling-mean line per run with rows (gid ``curve``), over a faint +- one std band; returns the count.

    Runs with an empty log are left out. ``styles`` (label -> colour / linestyle) overrides the palette order;
    else ``colors`` (label -> colour, the page's :func:`~deniednav.analysis.style.policy_colors`) does. Legend
    labels are wrapped (:func:`~deniednav.analysis.style.wrap_label`).
    """
    drawn = 0
    for i, (label, log) in enumerate(runs.items()):
        if log.empty:
            continue
        style = dict(styles[label]) if styles and label in styles else policy_style(label, colors, i)
        step, mean, std = rolling_return(log, window)
        ax.fill_between(step, mean - std, mean + std, color=style["color"], alpha=0.12, lw=0)
        ax.plot(
            step,
            mean,
            label=wrap_label(label),
            lw=1.3,
            gid="curve",
            color=style["color"],
            linestyle=style["linestyle"],
        )
        drawn += 1
    ax.set_xlabel("training steps")
    ax.set_ylabel(f"episode return (mean of {window})")
    ax.xaxis.set_major_formatter(EngFormatter(sep=""))
    return drawn


@styled
def training_curves(
    logs: Logs | Mapping[str, Logs],
    window: int = 100,
    title: str | None = None,
    columns: int = 3,
    colors: Mapping[str, str] | None = None,
) -> Figure:
    """Episode return vs training steps: ``{label: log}`` in one panel, or ``{panel title: {label: log}}``.

    Panels are laid out ``columns`` to a row in the mapping's order; each has one line per run that has rows,
    coloured by ``colors`` (label -> colour; the report's labels are policy ids) or the figure's own order, and
    its legend below it, long labels wrapped.
    """
    panels = _as_panels(logs)
    if not panels:
        raise ValueError("no training logs to plot")
    cols = min(columns, len(panels))
    rows = math.ceil(len(panels) / cols)
    longest = max((len(str(label)) for runs in panels.values() for label in runs), default=0)
    ncols = 1 if longest > LONG_LABEL else 2  # long run names (a suite's policy ids) one per line
    lines = max(sum(wrap_label(str(label)).count("\n") + 1 for label in runs) / ncols for runs in panels.values())
    width = max(4.0, 0.5 + 0.075 * min(longest, LEGEND_WRAP) * ncols)  # [in]: room for the legend under a panel
    fig = new_figure(0.4 + width * cols, 0.4 + (3.2 + 0.14 * math.ceil(lines)) * rows)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, (panel, runs) in zip(axes, panels.items(), strict=False):
        draw_runs(ax, runs, window, colors=colors)
        ax.set_title(panel)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncols=ncols)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    return fig


LONG_LABEL = 28
"""Legend labels longer than this many characters go one to a line."""


def _as_panels(logs: Logs | Mapping[str, Logs]) -> dict[str, Logs]:
    if all(isinstance(v, pd.DataFrame) for v in logs.values()):
        return {"": cast(Logs, logs)} if logs else {}
    if any(isinstance(v, pd.DataFrame) for v in logs.values()):
        raise TypeError("logs must map labels to frames or panel titles to {label: frame}, not a mix of both")
    return {str(k): cast(Logs, v) for k, v in logs.items()}


def _grid_figure(rows: int, cols: int) -> Figure:
    return new_figure(0.4 + 4.0 * cols, 0.4 + 3.2 * rows)


def rate_label(rate: float) -> str:
    """``lr 3e-04`` style, short and sortable by eye."""
    return f"lr {rate:.0e}"


@styled
def lr_curves(
    studies: Sequence[pd.DataFrame],
    logs: Logs,
    summary: pd.DataFrame | None = None,
    window: int = 100,
    colors: Mapping[str, str] | None = None,
) -> Figure:
    """The learning-rate study: one column per study (policies that differ only in learning rate).

    Top row: their training curves coloured by learning rate (the same rate, the same colour everywhere).
    Bottom row, when ``summary`` has clean (eval zone 0) rows for them: success vs learning rate, log x axis,
    with standard-error bars. ``studies`` are policy-table rows, as :func:`~deniednav.analysis.studies.lr_studies`
    gives them; ``logs`` is keyed by policy_id. With ``colors`` (policy_id -> colour, the page's
    :func:`~deniednav.analysis.style.policy_colors`) each curve takes its policy's colour instead (the legend
    names the rate), so that a policy looks the same in every figure of the report.
    """
    if not studies:
        raise ValueError("no learning-rate study to plot")
    rates = sorted({float(r) for s in studies for r in s["learning_rate"]})
    styles = {r: series_style(i) for i, r in enumerate(rates)}
    successes = [clean_success(summary, s) if summary is not None else pd.DataFrame() for s in studies]
    rows = 2 if any(not s.empty for s in successes) else 1
    fig = _grid_figure(rows, len(studies))
    axes = fig.subplots(rows, len(studies), squeeze=False)
    for j, study in enumerate(studies):
        runs: dict[str, pd.DataFrame] = {}
        run_styles: dict[str, Mapping[str, str | None]] = {}
        for policy_id, rate in zip(study["policy_id"], study["learning_rate"], strict=True):
            shared = (study["learning_rate"] == rate).sum() > 1  # several seeds at one rate: name each run
            label = f"{rate_label(rate)} {policy_id}" if shared else rate_label(rate)
            runs[label] = logs.get(str(policy_id), pd.DataFrame())
            own = policy_style(str(policy_id), colors, 0) if colors and str(policy_id) in colors else None
            run_styles[label] = own if own is not None else styles[float(rate)]
        draw_runs(axes[0, j], runs, window, run_styles)
        axes[0, j].set_title(lr_title(study, list(studies)))
        axes[0, j].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncols=2)
        if rows == 2:
            _success_vs_rate(axes[1, j], successes[j])
    return fig


def _success_vs_rate(ax: Axes, success: pd.DataFrame) -> None:
    """Success at eval zone 0 against learning rate, log x axis; an empty frame leaves a note."""
    if success.empty:
        ax.text(0.5, 0.5, "not evaluated", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return
    x, y, se = (success[c].to_numpy(dtype=float) for c in ("learning_rate", "success_mean", "success_se"))
    ax.errorbar(x, y, yerr=se, marker="o", ms=5, capsize=3, color="#000000", lw=1.0, gid="lr-success")
    ax.set_xscale("log")
    ax.set_xlabel("learning rate")
    ax.set_ylabel("success rate, clean evaluation")
    ax.set_ylim(0.0, 1.05)
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))

"""Robustness under denial in the report: the measures (:mod:`deniednav.evaluation.robustness`) as a table and
as relative success against zone size."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import PercentFormatter

from deniednav.analysis.page import Table
from deniednav.analysis.studies import regime_label, series_labels
from deniednav.analysis.style import new_figure, policy_style, side_label, styled, wrap_label


def _mean_se(row: pd.Series, name: str, scale: float = 1.0, digits: int = 2) -> str:
    """``mean ± se`` of a row, times ``scale``; ``–`` when undefined."""
    mean, se = float(row[f"{name}_mean"]), float(row[f"{name}_se"])
    return "–" if np.isnan(mean) else f"{scale * mean:.{digits}f} ± {scale * se:.{digits}f}"


def _value(value: object, scale: float = 1.0, digits: int = 2) -> str:
    number = float(value)  # type: ignore[arg-type]
    return "–" if np.isnan(number) else f"{scale * number:.{digits}f}"


ROBUSTNESS_HEADER = (
    "policy",
    "algo",
    "training regime",
    "eval zone [m]",
    "success [%]",
    "clean success [%]",
    "relative success [% of clean]",
    "clean successes kept [%]",
    "success AUC",
    "crash in zone [%]",
    "crash outside [%]",
    "failures: crash / timeout [%]",
    "blind distance [m]",
    "steps to recover",
    "exits recovered",
    "episodes",
)
"""The columns of :func:`format_robustness`."""


def format_robustness(frame: pd.DataFrame) -> Table:
    """:func:`robustness_table` rows as report cells: rates and relative success in percent, each mean ± standard
    error across repeats; blind driving pooled over episodes; ``–`` where a measure is undefined."""
    rows = []
    for _, r in frame.iterrows():
        risky, safe = _value(r["risky_mean"], 100, 0), _value(r["safe_mean"], 100, 0)
        rows.append((*_cells(r, risky, safe), _exits(r), f"{int(r['episodes'])} ({int(r['repeats'])} repeats)"))
    return Table(ROBUSTNESS_HEADER, tuple(rows))


def _exits(r: pd.Series) -> str:
    """``5 of 7 (71 %)``: the zone exits that recovered, of all; ``no exits`` or ``–`` (unknown)."""
    if pd.isna(r["exits"]):
        return "–"
    exits = int(r["exits"])
    if exits == 0:
        return "no exits"
    share = float(r["recovered_share"])
    recovered = 0 if np.isnan(share) else round(share * exits)
    return f"{recovered} of {exits} ({100 * recovered / exits:.0f} %)"


def _cells(r: pd.Series, risky: str, safe: str) -> tuple[str, ...]:
    """The cells of a row up to steps to recover."""
    return (
        str(r["policy_id"]),
        str(r["algo"]) or "?",
        regime_label(r),
        side_label(r["eval_zone"]),
        _mean_se(r, "success_denied", 100, 1),
        _mean_se(r, "success_clean", 100, 1),
        _mean_se(r, "relative_success", 100, 1),
        _mean_se(r, "kept", 100, 1),
        _mean_se(r, "auc", 1, 3),
        _mean_se(r, "crash_in_zone", 100, 1),
        _mean_se(r, "crash_outside", 100, 1),
        "–" if risky == "–" else f"{risky} / {safe}",
        _value(r["blind_distance"]),
        _value(r["recovery_steps"], digits=1),
    )


@styled
def relative_success_curves(
    frame: pd.DataFrame, title: str | None = None, colors: Mapping[str, str] | None = None
) -> Figure:
    """Relative success (mean ± standard error across repeats) against the evaluation zone side, one line (gid
    ``relative-success``) per policy of ``frame`` (:func:`robustness_table` rows of one study group); a dashed
    line at 1 marks "as good as clean". ``colors`` (policy_id -> colour, the page's
    :func:`~deniednav.analysis.style.policy_colors`) colours each policy; by default the figure's own order does.
    The legend stands below the axes, labels wrapped."""
    if frame.empty:
        raise ValueError("no robustness rows to plot")
    defined = frame.groupby("policy_id")["relative_success_mean"].transform(lambda v: v.notna().any())
    shown = frame[defined]  # a policy with no clean success has no relative success to draw
    labels = series_labels(frame.drop_duplicates("policy_id"))
    fig = new_figure(7.0, 3.4)
    ax = fig.subplots()
    if shown.empty:
        ax.text(
            0.5,
            0.5,
            "no policy succeeds clean: relative success is undefined",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
    for i, (policy_id, rows) in enumerate(shown.sort_values("eval_zone").groupby("policy_id", sort=True)):
        style = policy_style(str(policy_id), colors, i)
        x, y, se = (rows[c].to_numpy(float) for c in ("eval_zone", "relative_success_mean", "relative_success_se"))
        ax.errorbar(
            x,
            y,
            yerr=se,
            ms=4,
            capsize=3,
            lw=1.3,
            label=wrap_label(labels[str(policy_id)]),
            gid="relative-success",
            color=style["color"],
            linestyle=style["linestyle"],
            marker=style["marker"],
        )
    ax.axhline(1.0, color="#8C8C8C", lw=0.9, linestyle="--")
    zones = sorted(frame["eval_zone"].unique())
    ax.set_xticks(zones, [side_label(z) for z in zones])
    top = np.nanmax((frame["relative_success_mean"] + frame["relative_success_se"]).to_numpy(float), initial=1.0)
    ax.set_ylim(0.0, max(1.05, top + 0.05))
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    ax.set_xlabel("evaluation zone size [m]")
    ax.set_ylabel("success relative to clean")
    if not shown.empty:
        fig.legend(loc="outside lower center", ncols=2, fontsize=8)
    if title:
        ax.set_title(title)
    return fig

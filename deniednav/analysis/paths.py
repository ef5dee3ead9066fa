"""Path plots: the map, the zones and goals of a set of evaluation episodes, and every path with its ending."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure

from deniednav.analysis.style import OUTCOME_COLOURS, OUTCOME_NAMES, new_figure, styled, zone_text
from deniednav.envs.render import (
    CAMERA_ZONE_COLOUR,
    GOAL_COLOUR,
    GOAL_ZONE_COLOUR,
    LIDAR_ZONE_COLOUR,
    draw_map,
    draw_zone,
)
from deniednav.evaluation.records import SOURCE, steps_of
from deniednav.sim.maps import MapError, load_map

PATH_COLOUR = "#3a3a3a"
"""Paths of a policy without a page colour."""
START_STYLE: dict[str, Any] = {"marker": "o", "ms": 4.5, "mfc": "white", "mec": "black", "mew": 0.8}
"""Spawns: small hollow circles, apart from the filled outcome dots and the goal stars."""
OUTCOME_MARKERS = {"SUCCESS": "o", "COLLISION": "o", "TIMEOUT": "X"}
ZONES = (
    ("lidar", LIDAR_ZONE_COLOUR, "Lidar zone"),
    ("camera", CAMERA_ZONE_COLOUR, "camera zone"),
    ("goal", GOAL_ZONE_COLOUR, "goal zone"),
)
PANEL_COLUMNS = 2
"""Path panels per row: wide enough to read a path, square enough for a page."""
CONDITION = ("eval_map", "zone_placement", "denied", "eval_goal", "lidar_effect", "camera_effect", "goal_effect")
"""Condition columns besides ``eval_zone`` that a path plot must hold fixed."""


def select_episodes(
    episodes: pd.DataFrame,
    policy_id: str,
    eval_zone: float,
    repeat: int = 0,
    condition: Mapping[str, Any] | None = None,
) -> pd.DataFrame:
    """The episodes of one policy, zone and repeat; ``condition`` (column -> value) narrows them further.

    Raises ``ValueError`` when nothing matches or when several conditions (two maps, say) remain.
    """
    mask = (episodes["policy_id"] == policy_id) & (episodes["eval_zone"] == eval_zone) & (episodes["repeat"] == repeat)
    for column, value in (condition or {}).items():
        mask &= episodes[column] == value
    chosen = episodes[mask]
    if chosen.empty:
        where = f" with {dict(condition)}" if condition else ""
        raise ValueError(f"no episodes of policy {policy_id!r} at eval zone {eval_zone}, repeat {repeat}{where}")
    fixed = [c for c in (*CONDITION, SOURCE) if c in chosen.columns]
    variants = chosen[fixed].drop_duplicates()
    if len(variants) > 1:
        raise ValueError(
            f"policy {policy_id!r} at eval zone {eval_zone} has {len(variants)} conditions "
            f"({variants.to_dict('records')}); pick one with condition=..."
        )
    return chosen.sort_values("episode")


@styled
def path_plot(
    episodes: pd.DataFrame,
    steps: pd.DataFrame,
    policy_id: str,
    eval_zone: float,
    repeat: int = 0,
    condition: Mapping[str, Any] | None = None,
    title: str | None = None,
    colors: Mapping[str, str] | None = None,
) -> Figure:
    """One panel: the paths of one policy's episodes at one evaluation zone and repeat (see :func:`draw_paths`),
    in the policy's colour of ``colors`` (the page's :func:`~deniednav.analysis.style.policy_colors`) if given."""
    chosen = select_episodes(episodes, policy_id, eval_zone, repeat, condition)
    fig = new_figure(5.0, 5.6)
    ax = fig.add_subplot()
    counts = draw_paths(ax, chosen, steps, colour=_colour(policy_id, colors))
    where = f"{policy_id}, eval {zone_text(eval_zone)} on {chosen['eval_map'].iloc[0]}"
    ax.set_title(title or f"{where}\n{_counts_text(counts)}")
    _legend(fig, ax)
    return fig


@styled
def path_panels(
    episodes: pd.DataFrame,
    steps: pd.DataFrame,
    policy_id: str,
    eval_zones: Sequence[float] | None = None,
    repeat: int = 0,
    condition: Mapping[str, Any] | None = None,
    title: str | None = None,
    colors: Mapping[str, str] | None = None,
) -> Figure:
    """One panel per evaluation zone (default: every zone the policy has under ``condition``), as :func:`path_plot`;
    one legend below the panels."""
    if eval_zones is None:
        own = episodes[episodes["policy_id"] == policy_id]
        for column, value in (condition or {}).items():
            own = own[own[column] == value]
        eval_zones = sorted(own["eval_zone"].unique())
    if not eval_zones:
        raise ValueError(f"no episodes of policy {policy_id!r}" + (f" with {dict(condition)}" if condition else ""))
    cols = min(PANEL_COLUMNS, len(eval_zones))
    rows = -(-len(eval_zones) // cols)
    fig = new_figure(0.4 + 4.3 * cols, 0.6 + 4.4 * rows)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[len(eval_zones) :]:
        ax.set_visible(False)
    for ax, zone in zip(axes, eval_zones, strict=False):
        chosen = select_episodes(episodes, policy_id, zone, repeat, condition)
        counts = draw_paths(ax, chosen, steps, colour=_colour(policy_id, colors))
        ax.set_title(f"eval {zone_text(zone)}: {_counts_text(counts)}")
    _legend(fig, axes[len(eval_zones) - 1])
    fig.suptitle(title or f"{policy_id}: paths of repeat {repeat}")
    return fig


def draw_paths(ax: Axes, episodes: pd.DataFrame, steps: pd.DataFrame, colour: str = PATH_COLOUR) -> dict[str, int]:
    """Draw the map, zones, goals, spawns and paths of ``episodes`` (one map); return the count of each outcome.

    Artists are tagged for readers and tests: the paths are one ``LineCollection`` (gid ``paths``, in ``colour``)
    holding one polyline per episode, in episode order, from the spawn through every step; the spawns are one
    marker line (gid ``start``, hollow circles, one per distinct spawn); one marker line per outcome present
    (gid ``end-SUCCESS``, ``end-COLLISION``, ``end-TIMEOUT``) holds one marker per episode at its last
    position; the goals are gid ``goal``.
    """
    _draw_world(ax, str(episodes["eval_map"].iloc[0]))
    for sensor, zone_colour, label in ZONES:
        _draw_zones(ax, episodes, sensor, zone_colour, label)
    _draw_goals(ax, episodes)
    tracks = episode_tracks(episodes, steps)
    # one collection, not a Line2D per episode: 100 episodes x 4 panels would make layout and saving slow
    ax.add_collection(LineCollection(tracks, colors=colour, linewidths=1.0, alpha=0.6, zorder=6, gid="paths"))
    ax.autoscale_view()  # only moves limits that no map fixed
    starts = episodes[["start_x", "start_y"]].round(6).drop_duplicates()
    ax.plot(starts["start_x"], starts["start_y"], ls="none", zorder=7, gid="start", label="start", **START_STYLE)
    counts = {}
    for outcome in [*OUTCOME_COLOURS, *sorted(set(episodes["outcome"]) - set(OUTCOME_COLOURS))]:
        ends = np.array([t[-1] for t, o in zip(tracks, episodes["outcome"], strict=True) if o == outcome])
        counts[outcome] = len(ends)
        if len(ends):
            ax.plot(
                ends[:, 0],
                ends[:, 1],
                ls="none",
                marker=OUTCOME_MARKERS.get(outcome, "s"),
                ms=5,
                mec="white",
                mew=0.4,
                color=OUTCOME_COLOURS.get(outcome, "black"),
                zorder=8,
                gid=f"end-{outcome}",
                label=OUTCOME_NAMES.get(outcome, outcome.lower()),
            )
    return counts


def episode_tracks(episodes: pd.DataFrame, steps: pd.DataFrame) -> list[np.ndarray]:
    """Per episode (in the order of ``episodes``), its ``(steps + 1, 2)`` positions: the spawn, then each step."""
    joined = steps_of(episodes, steps)
    by_episode = {key: rows[["x", "y"]].to_numpy() for key, rows in joined.groupby("episode", sort=True)}
    empty = np.zeros((0, 2))
    return [
        np.vstack([[[e.start_x, e.start_y]], by_episode.get(e.episode, empty)])
        for e in episodes.itertuples(index=False)
    ]


def _draw_world(ax: Axes, map_name: str) -> None:
    """The map, or a note when it cannot be loaded here (a map file that stayed on another machine)."""
    try:
        draw_map(ax, load_map(map_name))
    except MapError:
        ax.set_aspect("equal")
        ax.text(0.02, 0.98, f"map {map_name!r} not found", transform=ax.transAxes, va="top", fontsize=8)
    ax.grid(False)


def _draw_zones(ax: Axes, episodes: pd.DataFrame, sensor: str, colour: str, label: str) -> None:
    """A zone shared by every episode once, as the environment draws it; many zones each faintly, in one
    ``PolyCollection`` (gid ``lidar-zones``, ``camera-zones`` or ``goal-zones``), one square per distinct zone;
    zones of unknown centre (records from before goal zones were recorded) are left out."""
    side, cx, cy = f"{sensor}_zone", f"{sensor}_zone_x", f"{sensor}_zone_y"
    zones = episodes.loc[episodes[side] > 0, [side, cx, cy]].dropna().round(6).drop_duplicates()
    if len(zones) == 1:
        s, x, y = zones.iloc[0]
        draw_zone(ax, np.array([x, y]), float(s), colour, label)
        return
    if zones.empty:
        return
    alpha = min(0.18, 0.8 / len(zones))  # many overlapping zones add up to a density, not a solid block
    squares = [_square(x, y, side / 2) for side, x, y in zones.itertuples(index=False)]
    zone_patches = PolyCollection(
        squares, facecolors=colour, edgecolors="none", alpha=alpha, zorder=2, gid=f"{sensor}-zones"
    )
    ax.add_collection(zone_patches, autolim=False)
    ax.fill([], [], color=colour, alpha=0.3, label=label)  # the legend's swatch: one faint square is invisible


def _square(x: float, y: float, h: float) -> np.ndarray:
    """The corners of the square of half-side ``h`` centred on ``(x, y)``, counter-clockwise."""
    return np.array([[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]])


def _draw_goals(ax: Axes, episodes: pd.DataFrame) -> None:
    goals = episodes[["goal_x", "goal_y"]].round(6).drop_duplicates()
    one = len(goals) == 1  # a static goal is drawn large, random goals as a faint scatter
    ax.plot(
        goals["goal_x"],
        goals["goal_y"],
        ls="none",
        marker="*",
        ms=12 if one else 5,
        color=GOAL_COLOUR,
        mec="black",
        mew=0.4 if one else 0.0,
        alpha=1.0 if one else 0.6,
        zorder=7,
        gid="goal",
        label="goal",
    )


def _counts_text(counts: dict[str, int]) -> str:
    return ", ".join(f"{counts.get(o, 0)} {OUTCOME_NAMES[o]}" for o in OUTCOME_COLOURS)


def _colour(policy_id: str, colors: Mapping[str, str] | None) -> str:
    return colors[policy_id] if colors is not None and policy_id in colors else PATH_COLOUR


def _legend(fig: Figure, ax: Axes) -> None:
    """The figure's legend, from ``ax`` (the panel drawn last), below the panels."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4), fontsize=8)

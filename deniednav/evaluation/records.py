"""The evaluation's result files: their columns, atomic writing and checked reading.

A results directory (what ``deniednav evaluate ... --out DIR`` writes) holds::

    DIR/
      evaluation.yaml          the policy (id, run directory, model file, training config) and the EvalSpec
      episodes.parquet         one row per evaluation episode (EPISODE_COLUMNS); it marks a results directory
      steps.parquet            one row per step of every episode (STEP_COLUMNS), for path plots
      repeats.csv              success, collision and timeout rates per condition and repeat
      summary.csv              their mean, standard deviation and standard error across repeats
      robustness.csv           the robustness measures per denied condition, when it has a clean one
                               (deniednav.evaluation.robustness.robustness_table)
      training_episodes.csv    a copy of the run's episodes.csv (the training curve), when there is one

A results directory holds one policy's evaluation on one spec. Every file is written to a temporary name and
renamed, and the directory as a whole is written beside its place and swapped in
(:mod:`deniednav.evaluation.results_dir`), so a failed evaluation leaves no half-written file.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from deniednav.io import parse_json

POLICY_COLUMNS = {
    "policy_id": "the policy's name (by default its run directory's name)",
    "algo": "td3, ppo, recurrent_ppo, ... ('' when unknown)",
    "modality": "lidar, camera or fusion",
    "preset": "the training preset ('' when unknown)",
    "train_steps": "environment steps it was trained for (-1 when unknown)",
    "train_seed": "its training seed (-1 when unknown)",
    "learning_rate": "its learning rate (NaN when unknown)",
    "train_map": "the map it was trained on",
    "train_goal": "random or static",
    "train_lidar_zone": "side of its training Lidar zone [m]",
    "train_camera_zone": "side of its training camera zone [m]",
    "train_goal_zone": "side of its training goal (GNSS) zone [m]",
    "train_config": "the full training config as JSON ('' when unknown)",
}
"""What every episode row says about the policy that drove it."""

CONDITION_COLUMNS = {
    "eval_map": "the evaluation map",
    "eval_goal": "random or static",
    "zone_placement": "random (a new centre every episode) or static",
    "denied": "the sensor(s) the evaluation zone denies: lidar, camera, both or goal (the goal vector)",
    "eval_zone": "side of the evaluation zone [m]; 0 = clean",
    "lidar_effect": "what the Lidar zone does",
    "camera_effect": "what the camera zone does",
    "goal_effect": "what the goal zone does",
    "eval_config": "the full EnvConfig of the condition as JSON",
}
"""What defines one evaluation condition (one bar of the success figure)."""

EPISODE_COLUMNS = {
    **POLICY_COLUMNS,
    **CONDITION_COLUMNS,
    "spec_seed": "the EvalSpec's seed",
    "repeat": "repeat index, 0 .. repeats-1 (each repeat is its own episode set)",
    "episode": "episode index in the repeat, 0 .. episodes-1",
    "episode_seed": "the reset seed of the episode, a pure function of (spec_seed, repeat, episode)",
    "outcome": "SUCCESS, COLLISION or TIMEOUT",
    "steps": "control steps of the episode",
    "return": "sum of its rewards",
    "path_length": "distance the robot's reference point travelled [m]",
    "straight_line": "straight-line distance from the spawn to the goal [m]",
    "spl": "success weighted by path length: S * l / max(p, l), l = straight_line - goal_radius",
    "steps_in_lidar_zone": "steps that ended inside the Lidar zone",
    "steps_in_camera_zone": "steps that ended inside the camera zone",
    "steps_in_goal_zone": "steps that ended inside the goal zone",
    "collision_in_zone": "the episode ended in a collision inside a zone (Lidar, camera or goal)",
    "start_x": "spawn x [m]",
    "start_y": "spawn y [m]",
    "start_yaw": "spawn yaw [rad]",
    "goal_x": "goal x [m]",
    "goal_y": "goal y [m]",
    "lidar_zone": "side of the episode's Lidar zone [m]; 0 = none",
    "lidar_zone_x": "its centre x [m]",
    "lidar_zone_y": "its centre y [m]",
    "camera_zone": "side of the episode's camera zone [m]; 0 = none",
    "camera_zone_x": "its centre x [m]",
    "camera_zone_y": "its centre y [m]",
    "goal_zone": "side of the episode's goal zone [m]; 0 = none",
    "goal_zone_x": "its centre x [m]",
    "goal_zone_y": "its centre y [m]",
}
"""``episodes.parquet``: column -> meaning."""

STEP_COLUMNS = {
    "policy_id": "as in episodes.parquet",
    "eval_zone": "as in episodes.parquet",
    "repeat": "as in episodes.parquet",
    "episode": "as in episodes.parquet",
    "step": "1 .. steps: the state after the step's action (the spawn is in episodes.parquet)",
    "x": "position x [m]",
    "y": "position y [m]",
    "yaw": "heading [rad]",
    "v": "the action's linear velocity command",
    "w": "the action's angular velocity command",
    "reward": "the step's reward",
    "in_lidar_zone": "inside the Lidar zone after the step",
    "in_camera_zone": "inside the camera zone after the step",
    "in_goal_zone": "inside the goal zone after the step",
    "dist_to_goal": "distance to the goal after the step [m]",
}
"""``steps.parquet``: column -> meaning."""

CONDITION_KEYS = ("policy_id", *[c for c in CONDITION_COLUMNS if c != "eval_config"])
"""The columns that identify one condition of one policy."""

GOAL_ZONE_COLUMNS = (
    "train_goal_zone",
    "goal_effect",
    "steps_in_goal_zone",
    "goal_zone",
    "goal_zone_x",
    "goal_zone_y",
    "in_goal_zone",
)
"""The columns added with goal-vector (GNSS) evaluations; records written before lack them (see
:func:`with_goal_zone_columns`)."""


STEP_KEYS = ("policy_id", "eval_zone", "repeat", "episode")
"""The columns that tie a step row to its episode within one results directory."""

SOURCE = "source"
"""Column the report adds to episodes and steps read from several results directories: the index of their
directory (:attr:`deniednav.analysis.results.Results.sources`)."""


def with_goal_zone_columns(frame: pd.DataFrame) -> pd.DataFrame:
    """Records written before goal (GNSS) zones were evaluated, with :data:`GOAL_ZONE_COLUMNS` filled in from
    the configs every row carries; a frame that has them (or is no records frame) is returned as it is.

    Episode rows: ``train_goal_zone`` from ``train_config`` (0 when unknown); ``goal_effect`` and ``goal_zone``
    from ``eval_config`` (the condition's EnvConfig); where that zone is 0, ``steps_in_goal_zone`` = 0 and the
    centre is ``zone_center``, as an evaluation without goal zone records them; a goal zone those records did not
    follow has ``steps_in_goal_zone`` = -1 and, placed at random, a NaN centre (unknown). Step rows:
    ``in_goal_zone`` False (steps of a condition with a goal zone were not recorded as such).
    """
    missing = [c for c in GOAL_ZONE_COLUMNS if c not in frame.columns]
    if not missing:
        return frame
    added: dict[str, Any] = {}
    if "train_config" in frame.columns and "train_goal_zone" in missing:
        added["train_goal_zone"] = _json_values(frame["train_config"], ("env", "goal_zone"), 0.0).astype(float)
    if "eval_config" in frame.columns and "steps_in_goal_zone" in missing:
        condition = frame["eval_config"]
        side = _json_values(condition, ("goal_zone",), 0.0).astype(float)
        static = _json_values(condition, ("zone_placement",), "random") == "static"
        centre = _json_values(condition, ("zone_center",), (0.0, 0.0))
        known = (side == 0) | static
        added["goal_effect"] = _json_values(condition, ("goal_effect",), "goal_noise").astype(str)
        added["steps_in_goal_zone"] = np.where(side == 0, 0, -1).astype(np.int64)
        added["goal_zone"] = side
        for axis, name in enumerate(("goal_zone_x", "goal_zone_y")):
            added[name] = np.where(known, [float(c[axis]) for c in centre], np.nan)
    if "in_camera_zone" in frame.columns and "in_goal_zone" in missing:
        added["in_goal_zone"] = np.zeros(len(frame), dtype=np.bool_)
    fill = {k: v for k, v in added.items() if k in missing}
    return frame.assign(**fill) if fill else frame


def _json_values(texts: pd.Series, path: tuple[str, ...], default: Any) -> pd.Series:
    """The value at ``path`` of each row's JSON object (``default`` where the text is empty, broken or lacks it);
    each distinct text is parsed once."""
    values = {}
    for text in texts.unique():
        value: Any = parse_json(text)
        for key in path:
            value = value.get(key) if isinstance(value, dict) else None
        values[text] = default if value is None else value
    return texts.map(values)


def read_records(path: Path, columns: dict[str, str]) -> pd.DataFrame:
    """Read a records file, with a clear error when it is missing, empty, corrupt or lacks columns; records
    written before goal zones were evaluated get their columns (:func:`with_goal_zone_columns`)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no records file at {path}")
    if path.stat().st_size == 0:
        raise ValueError(f"{path} is empty: the evaluation that wrote it did not finish; run deniednav evaluate again")
    try:
        frame = pd.read_parquet(io.BytesIO(path.read_bytes()))  # one read: a directory swapped in meanwhile is whole
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise ValueError(f"{path} is not a readable Parquet file ({exc}); run deniednav evaluate again") from exc
    frame = with_goal_zone_columns(frame)
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"{path} lacks the column(s) {missing}: it is not a deniednav records file")
    if frame.empty:
        raise ValueError(f"{path} holds no records")
    return frame


def steps_of(episodes: pd.DataFrame, steps: pd.DataFrame) -> pd.DataFrame:
    """The step rows of the given episodes, with their episode's ``start_x``, ``start_y`` and ``outcome``.

    Rows are matched on ``policy_id, eval_zone, repeat, episode`` and, when both frames have it, ``source``
    (steps.parquet has no map column, so the same policy on two maps is told apart by its directory).
    Sorted by episode and step.
    """
    keys = [*STEP_KEYS, *([SOURCE] if SOURCE in episodes and SOURCE in steps else [])]
    picked = episodes[[*keys, "start_x", "start_y", "outcome"]]
    if picked.duplicated(subset=keys).any():
        raise ValueError(f"the episodes are not told apart by {keys}: select one condition before matching steps")
    joined = steps.merge(picked, on=keys, how="inner")
    return joined.sort_values([*keys, "step"], kind="stable").reset_index(drop=True)

"""Result files: checked reading, and writing that leaves no half-written file behind."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from deniednav.envs.config import EnvConfig
from deniednav.evaluation.protocol import PolicyInfo, evaluate_policy
from deniednav.evaluation.records import (
    EPISODE_COLUMNS,
    GOAL_ZONE_COLUMNS,
    STEP_COLUMNS,
    read_records,
    with_goal_zone_columns,
)
from deniednav.evaluation.spec import EvalSpec
from deniednav.io import write_atomic

from .policies import TurnToGoal


def test_reading_names_missing_empty_corrupt_and_foreign_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="no records file"):
        read_records(tmp_path / "steps.parquet", STEP_COLUMNS)
    (tmp_path / "empty.parquet").write_bytes(b"")
    with pytest.raises(ValueError, match="is empty"):
        read_records(tmp_path / "empty.parquet", STEP_COLUMNS)
    (tmp_path / "bad.parquet").write_bytes(b"PAR1 this is not parquet")
    with pytest.raises(ValueError, match="not a readable Parquet file"):
        read_records(tmp_path / "bad.parquet", STEP_COLUMNS)
    write_atomic(pd.DataFrame({"x": [1.0]}), tmp_path / "other.parquet")
    with pytest.raises(ValueError, match="lacks the column"):
        read_records(tmp_path / "other.parquet", STEP_COLUMNS)
    write_atomic(pd.DataFrame({c: [] for c in STEP_COLUMNS}), tmp_path / "none.parquet")
    with pytest.raises(ValueError, match="holds no records"):
        read_records(tmp_path / "none.parquet", STEP_COLUMNS)


def test_a_failed_write_leaves_neither_the_file_nor_a_temporary(tmp_path):
    frame = pd.DataFrame({"mixed": [1, "a", 2.5]})  # pyarrow cannot type this column
    with pytest.raises(Exception):  # noqa: B017 - whatever pyarrow raises
        write_atomic(frame, tmp_path / "episodes.parquet")
    assert list(tmp_path.iterdir()) == []


def test_a_write_replaces_the_file_whole(tmp_path):
    path = tmp_path / "summary.csv"
    write_atomic(pd.DataFrame({"a": [1, 2]}), path)
    write_atomic(pd.DataFrame({"a": [3]}), path)
    assert pd.read_csv(path)["a"].tolist() == [3] and [p.name for p in tmp_path.iterdir()] == ["summary.csv"]


def test_the_docs_describe_every_column():
    docs = (Path(__file__).parents[2] / "docs" / "evaluation.md").read_text()
    for column in (*EPISODE_COLUMNS, *STEP_COLUMNS):
        assert f"| `{column}` |" in docs, column


def test_records_written_before_goal_zones_are_read_with_their_columns(tmp_path):
    info = PolicyInfo("p", EnvConfig(), {"algo": "ppo", "env": {"goal_zone": 0.0}})
    new = evaluate_policy(
        TurnToGoal(), info, EvalSpec(zones=(0.0, 3.0), episodes=4, repeats=1), num_envs=4, progress=False
    )
    for name, frame, columns in (("episodes", new.episodes, EPISODE_COLUMNS), ("steps", new.steps, STEP_COLUMNS)):
        old = frame.drop(columns=[c for c in GOAL_ZONE_COLUMNS if c in frame.columns])
        write_atomic(old, tmp_path / f"{name}.parquet")
        again = read_records(tmp_path / f"{name}.parquet", columns)
        pd.testing.assert_frame_equal(again[list(columns)], frame[list(columns)], check_dtype=False)


def test_a_goal_zone_old_records_did_not_follow_is_marked_unknown():
    def condition(placement: str) -> str:
        return json.dumps(
            {"goal_zone": 3.0, "goal_effect": "goal_freeze", "zone_placement": placement, "zone_center": [1.0, 2.0]}
        )

    frame = pd.DataFrame(
        {
            "train_config": ['{"env": {"goal_zone": 5.0}}', "", ""],
            "eval_config": [condition("random"), condition("static"), "not json"],
        }
    )
    out = with_goal_zone_columns(frame)
    assert out["train_goal_zone"].tolist() == [5.0, 0.0, 0.0]
    assert out["goal_effect"].tolist() == ["goal_freeze", "goal_freeze", "goal_noise"]
    assert out["goal_zone"].tolist() == [3.0, 3.0, 0.0] and out["steps_in_goal_zone"].tolist() == [-1, -1, 0]
    assert np.isnan(out.loc[0, "goal_zone_x"])  # a random centre nobody recorded
    assert out[["goal_zone_x", "goal_zone_y"]].iloc[1:].to_numpy().tolist() == [[1.0, 2.0], [0.0, 0.0]]
    assert "in_goal_zone" not in out  # not a steps frame
    assert with_goal_zone_columns(out) is out  # nothing to fill

"""The protocol: paired episode sets, an even split across environments, and records that agree with each other."""

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from gymnasium import spaces

from deniednav.envs.config import EnvConfig
from deniednav.evaluation.protocol import PolicyInfo, evaluate_policy
from deniednav.evaluation.spec import EvalSpec

from .policies import CountStarts, Straight, TurnToGoal

SPEC = EvalSpec(zones=(0.0, 5.0), episodes=12, repeats=2, seed=3)
INFO = PolicyInfo("scripted", EnvConfig())
EPISODE_SET = ["repeat", "episode", "episode_seed", "start_x", "start_y", "start_yaw", "goal_x", "goal_y"]


@pytest.fixture(scope="module")
def records():
    return evaluate_policy(TurnToGoal(), INFO, SPEC, num_envs=5, progress=False)


def test_records_do_not_depend_on_the_number_of_envs(records):
    other = evaluate_policy(TurnToGoal(), INFO, SPEC, num_envs=12, progress=False)
    pd.testing.assert_frame_equal(records.episodes, other.episodes)
    pd.testing.assert_frame_equal(records.steps, other.steps)
    assert set(records.episodes["outcome"]) >= {"SUCCESS", "COLLISION"}  # a mixed set, noise zone included


def test_the_episode_set_is_the_same_for_every_policy_and_zone_size(records):
    other = evaluate_policy(Straight(), PolicyInfo("straight", EnvConfig()), SPEC, num_envs=7, progress=False)
    ours, theirs = records.episodes, other.episodes
    columns = [*EPISODE_SET, "eval_zone", "lidar_zone_x", "lidar_zone_y"]
    pd.testing.assert_frame_equal(ours[columns], theirs[columns])
    assert not ours["steps"].equals(theirs["steps"])  # but different policies drove them
    clean, zoned = (ours[ours["eval_zone"] == z].reset_index(drop=True) for z in (0.0, 5.0))
    pd.testing.assert_frame_equal(clean[EPISODE_SET], zoned[EPISODE_SET])
    assert ours.groupby("repeat")["start_x"].apply(tuple).nunique() == 2  # repeats are different sets


def test_episodes_and_steps_agree(records):
    eps, steps = records.episodes, records.steps
    keys = ["eval_zone", "repeat", "episode"]
    per = (
        steps.groupby(keys)
        .agg(n=("step", "size"), last=("step", "max"), ret=("reward", "sum"), lidar=("in_lidar_zone", "sum"))
        .reset_index()
    )
    merged = eps.merge(per, on=keys)
    assert len(merged) == len(eps) == 2 * 2 * 12
    assert (merged["n"] == merged["steps"]).all() and (merged["last"] == merged["steps"]).all()
    np.testing.assert_allclose(merged["ret"], merged["return"])
    assert (merged["lidar"] == merged["steps_in_lidar_zone"]).all()
    assert (eps.loc[eps["eval_zone"] == 0, "steps_in_lidar_zone"] == 0).all()
    assert (eps.loc[eps["eval_zone"] == 5, "steps_in_lidar_zone"] > 0).any()
    first = steps.groupby(keys).first().reset_index().merge(eps, on=keys)
    hop = np.hypot(first["x"] - first["start_x"], first["y"] - first["start_y"])
    assert (hop < 0.3).all()  # the first step starts at the recorded spawn
    success = eps["outcome"] == "SUCCESS"
    assert ((eps["spl"] > 0) == success).all() and (eps["spl"] <= 1).all()


def test_the_evaluation_is_split_evenly_across_envs():
    policy = CountStarts()
    evaluate_policy(policy, INFO, EvalSpec(zones=(0.0,), episodes=10, repeats=1), num_envs=5, progress=False)
    assert policy.starts.tolist() == [2] * 5  # every environment ran two episodes, crashed or not


def test_a_policy_for_another_modality_is_refused_before_any_episode():
    class CameraModel(TurnToGoal):
        observation_space = spaces.Box(0, 255, (3, 32, 32), np.uint8)

    policy = CameraModel()
    with pytest.raises(ValueError, match="another modality"):
        evaluate_policy(policy, INFO, SPEC, progress=False)
    assert policy.calls == 0


def test_a_zone_that_does_not_fit_is_refused_before_any_episode():
    policy = TurnToGoal()
    with pytest.raises(ValueError, match="lidar"):
        evaluate_policy(policy, INFO, EvalSpec(zones=(0.0, 11.0)), progress=False)
    assert policy.calls == 0


GNSS = EvalSpec(
    zones=(0.0, 5.0),
    episodes=12,
    repeats=2,
    seed=3,
    denied="goal",
    goal_effect="goal_noise(distance_std=2, angle_std=1)",
)


@pytest.fixture(scope="module")
def gnss():
    return evaluate_policy(TurnToGoal(), INFO, GNSS, num_envs=5, progress=False)


def test_a_goal_denied_evaluation_records_the_goal_zone(gnss):
    eps, steps = gnss.episodes, gnss.steps
    assert set(eps["denied"]) == {"goal"} and set(eps["goal_effect"]) == {GNSS.goal_effect}
    assert (eps["goal_zone"] == eps["eval_zone"]).all() and (eps[["lidar_zone", "camera_zone"]] == 0).all().all()
    assert (eps[["steps_in_lidar_zone", "steps_in_camera_zone"]] == 0).all().all()
    clean, zoned = eps[eps["eval_zone"] == 0], eps[eps["eval_zone"] == 5]
    assert (clean["steps_in_goal_zone"] == 0).all() and (zoned["steps_in_goal_zone"] > 0).any()
    assert zoned[["goal_zone_x", "goal_zone_y"]].drop_duplicates().shape[0] > 1  # a new centre every episode
    keys = ["eval_zone", "repeat", "episode"]
    per = steps.groupby(keys).agg(goal=("in_goal_zone", "sum"), last=("in_goal_zone", "last")).reset_index()
    merged = eps.merge(per, on=keys)
    assert (merged["goal"] == merged["steps_in_goal_zone"]).all()
    crashed_inside = (merged["outcome"] == "COLLISION") & merged["last"]
    assert (merged["collision_in_zone"] == crashed_inside).all()  # a crash inside the goal zone counts
    assert not clean["outcome"].equals(zoned["outcome"].set_axis(clean.index))  # the noise changes the episodes


def test_a_goal_zone_that_does_nothing_gives_the_clean_episodes():
    spec = replace(GNSS, goal_effect="goal_noise(distance_std=0, angle_std=0)")
    eps = evaluate_policy(TurnToGoal(), INFO, spec, num_envs=5, progress=False).episodes
    clean, zoned = (eps[eps["eval_zone"] == z].reset_index(drop=True) for z in (0.0, 5.0))
    assert (zoned["steps_in_goal_zone"] > 0).any()
    same = ["outcome", "steps", "path_length"]
    pd.testing.assert_frame_equal(clean[same], zoned[same])


def test_an_evaluation_without_goal_zone_records_none(records):
    eps = records.episodes
    assert (eps[["goal_zone", "steps_in_goal_zone", "train_goal_zone"]] == 0).all().all()
    assert set(eps["goal_effect"]) == {"goal_noise"} and not records.steps["in_goal_zone"].any()

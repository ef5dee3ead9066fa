"""The protocol: paired episode sets, an even split across environments, and records that agree with each other."""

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
    per = steps.groupby(keys).agg(n=("step", "size"), last=("step", "max"), ret=("reward", "sum"),
                                  lidar=("in_lidar_zone", "sum")).reset_index()  # fmt: skip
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

"""Seeded episode sets: the same episodes whatever the batch size, each episode run exactly once."""

import numpy as np
import pytest

from deniednav.envs.config import EnvConfig
from deniednav.envs.task import Outcome
from deniednav.evaluation.rollout import run_episodes
from deniednav.evaluation.spec import episode_seed

from .policies import TurnToGoal


class Counting:
    """Records the episode_start flags it is given, to check the recurrent-state protocol."""

    def __init__(self):
        self.starts = []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.starts.append(np.asarray(episode_start).copy())
        return np.tile([0.0, 1.0], (len(obs), 1)), "state"


def test_episodes_do_not_depend_on_the_number_of_envs():
    config = EnvConfig()
    one = run_episodes(TurnToGoal(), config, 23, seed=4, num_envs=1)
    seven = run_episodes(TurnToGoal(), config, 23, seed=4, num_envs=7)
    np.testing.assert_array_equal(one.outcome, seven.outcome)
    np.testing.assert_array_equal(one.lengths, seven.lengths)
    np.testing.assert_allclose(one.returns, seven.returns)
    assert set(one.outcome.tolist()) >= {int(Outcome.SUCCESS), int(Outcome.COLLISION)}  # a mixed set
    other = run_episodes(TurnToGoal(), config, 23, seed=5, num_envs=7)
    assert not np.array_equal(one.lengths, other.lengths)


def test_every_episode_runs_once_and_ends():
    res = run_episodes(TurnToGoal(), EnvConfig(), 10, seed=0, num_envs=4)
    assert len(res.outcome) == 10 and (res.outcome != Outcome.NONE).all()
    assert ((res.lengths >= 1) & (res.lengths <= 50)).all()
    assert sum(res.rate(o) for o in (Outcome.SUCCESS, Outcome.COLLISION, Outcome.TIMEOUT)) == pytest.approx(1.0)


def test_episode_start_flags_follow_episode_ends():
    policy = Counting()
    res = run_episodes(policy, EnvConfig(map="empty", spawn_pose=(0.0, 0.0, 0.0)), 4, num_envs=2)
    assert (res.outcome == Outcome.TIMEOUT).all() and (res.lengths == 50).all()  # it only turns on the spot
    assert policy.starts[0].all() and not policy.starts[1].any()
    assert policy.starts[50].all()  # both environments started their second episode together


def test_episode_seed_is_a_pure_function():
    assert episode_seed(0, 3) == episode_seed(0, 3) != episode_seed(0, 4) != episode_seed(1, 3)


def test_episode_count_is_checked():
    with pytest.raises(ValueError, match="episodes must be an integer >= 1"):
        run_episodes(TurnToGoal(), EnvConfig(), 0)

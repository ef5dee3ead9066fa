"""``goal_reference``: what a random goal keeps its 4 m from, the new spawn or the previous episode's final pose."""

import numpy as np
import pytest

from deniednav import DeniedNavEnv, DeniedNavVectorEnv
from deniednav.sim.geometry import free_points
from deniednav.sim.maps import load_map

STOP = np.zeros(2)  # v = 0, w = 0: the robot stays where it spawned


def free_points_sample(m, rng, n):
    """``n`` free points drawn uniformly, by rejection with the readable reference ``free_points``."""
    b = m.spawn_bounds
    xy = rng.uniform([b.x0, b.y0], [b.x1, b.y1], (4 * n, 2))
    return xy[free_points(m, xy[:, 0], xy[:, 1])][:n]


def test_the_first_episode_after_seeding_measures_from_its_spawn():
    env = DeniedNavVectorEnv(256, goal_reference="previous_pose")
    env.reset(seed=3)
    assert (np.hypot(*(env.state.goals - env.state.poses[:, :2]).T) >= 4.0).all()
    env.step(np.tile([1.0, 0.3], (256, 1)))
    env.reset(seed=3)  # seeding again starts afresh: the same first episodes as before
    first = env.state.goals.copy()
    env.reset(seed=3)
    assert np.array_equal(env.state.goals, first)


@pytest.mark.parametrize("autoreset_mode", ["NextStep", "SameStep"])
def test_an_autoreset_measures_from_the_final_pose_of_the_episode_before(autoreset_mode):
    n = 64
    env = DeniedNavVectorEnv(n, goal_reference="previous_pose", autoreset_mode=autoreset_mode, max_steps=3)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(40):
        before = env.state.poses[:, :2].copy()
        starting = env.state.needs_reset.copy()  # NEXT_STEP: these environments start a new episode in this step
        _, _, terminated, truncated, info = env.step(rng.uniform([0, -1], [1, 1], (n, 2)))
        if autoreset_mode == "NextStep":
            rows = np.flatnonzero(starting)
            final = before[rows]
        else:
            rows = np.flatnonzero(terminated | truncated)
            final = info["final_info"]["position"][rows] if len(rows) else before[rows]
        if len(rows):
            assert (np.hypot(*(env.state.goals[rows] - final).T) >= 4.0).all()
            checked += len(rows)
    assert checked > 200


def test_the_spawn_rule_keeps_every_goal_4_m_from_the_new_spawn():
    env = DeniedNavVectorEnv(128, goal_reference="spawn", max_steps=1)
    env.reset(seed=1)
    for _ in range(10):
        env.step(np.tile(STOP, (128, 1)))
        assert (np.hypot(*(env.state.goals - env.state.poses[:, :2]).T) >= 4.0).all()


def test_the_share_of_goals_near_the_spawn_is_what_the_rule_gives():
    """Episodes of one step standing still end where they spawned, so a goal is drawn 4 m from the previous spawn
    and the new spawn is independent of both: the share of goals under 4 m from the new spawn is then a property of
    the map alone, computed here from the readable free-point reference."""
    n, rounds = 500, 12
    env = DeniedNavVectorEnv(n, goal_reference="previous_pose", max_steps=1)
    env.reset(seed=11)
    near = []
    for _ in range(rounds):
        env.step(np.tile(STOP, (n, 1)))  # NEXT_STEP: the step after a timeout starts the next episode
        env.step(np.tile(STOP, (n, 1)))
        near.append(np.hypot(*(env.state.goals - env.state.poses[:, :2]).T) < 4.0)
    share = np.mean(near)
    m = load_map("td3")
    rng = np.random.default_rng(0)
    previous, spawn, goal = (free_points_sample(m, rng, 40_000) for _ in range(3))
    far = np.hypot(*(goal - previous).T) >= 4.0
    expected = np.mean(np.hypot(*(goal[far] - spawn[far]).T) < 4.0)
    assert 0.2 < expected < 0.6  # the rule matters: a large share of goals lie near the spawn
    assert abs(share - expected) < 4 * np.sqrt(expected * (1 - expected) / (n * rounds)) + 0.01


def test_the_single_env_measures_from_where_its_last_episode_ended():
    env = DeniedNavEnv(goal_reference="previous_pose", max_steps=2)
    env.reset(seed=5)
    for _ in range(20):
        terminated = truncated = False
        while not (terminated or truncated):
            _, _, terminated, truncated, info = env.step(np.array([1.0, 0.5]))
        final = np.asarray(info["position"])
        env.reset()
        assert np.hypot(*(np.asarray(env.vector.state.goals[0]) - final)) >= 4.0


def test_goal_reference_is_checked():
    with pytest.raises(ValueError, match="goal_reference='odom' is not allowed; choose one of"):
        DeniedNavVectorEnv(1, goal_reference="odom")


def test_seeded_episode_sets_are_the_same_under_both_rules_and_for_any_batch():
    """The protocol's definition of "previous" for a seeded set: every episode is reset from its own seed, so it is
    the first episode of its environment and its goal keeps 4 m from its spawn under either rule. The set is then
    the same under both rules and for any number of environments."""
    from deniednav.envs.config import EnvConfig
    from deniednav.evaluation.rollout import run_episodes

    from ..evaluation.policies import TurnToGoal

    results = [
        run_episodes(TurnToGoal(), EnvConfig.from_kwargs(goal_reference=rule, lidar_zone=3.0), 40, seed=9, num_envs=n)
        for rule, n in (("previous_pose", 1), ("previous_pose", 7), ("spawn", 16))
    ]
    for res in results[1:]:
        for key in ("spawn", "goal", "lidar_center", "outcome", "lengths", "returns"):
            np.testing.assert_array_equal(getattr(res, key), getattr(results[0], key))
    assert (np.hypot(*(results[0].goal - results[0].spawn[:, :2]).T) >= 4.0).all()

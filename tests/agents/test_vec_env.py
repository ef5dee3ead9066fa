"""The SB3 adapter: SB3's done / truncation / terminal-observation conventions on scripted episodes."""

import numpy as np
import pytest

from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.envs.config import EnvConfig
from deniednav.envs.task import Outcome

# Two robots on the empty map run the same scripted episode towards a static goal at (0.65, 0); each test picks
# the spawn and the action that end it in one outcome, and reads environment 0.
GOAL = (0.65, 0.0)


def scripted(spawn, action, steps):
    config = EnvConfig(map="empty", goal="static", goal_position=GOAL, spawn_pose=spawn, wheel_ramp=False)
    env = DeniedNavSB3VecEnv(config, num_envs=2)
    first = env.reset()
    for k in range(1, steps + 1):
        obs, reward, done, infos = env.step(np.tile(action, (2, 1)))
        if done[0]:
            return first, obs, reward, done, infos, k
    raise AssertionError("the scripted episode did not end")


def test_success_terminates_without_bootstrap():
    first, obs, reward, done, infos, k = scripted((0.0, 0.0, 0.0), [1.0, 0.0], 5)
    info = infos[0]
    assert k == 1 and reward[0] == 1.0 and done.all()
    assert info["outcome"] == Outcome.SUCCESS and info["is_success"] is True
    assert info["TimeLimit.truncated"] is False
    assert info["episode"]["r"] == pytest.approx(1.0) and info["episode"]["l"] == 1
    terminal = info["terminal_observation"]
    assert terminal[0] < 0.05  # the goal distance / 10 at the end: inside the 0.5 m goal radius
    np.testing.assert_allclose(obs[0], first[0])  # the returned observation starts the next episode (static spawn)


def test_collision_terminates_without_bootstrap():
    first, obs, reward, done, infos, k = scripted((4.4, 0.0, 0.0), [1.0, 0.0], 10)
    info = infos[0]
    assert info["outcome"] == Outcome.COLLISION and info["is_success"] is False
    assert info["TimeLimit.truncated"] is False and reward[0] == -1.0
    assert info["episode"]["l"] == k and info["episode"]["r"] == pytest.approx(-1.0 - 0.02 * (k - 1))
    assert not np.allclose(info["terminal_observation"], first[0])


def test_timeout_is_truncation_with_terminal_observation():
    first, obs, reward, done, infos, k = scripted((-3.0, 0.0, 0.0), [0.0, 1.0], 60)
    info = infos[0]
    assert k == 50 and info["outcome"] == Outcome.TIMEOUT and info["TimeLimit.truncated"] is True
    assert info["episode"]["r"] == pytest.approx(-1.0) and info["episode"]["l"] == 50
    assert info["terminal_observation"].shape == (24,)
    assert not np.allclose(info["terminal_observation"][1], first[0][1])  # it turned for 10 s
    np.testing.assert_allclose(obs[0], first[0])


def test_running_steps_have_outcome_none_and_no_episode_keys():
    config = EnvConfig(map="empty")
    env = DeniedNavSB3VecEnv(config, num_envs=4)
    env.seed(3)
    env.reset()
    _, _, done, infos = env.step(np.zeros((4, 2)))
    assert not done.any()
    assert all(i == {"outcome": int(Outcome.NONE)} for i in infos)


def test_images_are_channels_first():
    camera = DeniedNavSB3VecEnv(EnvConfig(modality="camera", image_size=(24, 40)), num_envs=3)
    assert camera.observation_space.shape == (3, 24, 40)
    obs = camera.reset()
    assert obs.shape == (3, 3, 24, 40) and obs.dtype == np.uint8 and obs.flags.c_contiguous
    fusion = DeniedNavSB3VecEnv(EnvConfig(modality="fusion", image_size=32), num_envs=2)
    obs = fusion.reset()
    assert obs["image"].shape == (2, 3, 32, 32) and obs["vector"].shape == (2, 24)
    assert fusion.observation_space["image"].shape == (3, 32, 32)


def test_seed_reaches_the_environments():
    def first(seed):
        env = DeniedNavSB3VecEnv(EnvConfig(), num_envs=2)
        env.seed(seed)
        return env.reset()

    np.testing.assert_array_equal(first(5), first(5))
    assert not np.array_equal(first(5), first(6))


def test_plain_sb3_reads_the_success_rate():
    """SB3 fills ``rollout/success_rate`` from ``info["is_success"]`` of the environments that are done
    (``_update_info_buffer``): the adapter's infos feed it, with no Monitor."""
    from stable_baselines3 import PPO

    config = EnvConfig(map="empty", goal="static", goal_position=GOAL, spawn_pose=(0.0, 0.0, 0.0), wheel_ramp=False)
    env = DeniedNavSB3VecEnv(config, num_envs=2)
    model = PPO("MlpPolicy", env, n_steps=8, batch_size=8, policy_kwargs={"net_arch": [8]}, device="cpu")
    model._setup_learn(total_timesteps=8)  # SB3's start of learn(): its episode buffers, and a reset
    _, _, done, infos = env.step(np.tile([1.0, 0.0], (2, 1)))
    model._update_info_buffer(infos, done)
    assert done.all() and list(model.ep_success_buffer) == [True, True]
    assert [episode["l"] for episode in model.ep_info_buffer] == [1, 1]

import gymnasium as gym
import numpy as np
import pytest

import deniednav  # noqa: F401
from deniednav import DeniedNavEnv, DeniedNavVectorEnv, Outcome

KW = {"lidar_zone": 7, "camera_zone": 5, "image_size": 16}


def test_make_vec_returns_the_batched_implementation():
    env = gym.make_vec("deniednav/Lidar-v0", num_envs=64, vectorization_mode="vector_entry_point")
    assert isinstance(env, DeniedNavVectorEnv) and env.num_envs == 64
    assert env.observation_space.shape == (64, 24) and env.single_observation_space.shape == (24,)


@pytest.mark.parametrize("env_id", ["deniednav/Lidar-v0", "deniednav/Fusion-v0", "deniednav/Camera-v0"])
def test_make_vec_equals_n_single_envs(env_id):
    n, seed = 4, 10
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **KW)
    singles = [gym.make(env_id, **KW) for _ in range(n)]
    vobs, _ = vec.reset(seed=seed)
    for i, e in enumerate(singles):
        e.reset(seed=seed + i)
    done = [False] * n
    rng = np.random.default_rng(0)
    episodes_ended = 0
    for _ in range(80):
        actions = rng.uniform([0, -1], [1, 1], (n, 2))
        vobs, vrew, vterm, vtrunc, _ = vec.step(actions)
        for i, e in enumerate(singles):
            if done[i]:  # NEXT_STEP autoreset: this step resets instead
                obs, rew, term, trunc = e.reset()[0], 0.0, False, False
            else:
                obs, rew, term, trunc, _ = e.step(actions[i])
            if isinstance(obs, dict):
                for key in obs:
                    assert np.array_equal(obs[key], vobs[key][i])
            else:
                assert np.array_equal(obs, vobs[i])
            assert (rew, term, trunc) == (vrew[i], vterm[i], vtrunc[i])
            done[i] = term or trunc
            episodes_ended += done[i]
    assert episodes_ended >= 4  # the comparison went through resets


def test_same_step_autoreset_reports_final_observation():
    env = DeniedNavVectorEnv(
        num_envs=8, autoreset_mode="SameStep", map="empty", goal="static", goal_position=(3.0, 3.0)
    )
    env.reset(seed=0)
    for _ in range(50):
        obs, reward, terminated, truncated, info = env.step(np.tile([0.0, 1.0], (8, 1)))
    assert truncated.all()
    assert info["_final_obs"].all() and info["final_obs"][0].shape == (24,)
    assert np.all(info["final_info"]["outcome"] == Outcome.TIMEOUT)
    assert np.all(info["steps"] == 0) and np.all(info["outcome"] == Outcome.NONE)  # already the new episode
    assert not np.array_equal(info["final_obs"][0], obs[0])


def test_reset_mask_and_seed_list():
    env = DeniedNavVectorEnv(num_envs=3)
    env.reset(seed=[5, 6, 7])
    before = env.state.poses.copy()
    env.reset(options={"reset_mask": np.array([False, True, False])})
    assert np.array_equal(before[[0, 2]], env.state.poses[[0, 2]]) and not np.array_equal(before[1], env.state.poses[1])
    single = DeniedNavEnv()
    single.reset(seed=6)
    assert np.array_equal(single.vector.state.poses[0], before[1])


def test_step_before_reset_and_bad_shapes():
    env = DeniedNavVectorEnv(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 2)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        env.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="num_envs"):
        DeniedNavVectorEnv(num_envs=0)


def test_num_envs_is_bounded_and_takes_numpy_integers():
    with pytest.raises(ValueError, match=r"num_envs must be an integer in \[1, 10000\], got 0"):
        DeniedNavVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match=r"num_envs must be an integer in \[1, 10000\], got 1000000"):
        DeniedNavVectorEnv(num_envs=1_000_000)
    assert DeniedNavVectorEnv(num_envs=np.int64(3)).num_envs == 3

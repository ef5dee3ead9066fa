"""gymnasium's and SB3's conventions (issue 19): max_episode_steps, is_success, the types in info, Outcome's text,
render() with the camera, and the symmetric action recipe with gymnasium's own RescaleAction."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import RescaleAction, TimeLimit
from gymnasium.wrappers.vector import RescaleAction as VectorRescaleAction
from stable_baselines3.common.env_checker import check_env

from deniednav import DeniedNavEnv, DeniedNavVectorEnv, Outcome

# A robot turning on the spot on the empty map, far from its static goal: every episode times out.
TURNING = {"map": "empty", "goal": "static", "goal_position": (3.0, 3.0), "spawn_pose": (0.0, 0.0, 0.0)}
SPIN = [0.0, 1.0]
LOW, HIGH = np.float32(-1.0), np.float32(1.0)  # float32, as the box is: float64 bounds draw a precision warning


def episode_length(env, action=SPIN, most=200):
    """Steps until the episode ends, the return, and the last step's info."""
    env.reset(seed=0)
    total = 0.0
    for k in range(1, most + 1):
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            assert truncated and not terminated
            return k, total, info
    raise AssertionError(f"no episode end in {most} steps")


def test_make_with_max_episode_steps_truncates_there_as_a_timeout():
    env = gym.make("deniednav/Lidar-v0", max_episode_steps=100, **TURNING)
    assert env.spec.max_episode_steps == 100
    k, total, info = episode_length(env)
    assert k == 100 and info["outcome"] is Outcome.TIMEOUT and info["steps"] == 100
    assert total == pytest.approx(-1.0)  # the step penalty follows the limit: -1 / 100
    assert env.unwrapped.spec.max_episode_steps == env.unwrapped.config.max_steps == 100
    k, _, _ = episode_length(env)  # and every later episode
    assert k == 100


def test_the_default_limit_is_reported_and_max_steps_sets_it():
    env = gym.make("deniednav/Lidar-v0", **TURNING)
    assert env.spec.max_episode_steps == 50 and episode_length(env)[0] == 50
    env = gym.make("deniednav/Lidar-v0", max_steps=30, **TURNING)
    assert env.spec.max_episode_steps == 30 and episode_length(env)[0] == 30
    assert gym.make("deniednav/Lidar-v0", max_episode_steps=-1).spec.max_episode_steps == 50  # no TimeLimit


def test_a_time_limit_wrapped_by_hand_sets_the_limit_too():
    env = TimeLimit(DeniedNavEnv(**TURNING), max_episode_steps=20)
    k, total, info = episode_length(env)
    assert k == 20 and info["outcome"] is Outcome.TIMEOUT and total == pytest.approx(-1.0)
    nested = TimeLimit(gym.make("deniednav/Lidar-v0", max_episode_steps=40, **TURNING), max_episode_steps=25)
    assert episode_length(nested)[0] == 25  # the shortest limit around it


def test_a_limit_given_twice_differently_is_refused():
    env = gym.make("deniednav/Lidar-v0", max_episode_steps=100, max_steps=30)
    with pytest.raises(ValueError, match=r"max_episode_steps=100 and max_steps=30 disagree"):
        env.reset(seed=0)
    with pytest.raises(ValueError, match=r"max_episode_steps=100 and max_steps=30 disagree"):
        DeniedNavVectorEnv(2, max_episode_steps=100, max_steps=30)
    agreeing = gym.make("deniednav/Lidar-v0", max_episode_steps=30, max_steps=30, **TURNING)
    assert episode_length(agreeing)[0] == 30
    with pytest.raises(ValueError, match=r"max_episode_steps must be an integer in \[1, 1000000\], got 0"):
        DeniedNavVectorEnv(2, max_episode_steps=0)


@pytest.mark.parametrize("mode", ["vector_entry_point", "sync"])
def test_make_vec_honours_max_episode_steps(mode):
    vec = gym.make_vec("deniednav/Lidar-v0", num_envs=2, vectorization_mode=mode, max_episode_steps=70, **TURNING)
    if mode == "vector_entry_point":
        assert vec.spec.max_episode_steps == 70 and vec.unwrapped.config.max_steps == 70
    vec.reset(seed=0)
    for k in range(1, 71):
        _, _, terminated, truncated, info = vec.step(np.tile(SPIN, (2, 1)))
        assert not terminated.any() and truncated.all() == (k == 70)
    assert (info["outcome"] == Outcome.TIMEOUT).all()
    assert gym.make_vec("deniednav/Lidar-v0", num_envs=2).spec.max_episode_steps == 50


def test_is_success_at_episode_ends_only():
    env = DeniedNavEnv(map="empty", goal="static", goal_position=(0.65, 0.0), spawn_pose=(0.0, 0.0, 0.0))
    _, info = env.reset(seed=0)
    assert "is_success" not in info
    for _ in range(10):
        _, _, terminated, _, info = env.step([1.0, 0.0])
        if terminated:
            break
        assert "is_success" not in info
    assert info["outcome"] is Outcome.SUCCESS and info["is_success"] is True
    _, _, info = episode_length(DeniedNavEnv(max_steps=5, **TURNING))
    assert info["is_success"] is False


@pytest.mark.parametrize("autoreset_mode", ["NextStep", "SameStep"])
def test_vector_is_success_has_its_mask(autoreset_mode):
    env = DeniedNavVectorEnv(3, max_steps=4, autoreset_mode=autoreset_mode, **TURNING)
    _, info = env.reset(seed=0)
    assert "is_success" not in info
    for _ in range(4):
        _, _, _, truncated, info = env.step(np.tile(SPIN, (3, 1)))
    assert truncated.all()
    ended = info["final_info"] if autoreset_mode == "SameStep" else info
    assert ended["is_success"].dtype == np.bool_ and not ended["is_success"].any() and ended["_is_success"].all()


def test_single_info_holds_python_scalars_and_the_vector_info_arrays():
    env = DeniedNavEnv(modality="fusion", image_size=16, lidar_zone=5.0, goal_zone=3.0)
    for info in (env.reset(seed=0)[1], env.step([0.5, 0.1])[4]):
        for key, value in info.items():
            if key in ("position", "goal"):
                assert isinstance(value, np.ndarray) and value.shape == (2,), key
            else:
                assert type(value) in (bool, int, float, str, Outcome), (key, type(value))
        assert type(info["in_goal_zone"]) is bool and type(info["lidar_denied_by"]) is str
    vec = DeniedNavVectorEnv(2, lidar_zone=5.0)
    _, info = vec.reset(seed=0)
    for key, value in info.items():
        assert isinstance(value, np.ndarray) and len(value) == 2, key
        if not key.startswith("_"):
            assert info["_" + key].dtype == np.bool_ and info["_" + key].all(), key


def test_outcome_prints_its_name_and_still_formats_as_a_number():
    assert str(Outcome.NONE) == "Outcome.NONE" and f"{Outcome.TIMEOUT}" == "Outcome.TIMEOUT"
    assert f"{Outcome.SUCCESS:d}" == "1" and f"{Outcome.COLLISION:3d}" == "  2" and int(Outcome.TIMEOUT) == 3
    assert Outcome.SUCCESS == 1 and np.array([Outcome.SUCCESS]).dtype.kind == "i"


@pytest.mark.parametrize("env_id", ["deniednav/Lidar-v0", "deniednav/Camera-v0", "deniednav/Fusion-v0"])
def test_render_shows_the_camera_beside_the_map(env_id):
    env = gym.make(env_id, render_mode="rgb_array", image_size=(16, 32))
    env.reset(seed=0)
    picture = env.render()
    width = 480 if env_id == "deniednav/Lidar-v0" else 480 + 960  # the camera at the map's height, 480 px
    assert picture.dtype == np.uint8 and picture.shape == (480, width, 3)
    if env_id != "deniednav/Lidar-v0":  # the right part is the camera image, scaled to the map's height
        image = env.unwrapped.vector.frame(0).image
        camera = picture[:, 480:]
        scale = camera.shape[0] // image.shape[0]
        assert scale == 30 and np.array_equal(camera[scale // 2 :: scale, scale // 2 :: scale], image)


def test_symmetric_actions_with_gymnasiums_rescale_action():
    env = RescaleAction(gym.make("deniednav/Lidar-v0", map="empty", wheel_ramp=False), LOW, HIGH)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, warn=True)
    assert not [w for w in caught if "symmetric" in str(w.message)], [str(w.message) for w in caught]
    with pytest.warns(UserWarning, match="symmetric"):
        check_env(gym.make("deniednav/Lidar-v0"), warn=True)  # the recipe's reason: the raw box draws it
    env.reset(seed=0)
    for action, expected in (([-1.0, -1.0], [0.0, -1.0]), ([1.0, 0.0], [1.0, 0.0]), ([0.0, 1.0], [0.5, 1.0])):
        obs, *_ = env.step(np.array(action, dtype=np.float32))
        np.testing.assert_allclose(obs[2:4], expected, atol=1e-6)  # the previous action (v, w) in the observation
    vec = VectorRescaleAction(gym.make_vec("deniednav/Lidar-v0", num_envs=2, map="empty"), LOW, HIGH)
    vec.reset(seed=0)
    obs, *_ = vec.step(np.full((2, 2), -1.0, dtype=np.float32))
    np.testing.assert_allclose(obs[:, 2:4], [[0.0, -1.0], [0.0, -1.0]], atol=1e-6)

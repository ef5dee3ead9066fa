import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import deniednav
from deniednav import DeniedNavEnv, DeniedNavVectorEnv, Outcome
from deniednav.sim.robot import advance_robots

SMALL = {"image_size": 16}


@pytest.mark.parametrize("env_id", ["deniednav/Lidar-v0", "deniednav/Camera-v0", "deniednav/Fusion-v0"])
@pytest.mark.parametrize("map_name", ["td3", "empty"])
def test_check_env(env_id, map_name):
    env = gym.make(env_id, map=map_name, image_size=32, lidar_zone=5, camera_zone=5)
    check_env(env.unwrapped, skip_render_check=True)


def test_check_env_with_render():
    check_env(gym.make("deniednav/Lidar-v0", render_mode="rgb_array").unwrapped)


def test_defaults_follow_the_paper():
    assert gym.make("deniednav/Lidar-v0").unwrapped.config.goal == "random"
    camera = gym.make("deniednav/Camera-v0").unwrapped.config
    assert camera.goal == "static" and camera.goal_position == (0.0, 0.0) and camera.image_shape == (160, 160)
    assert gym.make("deniednav/Fusion-v0").unwrapped.config.goal == "random"
    for env_id in deniednav.ENV_IDS:
        c = gym.make(env_id).unwrapped.config
        assert c.lidar_zone == 0 and c.camera_zone == 0 and c.max_steps == 50
        assert (c.dt, c.goal_reference, c.profile) == (0.4, "previous_pose", "reference")  # docs/fidelity.md


def test_observation_layouts():
    obs, _ = gym.make("deniednav/Lidar-v0").reset(seed=0)
    assert obs.shape == (24,) and obs.dtype == np.float32
    assert np.all(obs[2:4] == 0)  # previous action is zero after reset
    image, _ = gym.make("deniednav/Camera-v0", image_size=(24, 40)).reset(seed=0)
    assert image.shape == (24, 40, 3) and image.dtype == np.uint8
    fused, _ = gym.make("deniednav/Fusion-v0", **SMALL).reset(seed=0)
    assert set(fused) == {"image", "vector"} and fused["vector"].shape == (24,)


def test_goal_vector_entries():
    env = DeniedNavEnv(map="empty", goal="static", goal_position=(3.0, 4.0), spawn_pose=(0.0, 0.0, math.pi / 2))
    obs, info = env.reset(seed=0)
    assert obs[0] == pytest.approx(0.5)  # 5 m / 10
    theta = math.atan2(4, 3) - math.pi / 2
    assert info["angle_to_goal"] == pytest.approx(theta)
    assert obs[1] == pytest.approx((theta + math.pi) / (2 * math.pi))
    obs, *_ = env.step([0.5, -0.25])
    assert obs[2:4].tolist() == [0.5, -0.25]


def test_info_keys():
    _, info = gym.make("deniednav/Lidar-v0").reset(seed=0)
    for key in (
        "outcome",
        "position",
        "yaw",
        "dist_to_goal",
        "angle_to_goal",
        "in_lidar_zone",
        "in_camera_zone",
        "steps",
    ):
        assert key in info
    assert info["outcome"] is Outcome.NONE and info["steps"] == 0 and info["position"].shape == (2,)


def test_success_reward_and_outcome():
    env = DeniedNavEnv(
        map="empty", goal="static", goal_position=(0.65, 0.0), spawn_pose=(0.0, 0.0, 0.0), wheel_ramp=False
    )
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step([1.0, 0.0])
    assert (reward, terminated, truncated, info["outcome"]) == (1.0, True, False, Outcome.SUCCESS)


def test_timeout_after_50_steps_returns_exactly_minus_one():
    env = DeniedNavEnv(map="empty", goal="static", goal_position=(3.0, 3.0), spawn_pose=(0.0, 0.0, 0.0))
    env.reset(seed=0)
    total = 0.0
    for k in range(1, 51):
        _, reward, terminated, truncated, info = env.step([0.0, 1.0])
        total += reward
        assert not terminated and truncated is (k == 50)
    assert info["outcome"] is Outcome.TIMEOUT and info["steps"] == 50
    assert total == pytest.approx(-1.0)


def test_collision_terminates():
    env = DeniedNavEnv(map="empty", goal="static", goal_position=(-3.0, 0.0), spawn_pose=(4.4, 0.0, 0.0))
    env.reset(seed=0)
    for _ in range(10):
        _, reward, terminated, _, info = env.step([1.0, 0.0])
        if terminated:
            break
    assert info["outcome"] is Outcome.COLLISION and reward == -1.0


def test_success_is_checked_before_collision():
    # A goal right at the wall: the step that reaches it also touches the wall (the spawn keeps goal_radius from it).
    env = DeniedNavEnv(
        map="empty",
        goal="static",
        goal_position=(4.72, 0.0),
        goal_radius=0.2,
        spawn_pose=(4.5, 0.0, 0.0),
        wheel_ramp=False,
    )
    env.reset(seed=0)
    poses, wheels = env.vector.state.poses.copy(), env.vector.state.wheels.copy()
    assert advance_robots(
        poses, wheels, np.array([[1.0, 0.0]]), env.config.dt, env.vector.world.robot, env.vector.world.body
    )[0]
    _, reward, _, _, info = env.step([1.0, 0.0])
    assert info["outcome"] is Outcome.SUCCESS and reward == 1.0


def test_same_seed_same_episode_and_different_seed_differs():
    def rollout(seed):
        env = gym.make("deniednav/Fusion-v0", lidar_zone=7, camera_zone=3, **SMALL)
        obs, info = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        frames = [obs["vector"].copy()]
        for _ in range(30):
            obs, reward, term, trunc, info = env.step(rng.uniform([0, -1], [1, 1]))
            frames.append(obs["vector"].copy())
            if term or trunc:
                obs, info = env.reset()
        return np.array(frames)

    assert np.array_equal(rollout(3), rollout(3))
    assert not np.array_equal(rollout(3), rollout(4))


def test_random_spawns_goals_and_zones_follow_the_rules():
    env = DeniedNavVectorEnv(num_envs=256, lidar_zone=3, camera_zone=7)
    env.reset(seed=1)
    from deniednav.sim.geometry import free_points

    assert free_points(env.world.map, env.state.poses[:, 0], env.state.poses[:, 1]).all()
    assert free_points(env.world.map, env.state.goals[:, 0], env.state.goals[:, 1]).all()
    assert np.all(np.hypot(*(env.state.goals - env.state.poses[:, :2]).T) >= 4.0)
    assert np.all(np.abs(env.state.centers["lidar"]) <= 5 - 1.5) and np.all(
        np.abs(env.state.centers["camera"]) <= 5 - 3.5
    )
    assert (
        np.std(env.state.poses[:, 2]) > 1.0 and np.std(env.state.centers["lidar"]) > 0.5
    )  # the initial state is random
    assert not np.allclose(env.state.centers["lidar"], env.state.centers["camera"])  # independent per sensor


def test_no_observation_entry_is_constant_and_robot_stays_in_the_map():
    env = DeniedNavVectorEnv(num_envs=64)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(1)
    seen = [obs]
    for _ in range(100):
        obs, *_ = env.step(rng.uniform([0, -1], [1, 1], (64, 2)))
        seen.append(obs)
        assert np.all(np.abs(env.state.poses[:, :2]) < 5.35)
    assert np.all(np.concatenate(seen).std(axis=0) > 0)


def test_actions_are_clipped_and_nan_raises():
    a = DeniedNavEnv(map="empty", spawn_pose=(0.0, 0.0, 0.0), wheel_ramp=False)
    b = DeniedNavEnv(map="empty", spawn_pose=(0.0, 0.0, 0.0), wheel_ramp=False)
    a.reset(seed=0)
    b.reset(seed=0)
    oa, *_ = a.step([5.0, -3.0])
    ob, *_ = b.step([1.0, -1.0])
    assert np.array_equal(oa, ob)
    with pytest.raises(ValueError, match="NaN"):
        a.step([math.nan, 0.0])


def test_pickling_preserves_the_episode():
    env = DeniedNavEnv(lidar_zone=5)
    env.reset(seed=0)
    env.step([0.5, 0.1])
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(5):
        assert np.array_equal(env.step([0.4, -0.2])[0], clone.step([0.4, -0.2])[0])


def test_render_rgb_array():
    env = DeniedNavEnv(render_mode="rgb_array", lidar_zone=3, camera_zone=5)
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.std() > 10
    assert DeniedNavEnv().render() is None


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"map": "mars"}, "map='mars'"),
        ({"lidar_zone": -1}, "lidar_zone must be >= 0"),
        ({"camera_zone": 11}, r"camera_zone=11.* \[0, 10\]"),
        ({"lidar_effect": "smoke"}, "lidar_effect='smoke'.*gaussian"),
        ({"camera_effect": "fog"}, "camera_effect='fog'.*blackout"),
        ({"image_size": 7}, r"image_size must be in \[8, 1024\]"),
        ({"image_size": 100_000}, r"image_size must be in \[8, 1024\] pixels on each side, got 100000"),
        ({"image_size": (16, 2048)}, r"image_size must be in \[8, 1024\]"),
        ({"max_steps": 10**30}, r"max_steps must be an integer in \[1, 1000000\]"),
        ({"dt": 1e9}, r"dt must be in \(0, 1\] s, got 1000000000.0"),
        ({"goal_radius": 1e308}, r"goal_radius must be in \(0, 5\] m"),
        ({"lidar_zone": 1e9}, r"lidar_zone must be in \[0, 100\] m"),
        ({"goal_min_distance": float("inf")}, r"goal_min_distance"),
        ({"lidar_effect_std": 1e6}, r"lidar_effect_std must be in \[0, 100\] m"),
        ({"lidar_rays": 20_000}, r"lidar_rays must be a multiple of 20 in \[20, 3600\]"),
        ({"map": "empty", "spawn_pose": (5.0, 0.0, 0.0)}, r"spawn_pose=\(5.0, 0.0, 0.0\) puts the .*inside"),
        ({"map": "empty", "spawn_pose": (4.8, 0.0, 0.0)}, r"spawn_pose=\(4.8, 0.0, 0.0\) .* against an obstacle"),
        (
            {"goal": "static", "goal_position": (3.0, 3.0), "spawn_pose": (3.2, 3.0, 0.0), "map": "empty"},
            r"spawn_pose=\(3.2, 3.0, 0.0\) lies within goal_radius=0.5 m of goal_position=\(3.0, 3.0\)",
        ),
        (
            {"goal": "static", "goal_position": (0.0, 4.98), "map": "empty"},
            r"goal_position=\(0.0, 4.98\) lies inside an obstacle of map 'empty'",
        ),
        ({"goal": "moving"}, "goal='moving'"),
        ({"zone_placement": "everywhere"}, "zone_placement"),
        ({"max_steps": 0}, "max_steps"),
        ({"dt": -0.1}, r"dt must be in \(0, 1\] s"),
        ({"render_mode": "human"}, "render_mode='human'"),
        ({"spawn_pose": (7.0, 0.0, 0.0)}, r"spawn_pose=\(7.0, 0.0\) lies outside map 'td3'"),
        ({"goal_position": (0.0, -6.0)}, "goal_position"),
    ],
)
def test_bad_arguments_raise_value_error_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DeniedNavEnv(**kwargs)


def test_unknown_keyword_is_named():
    with pytest.raises(TypeError, match="lidar_zoen"):
        DeniedNavEnv(lidar_zoen=3)


def test_numpy_numbers_are_accepted_and_kept_as_plain_python_numbers():
    import yaml

    env = DeniedNavEnv(
        map="empty",
        max_steps=np.int64(30),
        lidar_rays=np.int64(40),
        image_size=(np.int32(16), 24),
        dt=np.float32(0.25),
        lidar_zone=np.float32(2.0),
        goal_position=(np.float64(1.0), 2),
    )
    c = env.config
    assert (c.max_steps, c.lidar_rays, c.image_shape, c.dt, c.lidar_zone) == (30, 40, (16, 24), 0.25, 2.0)
    assert type(c.max_steps) is int and type(c.image_size[0]) is int and type(c.dt) is float
    yaml.safe_dump({k: v for k, v in c.kwargs().items() if k != "zones"})  # plain data: numpy scalars would fail


def test_bool_is_still_not_a_number():
    for kwargs in ({"max_steps": True}, {"lidar_rays": np.bool_(True)}, {"dt": True}):
        with pytest.raises(ValueError):
            DeniedNavEnv(**kwargs)


def test_stepping_before_reset_or_after_the_episode_ended_needs_a_reset():
    from gymnasium.error import ResetNeeded

    env = DeniedNavEnv(
        map="empty", goal="static", goal_position=(0.65, 0.0), spawn_pose=(0.0, 0.0, 0.0), wheel_ramp=False
    )
    with pytest.raises(ResetNeeded, match="reset"):
        env.step([0.0, 0.0])
    env.reset(seed=0)
    assert env.step([1.0, 0.0])[2]  # terminated: the goal is reached
    with pytest.raises(ResetNeeded, match="episode has ended"):
        env.step([1.0, 0.0])
    env.reset()
    short = DeniedNavEnv(map="empty", max_steps=2)
    short.reset(seed=0)
    assert not short.step([0.0, 0.0])[3] and short.step([0.0, 0.0])[3]  # truncated after two steps
    with pytest.raises(ResetNeeded):
        short.step([0.0, 0.0])
    assert env.step([0.0, 0.0])[4]["steps"] == 1  # a reset starts stepping again


def test_a_map_too_small_for_the_goal_distance_names_the_map_and_the_requirement(tmp_path):
    from deniednav.sim.sampling import SamplingError

    room = tmp_path / "closet.toml"
    room.write_text('name = "closet"\nspawn_bounds = [-1.0, 1.0, -1.0, 1.0]\n')
    env = DeniedNavEnv(map=str(room))
    with pytest.raises(
        SamplingError,
        match=r"map 'closet': no free spawn and goal points at least "
        r"goal_min_distance=4 m apart",
    ):
        env.reset(seed=0)
    assert issubclass(SamplingError, ValueError)
    DeniedNavEnv(map=str(room), goal_min_distance=1.0).reset(seed=0)  # a reachable distance is fine


@pytest.mark.parametrize("rule", ["keepout = []", "clearance = 0.0"])
def test_a_map_that_lets_points_be_drawn_inside_an_obstacle_is_refused(tmp_path, rule):
    """Random spawns and goals once landed inside a box that a map's empty keep-out list (or zero clearance) did
    not cover: a quarter of the episodes started in a collision."""
    path = tmp_path / "walled.toml"
    path.write_text(f"""name = "walled"
spawn_bounds = [-5.0, 5.0, -5.0, 5.0]
keep_in = [-4.5, 4.5, -4.5, 4.5]
{rule}
[[box]]
name = "big"
center = [0.0, 0.0]
yaw_deg = 0.0
size = [6.0, 6.0]
material = "wood"
z = [0.0, 2.0]
""")
    with pytest.raises(ValueError, match=r"map 'walled' lets spawns and goals be drawn inside an obstacle"):
        DeniedNavVectorEnv(2, map=str(path))
    path.write_text(path.read_text().replace(rule, "clearance = 0.3"))
    env = DeniedNavVectorEnv(200, map=str(path))
    env.reset(seed=0)
    assert (np.abs(env.state.poses[:, :2]) > 3.0).any(axis=1).all() and (np.abs(env.state.goals) > 3.0).any(
        axis=1
    ).all()


def test_a_numpy_seed_seeds_like_the_python_int():
    first, _ = DeniedNavEnv().reset(seed=np.int64(3))
    second, _ = DeniedNavEnv().reset(seed=3)
    np.testing.assert_array_equal(first, second)

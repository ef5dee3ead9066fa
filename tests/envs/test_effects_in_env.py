"""The effect library inside the environment: each effect acts only inside its zone, freeze and delay return the
right earlier readings, and the goal zone perturbs only the goal vector."""

import functools

import numpy as np
import pytest

from deniednav.denial.registry import EFFECTS
from deniednav.envs.vector_env import DeniedNavVectorEnv

ACTIONS = np.random.default_rng(5).uniform([0.2, -0.5], [0.8, 0.5], (30, 4, 2))


def run(**kwargs):
    """Observations and infos of 4 environments driven by fixed actions. Zones are static, so that a run with a
    zone and one without draw the same episodes (random zone centres come from the episode stream)."""
    env = DeniedNavVectorEnv(num_envs=4, image_size=16, zone_placement="static", zone_center=(1.0, -1.0), **kwargs)
    obs, info = env.reset(seed=11)
    frames, infos = [obs], [info]
    for action in ACTIONS:
        obs, _, _, _, info = env.step(action)
        frames.append(obs)
        infos.append(info)
    return frames, infos


@pytest.mark.parametrize(
    "effect",
    [
        "dropout(probability=0.6)",
        "spoof(distance=0.3, first=0, last=19)",
        "freeze",
        "delay(steps=2)",
        "range_gaussian(std=1)",
    ],
)
def test_lidar_effects_act_only_inside_the_zone(effect):
    clean, _ = run(modality="lidar")
    denied, infos = run(modality="lidar", lidar_zone=5.0, lidar_effect=effect)
    changed = inside = 0
    for c, d, info in zip(clean, denied, infos, strict=True):
        np.testing.assert_array_equal(c[~info["in_lidar_zone"]], d[~info["in_lidar_zone"]])
        inside += info["in_lidar_zone"].sum()
        changed += (c[info["in_lidar_zone"], 4:] != d[info["in_lidar_zone"], 4:]).any(axis=1).sum()
    assert inside > 5 and changed > 0


def test_lidar_delay_returns_the_reading_of_k_steps_ago():
    clean, clean_infos = run(modality="lidar")
    late, infos = run(modality="lidar", lidar_zone=9.0, lidar_effect="delay(steps=3)")
    checked = 0
    for t in range(len(clean)):
        for i in range(4):
            if not infos[t]["in_lidar_zone"][i]:
                np.testing.assert_array_equal(late[t][i], clean[t][i])
                continue
            back = min(3, int(infos[t]["steps"][i]))  # an episode younger than 3 steps gives its first reading
            np.testing.assert_array_equal(late[t][i, 4:], clean[t - back][i, 4:])
            np.testing.assert_array_equal(late[t][i, :4], clean[t][i, :4])  # the goal vector is not delayed
            checked += back > 0
    assert checked > 20


def test_camera_freeze_holds_the_last_image_from_outside():
    clean, _ = run(modality="camera")
    frozen, infos = run(modality="camera", camera_zone=5.0, camera_effect="freeze")
    for i in range(4):
        last = clean[0][i]
        for t in range(len(clean)):
            if infos[t]["in_camera_zone"][i] and infos[t]["steps"][i] > 0:  # an episode's first image is its own
                np.testing.assert_array_equal(frozen[t][i], last)
            else:
                np.testing.assert_array_equal(frozen[t][i], clean[t][i])
                last = clean[t][i]
    assert sum(info["in_camera_zone"].sum() for info in infos) > 5


@pytest.mark.parametrize(
    "effect",
    [
        "gaussian(std=60)",
        "random_erase",
        "blur(sigma=1)",
        "brightness_contrast(brightness=0.5)",
        "jpeg(quality=5)",
        "delay(steps=1)",
    ],
)
def test_camera_effects_act_only_inside_the_zone(effect):
    clean, _ = run(modality="camera")
    denied, infos = run(modality="camera", camera_zone=7.0, camera_effect=effect)
    changed = 0
    for c, d, info in zip(clean, denied, infos, strict=True):
        np.testing.assert_array_equal(c[~info["in_camera_zone"]], d[~info["in_camera_zone"]])
        changed += (c[info["in_camera_zone"]] != d[info["in_camera_zone"]]).reshape(-1, 16 * 16 * 3).any(axis=1).sum()
    assert changed > 0


def test_goal_zone_perturbs_the_goal_vector_only():
    clean, _ = run(modality="lidar")
    noisy, infos = run(modality="lidar", goal_zone=7.0, goal_effect="goal_noise(distance_std=2, angle_std=1)")
    inside = 0
    for c, d, info in zip(clean, noisy, infos, strict=True):
        in_goal = info["in_goal_zone"]
        inside += in_goal.sum()
        np.testing.assert_array_equal(c[~in_goal], d[~in_goal])
        np.testing.assert_array_equal(c[:, 2:], d[:, 2:])  # previous action and Lidar untouched
        if in_goal.any():
            assert (c[in_goal, :2] != d[in_goal, :2]).any()
    assert inside > 5


def test_goal_freeze_holds_the_last_goal_vector_from_outside():
    clean, _ = run(modality="lidar")
    frozen, infos = run(modality="lidar", goal_zone=7.0, goal_effect="goal_freeze")
    held = 0
    for i in range(4):
        last = clean[0][i, :2]
        for t in range(len(clean)):
            np.testing.assert_array_equal(frozen[t][i, 2:], clean[t][i, 2:])  # actions and Lidar untouched
            if infos[t]["in_goal_zone"][i] and infos[t]["steps"][i] > 0:  # an episode's first vector is its own
                np.testing.assert_array_equal(frozen[t][i, :2], last)
                held += not np.array_equal(last, clean[t][i, :2])
            else:
                np.testing.assert_array_equal(frozen[t][i, :2], clean[t][i, :2])
                last = clean[t][i, :2]
    assert held > 5


def test_goal_zone_is_refused_for_the_camera_and_bad_effects_are_named():
    with pytest.raises(ValueError, match="goal_zone must be 0 for the camera modality"):
        DeniedNavVectorEnv(modality="camera", goal_zone=3.0)
    with pytest.raises(ValueError, match=r"lidar_effect='dropout\(probability=2\)' is not allowed: .*probability"):
        DeniedNavVectorEnv(lidar_effect="dropout(probability=2)")
    with pytest.raises(ValueError, match=r"goal_zone=12\.0 m is not allowed"):
        DeniedNavVectorEnv(goal_zone=12.0)


def test_info_says_which_effect_denies_each_sensor():
    _, infos = run(modality="fusion", lidar_zone=5.0, camera_zone=3.0, goal_zone=7.0, camera_effect="jpeg")
    for info in infos:
        for sensor, effect in (("lidar", "gaussian"), ("camera", "jpeg"), ("goal", "goal_noise")):
            np.testing.assert_array_equal(info[f"{sensor}_denied_by"], np.where(info[f"in_{sensor}_zone"], effect, ""))
    assert any(info["camera_denied_by"].any() for info in infos)


@pytest.mark.parametrize("modality, sensors", [("lidar", ("lidar", "goal")), ("fusion", ("lidar", "camera", "goal"))])
def test_health_flags_end_the_vector_and_say_which_sensor_is_denied(modality, sensors):
    from gymnasium.utils.env_checker import check_env

    from deniednav.envs.env import DeniedNavEnv

    frames, infos = run(modality=modality, lidar_zone=5.0, camera_zone=3.0, goal_zone=7.0, health_flags=True)
    plain, _ = run(modality=modality, lidar_zone=5.0, camera_zone=3.0, goal_zone=7.0)
    for obs, info, clean in zip(frames, infos, plain, strict=True):
        vector = obs["vector"] if modality == "fusion" else obs
        base = clean["vector"] if modality == "fusion" else clean
        assert vector.shape[1] == 24 + len(sensors)
        np.testing.assert_array_equal(vector[:, :24], base)  # the flags add, they change nothing
        for k, sensor in enumerate(sensors):
            np.testing.assert_array_equal(vector[:, 24 + k], info[f"in_{sensor}_zone"].astype(np.float32))
    assert sum(f[:, 24:].sum() for f in (o["vector"] if modality == "fusion" else o for o in frames)) > 0
    check_env(DeniedNavEnv(modality=modality, image_size=16, health_flags=True, lidar_zone=3.0), skip_render_check=True)


def test_health_flags_need_a_vector():
    with pytest.raises(ValueError, match="health_flags needs a vector"):
        DeniedNavVectorEnv(modality="camera", health_flags=True)


def test_a_denial_preset_sets_the_effects_it_names():
    from deniednav.envs.config import EnvConfig

    fog = EnvConfig(modality="fusion", denial_preset="fog", lidar_zone=5.0, camera_zone=5.0)
    assert fog.effect("camera")[0] == "brightness_contrast" and fog.effect("lidar")[0] == "range_gaussian"
    assert fog.effect("goal") == EnvConfig().effect("goal")  # fog does not touch the goal vector
    _, infos = run(modality="fusion", denial_preset="glass_walls", lidar_zone=5.0)
    assert {str(v) for info in infos for v in info["lidar_denied_by"]} == {"", "dropout"}
    with pytest.raises(ValueError, match="denial_preset='smog' is not allowed: unknown denial preset 'smog'"):
        EnvConfig(denial_preset="smog")


@functools.cache
def clean_run(modality):
    return run(modality=modality)


@pytest.mark.parametrize("sensor, name", [(e.sensor.value, e.name) for e in EFFECTS])
def test_every_effect_named_without_parameters_acts_inside_its_zone(sensor, name):
    """A bare effect name is a real denial: no default is the identity (issue 19: brightness_contrast was)."""
    modality = "camera" if sensor == "camera" else "lidar"
    clean, _ = clean_run(modality)
    denied, infos = run(modality=modality, **{f"{sensor}_zone": 7.0, f"{sensor}_effect": name})
    changed = inside = 0
    for c, d, info in zip(clean, denied, infos, strict=True):
        rows = info[f"in_{sensor}_zone"]
        inside += rows.sum()
        part = slice(0, 2) if sensor == "goal" else slice(4, None) if sensor == "lidar" else slice(None)
        changed += (c[rows][:, part] != d[rows][:, part]).reshape(rows.sum(), -1).any(axis=1).sum()
    assert inside > 10 and changed > inside / 2, (inside, changed)

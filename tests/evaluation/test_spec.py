"""The evaluation spec: validation, conditions built from the training task, pure episode seeds."""

import re

import pytest

from deniednav.envs.config import EnvConfig
from deniednav.evaluation.protocol import conditions
from deniednav.evaluation.spec import EvalSpec, episode_seed


def test_defaults_are_the_protocol():
    spec = EvalSpec()
    assert spec.zones == (0.0, 3.0, 5.0, 7.0) and spec.episodes == 100 and spec.repeats == 5 and spec.deterministic


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"zones": ()}, "zones must be a non-empty tuple"),
        ({"zones": (0.0, -3.0)}, "zones must be finite numbers >= 0"),
        ({"zones": (3.0, 3.0)}, "must not repeat"),
        ({"denied": "radar"}, "denied='radar' is not allowed"),
        ({"episodes": 0}, r"episodes must be an integer in \[1, 1000000\]"),
        ({"repeats": 1.5}, r"repeats must be an integer in \[1, 10000\]"),
        ({"seed": -1}, r"seed must be an integer in \[0, 4294967295\]"),
        ({"episodes": 10**9}, r"episodes must be an integer in \[1, 1000000\], got 1000000000"),
    ],
)
def test_bad_specs_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        EvalSpec(**kwargs)


def test_from_kwargs_names_unknown_arguments_and_accepts_lists():
    assert EvalSpec.from_kwargs(zones=[0, 3]).zones == (0.0, 3.0)
    with pytest.raises(TypeError, match="unknown evaluation argument"):
        EvalSpec.from_kwargs(zone=3)


@pytest.mark.parametrize(("modality", "lidar", "camera"), [("lidar", 5, 0), ("camera", 0, 5), ("fusion", 5, 5)])
def test_the_zone_denies_the_policys_sensor(modality, lidar, camera):
    trained = EnvConfig(modality=modality, lidar_zone=3.0, goal="static", image_size=32)
    config = EvalSpec().condition(trained, 5.0)
    assert (config.lidar_zone, config.camera_zone) == (lidar, camera)
    assert config.goal == "static" and config.map == "td3" and config.image_size == 32  # as trained


def test_spec_overrides_map_goal_placement_and_effects():
    spec = EvalSpec(
        map="empty",
        goal="random",
        zone_placement="static",
        zone_center=(1.0, 2.0),
        lidar_effect="range_gaussian",
        lidar_effect_std=1.0,
        denied="both",
    )
    config = spec.condition(EnvConfig(goal="static"), 3.0)
    assert (config.map, config.goal, config.zone_placement, config.zone_center) == (
        "empty",
        "random",
        "static",
        (1.0, 2.0),
    )
    assert (config.lidar_effect, config.lidar_effect_std, config.camera_zone) == ("range_gaussian", 1.0, 3.0)


def test_a_zone_larger_than_the_map_is_refused():
    with pytest.raises(ValueError, match="lidar"):
        conditions(EvalSpec(zones=(0.0, 12.0)), EnvConfig())


def test_unknown_map_or_effect_is_refused():
    with pytest.raises((ValueError, FileNotFoundError), match="nowhere"):
        conditions(EvalSpec(map="nowhere"), EnvConfig())
    with pytest.raises(ValueError, match="lidar_effect"):
        conditions(EvalSpec(lidar_effect="fog"), EnvConfig())


def test_episode_seed_is_a_pure_function_of_its_arguments():
    assert episode_seed(0, 1, 2) == episode_seed(0, 1, 2)
    assert len({episode_seed(0, 1, 2), episode_seed(0, 2, 1), episode_seed(1, 1, 2), episode_seed(0, 1)}) == 4


@pytest.mark.parametrize("modality", ["lidar", "fusion"])
def test_a_goal_denied_condition_puts_the_zone_on_the_goal_vector_alone(modality):
    trained = EnvConfig(
        modality=modality, lidar_zone=3.0, camera_zone=3.0 if modality == "fusion" else 0.0, image_size=32
    )
    spec = EvalSpec(denied="goal", goal_effect="goal_noise(distance_std=2, angle_std=1)")
    config = spec.condition(trained, 5.0)
    assert (config.goal_zone, config.lidar_zone, config.camera_zone) == (5.0, 0.0, 0.0)
    assert config.goal_effect == "goal_noise(distance_std=2, angle_std=1)" and spec.denied_sensor(modality) == "goal"
    assert EvalSpec(denied="goal").condition(EnvConfig(goal_effect="goal_freeze"), 3.0).goal_effect == "goal_freeze"


def test_only_the_denied_sensors_zone_is_on():
    trained = EnvConfig(goal_zone=3.0, goal_effect="goal_freeze")  # trained with a goal zone
    config = EvalSpec().condition(trained, 5.0)
    assert (config.lidar_zone, config.goal_zone, config.goal_effect) == (5.0, 0.0, "goal_freeze")


def test_the_goal_vector_of_a_camera_policy_cannot_be_denied():
    with pytest.raises(ValueError, match="camera modality's observations do not carry"):
        EvalSpec(denied="goal").condition(EnvConfig(modality="camera", image_size=32), 3.0)


@pytest.mark.parametrize(
    ("field", "text", "message"),
    [
        ("goal_effect", "fog", "goal_effect='fog' is not allowed: unknown goal effect 'fog'"),
        ("goal_effect", "goal_noise(range=2)", "goal_effect='goal_noise(range=2)' is not allowed: unknown parameter"),
        ("goal_effect", "goal_noise(distance_std=-1)", "distance_std must be a number in"),
        ("goal_effect", 3, "goal_effect=3 is not allowed: a goal effect is NAME or NAME"),
        ("goal_effect", "dropout", "goal_effect='dropout' is not allowed"),  # a Lidar effect, not a goal one
        ("lidar_effect", "fog", "lidar_effect='fog' is not allowed"),
        ("camera_effect", "jpeg(quality=500)", "camera_effect='jpeg(quality=500)' is not allowed"),
    ],
)
def test_effects_are_checked_when_the_spec_is_made(field, text, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        EvalSpec(**{field: text})
    with pytest.raises(ValueError, match=re.escape(message)):
        EvalSpec.from_kwargs(**{field: text})


def test_goal_effect_round_trips_through_plain_data():
    spec = EvalSpec.from_kwargs(denied="goal", goal_effect="goal_freeze", zones=[0, 5])
    assert EvalSpec.from_kwargs(**spec.to_dict()) == spec and spec.to_dict()["goal_effect"] == "goal_freeze"


def test_an_effect_the_spec_sets_applies_over_the_training_preset():
    jammed = EnvConfig(denial_preset="gnss_jamming")
    config = EvalSpec(denied="goal", goal_effect="goal_freeze").condition(jammed, 3.0)
    assert config.effect("goal")[0] == "goal_freeze" and config.denial_preset == ""  # not the preset's goal_noise
    fog = EnvConfig(modality="fusion", image_size=32, denial_preset="fog")
    config = EvalSpec(lidar_effect="dropout").condition(fog, 3.0)
    assert config.effect("lidar")[0] == "dropout" and config.effect("camera") == fog.effect("camera")  # kept
    assert config.camera_effect == "brightness_contrast(brightness=0.25, contrast=0.35)"  # written out
    glass = EnvConfig(denial_preset="glass_walls")  # touches the Lidar only: a camera effect leaves it alone
    assert EvalSpec(camera_effect="jpeg").condition(glass, 3.0).denial_preset == "glass_walls"
    assert EvalSpec(denied="goal").condition(jammed, 3.0).denial_preset == "gnss_jamming"  # nothing overridden

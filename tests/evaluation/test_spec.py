"""The evaluation spec: validation, conditions built from the training task, pure episode seeds."""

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
        ({"episodes": 0}, "episodes must be an integer >= 1"),
        ({"repeats": 1.5}, "repeats must be an integer >= 1"),
        ({"seed": -1}, "seed must be an integer >= 0"),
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
    spec = EvalSpec(map="empty", goal="random", zone_placement="static", zone_center=(1.0, 2.0),
                    lidar_effect="range_gaussian", lidar_effect_std=1.0, denied="both")  # fmt: skip
    config = spec.condition(EnvConfig(goal="static"), 3.0)
    assert (config.map, config.goal, config.zone_placement, config.zone_center) == ("empty", "random", "static",
                                                                                   (1.0, 2.0))  # fmt: skip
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

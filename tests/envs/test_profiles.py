"""Task profiles: named bundles of EnvConfig values, the defaults, and what a field given beside one does."""

import dataclasses

import gymnasium as gym
import pytest

import deniednav  # noqa: F401
from deniednav import EnvConfig
from deniednav.cli.flags import given_fields
from deniednav.envs.profiles import DEFAULT_PROFILE, PROFILES


def test_the_defaults_are_the_default_profile():
    defaults = {f.name: f.default for f in dataclasses.fields(EnvConfig)}
    assert DEFAULT_PROFILE == "reference"
    assert {k: defaults[k] for k in PROFILES[DEFAULT_PROFILE]} == PROFILES[DEFAULT_PROFILE]
    assert EnvConfig().profile == "reference"


def test_every_profile_sets_the_same_fields():
    fields = {f.name for f in dataclasses.fields(EnvConfig)}
    keys = {name: set(values) for name, values in PROFILES.items()}
    assert len({frozenset(k) for k in keys.values()}) == 1
    assert keys[DEFAULT_PROFILE] <= fields


def test_a_profile_sets_its_fields_and_a_field_given_beside_it_wins():
    strict = EnvConfig.from_kwargs(profile="strict")
    assert (strict.dt, strict.goal_reference, strict.profile) == (0.2, "spawn", "strict")
    mixed = EnvConfig.from_kwargs(profile="strict", dt=0.4)
    assert (mixed.dt, mixed.goal_reference, mixed.profile) == (0.4, "spawn", "custom")
    assert EnvConfig.from_kwargs(dt=0.2, goal_reference="spawn").profile == "strict"


def test_an_unknown_profile_names_the_profiles_there_are():
    with pytest.raises(ValueError, match=r"profile='gazebo' is not allowed; choose one of \['reference', 'strict'\]"):
        EnvConfig.from_kwargs(profile="gazebo")


def test_the_gymnasium_ids_take_a_profile():
    assert gym.make("deniednav/Lidar-v0").unwrapped.vector.config.profile == "reference"
    env = gym.make("deniednav/Lidar-v0", profile="strict")
    assert env.unwrapped.vector.config.dt == 0.2
    vec = gym.make_vec(
        "deniednav/Camera-v0", num_envs=2, vectorization_mode="vector_entry_point", profile="strict", image_size=16
    )
    assert vec.config.goal_reference == "spawn"


def test_the_command_line_takes_a_profile():
    import argparse

    from deniednav.cli.flags import add_dataclass_arguments

    parser = argparse.ArgumentParser()
    add_dataclass_arguments(parser, EnvConfig)
    ns = parser.parse_args(["--profile", "strict", "--lidar-zone", "3"])
    kwargs = given_fields(EnvConfig, ns)
    assert kwargs == {"profile": "strict", "lidar_zone": 3.0}
    assert EnvConfig.from_kwargs(**kwargs).profile == "strict"

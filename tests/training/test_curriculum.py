"""The curriculum: training zones grow from nothing to their side over ``curriculum_steps``."""

import numpy as np
import pytest

from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.sensors.kinds import SENSORS, Sensor
from deniednav.training.train import train

from ..support.tiny import tiny_config


def test_zone_scale_shrinks_every_zone_and_is_checked():
    env = DeniedNavVectorEnv(num_envs=64, lidar_zone=6.0, camera_zone=4.0, goal_zone=2.0)
    env.reset(seed=0)
    full = env.zone_flags()[0].sum()
    env.set_zone_scale(0.5)
    assert tuple(env.world.square_side(s) for s in SENSORS) == (3.0, 2.0, 1.0)
    env.set_zone_scale(0.0)
    assert env.world.zones[Sensor.LIDAR].square is None and not env.zone_flags()[0].any()
    env.set_zone_scale(1.0)
    assert env.world.square_side(Sensor.LIDAR) == 6.0 and env.zone_flags()[0].sum() == full
    with pytest.raises(ValueError, match=r"scale must be a number in \[0, 1\]"):
        env.set_zone_scale(1.5)


def test_the_sb3_adapter_forwards_only_batch_methods():
    env = DeniedNavSB3VecEnv(tiny_config().env, 2)
    assert env.env_method("set_zone_scale", 0.25) == [None, None]
    with pytest.raises(AttributeError, match="no per-environment method 'reset'"):
        env.env_method("reset")
    env.close()


def test_training_grows_the_zones_to_full_size(tmp_path, monkeypatch):
    scales = []
    original = DeniedNavVectorEnv.set_zone_scale

    def spy(self, scale):
        scales.append(scale)
        original(self, scale)

    monkeypatch.setattr(DeniedNavVectorEnv, "set_zone_scale", spy)
    config = tiny_config(
        "ppo", steps=512, out=tmp_path / "run", checkpoint_every=512, curriculum_steps=256, env={"lidar_zone": 4.0}
    )
    train(config, progress=False)
    assert scales[0] == 0.0 and scales[-1] == 1.0
    assert np.all(np.diff(scales) > 0) and len(scales) > 3


def test_curriculum_is_refused_for_dreamerv3():
    from deniednav.training.config import make_train_config

    with pytest.raises(ValueError, match="curriculum_steps is for the SB3 algorithms"):
        make_train_config("dreamerv3", "lidar", steps=100, preset="smoke", curriculum_steps=50)


def test_a_delayed_curriculum_trains_as_the_clean_run_until_it_starts(tmp_path):
    clean = train(tiny_config("ppo", steps=512, out=tmp_path / "clean", checkpoint_every=512), progress=False)
    late = tiny_config(
        "ppo",
        steps=512,
        out=tmp_path / "late",
        checkpoint_every=512,
        curriculum_steps=128,
        curriculum_start=512,
        env={"lidar_zone": 6.0, "lidar_effect": "dropout(probability=1)"},
    )
    assert [late.zone_scale(s) for s in (0, 512, 544, 640, 900)] == [0.0, 0.0, 0.25, 1.0, 1.0]
    delayed = train(late, progress=False)
    episodes = [(path / "episodes.csv").read_text() for path in (clean, delayed)]
    assert episodes[0] == episodes[1] and episodes[0].count("\n") > 10  # the same episodes, step for step


def test_a_delayed_curriculum_needs_a_curriculum():
    with pytest.raises(ValueError, match="curriculum_start delays a curriculum: it needs curriculum_steps > 0"):
        tiny_config("ppo", curriculum_start=100, env={"lidar_zone": 3.0})

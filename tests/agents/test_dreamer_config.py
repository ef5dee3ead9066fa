"""The sheeprl configuration composed for each preset and modality, and the checks on sheeprl and its options."""

import sys
from importlib import metadata

import pytest

from deniednav.agents.dreamer import requirement
from deniednav.agents.dreamer.config import IMAGE_KEY, VECTOR_KEY, compose_run, resolve
from deniednav.agents.dreamer.requirement import SheeprlMissing, check_version, sheeprl_version
from deniednav.experiments.config import make_train_config

SIZES = {"paper": ("S", 512), "cpu": ("XS", 256), "smoke": ("XS", 16)}
"""The model size of each preset and the recurrent state size that goes with it."""


def composed(preset, modality, steps=12_000, seed=7, **params):
    config = make_train_config("dreamerv3", modality, steps=steps, preset=preset, seed=seed, params=params)
    return config, compose_run(config.params, config.env, steps=steps, seed=seed, checkpoint_every=500)


@pytest.mark.parametrize("preset", ["paper", "cpu", "smoke"])
@pytest.mark.parametrize("modality", ["lidar", "camera", "fusion"])
def test_composed_config_has_the_keys_that_matter(preset, modality):
    config, cfg = composed(preset, modality)
    cnn = [IMAGE_KEY] if modality != "lidar" else []
    mlp = [VECTOR_KEY] if modality != "camera" else []
    assert list(cfg.algo.cnn_keys.encoder) == cnn and list(cfg.algo.cnn_keys.decoder) == cnn
    assert list(cfg.algo.mlp_keys.encoder) == mlp and list(cfg.algo.mlp_keys.decoder) == mlp
    assert cfg.algo.name == "dreamer_v3"
    size, recurrent = SIZES[preset]
    assert cfg.algo.world_model.recurrent_model.recurrent_state_size == recurrent, size
    assert cfg.algo.total_steps == 12_000 and cfg.seed == 7
    assert cfg.env.num_envs == config.params.n_envs
    assert cfg.algo.per_rank_batch_size == config.params.batch_size
    assert cfg.algo.per_rank_sequence_length == config.params.sequence_length
    assert cfg.algo.replay_ratio == config.params.replay_ratio
    assert cfg.algo.normalize_actions is True and cfg.algo.run_test is False
    if modality != "lidar":
        assert cfg.env.screen_size == config.env.image_shape[0] == {"paper": 64, "cpu": 64, "smoke": 32}[preset]


def test_paper_preset_is_sheeprls_default_recipe():
    config, cfg = composed("paper", "camera")
    assert config.params.size == "S" and not config.params.sheeprl
    assert config.env.goal == "random"  # the paper's DreamerV3 camera runs had random goals
    assert (cfg.algo.replay_ratio, cfg.algo.per_rank_batch_size, cfg.algo.per_rank_sequence_length) == (1, 16, 64)
    assert cfg.algo.world_model.optimizer.lr == 1e-4 and cfg.algo.actor.optimizer.lr == 3e-5
    assert cfg.algo.dense_units == 512 and cfg.algo.mlp_layers == 2  # sheeprl's dreamer_v3_S


def test_extra_sheeprl_options_are_composed_after_the_presets():
    config = make_train_config("dreamerv3", "lidar", steps=100, preset="smoke",
                               params={"sheeprl": ("algo.world_model.kl_free_nats=0.5",)})  # fmt: skip
    assert config.params.sheeprl[-1] == "algo.world_model.kl_free_nats=0.5" and len(config.params.sheeprl) > 1
    cfg = compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50)
    assert cfg.algo.world_model.kl_free_nats == 0.5 and cfg.algo.dense_units == 16


def test_unknown_sheeprl_option_is_named():
    config = make_train_config("dreamerv3", "lidar", steps=100, preset="smoke",
                               params={"sheeprl": ("algo.world_model.kl_free_nat=0.5", "algo.horizon_x=3")})
    with pytest.raises(ValueError, match=r"sheeprl does not know \['algo.world_model.kl_free_nat=0.5', "
                                         r"'algo.horizon_x=3'\]"):  # fmt: skip
        compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50)


@pytest.mark.parametrize(("option", "hint"), [
    ("algo.per_rank_batch_size=4", "--hp batch_size=VALUE"), ("seed=3", "--seed"),
    ("env.num_envs=2", "the environment flags"), ("fabric.callbacks=[]", "deniednav fixes it"),
    ("algo.normalize_actions=False", "deniednav fixes it"), ("buffer.memmap=True", "deniednav fixes it"),
])  # fmt: skip
def test_options_deniednav_sets_are_refused(option, hint):
    config = make_train_config("dreamerv3", "lidar", steps=100, preset="smoke", params={"sheeprl": (option,)})
    with pytest.raises(ValueError, match=f"deniednav sets .*{hint}"):
        compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50)


def test_values_sheeprl_refuses_are_errors_before_anything_runs():
    config = make_train_config("dreamerv3", "lidar", steps=100, preset="smoke",
                               params={"sheeprl": ("float32_matmul_precision=low",)})  # fmt: skip
    with pytest.raises(ValueError, match="Invalid value 'low'"):
        resolve(compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50))
    config = make_train_config("dreamerv3", "lidar", steps=100, preset="smoke",
                               params={"sheeprl": ("algo.world_model.kl_free_nats=${algo.no_such_key}",)})  # fmt: skip
    with pytest.raises(ValueError, match="does not resolve"):
        resolve(compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50))


def test_bad_dreamer_params_are_named():
    with pytest.raises(ValueError, match="not a sheeprl DreamerV3 size"):
        make_train_config("dreamerv3", "lidar", steps=100, params={"size": "XXL"})
    with pytest.raises(ValueError, match="KEY=VALUE"):
        make_train_config("dreamerv3", "lidar", steps=100, params={"sheeprl": ("algo.horizon",)})
    with pytest.raises(ValueError, match="replay_ratio must be a positive"):
        make_train_config("dreamerv3", "lidar", steps=100, params={"replay_ratio": 0})
    config = make_train_config("dreamerv3", "camera", steps=100, env={"image_size": 48})
    with pytest.raises(ValueError, match="power-of-two side"):
        compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50)


def test_sheeprl_version_checks():
    assert sheeprl_version() == metadata.version("sheeprl")
    assert check_version("0.8.9") == "0.8.9"
    for old in ("0.5.7", "0.8.2", "1.0.0", "dev"):
        with pytest.raises(SheeprlMissing, match=rf"sheeprl 0\.8\.x from 0\.8\.4 on, but {old} is installed: pip"):
            check_version(old)


def test_sheeprl_that_cannot_be_imported_is_named(monkeypatch):
    monkeypatch.setitem(sys.modules, "sheeprl", None)
    with pytest.raises(SheeprlMissing, match="installed but cannot be imported"):
        sheeprl_version()


def test_missing_sheeprl_says_what_to_install(monkeypatch):
    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(requirement.metadata, "version", missing)
    with pytest.raises(SheeprlMissing, match=r"pip install 'sheeprl==0\.8\.4' 'torch==2\.13\.0'"):
        sheeprl_version()

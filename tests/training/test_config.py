"""Training configs: presets as data, overrides, validation, and the YAML round trip."""

import pytest

from deniednav.agents.params import ALGORITHMS, PPOParams, RecurrentPPOParams, TD3Params
from deniednav.training.config import TrainConfig, make_train_config
from deniednav.training.presets import PRESETS


def test_paper_preset_is_spec_5():
    td3 = make_train_config("td3", "lidar", steps=10, preset="paper").params
    assert isinstance(td3, TD3Params)
    assert (
        td3.learning_rate,
        td3.batch_size,
        td3.buffer_size,
        td3.learning_starts,
        td3.tau,
        td3.gamma,
        td3.action_noise_sigma,
        td3.net_arch,
        td3.n_envs,
    ) == (3e-4, 16384, 1_000_000, 5000, 0.005, 0.99, 0.3, (400, 300), 1)
    td3c = make_train_config("td3", "camera", steps=10, preset="paper")
    assert (td3c.params.batch_size, td3c.params.buffer_size, td3c.params.learning_starts) == (256, 1000, 2500)
    ppo = make_train_config("ppo", "lidar", steps=10, preset="paper").params
    # n_steps 2048: the rollout of the paper's PPO Lidar runs (docs/fidelity.md), not the release's 256
    assert (ppo.learning_rate, ppo.n_steps, ppo.batch_size, ppo.net_arch, ppo.n_envs) == (3e-3, 2048, 256, (64, 64), 1)
    ppoc = make_train_config("ppo", "camera", steps=10, preset="paper")
    assert ppoc.params.learning_rate == 3e-4 and ppoc.env.image_size == 160
    assert (ppoc.params.n_steps, ppoc.params.batch_size) == (256, 256)
    rppo = make_train_config("recurrent_ppo", "lidar", steps=10, preset="paper").params
    assert isinstance(rppo, RecurrentPPOParams) and (rppo.lstm_hidden_size, rppo.n_lstm_layers) == (256, 1)
    assert rppo.learning_rate == 3e-3 and (rppo.n_steps, rppo.batch_size) == (2048, 256)
    rppoc = make_train_config("recurrent_ppo", "camera", steps=10, preset="paper").params
    assert (rppoc.n_steps, rppoc.batch_size) == (256, 256)


def test_every_preset_entry_builds():
    for preset, table in PRESETS.items():
        for algo, kind in table:
            config = make_train_config(algo, "lidar" if kind == "vector" else "camera", steps=10, preset=preset)
            assert config.preset == preset


def test_every_preset_covers_every_algorithm_and_sensor_kind():
    for preset, table in PRESETS.items():
        assert set(table) == {(algo, kind) for algo in ALGORITHMS for kind in ("vector", "image")}, preset


def test_dreamer_config_round_trips_with_its_sheeprl_options(tmp_path):
    config = make_train_config(
        "dreamerv3", "fusion", steps=100, preset="smoke", params={"sheeprl": ("algo.world_model.kl_free_nats=0.5",)}
    )
    config.save(tmp_path / "config.yaml")
    assert TrainConfig.load(tmp_path / "config.yaml") == config


def test_cpu_preset_uses_64_pixel_images_and_batched_envs():
    config = make_train_config("ppo", "camera", steps=10, preset="cpu")
    assert config.env.image_size == 64 and config.params.n_envs > 1


def test_paper_goal_mode_per_modality_and_override():
    assert make_train_config("ppo", "lidar", steps=1).env.goal == "random"
    assert make_train_config("ppo", "camera", steps=1).env.goal == "static"
    assert make_train_config("ppo", "camera", steps=1, env={"goal": "random"}).env.goal == "random"


def test_overrides_win_over_the_preset():
    config = make_train_config(
        "ppo",
        "lidar",
        steps=1,
        preset="paper",
        params={"learning_rate": 3e-5, "n_envs": 4},
        env={"lidar_zone": 3.0, "image_size": 48},
    )
    assert config.params.learning_rate == 3e-5 and config.params.n_envs == 4 and config.params.n_steps == 2048
    assert config.env.lidar_zone == 3.0 and config.env.image_size == 48


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"algo": "sac"}, "unknown algorithm 'sac'"),
        ({"modality": "sonar"}, "unknown modality 'sonar'"),
        ({"preset": "gpu"}, "unknown preset 'gpu'"),
        ({"params": {"learning_rate": 0.0}}, "learning_rate must be a positive"),
        ({"params": {"learning_rate": -3e-4}}, "learning_rate must be a positive"),
        ({"params": {"batch_sizes": 4}}, "unknown ppo hyper-parameter"),
        ({"params": {"buffer_size": 10}}, "unknown ppo hyper-parameter"),
        ({"steps": 0}, r"steps must be an integer in \[1, "),
        ({"steps": -5}, r"steps must be an integer in \[1, "),
        ({"env": {"lidar_zone": -1.0}}, "lidar_zone must be >= 0"),
        ({"params": {"net_arch": ()}}, "net_arch"),
    ],
)
def test_bad_input_names_what_is_wrong(kwargs, message):
    args = {"algo": "ppo", "modality": "lidar", "steps": 100, **kwargs}
    with pytest.raises(ValueError, match=message):
        make_train_config(args.pop("algo"), args.pop("modality"), **args)


def test_yaml_round_trip(tmp_path):
    config = make_train_config(
        "recurrent_ppo",
        "fusion",
        steps=1000,
        seed=3,
        params={"net_arch": [32, 32]},
        env={"camera_zone": 3.0},
        out=str(tmp_path / "r"),
    )
    config.save(tmp_path / "c.yaml")
    again = TrainConfig.load(tmp_path / "c.yaml")
    assert again == config and again.params.net_arch == (32, 32)


def test_broken_yaml_is_a_clear_error(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("algo: ppo\nenv: {modality: lidar}\nparams: {learning_rat: 1}\nsteps: 10\n")
    with pytest.raises(ValueError, match=r"c.yaml is not a valid training config.*learning_rat"):
        TrainConfig.load(path)
    path.write_text("algo: [unclosed\n")
    with pytest.raises(ValueError, match="not a valid training config"):
        TrainConfig.load(path)


def test_params_class_must_match_algorithm():
    config = make_train_config("ppo", "lidar", steps=1)
    with pytest.raises(ValueError, match=r"algo .td3. needs TD3Params, got PPOParams"):
        TrainConfig(algo="td3", env=config.env, params=PPOParams(), steps=1)


def test_a_config_written_before_goal_reference_keeps_its_spawn_goals(tmp_path):
    """Run directories written before the reference profile hold every field but goal_reference: they trained and
    resume with goals 4 m from the spawn, at the dt they name."""
    config = make_train_config("ppo", "lidar", steps=100, preset="smoke", env={"profile": "strict"})
    data = config.to_dict()
    del data["env"]["goal_reference"]
    assert TrainConfig.from_dict(data).env.profile == "strict"
    current = make_train_config("ppo", "lidar", steps=100, preset="smoke").to_dict()
    assert TrainConfig.from_dict(current).env.goal_reference == "previous_pose"
    partial = {**current, "env": {"modality": "lidar", "dt": 0.4}}  # a partial env takes the defaults
    assert TrainConfig.from_dict(partial).env.goal_reference == "previous_pose"


@pytest.mark.parametrize(
    ("run", "message"),
    [
        ({"steps": 10**13}, r"steps must be an integer in \[1, 1000000000000\]"),
        ({"checkpoint_every": 10**13}, r"checkpoint_every must be an integer in \[1, "),
        ({"eval_every": 10**30}, r"eval_every must be an integer in \[0, "),
        ({"eval_episodes": 10**7}, r"eval_episodes must be an integer in \[1, 1000000\]"),
        ({"curriculum_steps": 10**13}, r"curriculum_steps must be an integer in \[0, "),
    ],
)
def test_counts_of_a_run_have_upper_bounds(run, message):
    steps = run.pop("steps", 1000)
    with pytest.raises(ValueError, match=message):
        make_train_config("ppo", steps=steps, **run)

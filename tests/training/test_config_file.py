"""Training from a config file with overrides (``--config``), and each preset's default length."""

import argparse
import dataclasses
import re

import pytest

from deniednav.agents.params import ALGORITHMS
from deniednav.cli.main import build_parser
from deniednav.cli.train import _new_config
from deniednav.training.config import TrainConfig, load_train_config, make_train_config
from deniednav.training.presets import PRESET_NOTES, PRESET_STEPS, PRESETS, SMOKE_STEPS


def _cli_config(*args):
    """The config ``deniednav train ARGS`` would train (the function the command calls), without training."""
    return _new_config(build_parser().parse_args(["train", *args]))


def test_a_saved_config_gives_back_its_run_and_flags_override_it(tmp_path):
    saved = make_train_config(
        "ppo",
        "lidar",
        steps=3000,
        preset="smoke",
        seed=4,
        env={"lidar_zone": 3.0},
        params={"learning_rate": 1e-3, "target_kl": 0.02},
        eval_every=1000,
        out=str(tmp_path / "a"),
    )
    saved.save(tmp_path / "config.yaml")
    assert load_train_config(tmp_path / "config.yaml") == saved == TrainConfig.load(tmp_path / "config.yaml")
    config = _cli_config(
        "--config",
        str(tmp_path / "config.yaml"),
        "--steps",
        "600",
        "--seed",
        "7",
        "--out",
        str(tmp_path / "b"),
        "--lidar-zone",
        "5",
        "--lr",
        "3e-4",
        "--hp",
        "use_sde=true",
        "--hp",
        "n_epochs=3",
        "--eval-every",
        "0",
    )
    expected = dataclasses.replace(
        saved,
        steps=600,
        seed=7,
        out=str(tmp_path / "b"),
        eval_every=0,
        env=dataclasses.replace(saved.env, lidar_zone=5.0),
        params=dataclasses.replace(
            saved.params, learning_rate=3e-4, n_epochs=3, sb3_kwargs={"target_kl": 0.02, "use_sde": True}
        ),
    )
    assert config == expected
    python = load_train_config(
        tmp_path / "config.yaml",
        steps=600,
        seed=7,
        out=str(tmp_path / "b"),
        eval_every=0,
        env={"lidar_zone": 5.0},
        params={"learning_rate": 3e-4, "use_sde": True, "n_epochs": 3},
    )
    assert python == expected


def test_a_hand_written_config_starts_from_its_preset(tmp_path):
    file = tmp_path / "mine.yaml"
    file.write_text("algo: ppo\npreset: cpu\nenv: {modality: camera, camera_zone: 3}\nparams: {use_sde: true}\n")
    config = load_train_config(file)
    preset = make_train_config("ppo", "camera", preset="cpu", env={"camera_zone": 3.0}, params={"use_sde": True})
    assert config == preset and config.steps == PRESET_STEPS["cpu"][("ppo", "image")]
    assert config.env.image_size == 64 and config.env.goal == "static" and config.params.n_envs == 16


def test_dreamer_options_of_a_saved_config_are_not_doubled(tmp_path):
    saved = make_train_config(
        "dreamerv3", "lidar", steps=100, preset="smoke", params={"sheeprl": ("algo.unimix=0.02",)}
    )
    saved.save(tmp_path / "config.yaml")
    assert load_train_config(tmp_path / "config.yaml") == saved
    more = load_train_config(tmp_path / "config.yaml", params={"sheeprl": ("algo.unimix=0.03",)})
    assert more.params.sheeprl == (*saved.params.sheeprl, "algo.unimix=0.03")


def test_a_profile_override_replaces_the_fields_of_the_file_it_sets(tmp_path):
    make_train_config("ppo", steps=10).save(tmp_path / "config.yaml")  # the reference profile's dt
    strict = load_train_config(tmp_path / "config.yaml", env={"profile": "strict"})
    assert strict.env == make_train_config("ppo", steps=10, env={"profile": "strict"}).env


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("- a\n- b\n", r"not a deniednav training config: it holds list"),
        ("n_timesteps: 1e6\npolicy: MlpPolicy\n", r"not a deniednav training config: unknown keys \['n_timesteps'"),
        ("env: {}\nparams: {}\n", r"it names no algo"),
        ("algo: ppo\nenv: [1]\n", r"env must be a mapping"),
        ("algo: ppo\nparams: {seed: 3}\n", r"mine.yaml: seed is set by deniednav: use --seed"),
        ("algo: ppo\nparams: !!python/object/apply:os.system [echo hi]\n", r"not plain YAML data"),
        ("algo: [unclosed\n", r"not plain YAML data"),
        ("algo: sac\n", r"unknown algorithm 'sac'"),
    ],
)
def test_a_file_that_is_not_a_deniednav_config_is_refused_naming_the_problem(tmp_path, text, message):
    file = tmp_path / "mine.yaml"
    file.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_train_config(file)


def test_missing_file_directory_and_binary_file_are_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="no training config file at"):
        load_train_config(tmp_path / "none.yaml")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "config.yaml").write_text("algo: ppo\n")
    with pytest.raises(ValueError, match=r"is a directory, not a training config file \(the run's config is"):
        load_train_config(tmp_path / "run")
    (tmp_path / "model.zip").write_bytes(b"PK\x03\x04\xff\xfe\x00")
    with pytest.raises(ValueError, match="is not a text file"):
        load_train_config(tmp_path / "model.zip")


def test_the_file_is_the_start_another_algo_or_preset_is_refused(tmp_path):
    make_train_config("ppo", steps=10, preset="smoke").save(tmp_path / "config.yaml")
    with pytest.raises(ValueError, match=r"algo 'td3': .* is a 'ppo' config"):
        _cli_config("--config", str(tmp_path / "config.yaml"), "--algo", "td3")
    with pytest.raises(ValueError, match=r"preset 'cpu': .* is a 'smoke' config"):
        _cli_config("--config", str(tmp_path / "config.yaml"), "--preset", "cpu")
    assert _cli_config("--config", str(tmp_path / "config.yaml"), "--algo", "ppo", "--preset", "smoke").steps == 10


def test_config_and_resume_together_are_refused(tmp_path, capsys):
    from deniednav.cli.main import main

    assert main(["train", "--config", str(tmp_path / "c.yaml"), "--resume", str(tmp_path)]) == 2
    assert "--config and --resume do not go together" in capsys.readouterr().err


def test_each_preset_has_a_default_length_that_the_cli_uses_without_steps():
    assert set(PRESET_STEPS) == set(PRESETS)
    for preset, table in PRESETS.items():
        assert set(PRESET_STEPS[preset]) == set(table), preset
    assert make_train_config("dreamerv3", "camera", preset="smoke").steps == SMOKE_STEPS == 512
    assert make_train_config("ppo", "lidar", preset="cpu").steps == 500_000
    assert make_train_config("td3", "camera", preset="cpu").steps == 100_000
    assert make_train_config("ppo", "lidar", preset="paper").steps == 500_000
    assert make_train_config("ppo", preset="smoke", steps=64).steps == 64
    assert _cli_config("--algo", "ppo", "--preset", "smoke").steps == 512
    assert _cli_config("--algo", "td3").steps == 100_000  # cpu, the Lidar
    assert "512 steps unless --steps" in PRESET_NOTES["smoke"]
    assert "ppo 500k or 150k on images" in PRESET_NOTES["cpu"]


def test_train_help_is_plain_language_with_choices_and_groups(capsys):
    parser = build_parser()
    train = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices["train"]
    groups = {g.title: g for g in train._action_groups}
    for title in ("training", "output"):
        for action in groups[title]._group_actions:
            assert not re.search(r"``|SPEC|:mod:|:func:|:class:", action.help), action.help
    flags = {a.dest: a for a in train._actions}
    assert flags["preset"].choices == sorted(PRESETS) and flags["algo"].choices == sorted(ALGORITHMS)
    with pytest.raises(SystemExit):
        parser.parse_args(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--preset {cpu,paper,smoke}" in text and "cuda:N" in text and "(512 steps unless --steps)" in text
    with pytest.raises(SystemExit):
        parser.parse_args(["train", "--algo", "ppo", "--device", "gpu"])
    assert "argument --device: must be auto" in capsys.readouterr().err

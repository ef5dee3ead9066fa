"""Tracking without training: the hyper-parameters for TensorBoard, W&B options and their refusals, provenance,
and the steps a run really trains."""

import shutil
import subprocess
import sys

import pytest
from stable_baselines3.common.callbacks import BaseCallback

from deniednav.provenance import git_state, provenance, provenance_comment, read_provenance
from deniednav.training.config import TrainConfig, make_train_config
from deniednav.training.prepare import write_config
from deniednav.training.steps import rounding_message, trained_steps
from deniednav.training.tracking import Tracking, as_tracking, hparam_values
from deniednav.training.train import train
from deniednav.version import __version__

from ..support.tiny import tiny_config


class Nothing(BaseCallback):
    def _on_step(self) -> bool:
        return True


def test_hparams_are_the_config_as_flat_scalars():
    values = hparam_values(tiny_config("ppo", steps=300))
    assert values["algo"] == "ppo" and values["steps"] == 300 and values["params.n_steps"] == 32
    config = tiny_config("ppo", steps=300)
    assert values["params.learning_rate"] == config.params.learning_rate and values["env.modality"] == "lidar"
    assert values["params.net_arch"] == "[16, 16]"  # a sequence as its text
    assert "out" not in values
    assert all(isinstance(v, (bool, int, float, str)) for v in values.values())


def test_tracking_options_are_checked():
    assert as_tracking("my-project") == Tracking("my-project") and as_tracking(None) is None
    assert Tracking("p", tags=["a", "b"]).tags == ("a", "b")
    with pytest.raises(ValueError, match=r"W&B mode 'cloud' is not allowed; choose one of \['online', 'offline'\]"):
        Tracking("p", mode="cloud")
    with pytest.raises(ValueError, match="non-empty"):
        Tracking(" ")
    with pytest.raises(TypeError, match="got int"):
        as_tracking(3)  # type: ignore[arg-type]


def test_tracking_without_wandb_names_the_extra_before_writing(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "wandb", None)  # import wandb raises ImportError
    out = tmp_path / "run"
    with pytest.raises(ImportError, match=r"pip install deniednav\[track\]"):
        train(tiny_config("ppo", out=out), progress=False, track="my-project")
    assert not out.exists()


def test_callbacks_are_refused_for_dreamer_and_when_not_sb3_callbacks(tmp_path):
    out = tmp_path / "run"
    dreamer = make_train_config("dreamerv3", "lidar", steps=100, preset="smoke", out=str(out))
    with pytest.raises(ValueError, match="dreamerv3 trains with sheeprl, which runs no Stable-Baselines3 callbacks"):
        train(dreamer, progress=False, callbacks=[Nothing()])
    with pytest.raises(TypeError, match="BaseCallback objects; got <built-in function print>"):
        train(tiny_config("ppo", out=out), progress=False, callbacks=[print])  # type: ignore[list-item]
    with pytest.raises(TypeError, match="a list of Stable-Baselines3 callbacks, got Nothing"):
        train(tiny_config("ppo", out=out), progress=False, callbacks=Nothing())  # type: ignore[arg-type]
    assert not out.exists()


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_git_state_of_a_checkout_a_copy_and_no_checkout(tmp_path):
    assert git_state(tmp_path) == (None, None)  # not a checkout
    repo, package = tmp_path / "repo", tmp_path / "repo" / "pkg"
    package.mkdir(parents=True)

    def git(*args):
        subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True)

    git("init", "-q")
    (package / "__init__.py").write_text("x = 1\n")
    assert git_state(package) == (None, None)  # inside a checkout that does not track it
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "one")
    commit, dirty = git_state(package)
    assert commit is not None and len(commit) == 40 and dirty is False
    (package / "__init__.py").write_text("x = 2\n")
    assert git_state(package) == (commit, True)


def test_config_yaml_carries_provenance_and_still_loads(tmp_path):
    config = tiny_config("ppo", steps=300)
    path = tmp_path / "config.yaml"
    write_config(config, path)
    assert TrainConfig.load(path) == config
    text = path.read_text()
    assert text.startswith(f"# written by deniednav {__version__}, ")
    assert read_provenance(text) == provenance() and provenance()["version"] == __version__
    assert read_provenance("algo: ppo\n") is None
    assert read_provenance("# written by deniednav 0.1.0, not from a git checkout\n") == {
        "version": "0.1.0",
        "commit": None,
        "dirty": None,
    }
    assert provenance_comment().endswith("\n") and provenance_comment().count("\n") == 1


@pytest.mark.parametrize(
    ("algo", "steps", "n_envs", "total", "says"),
    [
        ("ppo", 300, 4, 384, "stops only at the end of a rollout of 32 steps x 4 environments (128 steps)"),
        ("ppo", 256, 4, 256, None),
        ("recurrent_ppo", 129, 4, 256, "rollout of 32 steps x 4 environments"),
        ("td3", 301, 4, 304, "collects 4 steps between updates"),
        ("td3", 300, 4, 300, None),
        ("dreamerv3", 201, 4, 200, "steps its 4 environments together"),
    ],
)
def test_the_steps_a_run_really_trains_and_what_it_says(algo, steps, n_envs, total, says):
    if algo == "dreamerv3":
        config = make_train_config(algo, "lidar", steps=steps, preset="smoke", params={"n_envs": n_envs})
    else:
        config = tiny_config(algo, steps=steps)
    assert trained_steps(config) == total
    message = rounding_message(config)
    if says is None:
        assert message is None
    else:
        assert message is not None and says in message
        assert message.endswith(f"it trains {total} steps, not the {steps} asked for")


def test_the_rollout_of_the_20000_step_example():
    config = make_train_config("ppo", "lidar", steps=20_000, preset="cpu")
    unit = config.params.n_steps * config.params.n_envs  # type: ignore[attr-defined]
    assert trained_steps(config) == -(-20_000 // unit) * unit > 20_000
    assert f"it trains {trained_steps(config)} steps, not the 20000 asked for" in (rounding_message(config) or "")


def test_the_cli_says_in_one_line_how_to_install_the_track_extra(tmp_path, monkeypatch, capsys):
    from deniednav.cli.main import main

    monkeypatch.setitem(sys.modules, "wandb", None)
    out = tmp_path / "run"
    code = main(["train", "--algo", "ppo", "--preset", "smoke", "--track", "my-project", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "pip install deniednav[track]" in err
    assert not out.exists()

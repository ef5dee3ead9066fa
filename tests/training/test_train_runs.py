"""Run directories: determinism, stop and resume, refusing to overwrite, broken checkpoints, the CLI."""

import dataclasses
import json
import sys
import time

import pandas as pd
import pytest
import torch
from stable_baselines3.common.callbacks import BaseCallback

from deniednav.agents.builders import build_model
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.cli import main
from deniednav.training.backends import sb3_callback as callback_module
from deniednav.training.config import make_train_config
from deniednav.training.run_dir import RunDir
from deniednav.training.train import train

from ..support.killing import kill_after_checkpoint
from ..support.tiny import TINY_PARAMS, tiny_config


def stop_at(monkeypatch, steps):
    """Make the next training raise KeyboardInterrupt (as Ctrl-C would) once it has passed ``steps``."""
    original = callback_module.RunCallback._on_step

    def on_step(self):
        if self.num_timesteps >= steps:
            raise KeyboardInterrupt
        return original(self)

    monkeypatch.setattr(callback_module.RunCallback, "_on_step", on_step)


def test_same_seed_same_first_rollout():
    def first_rollout(seed):
        config = tiny_config("ppo", seed=seed)
        model = build_model("ppo", config.params, DeniedNavSB3VecEnv(config.env, config.params.n_envs), "lidar", seed)
        model.learn(config.params.n_steps * config.params.n_envs)
        return model.rollout_buffer.observations.copy(), model.rollout_buffer.actions.copy()

    obs_a, act_a = first_rollout(0)
    obs_b, act_b = first_rollout(0)
    assert (obs_a == obs_b).all() and (act_a == act_b).all()
    obs_c, _ = first_rollout(1)
    assert not (obs_a == obs_c).all()


def test_same_seed_same_run(tmp_path):
    a = RunDir(train(tiny_config("td3", steps=200, out=tmp_path / "a"), progress=False))
    b = RunDir(train(tiny_config("td3", steps=200, out=tmp_path / "b"), progress=False))
    pd.testing.assert_frame_equal(pd.read_csv(a.episodes), pd.read_csv(b.episodes))


@pytest.mark.parametrize("algo", ["ppo", "td3"])
def test_resume_after_a_stop_reaches_the_same_total_with_a_continuous_log(tmp_path, monkeypatch, algo):
    whole = RunDir(train(tiny_config(algo, steps=512, out=tmp_path / "whole"), progress=False))
    config = tiny_config(algo, steps=512, out=tmp_path / "resumed")
    started = time.perf_counter()
    stop_at(monkeypatch, 330)
    with pytest.raises(KeyboardInterrupt):
        train(config, progress=False)
    run = RunDir(config.run_dir)
    stopped = run.read_state()
    assert stopped.status == "running" and 0 < stopped.steps <= 330 and stopped.checkpoint
    monkeypatch.undo()

    train(config, resume=True, progress=False)
    state = run.read_state()
    assert state.status == "done" and state.steps == whole.read_state().steps
    assert 0 < stopped.wall_s < state.wall_s <= time.perf_counter() - started  # summed over sessions, once
    log, reference = pd.read_csv(run.episodes), pd.read_csv(whole.episodes)
    assert log["step"].is_monotonic_increasing and log["step"].max() <= state.steps
    before = log[log["step"] <= stopped.steps]
    pd.testing.assert_frame_equal(before, reference[reference["step"] <= stopped.steps])  # nothing lost or doubled
    assert (log["step"] > stopped.steps).sum() > 0  # and the log goes on after the checkpoint
    assert [p.name for p in run.tensorboard.iterdir()] == ["train_1"]  # the same TensorBoard run continues
    if algo == "td3":
        assert len(list(run.checkpoints.glob("step_*/replay_buffer.npz"))) == 1  # only the latest is kept


def test_finished_run_is_not_retrained(tmp_path, capsys):
    config = tiny_config("ppo", steps=128, out=tmp_path / "r")
    run = RunDir(train(config, progress=False))
    stamp = run.final_model.stat().st_mtime_ns
    train(config, resume=True, progress=False)
    assert run.final_model.stat().st_mtime_ns == stamp
    assert "already trained" in capsys.readouterr().out


def test_refuses_to_overwrite_a_run(tmp_path):
    config = tiny_config("ppo", steps=128, out=tmp_path / "r")
    run = RunDir(train(config, progress=False))
    saved = run.config.read_text(), run.final_model.read_bytes()
    with pytest.raises(ValueError, match="already holds this run; pass --resume"):
        train(config, progress=False)
    with pytest.raises(ValueError, match=r"holds a different run \(steps: 128 there, 256 asked"):
        train(tiny_config("ppo", steps=256, out=run.path), progress=False)
    with pytest.raises(ValueError, match="holds a different run"):
        train(tiny_config("ppo", steps=256, out=run.path), resume=True, progress=False)
    assert (run.config.read_text(), run.final_model.read_bytes()) == saved
    train(tiny_config("ppo", steps=256, out=run.path), force=True, progress=False)
    assert run.read_state().steps == 256


def test_refuses_a_foreign_directory_and_resume_of_nothing(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not empty and is not a deniednav run"):
        train(tiny_config("ppo", out=tmp_path), progress=False)
    with pytest.raises(FileNotFoundError, match="no run to resume"):
        train(tiny_config("ppo", out=tmp_path / "none"), resume=True, progress=False)
    assert (tmp_path / "notes.txt").read_text() == "mine"


def stopped_run(tmp_path, monkeypatch):
    config = tiny_config("ppo", steps=512, out=tmp_path / "r")
    stop_at(monkeypatch, 300)
    with pytest.raises(KeyboardInterrupt):
        train(config, progress=False)
    monkeypatch.undo()
    return config, RunDir(config.run_dir)


def test_missing_checkpoint_is_a_clear_error(tmp_path, monkeypatch):
    config, run = stopped_run(tmp_path, monkeypatch)
    state = run.read_state()
    (run.path / state.checkpoint / "model.zip").unlink()
    before = run.state_file.read_text(), run.episodes.read_text()
    with pytest.raises(FileNotFoundError, match=r"has no model\.zip"):
        train(config, resume=True, progress=False)
    assert (run.state_file.read_text(), run.episodes.read_text()) == before


def test_corrupt_checkpoint_is_a_clear_error(tmp_path, monkeypatch):
    config, run = stopped_run(tmp_path, monkeypatch)
    (run.path / run.read_state().checkpoint / "model.zip").write_bytes(b"not a zip")
    before = run.state_file.read_text(), run.episodes.read_text()
    with pytest.raises(ValueError, match="not a saved SB3 model"):
        train(config, resume=True, progress=False)
    assert (run.state_file.read_text(), run.episodes.read_text()) == before
    run.state_file.write_text("{broken")
    with pytest.raises(ValueError, match=r"state\.json is corrupt"):
        train(config, resume=True, progress=False)


def test_cli_trains_resumes_and_reports_errors(tmp_path, capsys):
    out = tmp_path / "cli"
    args = [
        "train",
        "--algo",
        "ppo",
        "--steps",
        "128",
        "--out",
        str(out),
        "--no-progress",
        "--eval-every",
        "0",
        "--lidar-zone",
        "3",
        "--lidar-effect",
        "range_gaussian",
        "--lr",
        "3e-4",
        "--map",
        "empty",
    ]
    for key, value in TINY_PARAMS["ppo"].items():
        args += ["--hp", f"{key}={list(value) if isinstance(value, tuple) else value}"]
    assert main(args) == 0
    config = RunDir(out).config.read_text()
    assert "lidar_zone: 3.0" in config and "learning_rate: 0.0003" in config and "map: empty" in config
    assert "net_arch:\n  - 16\n  - 16" in config
    assert main(["train", "--resume", str(out)]) == 0
    assert "already trained" in capsys.readouterr().out
    assert main(["train", "--resume", str(out), "--steps", "10"]) == 2
    assert "drop ['steps']" in capsys.readouterr().err
    assert main(["train", "--algo", "ppo", "--hp", "nope=1", "--out", str(tmp_path / "x")]) == 2
    assert "unknown ppo hyper-parameter 'nope'" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="2"):  # argparse: --preset has choices
        main(["train", "--algo", "ppo", "--preset", "gpu", "--out", str(tmp_path / "x")])
    assert not (tmp_path / "x").exists()


def test_resume_after_sigkill_of_the_cli(tmp_path):
    out = tmp_path / "killed"
    args = [
        sys.executable,
        "-m",
        "deniednav.cli",
        "train",
        "--algo",
        "ppo",
        "--steps",
        "8192",
        "--out",
        str(out),
        "--no-progress",
        "--eval-every",
        "0",
        "--checkpoint-every",
        "128",
        "--threads",
        "1",
    ]
    for key, value in TINY_PARAMS["ppo"].items():
        args += ["--hp", f"{key}={list(value) if isinstance(value, tuple) else value}"]
    run = RunDir(out)
    kill_after_checkpoint(args, run, 256, timeout=120)
    with run.episodes.open("a") as f:
        f.write("999999,1,-1.0")  # a row cut short by the kill
    stopped = run.read_state()
    assert stopped.status == "running" and 256 <= stopped.steps < 8192

    assert main(["train", "--resume", str(out), "--no-progress"]) == 0
    state = run.read_state()
    assert state.status == "done" and state.steps == 8192  # 64 rollouts of 4 x 32 steps, as without the kill
    log = pd.read_csv(run.episodes)
    assert log["step"].is_monotonic_increasing and log["step"].max() <= 8192 and not log.isna().any().any()


@pytest.mark.skipif(torch.cuda.is_available(), reason="needs a machine without CUDA")
def test_cuda_without_a_gpu_is_refused_before_writing(tmp_path):
    config = tiny_config("ppo", out=tmp_path / "gpu")
    config = dataclasses.replace(config, params=dataclasses.replace(config.params, device="cuda"))
    with pytest.raises(ValueError, match="PyTorch sees no CUDA GPU"):
        train(config, progress=False)
    assert not (tmp_path / "gpu").exists()


class CountSteps(BaseCallback):
    """A user's callback: counts the steps it sees."""

    def __init__(self):
        super().__init__()
        self.calls, self.started = 0, False

    def _on_training_start(self):
        self.started = True

    def _on_step(self):
        self.calls += 1
        return True


def test_tensorboard_and_wandb_get_every_evaluation_at_its_step_the_hparams_and_the_config(
    tmp_path, monkeypatch, capsys
):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    from tensorboard.plugins.hparams import plugin_data_pb2
    from wandb.proto import wandb_internal_pb2
    from wandb.sdk.internal import datastore

    from deniednav.training.tracking import Tracking

    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_DIR", str(tmp_path / "wandb-home"))
    monkeypatch.setenv("WANDB_SILENT", "true")
    out = tmp_path / "run"
    config = make_train_config(
        "ppo", "lidar", steps=300, preset="smoke", out=str(out), eval_every=128, eval_episodes=2, checkpoint_every=10**6
    )
    counter = CountSteps()
    run = RunDir(train(config, callbacks=[counter], track=Tracking("deniednav-test", mode="offline")))
    state = run.read_state()
    assert state.steps == 384  # 300 rounded up to whole rollouts of 32 x 4, said before it started:
    err = capsys.readouterr().err
    assert "it trains 384 steps, not the 300 asked for" in err.splitlines()[0]
    bar = [line for line in err.splitlines() if line.startswith("ppo lidar: ")]  # stderr is no terminal here
    assert bar[-1].startswith("ppo lidar: 384/384 steps (100%), ") and all("/384 steps" in line for line in bar)
    assert counter.started and counter.calls == 384 // 4  # the user's callback ran at every step

    evaluations = pd.read_csv(run.evaluations)["step"].tolist()
    assert evaluations == [128, 256, 384]  # the last at the final step
    events = EventAccumulator(str(run.tensorboard / "train_1"), size_guidance={"scalars": 0, "tensors": 0})
    events.Reload()
    evals = [tag for tag in events.Tags()["scalars"] if tag.startswith("eval/")]
    assert sorted(evals) == ["eval/collision", "eval/mean_return", "eval/success", "eval/timeout"]
    for tag in evals:
        assert [e.step for e in events.Scalars(tag)] == evaluations, tag
    assert [e.step for e in events.Scalars("train/loss")] == [256, 384]  # SB3's own keys at its own dumps
    hparams = plugin_data_pb2.HParamsPluginData.FromString(
        events.PluginTagToContent("hparams")["_hparams_/session_start_info"]
    ).session_start_info.hparams
    assert hparams["params.n_steps"].number_value == 32 and hparams["algo"].string_value == "ppo"
    text = events.Tensors("config/text_summary")[0].tensor_proto.string_val[0].decode()
    assert "    # written by deniednav " in text and "    algo: ppo" in text  # config.yaml, provenance first

    (wandb_file,) = (run.path / "wandb").glob("offline-run-*/run-*.wandb")
    store = datastore.DataStore()
    store.open_for_scan(str(wandb_file))
    records, wandb_config, history = [], {}, []
    while (data := store.scan_data()) is not None:
        record = wandb_internal_pb2.Record()
        record.ParseFromString(data)
        records.append(record)
    for record in records:
        if record.WhichOneof("record_type") == "run":
            wandb_config.update({item.key: item.value_json for item in record.run.config.update})
        elif record.WhichOneof("record_type") == "history":
            history.append({item.key or "/".join(item.nested_key): item.value_json for item in record.history.item})
    assert wandb_config["algo"] == '"ppo"' and '"commit"' in wandb_config["provenance"]
    synced = sorted(int(h["global_step"]) for h in history if "eval/success" in h)
    assert synced == evaluations  # the TensorBoard sync saw every evaluation, the last included
    assert json.loads(run.manifest.read_text())["folders"] == ["tb", "checkpoints", "wandb"]

"""DreamerV3 through the real sheeprl: a smoke training writes the run directory, its checkpoints load and evaluate
with the protocol, a killed run resumes, and a checkpoint of another observation layout is refused."""

import csv
import pathlib
import shutil
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from deniednav.agents.dreamer.policy import load_policy
from deniednav.evaluation.rollout import run_episodes
from deniednav.evaluation.spec import EvalSpec
from deniednav.training.config import TrainConfig, make_train_config
from deniednav.training.evaluate import evaluate, load_run_policy
from deniednav.training.run_dir import EPISODE_COLUMNS, RunDir
from deniednav.training.train import train
from deniednav.trust import UntrustedFileError

from ..support.killing import kill_after_checkpoint


def smoke_config(modality="camera", steps=400, out="", **run):
    run.setdefault("checkpoint_every", 200)
    run.setdefault("eval_every", 200)
    run.setdefault("eval_episodes", 4)
    return make_train_config("dreamerv3", modality, steps=steps, preset="smoke", out=str(out), **run)


@pytest.fixture(scope="module")
def camera_run(tmp_path_factory):
    return RunDir(train(smoke_config(out=tmp_path_factory.mktemp("dreamer") / "camera"), progress=False), "dreamerv3")


def test_smoke_training_writes_the_run_directory(camera_run):
    run = camera_run
    for path in (
        run.config,
        run.state_file,
        run.episodes,
        run.evaluations,
        run.final_model,
        run.best_model,
        run.sheeprl_config,
    ):
        assert path.is_file(), path
    state = run.read_state()
    assert (state.status, state.steps, state.checkpoint) == ("done", 400, "checkpoints/step_000000200")
    assert (run.path / state.checkpoint / "model.ckpt").is_file()
    assert list((run.checkpoints / "checkpoint_buffers").glob("step_000000200_buffer_rank_0.pt"))
    assert list(run.tensorboard.glob("dreamer_v3/version_0/events.out.tfevents.*"))
    with run.episodes.open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == EPISODE_COLUMNS
    steps = [int(r["step"]) for r in rows]
    assert rows and steps == sorted(steps) and steps[-1] <= 400
    assert {r["outcome"] for r in rows} <= {"SUCCESS", "COLLISION", "TIMEOUT"}
    assert all(1 <= int(r["length"]) <= 50 and int(r["env"]) in (0, 1) for r in rows)
    with run.evaluations.open() as f:
        assert [int(r["step"]) for r in csv.DictReader(f)] == [200, 400]


def test_checkpoint_loads_and_evaluates_with_the_protocol(camera_run, tmp_path):
    spec = EvalSpec(zones=(0.0, 3.0), episodes=6, repeats=2)
    out = evaluate(camera_run.path, spec, tmp_path / "res", num_envs=4, progress=False)
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert len(episodes) == 24 and set(episodes["algo"]) == {"dreamerv3"}
    again = evaluate(camera_run.path, spec, tmp_path / "again", num_envs=4, progress=False)
    assert pd.read_parquet(again / "episodes.parquet")["return"].equals(episodes["return"])  # deterministic
    checkpoint = camera_run.path / camera_run.read_state().checkpoint / "model.ckpt"
    out = evaluate(
        camera_run.path,
        EvalSpec(zones=(0.0,), episodes=3, repeats=1),
        tmp_path / "ckpt",
        model=str(checkpoint),
        progress=False,
    )
    assert len(pd.read_parquet(out / "episodes.parquet")) == 3


def test_policy_carries_and_resets_the_world_model_state(camera_run):
    policy, info, _ = load_run_policy(camera_run.path, "best", device="cpu")
    first = run_episodes(policy, info.env, 5, seed=3, num_envs=5)
    second = run_episodes(policy, info.env, 5, seed=3, num_envs=5)  # state=None resets every row
    assert np.array_equal(first.returns, second.returns) and np.array_equal(first.lengths, second.lengths)
    one_by_one = run_episodes(policy, info.env, 5, seed=3, num_envs=1)  # deterministic: no batch-dependent samples
    assert np.array_equal(first.returns, one_by_one.returns)
    obs = np.full((2, 3, 32, 32), 100, dtype=np.uint8)
    actions, state = policy.predict(obs, None, np.ones(2, dtype=bool), deterministic=True)
    assert actions.shape == (2, 2) and (actions[:, 0] >= 0).all() and (np.abs(actions) <= 1).all()
    first_step = policy.player.recurrent_state.clone()
    for _ in range(3):
        _, state = policy.predict(obs, state, np.zeros(2, dtype=bool), deterministic=True)
    _, state = policy.predict(obs, state, np.array([True, False]), deterministic=True)
    now = policy.player.recurrent_state
    assert np.allclose(now[0, 0], first_step[0, 0])  # row 0 restarted its episode: the first step again
    assert not np.allclose(now[0, 1], first_step[0, 1])  # row 1 carried its state over five steps


def test_checkpoint_of_another_observation_layout_is_refused(camera_run, tmp_path):
    lidar = RunDir(
        train(smoke_config("lidar", steps=200, out=tmp_path / "lidar", eval_every=0), progress=False), "dreamerv3"
    )
    config = make_train_config("dreamerv3", "camera", steps=400, preset="smoke")
    with pytest.raises(
        ValueError,
        match=r"trained on 'lidar' observations; it cannot act on 'camera' observations "
        r"with 32x32 images",
    ):
        load_policy(lidar.final_model, config.env, camera_run.sheeprl_config)
    with pytest.raises(ValueError, match="trained on 'lidar'"):
        evaluate(
            camera_run.path,
            EvalSpec(zones=(0.0,), episodes=2, repeats=1),
            tmp_path / "x",
            model=str(lidar.final_model),
            progress=False,
        )
    assert not (tmp_path / "x").exists()
    broken = tmp_path / "broken.ckpt"
    broken.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="is not a DreamerV3 checkpoint"):
        load_policy(broken, config.env, camera_run.sheeprl_config)


def test_corrupt_checkpoint_on_resume_is_a_clear_error(camera_run, tmp_path):
    copy = RunDir(shutil.copytree(camera_run.path, tmp_path / "copy"), "dreamerv3")
    copy.write_state(replace(copy.read_state(), status="running", steps=200))
    (copy.path / "checkpoints/step_000000200/model.ckpt").write_bytes(b"truncated")
    before = copy.state_file.read_text(), copy.episodes.read_text()
    config = replace(TrainConfig.load(copy.config), out=str(copy.path))
    with pytest.raises(ValueError, match=r"model\.ckpt is not a DreamerV3 checkpoint"):
        train(config, resume=True, progress=False)
    assert (copy.state_file.read_text(), copy.episodes.read_text()) == before


def test_refuses_sheeprl_option_off_the_allowlist_before_writing(tmp_path):
    with pytest.raises(ValueError, match=r"'algo.not_an_option' is not on deniednav's allowlist"):
        config = make_train_config(
            "dreamerv3",
            "lidar",
            steps=100,
            preset="smoke",
            out=str(tmp_path / "r"),
            params={"sheeprl": ("algo.not_an_option=1",)},
        )
        train(config, progress=False)
    assert not (tmp_path / "r").exists()


class Payload:
    """Unpickled, it writes a marker file: what a crafted checkpoint or buffer would do."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (pathlib.Path.write_text, (pathlib.Path(self.marker), "pwned"))


def test_crafted_checkpoint_runs_no_code(camera_run, tmp_path, capsys):
    import torch

    from deniednav.cli import main

    marker, crafted = tmp_path / "marker", tmp_path / "crafted.ckpt"
    state = torch.load(camera_run.final_model, weights_only=True)
    torch.save({**state, "extra": Payload(marker)}, crafted)
    config = TrainConfig.load(camera_run.config)
    with pytest.raises(UntrustedFileError, match=r"crafted\.ckpt holds pickled Python objects .*--trust-model"):
        load_policy(crafted, config.env, camera_run.sheeprl_config)
    assert not marker.exists()
    out = tmp_path / "res"
    code = main(
        [
            "evaluate",
            str(camera_run.path),
            "--model",
            str(crafted),
            "--out",
            str(out),
            "--zones",
            "0",
            "--episodes",
            "1",
            "--repeats",
            "1",
            "--no-progress",
        ]
    )
    assert code == 2 and "holds pickled Python objects" in capsys.readouterr().err
    assert not marker.exists() and not out.exists()
    load_policy(crafted, config.env, camera_run.sheeprl_config, trusted=True)  # the user says it is trusted
    assert marker.exists()


def test_sheeprl_yaml_naming_other_classes_is_refused(camera_run, tmp_path):
    import yaml

    config = TrainConfig.load(camera_run.config)
    cfg = yaml.safe_load(camera_run.sheeprl_config.read_text())
    cfg["algo"]["actor"]["cls"] = "subprocess.Popen"
    crafted = tmp_path / "sheeprl.yaml"
    crafted.write_text(yaml.safe_dump(cfg))
    with pytest.raises(UntrustedFileError, match=r"algo\.actor\.cls: 'subprocess.Popen', a class to build"):
        load_policy(camera_run.final_model, config.env, crafted)


def test_an_interpolation_in_a_sheeprl_yaml_is_refused(camera_run, tmp_path):
    import yaml

    config = TrainConfig.load(camera_run.config)
    cfg = yaml.safe_load(camera_run.sheeprl_config.read_text())
    cfg["env"]["id"] = "${oc.create:{_target_:pathlib.Path.touch,_args_:[marker]}}"
    crafted = tmp_path / "sheeprl.yaml"
    crafted.write_text(yaml.safe_dump(cfg))
    with pytest.raises(UntrustedFileError, match=r"env\.id: .*an interpolation"):
        load_policy(camera_run.final_model, config.env, crafted)


def test_a_map_path_holding_an_interpolation_runs_no_code(tmp_path, monkeypatch):
    """The environment's values go to sheeprl's configuration as encoded text: a map file named like an OmegaConf
    interpolation stays a name (it once made Hydra build ``pathlib.Path.touch`` of a marker), and a broken map is a
    clear error before the run directory is written."""
    monkeypatch.chdir(tmp_path)
    name = "${oc.create:{_target_:pathlib.Path.touch,_args_:[{_target_:pathlib.Path,_args_:[marker]}]}}"
    shutil.copyfile(pathlib.Path(__file__).parents[2] / "deniednav/sim/maps/empty.toml", tmp_path / name)
    config = smoke_config("lidar", steps=64, out=tmp_path / "run", checkpoint_every=64, eval_every=0, env={"map": name})
    with pytest.raises(ValueError, match=r"is neither a built-in map .* nor a \.toml/\.yaml/\.yml file path"):
        train(config, progress=False)  # the name reaches the map loader as it is, which refuses it
    assert not (tmp_path / "marker").exists() and not (tmp_path / "run").exists()
    shutil.copyfile(tmp_path / name, tmp_path / f"{name}.toml")
    config = replace(config, env=replace(config.env, map=f"{name}.toml"))
    train(config, progress=False)  # a map file of that name (with its suffix) trains
    assert not (tmp_path / "marker").exists()
    assert TrainConfig.load(tmp_path / "run" / "config.yaml").env.map == f"{name}.toml"


def test_resume_loads_checkpoint_and_buffer_as_data(camera_run, tmp_path):
    from deniednav.agents.dreamer.files import pickled_globals

    model = camera_run.path / camera_run.read_state().checkpoint / "model.ckpt"
    buffer = camera_run.sheeprl_buffer(model.parent.name)
    for path in (model, buffer, camera_run.final_model, camera_run.best_model):  # tensors only: no class is named
        assert {name.split()[0] for name in pickled_globals(path)} <= {"torch", "torch._utils", "collections"}, path
    copy = RunDir(shutil.copytree(camera_run.path, tmp_path / "copy"), "dreamerv3")
    copy.write_state(replace(copy.read_state(), status="running", steps=200))
    marker = tmp_path / "marker"
    crafted = copy.sheeprl_buffer(model.parent.name)
    import torch

    torch.save(Payload(marker), crafted)  # a replay buffer pickled as objects, as sheeprl (and deniednav) saved them
    before = copy.state_file.read_text(), copy.episodes.read_text()
    config = replace(TrainConfig.load(copy.config), out=str(copy.path))
    with pytest.raises(UntrustedFileError, match=r"buffer_rank_0\.pt holds a pickled replay buffer"):
        train(config, resume=True, progress=False)
    assert not marker.exists()
    assert (copy.state_file.read_text(), copy.episodes.read_text()) == before


def test_resume_after_sigkill(tmp_path):
    out = tmp_path / "killed"
    args = [
        sys.executable,
        "-m",
        "deniednav.cli",
        "train",
        "--algo",
        "dreamerv3",
        "--modality",
        "lidar",
        "--preset",
        "smoke",
        "--steps",
        "1200",
        "--out",
        str(out),
        "--no-progress",
        "--eval-every",
        "0",
        "--checkpoint-every",
        "200",
        "--threads",
        "1",
    ]
    run = RunDir(out, "dreamerv3")
    kill_after_checkpoint(args, run, 200, timeout=180)
    checkpoint = run.read_state().steps
    assert checkpoint < 1200 and not run.final_model.exists()
    done = subprocess.run(
        [*args[:4], "--resume", str(out), "--no-progress", "--threads", "1"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    state = run.read_state()
    assert (state.status, state.steps) == ("done", 1200) and run.final_model.is_file()
    with run.episodes.open() as f:
        rows = [(int(r["step"]), int(r["env"])) for r in csv.DictReader(f)]
    steps = [step for step, _ in rows]
    assert steps == sorted(steps) and steps[-1] > checkpoint
    assert len(set(rows)) == len(rows)  # the rows written after the checkpoint were cut before the resume
    assert sorted(p.name for p in (run.tensorboard / "dreamer_v3").iterdir()) == ["version_0", "version_1"]
    shutil.rmtree(out)


def test_cli_errors_before_anything_is_written(tmp_path, monkeypatch, capsys):
    import torch

    from deniednav.agents.dreamer import requirement
    from deniednav.cli import main

    out = tmp_path / "never"
    base = ["train", "--algo", "dreamerv3", "--preset", "smoke", "--steps", "100", "--out", str(out)]
    assert main([*base, "--sheeprl", "algo.horizon_typo=3"]) == 2
    assert "'algo.horizon_typo' is not on deniednav's allowlist" in capsys.readouterr().err
    if not torch.cuda.is_available():
        assert main([*base, "--device", "cuda"]) == 2
        assert "sees no CUDA GPU" in capsys.readouterr().err
    monkeypatch.setattr(requirement.metadata, "version", lambda name: "0.6.0")
    assert main(base) == 2
    assert "needs sheeprl 0.8.x from 0.8.4 on, but 0.6.0 is installed" in capsys.readouterr().err
    assert not out.exists()

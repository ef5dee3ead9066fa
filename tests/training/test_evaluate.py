"""Evaluating and recording a trained run directory, and the errors a user can run into."""

import shutil

import numpy as np
import pandas as pd
import pytest
import yaml
from PIL import Image

from deniednav.cli import main
from deniednav.envs.config import EnvConfig
from deniednav.evaluation.spec import EvalSpec
from deniednav.training.evaluate import evaluate, record
from deniednav.training.train import train

from ..support.tiny import tiny_config

SPEC = EvalSpec(zones=(0.0, 3.0), episodes=4, repeats=2)
FILES = {
    "episodes.parquet",
    "steps.parquet",
    "repeats.csv",
    "summary.csv",
    "robustness.csv",
    "evaluation.yaml",
    "training_episodes.csv",
}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return train(tiny_config("ppo", out=tmp_path_factory.mktemp("runs") / "ppo-l0"), progress=False)


def test_evaluation_writes_complete_identical_records(run, tmp_path):
    out = evaluate(run, SPEC, tmp_path / "a", num_envs=3, progress=False)
    assert {p.name for p in out.iterdir()} == FILES
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert len(episodes) == 2 * 2 * 4 and set(episodes["policy_id"]) == {"ppo-l0"}
    assert set(episodes["algo"]) == {"ppo"} and set(episodes["train_steps"]) == {256}
    meta = yaml.safe_load((out / "evaluation.yaml").read_text())
    assert meta["spec"]["zones"] == [0.0, 3.0] and meta["train_config"]["algo"] == "ppo"
    summary = pd.read_csv(out / "summary.csv")
    assert summary["eval_zone"].tolist() == [0.0, 3.0] and (summary["repeats"] == 2).all()
    robustness = pd.read_csv(out / "robustness.csv")  # the denied condition against its clean twin
    assert robustness["eval_zone"].tolist() == [3.0] and robustness["episodes"].tolist() == [8]
    assert {"relative_success_mean", "auc_mean", "blind_distance", "recovery_steps"} <= set(robustness.columns)
    again = evaluate(run, SPEC, tmp_path / "b", num_envs=8, progress=False)
    for name in ("episodes.parquet", "steps.parquet"):
        pd.testing.assert_frame_equal(pd.read_parquet(out / name), pd.read_parquet(again / name))


def test_an_existing_evaluation_is_kept_unless_forced(run, tmp_path):
    out = evaluate(run, SPEC, tmp_path / "r", progress=False)
    before = (out / "episodes.parquet").read_bytes()
    with pytest.raises(FileExistsError, match="--force"):
        evaluate(run, EvalSpec(zones=(0.0,), episodes=2, repeats=1), out, progress=False)
    assert (out / "episodes.parquet").read_bytes() == before
    evaluate(run, EvalSpec(zones=(0.0,), episodes=2, repeats=1), out, force=True, progress=False)
    assert len(pd.read_parquet(out / "episodes.parquet")) == 2
    assert not (out / "robustness.csv").exists()  # clean only: nothing to compare


def test_bad_requests_are_refused_and_write_nothing(run, tmp_path):
    out = tmp_path / "none"
    with pytest.raises(ValueError, match="trained on 'lidar' observations"):
        evaluate(run, SPEC, out, modality="camera", progress=False)
    with pytest.raises(ValueError, match="lidar"):
        evaluate(run, EvalSpec(zones=(0.0, 20.0)), out, progress=False)
    with pytest.raises(FileNotFoundError, match="not a run directory"):
        evaluate(tmp_path, SPEC, out, progress=False)
    with pytest.raises(FileNotFoundError, match="no run directory"):
        evaluate(tmp_path / "missing", SPEC, out, progress=False)
    assert not out.exists()


def test_a_run_without_a_model_names_what_it_has(run, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(run, copy)
    (copy / "final_model.zip").unlink()
    with pytest.raises(FileNotFoundError, match="has checkpoints"):
        evaluate(copy, SPEC, tmp_path / "out", progress=False)
    (copy / "final_model.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a saved SB3 model"):
        evaluate(copy, SPEC, tmp_path / "out", progress=False)


def test_recording_has_one_frame_per_step_and_one_at_each_spawn(run, tmp_path):
    spec = EvalSpec(zones=(3.0,), episodes=2, repeats=1)
    results = evaluate(run, spec, tmp_path / "res", progress=False)
    steps = pd.read_parquet(results / "episodes.parquet")["steps"].tolist()
    path, frames = record(run, tmp_path / "ep.gif", episodes=2, zones=3.0, spec=spec, progress=False)
    assert frames == sum(steps) + 2
    with Image.open(path) as gif:
        assert gif.n_frames == frames
    with pytest.raises(ValueError, match=r"writes no \.avi video"):
        record(run, tmp_path / "ep.avi", episodes=1, progress=False)


def test_cli_evaluates_and_reports_errors(run, tmp_path, capsys):
    out = tmp_path / "cli"
    args = [
        "evaluate",
        str(run),
        "--zones",
        "0",
        "5",
        "--episodes",
        "3",
        "--repeats",
        "1",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main(args) == 0
    assert "success_mean" in capsys.readouterr().out and (out / "episodes.parquet").exists()
    assert main(args) == 2
    assert "already holds an evaluation" in capsys.readouterr().err
    assert main(["evaluate", str(run), "--zones", "-1", "--out", str(tmp_path / "x")]) == 2
    assert "zones must be finite numbers >= 0" in capsys.readouterr().err


@pytest.mark.parametrize(("algo", "modality"), [("recurrent_ppo", "lidar"), ("ppo", "camera"), ("td3", "fusion")])
def test_other_algorithms_and_modalities_evaluate_identically_for_any_batch(algo, modality, tmp_path):
    run = train(tiny_config(algo, modality, steps=128, out=tmp_path / "run"), progress=False)
    spec = EvalSpec(zones=(0.0, 3.0), episodes=3, repeats=1)
    one = pd.read_parquet(evaluate(run, spec, tmp_path / "a", num_envs=1, progress=False) / "episodes.parquet")
    three = pd.read_parquet(evaluate(run, spec, tmp_path / "b", num_envs=3, progress=False) / "episodes.parquet")
    pd.testing.assert_frame_equal(one, three)
    denied = {"lidar": "lidar", "camera": "camera", "fusion": "both"}[modality]
    assert set(one["denied"]) == {denied} and set(one["modality"]) == {modality}
    _, frames = record(run, tmp_path / "ep.gif", episodes=1, zones=3.0, spec=spec, progress=False)
    assert frames == one.loc[one["eval_zone"] == 3.0, "steps"].iloc[0] + 1


class Spin:
    """Any object with SB3's predict: turns on the spot, so every episode times out."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.tile([0.0, 1.0], (len(obs), 1)), None


def test_a_policy_object_is_evaluated_like_a_run(tmp_path):
    import deniednav

    spec = EvalSpec(zones=(0.0, 3.0), episodes=3, repeats=2)
    out = deniednav.evaluate(Spin(), spec, tmp_path / "spin", env=EnvConfig(), policy_id="spin", progress=False)
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert set(episodes["policy_id"]) == {"spin"} and set(episodes["outcome"]) == {"TIMEOUT"}
    assert set(episodes["algo"]) == {""} and "training_episodes.csv" not in {p.name for p in out.iterdir()}
    html, _ = deniednav.write_report(out, tmp_path / "report.html")
    assert "spin" in html.read_text()
    with pytest.raises(ValueError, match="needs env=EnvConfig"):
        deniednav.evaluate(Spin(), spec, tmp_path / "x", progress=False)

"""Run directories: --force deletes only what a run's manifest lists, one writer per run, no half-runs."""

import dataclasses
import fcntl
import json
import shutil

import pytest

from deniednav.cli import main
from deniednav.training.backends import sb3_callback as callback_module
from deniednav.training.run_dir import RunDir
from deniednav.training.train import train

from ..support.tiny import tiny_config
from .test_train_runs import stopped_run


def write_foreign(root, names):
    for name in names:
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text("not deniednav's")


def assert_foreign(root, names):
    assert all((root / name).read_text() == "not deniednav's" for name in names)


def test_force_refuses_a_hand_made_directory_and_deletes_nothing(tmp_path):
    config = tiny_config("ppo", steps=128, out=tmp_path / "r")
    run = RunDir(config.run_dir)
    run.path.mkdir()
    config.save(run.config)  # a hand-made directory that merely has a config.yaml
    foreign = ["checkpoints/mine.txt", "tb/mine/events.txt", "notes.txt"]
    write_foreign(run.path, foreign)
    with pytest.raises(
        ValueError,
        match=r"holds config\.yaml, tb/, checkpoints/, which a new run would write over; "
        r"--force deletes only what a run's manifest lists",
    ):
        train(config, force=True, progress=False)
    assert_foreign(run.path, foreign)
    assert run.config.is_file() and not (run.path / "manifest.json").exists() and not (run.path / ".lock").exists()
    with pytest.raises(ValueError, match=r"--force cannot replace it: it has no manifest\.json"):
        train(tiny_config("ppo", steps=256, out=run.path), progress=False)  # the refusal does not invite --force


def test_force_deletes_only_what_the_manifest_lists(tmp_path):
    run = RunDir(train(tiny_config("ppo", steps=128, out=tmp_path / "r"), progress=False))
    manifest = json.loads((run.path / "manifest.json").read_text())
    assert manifest["files"] == [
        "config.yaml",
        "state.json",
        "episodes.csv",
        "evaluations.csv",
        "best_model.zip",
        "final_model.zip",
    ] and manifest["folders"] == ["tb", "checkpoints", "wandb"]
    foreign = ["notes.txt", "tb/mine.txt", "checkpoints/mine.txt", "plots/a.png"]
    write_foreign(run.path, foreign)
    with pytest.raises(
        ValueError,
        match=r"pass --force to delete that run \(config\.yaml, state\.json, "
        r"episodes\.csv, final_model\.zip, tb/, checkpoints/, manifest\.json",
    ):
        train(tiny_config("ppo", steps=256, out=run.path), progress=False)
    train(tiny_config("ppo", steps=256, out=run.path), force=True, progress=False)
    assert_foreign(run.path, foreign)
    assert run.read_state().steps == 256 and (run.path / "manifest.json").is_file()
    assert sorted(p.name for p in run.tensorboard.iterdir()) == ["mine.txt", "train_1"]  # the old train_1 went


def test_a_manifest_listing_other_files_is_refused_and_deletes_nothing(tmp_path):
    run = RunDir(train(tiny_config("ppo", steps=128, out=tmp_path / "r"), progress=False))
    write_foreign(run.path, ["precious.txt"])
    manifest = json.loads((run.path / "manifest.json").read_text())
    manifest["files"].append("precious.txt")  # edited by hand: --force must not take it for the run's
    (run.path / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"lists \['precious\.txt'\], which a run never writes"):
        train(tiny_config("ppo", steps=256, out=run.path), force=True, progress=False)
    assert_foreign(run.path, ["precious.txt"])


@pytest.mark.parametrize("folder", ["checkpoints", "tb"])
def test_force_never_deletes_through_a_linked_folder(tmp_path, folder):
    run = RunDir(train(tiny_config("ppo", steps=128, out=tmp_path / "r"), progress=False))
    victim = tmp_path / "victim"
    write_foreign(victim, ["step_000000001/important.txt", "train_1/important.txt"])
    shutil.rmtree(run.path / folder, ignore_errors=True)
    (run.path / folder).symlink_to(victim)
    for resume, force in ((False, True), (True, False)):
        with pytest.raises(ValueError, match=rf"{folder} is a symbolic link .*remove the link"):
            train(tiny_config("ppo", steps=256, out=run.path), resume=resume, force=force, progress=False)
    assert_foreign(victim, ["step_000000001/important.txt", "train_1/important.txt"])


def test_a_second_train_on_a_locked_run_is_refused(tmp_path, monkeypatch, capsys):
    config, run = stopped_run(tmp_path, monkeypatch)
    before = {p.name: p.read_bytes() for p in run.path.iterdir() if p.is_file() and p.name != ".lock"}
    with open((run.path / ".lock"), "a+") as lock:  # another process's lock (flock locks are per open file)
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        lock.truncate(0)
        lock.write("pid 4242 on otherhost")
        lock.flush()
        with pytest.raises(ValueError, match=r"another deniednav process \(pid 4242 on otherhost\) is training"):
            train(config, resume=True, progress=False)
        assert main(["train", "--resume", str(run.path), "--no-progress"]) == 2
        assert "pid 4242 on otherhost" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in run.path.iterdir() if p.is_file() and p.name != ".lock"} == before
    train(config, resume=True, progress=False)  # once the lock is released
    assert run.read_state().status == "done"


def test_a_new_run_into_a_locked_directory_is_refused(tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    with open(out / ".lock", "a+") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(ValueError, match="is training the run in"):
            train(tiny_config("ppo", steps=128, out=out), progress=False)
    assert [p.name for p in out.iterdir()] == [".lock"]


def test_a_config_error_leaves_no_half_run(tmp_path):
    out = tmp_path / "new" / "r"
    bad = tiny_config("ppo", steps=128, out=out)
    bad = dataclasses.replace(bad, params=dataclasses.replace(bad.params, n_envs=1, n_steps=1, batch_size=1))
    with pytest.raises((ValueError, AssertionError), match="batch_size"):  # SB3 refuses it when the model is built
        train(bad, progress=False)
    assert not (tmp_path / "new").exists()
    train(tiny_config("ppo", steps=128, out=out), progress=False)  # the corrected command works
    assert RunDir(out).read_state().status == "done"


def test_a_failure_before_the_first_checkpoint_undoes_the_new_run(tmp_path, monkeypatch):
    def fail(self):
        raise RuntimeError("broken")

    out = tmp_path / "r"
    out.mkdir()
    write_foreign(out, ["notes.txt"])
    monkeypatch.setattr(callback_module.RunCallback, "_on_training_start", fail)
    with pytest.raises(RuntimeError, match="broken"):
        train(tiny_config("ppo", steps=128, out=out), force=True, progress=False)
    assert [p.name for p in out.iterdir()] == ["notes.txt"]  # as it was before
    monkeypatch.undo()
    train(tiny_config("ppo", steps=128, out=out), force=True, progress=False)
    assert RunDir(out).read_state().status == "done"


def test_a_failure_after_a_checkpoint_keeps_the_run_to_resume(tmp_path, monkeypatch):
    original = callback_module.RunCallback._on_step

    def fail_late(self):
        if self.num_timesteps > 200:
            raise RuntimeError("broken")
        return original(self)

    config = tiny_config("ppo", steps=512, out=tmp_path / "r")
    monkeypatch.setattr(callback_module.RunCallback, "_on_step", fail_late)
    with pytest.raises(RuntimeError, match="broken"):
        train(config, progress=False)
    run = RunDir(config.run_dir)
    assert run.read_state().checkpoint and (run.path / "manifest.json").is_file()
    monkeypatch.undo()
    train(config, resume=True, progress=False)
    assert run.read_state().status == "done"


def test_force_over_a_dreamer_run_deletes_only_what_its_manifest_lists(tmp_path):
    pytest.importorskip("sheeprl")
    from deniednav.training.config import make_train_config

    out = tmp_path / "r"
    dreamer = make_train_config(
        "dreamerv3", "lidar", steps=100, preset="smoke", out=str(out), checkpoint_every=100, eval_every=0
    )
    train(dreamer, progress=False)
    manifest = json.loads((out / "manifest.json").read_text())
    assert {"sheeprl.yaml", "final_model.ckpt", "best_model.ckpt"} <= set(manifest["files"])
    assert manifest["folders"] == ["tb", "checkpoints", "wandb"]
    foreign = ["tb/mine.txt", "checkpoints/mine.txt", "notes.txt"]
    write_foreign(out, foreign)
    train(tiny_config("ppo", steps=128, out=out), force=True, progress=False)  # another run in its place
    assert_foreign(out, foreign)
    assert not (out / "sheeprl.yaml").exists() and not (out / "final_model.ckpt").exists()
    assert not (out / "tb" / "dreamer_v3").exists() and not (out / "checkpoints" / "checkpoint_buffers").exists()
    assert RunDir(out).read_state().status == "done"

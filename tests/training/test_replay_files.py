"""TD3's replay buffer is saved as plain arrays; a resume from it goes on exactly as from SB3's pickle."""

import pickle
import shutil

import numpy as np
import pandas as pd
import pytest

from deniednav.agents.replay_files import load_replay_buffer
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.cli import main
from deniednav.training.backends.sb3_models import load_model
from deniednav.training.run_dir import RunDir
from deniednav.training.train import train
from deniednav.trust import TRUST_FLAG, UntrustedFileError

from ..support.tiny import tiny_config
from .test_model_files import Payload
from .test_train_runs import stop_at


@pytest.fixture(scope="module")
def stopped(tmp_path_factory):
    """A TD3 run stopped after its first checkpoint (a replay buffer of 128 transitions)."""
    config = tiny_config("td3", steps=384, out=tmp_path_factory.mktemp("runs") / "td3")
    with pytest.MonkeyPatch.context() as monkeypatch:
        stop_at(monkeypatch, 200)
        with pytest.raises(KeyboardInterrupt):
            train(config, progress=False)
    return config, RunDir(config.run_dir)


def copy(stopped, tmp_path, name):
    config, run = stopped
    path = shutil.copytree(run.path, tmp_path / name)
    return tiny_config("td3", steps=config.steps, out=path), RunDir(path)


def buffer_files(run):
    folder = run.path / run.read_state().checkpoint
    return folder / "replay_buffer.npz", folder / "replay_buffer.pkl"


def test_resume_from_npz_goes_on_as_from_the_pickle(stopped, tmp_path):
    config_npz, run_npz = copy(stopped, tmp_path, "npz")
    config_pkl, run_pkl = copy(stopped, tmp_path, "pkl")
    npz, pkl = buffer_files(run_pkl)
    env = DeniedNavSB3VecEnv(config_pkl.env, config_pkl.params.n_envs)
    model = load_model(config_pkl, npz.parent / "model.zip", env=env, device="cpu")
    load_replay_buffer(model.replay_buffer, npz)
    assert model.replay_buffer.pos == 128 // 4 and not model.replay_buffer.full
    model.save_replay_buffer(pkl)  # the checkpoint as deniednav wrote it before: SB3's pickle
    npz.unlink()
    env.close()
    with pytest.raises(UntrustedFileError, match=r"replay_buffer\.pkl"):
        train(config_pkl, resume=True, progress=False)
    train(config_pkl, resume=True, progress=False, trusted=True)
    train(config_npz, resume=True, progress=False)
    pd.testing.assert_frame_equal(pd.read_csv(run_npz.episodes), pd.read_csv(run_pkl.episodes))
    a = load_model(config_npz, run_npz.final_model, device="cpu").policy.state_dict()
    b = load_model(config_pkl, run_pkl.final_model, device="cpu").policy.state_dict()
    assert all((a[k] == b[k]).all() for k in a)
    assert list(run_pkl.checkpoints.glob("step_*/replay_buffer.*")) == [buffer_files(run_pkl)[0]]  # latest only


def test_a_crafted_pickle_does_not_run_on_resume(stopped, tmp_path, capsys):
    _, run = copy(stopped, tmp_path, "crafted")
    npz, pkl = buffer_files(run)
    npz.unlink(missing_ok=True)
    marker = tmp_path / "marker"
    pkl.write_bytes(pickle.dumps(Payload(marker)))
    before = run.state_file.read_text(), run.episodes.read_text()
    assert main(["train", "--resume", str(run.path), "--no-progress"]) == 2
    assert TRUST_FLAG in capsys.readouterr().err
    assert not marker.exists()
    assert (run.state_file.read_text(), run.episodes.read_text()) == before
    assert main(["train", "--resume", str(run.path), "--no-progress", TRUST_FLAG]) == 2  # unpickled: not a buffer
    assert marker.read_text() == "code ran" and "could not load the replay buffer" in capsys.readouterr().err


def test_a_crafted_npz_runs_nothing_and_a_wrong_one_is_named(stopped, tmp_path):
    config, run = copy(stopped, tmp_path, "wrong")
    npz, _ = buffer_files(run)
    saved = dict(np.load(npz))
    marker = tmp_path / "marker"
    np.savez(npz, **{**saved, "actions": np.array([Payload(marker)], dtype=object)})
    with pytest.raises(ValueError, match=rf"{npz} is not a replay buffer of this run: it cannot be read"):
        train(config, resume=True, progress=False)
    assert not marker.exists()
    np.savez(npz, **{**saved, "actions": saved["actions"][:, :, :1]})
    with pytest.raises(ValueError, match=r"actions is float32 \(32, 4, 1\), the run's model needs float32 \(32, 4, 2"):
        train(config, resume=True, progress=False)
    np.savez(npz, **{**saved, "state.n_envs": np.asarray(2)})
    with pytest.raises(ValueError, match=r"saved with n_envs=2, the run's model has 4"):
        train(config, resume=True, progress=False)
    np.savez(npz, **{k: v for k, v in saved.items() if k != "timeouts"})
    with pytest.raises(ValueError, match=r"holds the arrays .* the run's model has"):
        train(config, resume=True, progress=False)

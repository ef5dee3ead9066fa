"""Every algorithm on every modality trains through the real SB3 classes, saves, reloads and predicts."""

import numpy as np
import pytest
import yaml

from deniednav.agents.features import FusionExtractor, PaperCNN
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.training.backends.sb3_models import load_model
from deniednav.training.run_dir import RunDir
from deniednav.training.train import train

from ..support.tiny import tiny_config


@pytest.mark.parametrize("modality", ["lidar", "camera", "fusion"])
@pytest.mark.parametrize("algo", ["ppo", "recurrent_ppo", "td3"])
def test_train_save_reload_predict(tmp_path, algo, modality):
    config = tiny_config(algo, modality, steps=160, out=tmp_path / "run", eval_every=128)
    path = train(config, progress=False)
    run = RunDir(path)
    for file in (run.config, run.state_file, run.episodes, run.evaluations, run.final_model, run.best_model):
        assert file.is_file(), file
    assert list(run.tensorboard.glob("*/events.out.tfevents.*"))
    assert yaml.safe_load(run.config.read_text())["algo"] == algo
    state = run.read_state()
    assert state.status == "done" and state.steps >= 160
    checkpoints = sorted(run.checkpoints.glob("step_*/model.zip"))
    assert checkpoints
    if algo == "td3":
        assert (run.path / state.checkpoint / "replay_buffer.npz").is_file()

    model = load_model(config, run.final_model, device="cpu")
    extractor = model.policy.actor.features_extractor if algo == "td3" else model.policy.features_extractor
    expected = {"lidar": "FlattenExtractor", "camera": PaperCNN.__name__, "fusion": FusionExtractor.__name__}
    assert type(extractor).__name__ == expected[modality]
    env = DeniedNavSB3VecEnv(config.env, num_envs=3)
    obs = env.reset()
    actions, state_out = model.predict(obs, state=None, episode_start=np.ones(3, bool), deterministic=True)
    assert actions.shape == (3, 2) and np.isfinite(actions).all()
    assert (state_out is not None) == (algo == "recurrent_ppo")

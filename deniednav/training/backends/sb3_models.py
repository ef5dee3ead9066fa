"""A run's saved SB3 model, loaded without unpickling anything from it: its pickled entries are rebuilt from a
fresh model of the run's ``config.yaml`` (:mod:`deniednav.agents.model_files`, docs/security.md)."""

from __future__ import annotations

import warnings
import zipfile
from dataclasses import replace
from pathlib import Path

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from deniednav.agents.builders import algorithm_class, build_model
from deniednav.agents.model_files import check_algorithm, custom_objects, read_model_data
from deniednav.agents.params import TD3Params
from deniednav.agents.replay_files import save_replay_buffer
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.training.config import TrainConfig
from deniednav.training.run_dir import BUFFER_FILE


def template_model(config: TrainConfig, env: VecEnv | None = None) -> BaseAlgorithm:
    """A fresh model of the run's algorithm, hyper-parameters and modality, on the CPU: what a saved model's
    pickled entries are rebuilt from (a one-robot environment of ``config.env`` when no ``env`` is given)."""
    params = replace(config.params, device="cpu")
    if isinstance(params, TD3Params):  # the buffer's class, not its memory
        params = replace(params, buffer_size=1)
    own = env is None
    vec_env = DeniedNavSB3VecEnv(config.env, 1) if env is None else env
    try:
        with warnings.catch_warnings():  # PPO's batch size against one robot's rollout: the template never learns
            warnings.simplefilter("ignore", UserWarning)
            return build_model(config.algo, params, vec_env, config.env.modality, config.seed)
    finally:
        if own:
            vec_env.close()


def load_model(
    config: TrainConfig, path: Path | str, env: VecEnv | None = None, device: str = "auto", trusted: bool = False
) -> BaseAlgorithm:
    """Load the run's saved model without unpickling anything from the file (docs/security.md).

    Every pickled entry of the file's ``data`` is replaced by the value a fresh model built from ``config`` has
    (:func:`template_model`); an entry it cannot rebuild is an :class:`~deniednav.trust.UntrustedFileError`,
    unless ``trusted``, which loads the file with SB3's plain ``load`` (that unpickles). A missing, corrupt or
    truncated file, or a model of another algorithm, is a clear error naming the file.
    """
    path = Path(path)
    data = read_model_data(path)
    check_algorithm(path, data, config.algo)
    objects = None if trusted else custom_objects(path, data, template_model(config, env))
    try:
        return algorithm_class(config.algo).load(path, env=env, device=device, custom_objects=objects)
    except (zipfile.BadZipFile, KeyError, EOFError, RuntimeError, ValueError, AssertionError) as exc:
        raise ValueError(f"could not load the {config.algo} model {path}: {exc}") from exc


def write_checkpoint(model: BaseAlgorithm, folder: Path) -> None:
    """An SB3 checkpoint's files: ``model.zip``, and for off-policy algorithms (TD3) the replay buffer as data."""
    model.save(folder / "model.zip")
    if isinstance(model, OffPolicyAlgorithm):
        assert model.replay_buffer is not None
        save_replay_buffer(model.replay_buffer, folder / BUFFER_FILE)

"""The Stable-Baselines3 backend: TD3, PPO and RecurrentPPO on the batched environment in one process, their
run directory written by :class:`~deniednav.training.backends.sb3_callback.RunCallback`."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from deniednav.agents.builders import build_model
from deniednav.agents.replay_files import load_buffer_file
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.training.backends import Backend
from deniednav.training.backends.sb3_callback import RunCallback
from deniednav.training.backends.sb3_models import load_model
from deniednav.training.config import TrainConfig
from deniednav.training.run_dir import RunDir, RunState

TB_NAME = "train"
"""SB3's TensorBoard logs go to ``tb/train_<session>``."""


class SB3Learner:
    """An SB3 model of the run on ``num_envs`` robots of its task."""

    def __init__(self, config: TrainConfig, run: RunDir, model: BaseAlgorithm, env: DeniedNavSB3VecEnv) -> None:
        self.config, self.run, self.model, self.env = config, run, model, env

    def learn(self, state: RunState, progress: bool, callbacks: Sequence[BaseCallback] = ()) -> None:
        """Train to the run's total, writing the run directory as it goes; ``state.json`` says done at the end.
        ``callbacks`` run after the run's own callback at every step; one that returns False ends training there
        (the run is then done at that step)."""
        config, run, model = self.config, self.run, self.model
        if config.curriculum_steps:  # the zones' size from the first reset on, which learn() does before callbacks
            self.env.env_method("set_zone_scale", config.zone_scale(state.steps))
        run.truncate_logs(state.steps)
        callback = RunCallback(config, run, state, progress=progress)
        every: BaseCallback = CallbackList([callback, *callbacks]) if callbacks else callback
        remaining = config.steps - model.num_timesteps
        try:
            model.learn(remaining, callback=every, tb_log_name=TB_NAME, reset_num_timesteps=not state.checkpoint)
        except KeyboardInterrupt:
            callback.flush()
            raise
        if config.eval_every and callback.last_eval_step != model.num_timesteps:
            callback.evaluate()
        run.save_file(model.save, run.final_model)
        done = replace(callback.state, status="done", steps=model.num_timesteps, wall_s=callback.wall_s())
        run.write_state(done)


class SB3Backend:
    """:class:`~deniednav.training.backends.Backend` of the Stable-Baselines3 algorithms."""

    def check(self, config: TrainConfig, run: RunDir) -> None:
        """Nothing before the run directory: the model is built (and so checked) in :meth:`learner`."""

    @contextmanager
    def learner(self, config: TrainConfig, run: RunDir, state: RunState, trusted: bool) -> Iterator[SB3Learner]:
        env = DeniedNavSB3VecEnv(config.env, config.params.n_envs)
        try:
            try:
                model = _model(config, run, state, env, trusted)
            except AssertionError as exc:  # SB3 checks some hyper-parameter combinations with assert
                if state.checkpoint:
                    raise
                raise ValueError(f"Stable-Baselines3 refuses the {config.algo} hyper-parameters: {exc}") from exc
            yield SB3Learner(config, run, model, env)
        finally:
            env.close()

    def load_policy(self, config: TrainConfig, run: RunDir, path: Path, device: str, trusted: bool) -> BaseAlgorithm:
        return load_model(config, path, device=device, trusted=trusted)


def _model(config: TrainConfig, run: RunDir, state: RunState, env: DeniedNavSB3VecEnv, trusted: bool) -> BaseAlgorithm:
    """A fresh model, or the checkpoint's with its replay buffer, on ``env`` (nothing unpickled unless
    ``trusted``)."""
    tensorboard = str(run.tensorboard)
    if not state.checkpoint:
        return build_model(config.algo, config.params, env, config.env.modality, config.seed, tensorboard)
    model_file, buffer_file = run.checkpoint_files(state)
    model = load_model(config, model_file, env=env, device=config.params.device, trusted=trusted)
    if isinstance(model, OffPolicyAlgorithm) and buffer_file is not None:
        load_buffer_file(model, buffer_file, trusted)
    model.tensorboard_log = tensorboard
    env.seed(config.seed + state.steps)  # new episodes, not a replay of the run's first ones
    return model


BACKEND: Backend = SB3Backend()

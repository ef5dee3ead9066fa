"""``deniednav.train(config) -> Path``: train one run into its directory, or resume it. The CLI calls this."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from deniednav.agents.builders import build_model, load_model
from deniednav.agents.replay_files import load_buffer_file
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.training.callback import RunCallback
from deniednav.training.config import TrainConfig
from deniednav.training.prepare import RunSession, check_device
from deniednav.training.run_dir import RunDir, RunState

TB_NAME = "train"


def train(
    config: TrainConfig, *, resume: bool = False, force: bool = False, progress: bool = True, trusted: bool = False
) -> Path:
    """Train ``config`` into ``config.run_dir`` and return that directory.

    A directory that already holds a run is refused, unless ``resume`` (continue the same run from its last
    checkpoint to the same total; a finished run is returned as it is) or ``force`` (delete that run's files and
    start over: deletes what that run's manifest lists, nothing else). The run directory is locked while training:
    a second process training the same directory is refused. The environments and the model are built before
    anything is written, and a new run that fails before its first checkpoint is undone, so the corrected command
    starts afresh. ``trusted`` lets a resumed run unpickle its checkpoint (a ``replay_buffer.pkl`` of older
    deniednav versions; ``--trust-model``, docs/security.md).
    """
    check_device(config.params.device)
    run = RunDir(config.run_dir, config.algo)
    with RunSession(run) as session:  # locked; a new run that fails before its first checkpoint is undone
        if config.algo == "dreamerv3":
            from deniednav.training.dreamer_train import train_dreamer

            return train_dreamer(config, session, resume=resume, force=force, progress=progress,
                                 trusted=trusted)  # fmt: skip
        start = session.check(config, resume=resume, force=force)
        if start.state.status == "done":
            print(f"{run.path} is already trained to {start.state.steps} steps; nothing to do")
            return run.path
        env = DeniedNavSB3VecEnv(config.env, config.params.n_envs)
        try:
            # the model is built (or the checkpoint loaded) before anything is written: a config error or a
            # corrupt checkpoint raises here
            try:
                model = _model(config, run, start.state, env, trusted)
            except AssertionError as exc:  # SB3 checks some hyper-parameter combinations with assert
                if start.state.checkpoint:
                    raise
                raise ValueError(f"Stable-Baselines3 refuses the {config.algo} hyper-parameters: {exc}") from exc
            state = session.begin(config, start)
            _learn(config, run, state, model, env, progress)
        finally:
            env.close()
    return run.path


def _learn(config: TrainConfig, run: RunDir, state: RunState, model: BaseAlgorithm, env: DeniedNavSB3VecEnv,
           progress: bool) -> None:  # fmt: skip
    """Train ``model`` to the run's total, writing the run directory as it goes; ``state.json`` says done at the end."""
    if config.curriculum_steps:  # the zones' size from the first reset on, which learn() does before any callback
        env.env_method("set_zone_scale", config.zone_scale(state.steps))
    run.truncate_logs(state.steps)
    callback = RunCallback(config, run, state, progress=progress)
    remaining = config.steps - model.num_timesteps
    try:
        model.learn(remaining, callback=callback, tb_log_name=TB_NAME, reset_num_timesteps=not state.checkpoint)
    except KeyboardInterrupt:
        callback.flush()
        raise
    if config.eval_every and callback.last_eval_step != model.num_timesteps:
        callback.evaluate()
    run.save_model(model, run.final_model)
    run.write_state(replace(callback.state, status="done", steps=model.num_timesteps, wall_s=callback.wall_s()))


def _model(
    config: TrainConfig, run: RunDir, state: RunState, env: DeniedNavSB3VecEnv, trusted: bool = False
) -> BaseAlgorithm:
    """A fresh model, or the checkpoint's with its replay buffer, on ``env`` (nothing unpickled unless
    ``trusted``)."""
    if not state.checkpoint:
        return build_model(config.algo, config.params, env, config.env.modality, config.seed,
                           tensorboard_log=str(run.tensorboard))  # fmt: skip
    model_file, buffer_file = run.checkpoint_files(state)
    model = load_model(config, model_file, env=env, device=config.params.device, trusted=trusted)
    if isinstance(model, OffPolicyAlgorithm) and buffer_file is not None:
        load_buffer_file(model, buffer_file, trusted)
    model.tensorboard_log = str(run.tensorboard)
    env.seed(config.seed + state.steps)  # new episodes, not a replay of the run's first ones
    return model

"""The sheeprl backend: DreamerV3, trained by sheeprl in this process into the same run-directory layout as the
SB3 algorithms. sheeprl instantiates deniednav's hooks by name from its configuration
(:mod:`deniednav.training.dreamer_hooks`); they write the episode log, the checkpoints, the evaluations and the
final model."""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from deniednav.agents.dreamer.config import compose_run, resolve
from deniednav.agents.dreamer.env import encode_env, make_env
from deniednav.agents.dreamer.files import check_buffer
from deniednav.agents.dreamer.policy import DreamerV3Policy, load_policy, read_checkpoint
from deniednav.agents.dreamer.requirement import sheeprl_version
from deniednav.agents.params import DreamerV3Params
from deniednav.training.backends import Backend
from deniednav.training.config import TrainConfig
from deniednav.training.run_dir import RunDir, RunState

TB_NAME = "dreamer_v3"
"""sheeprl's TensorBoard logs go to ``tb/dreamer_v3/version_<session>``."""
HOOKS = "deniednav.training.dreamer_hooks"
"""The module of the hooks sheeprl instantiates; its dotted path is written into every run's ``sheeprl.yaml``."""


def sheeprl_config(
    config: TrainConfig,
    run: RunDir,
    *,
    step_offset: int = 0,
    resume_from: str = "",
    progress: bool = True,
    trusted: bool = False,
) -> Any:
    """The composed sheeprl configuration of a run (an ``OmegaConf`` ``DictConfig``), with deniednav's hooks;
    ``trusted``: the checkpoint and replay buffer it resumes from may be loaded as pickles."""
    from omegaconf import open_dict

    params = config.params
    assert isinstance(params, DreamerV3Params)
    n = params.n_envs
    total = config.steps // n * n
    if total < 1:
        raise ValueError(f"steps={config.steps} is fewer than one step of the {n} environments of the run")
    every = math.gcd(config.checkpoint_every, config.eval_every)  # sheeprl calls back at both periods' multiples
    # a resumed session seeds PyTorch and the environments anew, so it does not replay the first session's streams
    cfg = compose_run(params, config.env, steps=total, seed=config.seed + step_offset, checkpoint_every=every)
    root = str(run.path.resolve())
    if "$" in root:  # sheeprl's configuration would interpolate it, and OmegaConf's resolvers can build objects
        raise ValueError(
            f"a DreamerV3 run directory cannot have a '$' in its path (sheeprl's configuration would "
            f"interpolate it): {root}; choose another --out"
        )
    with open_dict(cfg):
        cfg.env.wrapper = {
            "_target_": f"{HOOKS}.make_train_env",
            "env": encode_env(config.env),
            "seed": 0,
            "rank": 0,
            "run_dir": root,
            "num_envs": n,
            "step_offset": step_offset,
            "total_steps": total,
            "progress": progress,
        }
        cfg.fabric._target_ = f"{HOOKS}.QuietFabric"
        cfg.fabric.trusted = trusted
        cfg.fabric.callbacks = [{"_target_": f"{HOOKS}.RunCheckpoint", "run_dir": root, "step_offset": step_offset}]
        cfg.log_root, cfg.root_dir, cfg.run_name = root, run.tensorboard.name, TB_NAME
        cfg.checkpoint.resume_from = resume_from or None
    return cfg


class SheeprlLearner:
    """A DreamerV3 run for sheeprl: the checkpoint it resumes from (empty for a new run)."""

    def __init__(self, config: TrainConfig, run: RunDir, resume_from: str, trusted: bool) -> None:
        self.config, self.run, self.resume_from, self.trusted = config, run, resume_from, trusted

    def learn(self, state: RunState, progress: bool, callbacks: Sequence[Any] = ()) -> None:
        """Compose the session's sheeprl configuration and run sheeprl's DreamerV3; its hooks write the run. sheeprl
        runs no SB3 callbacks: ``callbacks`` must be empty."""
        if callbacks:
            raise ValueError("DreamerV3 trains with sheeprl, which runs no Stable-Baselines3 callbacks")
        run = self.run
        cfg = sheeprl_config(
            self.config,
            run,
            step_offset=state.steps,
            resume_from=self.resume_from,
            progress=progress,
            trusted=self.trusted,
        )
        _launch(cfg, run, state.steps)
        if not run.final_model.is_file():
            raise RuntimeError(f"sheeprl returned without saving {run.final_model}")


class SheeprlBackend:
    """:class:`~deniednav.training.backends.Backend` of DreamerV3. The checkpoint and replay buffer of a resume
    load as data; as pickles (an earlier deniednav's buffer) only if ``trusted`` (docs/security.md)."""

    def check(self, config: TrainConfig, run: RunDir) -> None:
        """sheeprl installed, the composed configuration valid (an unknown, forbidden or broken sheeprl option fails
        here) and the environment buildable (a broken map or environment value), before anything is written."""
        sheeprl_version()
        resolve(sheeprl_config(config, run, progress=False))
        make_env(config.env).close()

    @contextmanager
    def learner(self, config: TrainConfig, run: RunDir, state: RunState, trusted: bool) -> Iterator[SheeprlLearner]:
        """The checkpoint to resume from, checked: corrupt, foreign or unsafe is an error before any write."""
        resume_from = ""
        if state.checkpoint:
            model, _ = run.checkpoint_files(state)
            read_checkpoint(model, config.env, trusted=trusted)
            buffer = run.sheeprl_buffer(model.parent.name)
            if not buffer.is_file():
                raise FileNotFoundError(f"the replay buffer of {model} is missing: {buffer}")
            check_buffer(buffer, trusted=trusted)
            resume_from = str(model.resolve())
        yield SheeprlLearner(config, run, resume_from, trusted)

    def load_policy(self, config: TrainConfig, run: RunDir, path: Path, device: str, trusted: bool) -> DreamerV3Policy:
        return load_policy(path, config.env, run.sheeprl_config, device=device, trusted=trusted)


def _launch(cfg: Any, run: RunDir, step_offset: int) -> None:
    """Write ``sheeprl.yaml`` (the resolved configuration, which the policy loader builds the networks from) and run
    sheeprl's DreamerV3 in this process."""
    from sheeprl.cli import check_configs, run_algorithm
    from sheeprl.utils.utils import dotdict

    from deniednav.training.dreamer_hooks import Monitor

    resolved = resolve(cfg)
    run.sheeprl_config.write_text(yaml.safe_dump(resolved, sort_keys=False))
    run.truncate_logs(step_offset)
    settings = dotdict(resolved)
    check_configs(settings)
    quiet = [logging.getLogger(name) for name in ("lightning.fabric", "lightning_fabric")]
    levels = [logger.level for logger in quiet]
    for logger in quiet:
        logger.setLevel(logging.WARNING)
    try:
        run_algorithm(settings)
    finally:
        Monitor.close(str(run.path.resolve()))
        for logger, level in zip(quiet, levels, strict=True):
            logger.setLevel(level)


BACKEND: Backend = SheeprlBackend()

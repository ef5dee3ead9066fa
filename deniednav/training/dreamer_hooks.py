"""What sheeprl instantiates from a DreamerV3 run's configuration to write the run directory as SB3 runs do.

* :func:`make_train_env` (``env.wrapper``): one robot with a ``Dict`` observation, wrapped in
  :class:`EpisodeLog`, which appends every finished episode to ``episodes.csv`` (the same columns as SB3 runs,
  ``step`` being the run's environment steps when the episode ended) and moves the progress bar.
* :class:`RunCheckpoint` (``fabric.callbacks``): sheeprl's checkpoint hook, writing
  ``checkpoints/step_N/model.ckpt`` and ``state.json``, running the periodic deterministic evaluation (which
  keeps ``best_model.ckpt``) and saving ``final_model.ckpt`` at the end.
* :class:`QuietFabric` (``fabric._target_``): Lightning's Fabric without sheeprl's line per episode on stdout.

This module stays where it is: its dotted path is written into every DreamerV3 run's ``sheeprl.yaml``
(:data:`deniednav.training.backends.sheeprl.HOOKS`).
"""

from __future__ import annotations

import logging
import os
import shutil
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import yaml
from lightning import Fabric
from sheeprl.utils.callback import CheckpointCallback

from deniednav.agents.dreamer.env import decode_env, make_env
from deniednav.agents.dreamer.files import load_buffer, load_checkpoint, save_buffer
from deniednav.agents.dreamer.policy import LAYOUT_KEY, observation_layout, policy_from_state
from deniednav.envs.task import Outcome
from deniednav.progress import EpisodeStats, Progress
from deniednav.training.config import TrainConfig
from deniednav.training.periodic import EVAL_KEYS, evaluation_message, periodic_evaluation
from deniednav.training.run_dir import EPISODE_COLUMNS, RunDir

log = logging.getLogger("deniednav.sheeprl")


class Monitor:
    """The progress bar of a run and its recent training episodes, shared by the environments of the run."""

    _open: ClassVar[dict[str, Monitor]] = {}

    def __init__(self, total: int, initial: int, desc: str, enabled: bool) -> None:
        self.bar = Progress(total, initial=initial, desc=desc, enabled=enabled)
        self.stats = EpisodeStats()
        self.bar.note(self.stats.summary())
        self.steps: dict[int, int] = {}
        """Steps of each environment in this session (kept here: sheeprl may rebuild an environment that raised)."""

    @classmethod
    def of(cls, run_dir: str, **kwargs: Any) -> Monitor:
        """The run's monitor, opened by the first environment that asks."""
        if run_dir not in cls._open:
            cls._open[run_dir] = cls(**kwargs)
        return cls._open[run_dir]

    @classmethod
    def close(cls, run_dir: str) -> None:
        monitor = cls._open.pop(run_dir, None)
        if monitor is not None:
            monitor.bar.close()

    def write(self, line: str) -> None:
        self.bar.write(line) if self.bar.enabled else log.info(line)


class EpisodeLog(gym.Wrapper):
    """Appends each finished episode of environment ``index`` to the run's ``episodes.csv`` as it ends."""

    def __init__(
        self, env: gym.Env, run: RunDir, index: int, num_envs: int, step_offset: int, monitor: Monitor
    ) -> None:
        super().__init__(env)
        self.run, self.index, self.num_envs, self.step_offset = run, index, num_envs, step_offset
        self.monitor = monitor
        monitor.steps.setdefault(index, 0)
        self._return, self._length = 0.0, 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        self._return, self._length = 0.0, 0
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.monitor.steps[self.index] += 1
        self._return += float(reward)
        self._length += 1
        step = self.step_offset + self.monitor.steps[self.index] * self.num_envs
        if terminated or truncated:
            outcome = Outcome(info["outcome"])
            row = {
                "step": step,
                "env": self.index,
                "return": round(self._return, 6),
                "length": self._length,
                "outcome": outcome.name,
            }
            self.run.append_rows(self.run.episodes, EPISODE_COLUMNS, [row])
            self.monitor.stats.add(self._return, outcome == Outcome.SUCCESS)
            self.monitor.bar.note(self.monitor.stats.summary())
        if self.index == 0:
            self.monitor.bar.goto(step)
        return obs, reward, terminated, truncated, info


def make_train_env(
    env: str, seed: int, rank: int, run_dir: str, num_envs: int, step_offset: int, total_steps: int, progress: bool
) -> gym.Env:
    """Environment ``rank`` of a run (sheeprl passes ``seed`` and ``rank``; sheeprl seeds it at its reset); ``env``
    is the run's :class:`EnvConfig` as :func:`~deniednav.agents.dreamer.env.encode_env` wrote it."""
    del seed
    config = decode_env(env)
    monitor = Monitor.of(
        run_dir, total=total_steps, initial=step_offset, desc=f"dreamerv3 {config.modality}", enabled=progress
    )
    return EpisodeLog(make_env(config), RunDir(run_dir, "dreamerv3"), rank, num_envs, step_offset, monitor)


class QuietFabric(Fabric):
    """Lightning's Fabric whose ``print`` (sheeprl's per-episode lines, its key listings) goes to the log, and whose
    ``load`` (sheeprl's resume, which asks for ``weights_only=False``) loads a run's checkpoint and replay buffer as
    data (:mod:`deniednav.agents.dreamer.files`), as pickles only if ``trusted``."""

    def __init__(self, *args: Any, trusted: bool = False, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.trusted = trusted

    def load(self, path: Any, state: Any = None, strict: bool = True, *, weights_only: bool | None = None) -> Any:
        """The checkpoint at ``path`` (``checkpoints/step_N/model.ckpt``) with its replay buffer as ``rb``, the
        list of one buffer per process that sheeprl's resume expects."""
        del weights_only  # sheeprl's False: what it would unpickle is read here as data
        if state is not None:
            return super().load(path, state, strict=strict, weights_only=True)
        path = Path(path)
        checkpoint = load_checkpoint(path, trusted=self.trusted)
        buffer = RunDir(path.parent.parent.parent, "dreamerv3").sheeprl_buffer(path.parent.name)
        checkpoint.pop("rb", None)  # the paths of an earlier deniednav's checkpoint: the buffer is found by name
        if buffer.is_file():
            checkpoint["rb"] = [load_buffer(buffer, trusted=self.trusted)]
        return checkpoint

    def print(self, *args: Any, **kwargs: Any) -> None:
        if self.local_rank == 0:
            log.info(" ".join(str(a) for a in args))


class RunCheckpoint(CheckpointCallback):
    """sheeprl's checkpoint hook, called every ``checkpoint.every`` steps and at the end, writing the run directory.

    sheeprl is asked for a call at every checkpoint and every evaluation step (the smaller of the two periods);
    this decides which it is.
    """

    def __init__(self, run_dir: str, step_offset: int) -> None:
        super().__init__(keep_last=None)
        self.run = RunDir(run_dir, "dreamerv3")
        self.config = TrainConfig.load(self.run.config)
        self.sheeprl_config = yaml.safe_load(self.run.sheeprl_config.read_text())
        self.state = self.run.read_state()
        self._wall_before = self.state.wall_s  # training time of earlier sessions of this run
        self.total = int(self.sheeprl_config["algo"]["total_steps"])
        self._session_start = time.perf_counter()
        self._next_checkpoint = step_offset + self.config.checkpoint_every
        every = self.config.eval_every
        self._next_eval = (step_offset // every + 1) * every if every else None

    def on_checkpoint_coupled(
        self, fabric: Fabric, ckpt_path: str, state: dict[str, Any], replay_buffer: Any = None
    ) -> None:
        del ckpt_path  # sheeprl's own path; the run directory has its layout
        step = int(state["iter_num"]) * self.config.params.n_envs
        state[LAYOUT_KEY] = observation_layout(self.config.env)
        last = step >= self.total
        self.state = replace(self.state, wall_s=self._wall_s())  # this hook is the only writer of state.json
        if last:
            self.run.save_file(lambda path: _save_weights(state, path), self.run.final_model)
        elif step >= self._next_checkpoint:
            self._checkpoint(fabric, step, state, replay_buffer)
            self._next_checkpoint = step + self.config.checkpoint_every
        if self._next_eval is not None and (step >= self._next_eval or last):
            self._evaluate(fabric, step, state)
            self._next_eval = (step // self.config.eval_every + 1) * self.config.eval_every
        if last:
            self.state = replace(self.state, status="done", steps=step, wall_s=self._wall_s())
            self.run.write_state(self.state)

    def _wall_s(self) -> float:
        return self._wall_before + time.perf_counter() - self._session_start

    def _checkpoint(self, fabric: Fabric, step: int, state: dict[str, Any], replay_buffer: Any) -> None:
        """``checkpoints/step_N/model.ckpt`` (sheeprl's checkpoint, loadable by ``checkpoint.resume_from``) with the
        replay buffer in ``checkpoints/checkpoint_buffers/``; older buffers are deleted once it is written."""
        name = f"step_{step:09d}"
        folder, tmp = self.run.checkpoints / name, self.run.checkpoints / f".{name}.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        buffer_file = self.run.sheeprl_buffer(name)
        buffer_file.parent.mkdir(exist_ok=True)
        if replay_buffer is not None:  # as data, not a pickle (files.save_buffer); QuietFabric.load finds it by name
            saved = self._ckpt_rb(replay_buffer)
            self.run.save_file(lambda path: save_buffer(replay_buffer, path), buffer_file)
            self._experiment_consistent_rb(replay_buffer, saved)
        fabric.save(tmp / "model.ckpt", state)
        shutil.rmtree(folder, ignore_errors=True)
        os.replace(tmp, folder)
        self.state = replace(self.state, steps=step, checkpoint=f"checkpoints/{name}")
        self.run.write_state(self.state)
        for old in buffer_file.parent.glob("step_*_buffer_rank_*.pt"):
            if old != buffer_file:
                old.unlink()

    def _evaluate(self, fabric: Fabric, step: int, state: dict[str, Any]) -> None:
        """The periodic evaluation, in a forked random stream: building the networks draws their initial weights,
        which must not shift the training's stream."""
        import torch

        with torch.random.fork_rng(devices=[fabric.device] if fabric.device.type == "cuda" else []):
            policy = policy_from_state(state, self.sheeprl_config, self.config.env, device=str(fabric.device))

            def save(path: Path) -> None:
                self.run.save_file(lambda tmp: _save_weights(state, tmp), path)

            self.state, row = periodic_evaluation(
                policy, self.config, self.run, self.state, step=step, wall_s=self._wall_s(), save_best=save
            )
        if fabric.loggers:
            fabric.log_dict({f"eval/{k}": float(row[k]) for k in EVAL_KEYS}, step)
        Monitor.of(str(self.run.path), total=self.total, initial=step, desc="", enabled=False).write(
            evaluation_message(row, self.state)
        )


def _save_weights(state: dict[str, Any], path: Path) -> None:
    """What acting needs of a checkpoint: the world model, the actor, the observation layout."""
    import torch

    torch.save({k: state[k] for k in ("world_model", "actor", LAYOUT_KEY)}, path)

"""The SB3 callback of a run: episode log, progress bar, periodic checkpoints and evaluations, best model."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from deniednav.envs.task import Outcome
from deniednav.progress import EpisodeStats, Progress
from deniednav.training.backends.sb3_models import write_checkpoint
from deniednav.training.config import TrainConfig
from deniednav.training.periodic import EVAL_KEYS, evaluation_message, periodic_evaluation
from deniednav.training.run_dir import EPISODE_COLUMNS, RunDir, RunState
from deniednav.training.steps import trained_steps
from deniednav.training.tracking import start_values, write_tensorboard

FLUSH_EVERY_S = 5.0
"""The episode log is written to disk at least this often [s]."""


class RunCallback(BaseCallback):
    """Writes everything of a run to its directory while SB3 trains. Checkpoints and evaluations happen at the
    end of a rollout, so that a resumed PPO run restarts on a rollout boundary and reaches the same total.

    A new run writes its hyper-parameters and ``config.yaml`` to TensorBoard when it starts; each evaluation is
    written to TensorBoard at the step it was made (``eval/*``), not held for SB3's next dump."""

    def __init__(self, config: TrainConfig, run: RunDir, state: RunState, progress: bool = True) -> None:
        super().__init__(verbose=0)
        self.config, self.run, self.state = config, run, state
        self.progress = progress
        self._rows: list[dict[str, Any]] = []
        self.stats = EpisodeStats()
        """The rolling return and success rate of the recent training episodes."""
        self._bar: Progress | None = None
        self._flushed = time.perf_counter()
        self._session_start = time.perf_counter()
        self._wall_before = state.wall_s  # training time of earlier sessions of this run
        self._next_checkpoint = state.steps + config.checkpoint_every
        every = config.eval_every
        self._next_eval = (state.steps // every + 1) * every if every else None
        self.last_eval_step: int | None = None
        """The step of this session's last evaluation (the log keeps none after the checkpoint resumed from)."""
        self._zone_scale = 1.0

    def _on_training_start(self) -> None:
        self._zone_scale = self.config.zone_scale(self.num_timesteps)  # train() sized the zones before learn()
        if not self.state.checkpoint:  # a new TensorBoard run (a resumed one continues the first session's)
            write_tensorboard(self.logger, start_values(self.config, self.run.config.read_text()), self.num_timesteps)
        self._bar = Progress(
            trained_steps(self.config),
            initial=self.num_timesteps,
            desc=f"{self.config.algo} {self.config.env.modality}",
            enabled=self.progress,
        )
        self._bar.note(self.stats.summary())

    def _on_step(self) -> bool:
        if self.config.curriculum_steps:
            self._grow_zones()
        ended = False
        for i, info in enumerate(self.locals["infos"]):
            episode = info.get("episode")
            if episode is None:
                continue
            outcome = Outcome(info["outcome"])
            row = {"step": self.num_timesteps, "env": i, "return": round(episode["r"], 6), "length": episode["l"]}
            self._rows.append({**row, "outcome": outcome.name})
            self.stats.add(episode["r"], outcome == Outcome.SUCCESS)
            ended = True
        if self._bar is not None:
            if ended:
                self._bar.note(self.stats.summary())
            self._bar.goto(self.num_timesteps)
        if time.perf_counter() - self._flushed > FLUSH_EVERY_S:
            self.flush()
        return True

    def _grow_zones(self) -> None:
        """The curriculum: zones at :meth:`TrainConfig.zone_scale` of their side."""
        scale = self.config.zone_scale(self.num_timesteps)
        if scale != self._zone_scale:
            self.training_env.env_method("set_zone_scale", scale)
            self._zone_scale = scale

    def _on_rollout_end(self) -> None:
        if self._next_eval is not None and self.num_timesteps >= self._next_eval:
            self.evaluate()
            self._next_eval = (self.num_timesteps // self.config.eval_every + 1) * self.config.eval_every
        if self.num_timesteps >= self._next_checkpoint and self.num_timesteps < self.config.steps:
            self.checkpoint()
            self._next_checkpoint = self.num_timesteps + self.config.checkpoint_every

    def _on_training_end(self) -> None:
        self.flush()
        if self._bar is not None:
            self._bar.close()

    # ------------------------------------------------------------------------

    def flush(self) -> None:
        """Append the finished episodes to ``episodes.csv`` and log the rolling success rate."""
        if self._rows:
            self.run.append_rows(self.run.episodes, EPISODE_COLUMNS, self._rows)
            self._rows = []
        rate = self.stats.success_rate()
        if rate is not None:
            self.logger.record("rollout/success_rate_recent", rate)
        self._flushed = time.perf_counter()

    def wall_s(self) -> float:
        """Training wall time of the run so far, over all its sessions [s]."""
        return self._wall_before + time.perf_counter() - self._session_start

    def checkpoint(self) -> None:
        self.flush()
        state = replace(self.state, wall_s=self.wall_s())
        self.state = self.run.save_checkpoint(
            self.num_timesteps, state, lambda folder: write_checkpoint(self.model, folder)
        )

    def evaluate(self) -> None:
        """A deterministic evaluation on the run's fixed episode set; a better one becomes ``best_model.zip``."""
        self.state, row = periodic_evaluation(
            self.model,
            self.config,
            self.run,
            self.state,
            step=self.num_timesteps,
            wall_s=self.wall_s(),
            save_best=lambda path: self.run.save_file(self.model.save, path),
        )
        self.last_eval_step = self.num_timesteps
        write_tensorboard(self.logger, {f"eval/{key}": float(row[key]) for key in EVAL_KEYS}, self.num_timesteps)
        if self._bar is not None:
            self._bar.write(evaluation_message(row, self.state))

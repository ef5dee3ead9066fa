"""The periodic deterministic evaluation of a run, the same for every backend: a fixed seeded episode set, a row
in ``evaluations.csv``, and the best model kept."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from deniednav.envs.task import Outcome
from deniednav.evaluation.rollout import Policy, run_episodes
from deniednav.training.config import TrainConfig
from deniednav.training.run_dir import EVALUATION_COLUMNS, RunDir, RunState

EVAL_SEED = 10_000
"""Seed offset of the periodic evaluation's episode set (fixed for the run, distinct from training)."""
EVAL_KEYS = ("success", "collision", "timeout", "mean_return")
"""What each evaluation logs to TensorBoard, under ``eval/``."""
Saver = Callable[[Path], None]
"""Saves the learner's current model to a path (written atomically)."""


def periodic_evaluation(
    policy: Policy, config: TrainConfig, run: RunDir, state: RunState, *, step: int, wall_s: float, save_best: Saver
) -> tuple[RunState, dict[str, Any]]:
    """Run ``policy`` at ``step`` (``wall_s`` of training so far) on the run's fixed evaluation episodes, append
    the row to ``evaluations.csv`` and, when it beats the best so far (success rate, then mean return),
    ``save_best(run.best_model)``. Returns the new state and the row."""
    episodes = config.eval_episodes
    results = run_episodes(policy, config.env, episodes, seed=EVAL_SEED + config.seed, num_envs=min(16, episodes))
    success, mean_return = results.rate(Outcome.SUCCESS), float(np.mean(results.returns))
    row = {
        "step": step,
        "wall_s": round(wall_s, 2),
        "episodes": episodes,
        "success": success,
        "collision": results.rate(Outcome.COLLISION),
        "timeout": results.rate(Outcome.TIMEOUT),
        "mean_return": round(mean_return, 6),
        "mean_length": float(np.mean(results.lengths)),
    }
    run.append_rows(run.evaluations, EVALUATION_COLUMNS, [row])
    if (success, mean_return) > (state.best_success, state.best_return):
        save_best(run.best_model)
        state = replace(state, best_success=success, best_return=mean_return)
        run.write_state(state)
    return state, row


def evaluation_message(row: dict[str, Any], state: RunState) -> str:
    """One line on a periodic evaluation, for the progress bar."""
    return (
        f"step {row['step']}: deterministic evaluation, {row['success']:.0%} success over {row['episodes']} "
        f"episodes (best {state.best_success:.0%})"
    )

"""How many steps a run really trains: the algorithms stop only at the end of a unit of steps, not at any step.

* PPO and RecurrentPPO stop at the end of a rollout, ``n_steps x n_envs`` steps: ``steps`` rounds up to a whole
  number of rollouts (SB3 checks the total only between rollouts).
* TD3 collects ``train_freq`` steps of its ``n_envs`` environments between updates: ``steps`` rounds up to a
  multiple of ``train_freq x n_envs``.
* DreamerV3 steps its ``n_envs`` environments together and rounds ``steps`` down to a multiple of ``n_envs``.

:func:`trained_steps` is that total (the progress bar's, and what ``state.json`` records at the end);
:func:`rounding_message` is the line ``train`` prints before it starts when the total differs from ``steps``.
"""

from __future__ import annotations

import math

from deniednav.training.config import TrainConfig


def step_unit(config: TrainConfig) -> int:
    """The steps a run trains in whole units of (TD3's ``train_freq`` is a whole number of steps per environment:
    :class:`~deniednav.agents.params.TD3Params` checks it)."""
    params = config.params
    n_envs = params.n_envs
    if config.algo in ("ppo", "recurrent_ppo"):
        return int(params.n_steps) * n_envs  # type: ignore[attr-defined]
    if config.algo == "td3":
        return int(params.train_freq) * n_envs  # type: ignore[attr-defined]
    return n_envs


def trained_steps(config: TrainConfig) -> int:
    """The steps the run trains in all: ``config.steps`` rounded to the algorithm's unit (:func:`step_unit`), up
    for the SB3 algorithms, down for DreamerV3."""
    unit = step_unit(config)
    if config.algo == "dreamerv3":
        return config.steps // unit * unit
    return math.ceil(config.steps / unit) * unit


def rounding_message(config: TrainConfig) -> str | None:
    """What ``train`` says before it starts when the run trains another number of steps than ``config.steps``
    (None when it trains exactly that many)."""
    total = trained_steps(config)
    if total == config.steps:
        return None
    params = config.params
    if config.algo in ("ppo", "recurrent_ppo"):
        why = (
            f"{config.algo} stops only at the end of a rollout of {params.n_steps} steps x {params.n_envs} "  # type: ignore[attr-defined]
            f"environments ({step_unit(config)} steps)"
        )
    elif config.algo == "td3":
        why = f"td3 collects {step_unit(config)} steps between updates (train_freq x {params.n_envs} environments)"
    else:
        why = f"{config.algo} steps its {params.n_envs} environments together"
    return f"{why}: it trains {total} steps, not the {config.steps} asked for"

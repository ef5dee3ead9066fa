"""What a run tells TensorBoard and, optionally, Weights & Biases.

* :func:`write_tensorboard` writes values straight to the TensorBoard files of an SB3 logger at a given step, so
  that an evaluation appears at the step it was made (SB3's own ``record``/``dump`` would hold it until the
  algorithm's next dump, at a later step, and lose the last one).
* :func:`hparam_values` is the flat, scalar form of a config for TensorBoard's HPARAMS tab.
* :class:`Tracking` and :func:`start_tracking`: ``train(config, track=Tracking("my-project"))`` opens a W&B run that
  syncs the run's TensorBoard files, with the config as the W&B config and the W&B files in the run directory
  (``RUN/wandb/``). wandb is the ``track`` extra: ``pip install deniednav[track]``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from deniednav.provenance import provenance
from deniednav.training.config import TrainConfig

WANDB_MODES = ("online", "offline")
HPARAM_METRICS = ("eval/success", "eval/mean_return", "rollout/ep_rew_mean")
"""The curves TensorBoard's HPARAMS tab compares runs by (the eval ones need ``eval_every``)."""


@dataclass(frozen=True)
class Tracking:
    """A Weights & Biases run beside the training run: ``train(config, track=Tracking("my-project"))``."""

    project: str
    """The W&B project."""
    entity: str | None = None
    """The W&B team or user; None = your default entity."""
    mode: str = "online"
    """``online`` (synced as it trains) or ``offline`` (written to ``RUN/wandb/``, ``wandb sync`` it later); the
    ``WANDB_MODE`` environment variable, when set, wins, as in wandb itself."""
    name: str | None = None
    """The W&B run's name; None = the run directory's name."""
    group: str | None = None
    """A W&B group (the seeds of one configuration, for instance)."""
    tags: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.project, str) or not self.project.strip():
            raise ValueError(f"the W&B project must be a non-empty name, got {self.project!r}")
        if self.mode not in WANDB_MODES:
            raise ValueError(f"W&B mode {self.mode!r} is not allowed; choose one of {list(WANDB_MODES)}")
        object.__setattr__(self, "tags", tuple(self.tags))


def as_tracking(track: Tracking | str | None) -> Tracking | None:
    """``train``'s ``track``: a :class:`Tracking`, a W&B project name, or None (no W&B)."""
    if track is None or isinstance(track, Tracking):
        return track
    if isinstance(track, str):
        return Tracking(track)
    raise TypeError(f"track must be a Tracking, a W&B project name or None, got {type(track).__name__}")


def import_wandb() -> Any:
    """wandb, or an ImportError saying how to install it."""
    try:
        import wandb
    except ImportError as exc:
        raise ImportError(
            "tracking a run with Weights & Biases needs wandb, which is not installed: pip install deniednav[track]"
        ) from exc
    return wandb


@contextmanager
def start_tracking(track: Tracking | None, config: TrainConfig, run_dir: Path) -> Iterator[Any]:
    """A W&B run for ``config`` in ``run_dir`` while the block runs (nothing when ``track`` is None), syncing the
    TensorBoard files written after it starts: enter it before the learner creates its TensorBoard writer."""
    if track is None:
        yield None
        return
    wandb = import_wandb()
    run = wandb.init(
        project=track.project,
        entity=track.entity,
        mode=os.environ.get("WANDB_MODE") or track.mode,
        name=track.name or run_dir.resolve().name,
        group=track.group,
        tags=list(track.tags) or None,
        config={**config.to_dict(), "provenance": provenance()},
        dir=str(run_dir),
        sync_tensorboard=True,
        reinit="finish_previous",
    )
    failed = True
    try:
        yield run
        failed = False
    finally:
        run.finish(exit_code=1 if failed else 0)
        if wandb.patched.get("tensorboard"):  # finish() leaves TensorBoard patched: later writers are not synced
            wandb.tensorboard.unpatch()


def hparam_values(config: TrainConfig) -> dict[str, bool | int | float | str]:
    """The config as flat scalars (``params.learning_rate``, ``env.lidar_zone``, ``steps``, ...): what
    TensorBoard's HPARAMS tab takes; sequences and None become their text."""
    flat: dict[str, bool | int | float | str] = {}

    def put(prefix: str, data: dict[str, Any]) -> None:
        for key, value in data.items():
            name = f"{prefix}{key}"
            if isinstance(value, dict):
                put(f"{name}.", value)
            elif isinstance(value, (bool, int, float, str)):
                flat[name] = value
            else:
                flat[name] = str(value)

    put("", {k: v for k, v in config.to_dict().items() if k != "out"})
    return flat


def write_tensorboard(logger: Any, values: dict[str, Any], step: int) -> None:
    """Write ``values`` (scalars, text, an SB3 ``HParam``) to the TensorBoard files of the SB3 ``logger`` at
    ``step``, now, without touching what SB3 has recorded for its next dump."""
    from stable_baselines3.common.logger import TensorBoardOutputFormat

    for output in getattr(logger, "output_formats", ()):
        if isinstance(output, TensorBoardOutputFormat):
            output.write(values, dict.fromkeys(values, ()), step)


def start_values(config: TrainConfig, config_text: str) -> dict[str, Any]:
    """What a new run writes to TensorBoard when it starts: the hyper-parameters (HPARAMS tab) and its
    ``config.yaml`` (TEXT tab, as a code block)."""
    from stable_baselines3.common.logger import HParam

    metrics: dict[str, float | int] = dict.fromkeys(HPARAM_METRICS, 0.0)
    text = "".join(f"    {line}\n" for line in config_text.splitlines())  # Markdown code: indentation kept
    return {"hparams": HParam(hparam_values(config), metrics), "config": text}

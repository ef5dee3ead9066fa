"""``deniednav.train(config) -> Path``: train one run into its directory, or resume it. The CLI calls this.

Every algorithm runs the same steps; what differs (Stable-Baselines3 or sheeprl) is the run's backend
(:mod:`deniednav.training.backends`), chosen once from the algorithm.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from deniednav.training.backends import backend_for, backend_name
from deniednav.training.config import TrainConfig
from deniednav.training.prepare import RunSession, check_device
from deniednav.training.run_dir import RunDir
from deniednav.training.steps import rounding_message
from deniednav.training.tracking import Tracking, as_tracking, import_wandb, start_tracking


def train(
    config: TrainConfig,
    *,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
    trusted: bool = False,
    callbacks: Sequence[Any] = (),
    track: Tracking | str | None = None,
) -> Path:
    """Train ``config`` into ``config.run_dir`` and return that directory.

    A directory that already holds a run is refused, unless ``resume`` (continue the same run from its last
    checkpoint to the same total; a finished run is returned as it is) or ``force`` (delete that run's files and
    start over: deletes what that run's manifest lists, nothing else). The run directory is locked while training:
    a second process training the same directory is refused. The environments and the model are built before
    anything is written, and a new run that fails before its first checkpoint is undone, so the corrected command
    starts afresh. ``trusted`` lets a resumed run unpickle its checkpoint (a ``replay_buffer.pkl`` of older
    deniednav versions, an earlier deniednav's DreamerV3 buffer; ``--trust-model``, docs/security.md).

    ``callbacks``: Stable-Baselines3 ``BaseCallback`` objects, run after the run's own callback at every step
    (TD3, PPO and RecurrentPPO; DreamerV3, trained by sheeprl, refuses them). One that returns False ends the
    training there, and the run is done at that step. ``track``: a :class:`~deniednav.training.tracking.Tracking`
    or a W&B project name, to sync the run's TensorBoard files to Weights & Biases (``pip install
    deniednav[track]``). PPO and RecurrentPPO stop only at the end of a rollout, so the run may train a few more
    steps than ``config.steps``; a line says so before training starts (:mod:`deniednav.training.steps`).
    """
    check_device(config.params.device)
    _check_callbacks(config, callbacks)
    tracking = as_tracking(track)
    if tracking is not None:
        import_wandb()  # missing: an error before the run directory is touched
    backend = backend_for(config.algo)
    run = RunDir(config.run_dir, config.algo)
    with RunSession(run) as session:  # locked; a new run that fails before its first checkpoint is undone
        backend.check(config, run)
        start = session.check(config, resume=resume, force=force)
        if start.state.status == "done":
            print(f"{run.path} is already trained to {start.state.steps} steps; nothing to do")
            return run.path
        with backend.learner(config, run, start.state, trusted) as learner:  # nothing written before it is built
            message = rounding_message(config)
            if message is not None:
                print(message, file=sys.stderr, flush=True)
            state = session.begin(config, start)
            with start_tracking(tracking, config, run.path):  # before the learner opens its TensorBoard writer
                learner.learn(state, progress, callbacks)
    return run.path


def _check_callbacks(config: TrainConfig, callbacks: Sequence[Any]) -> None:
    """SB3 callbacks, and only for the SB3 algorithms."""
    if isinstance(callbacks, (str, bytes)) or not isinstance(callbacks, Sequence):
        raise TypeError(f"callbacks must be a list of Stable-Baselines3 callbacks, got {type(callbacks).__name__}")
    if not callbacks:
        return
    if backend_name(config.algo) != "sb3":
        raise ValueError(
            f"{config.algo} trains with sheeprl, which runs no Stable-Baselines3 callbacks; pass callbacks only "
            "with td3, ppo or recurrent_ppo"
        )
    from stable_baselines3.common.callbacks import BaseCallback

    bad = [repr(c)[:80] for c in callbacks if not isinstance(c, BaseCallback)]
    if bad:
        raise TypeError(
            f"callbacks must be Stable-Baselines3 BaseCallback objects; got {', '.join(bad)} (subclass "
            "stable_baselines3.common.callbacks.BaseCallback, or wrap a function f(locals, globals) -> bool in its "
            "ConvertCallback)"
        )

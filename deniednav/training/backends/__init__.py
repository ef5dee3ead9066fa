"""The two ways a run trains, behind one interface: Stable-Baselines3 (TD3, PPO, RecurrentPPO) and sheeprl
(DreamerV3). :func:`deniednav.training.train.train` picks the backend once, from the algorithm::

    backend = backend_for(config.algo)
    backend.check(config, run)                             # what the backend can refuse before the directory
    start = session.check(config, ...)                     # the run directory's refusals
    with backend.learner(config, run, start.state, trusted) as learner:  # built, or resumed from a checkpoint
        learner.learn(session.begin(config, start), progress, callbacks) # checkpoints, evaluations, final model

Both write the same run directory (:mod:`deniednav.training.run_dir`); the backend decides how its learner saves
checkpoints and the final model there, and how a saved model loads again as a policy for evaluation.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from contextlib import AbstractContextManager
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from deniednav.agents.params import ALGORITHMS, SB3_ALGORITHMS

if TYPE_CHECKING:
    from deniednav.evaluation.rollout import Policy
    from deniednav.training.config import TrainConfig
    from deniednav.training.run_dir import RunDir, RunState


class Learner(Protocol):
    """A run's model, built or resumed, on its training environments."""

    def learn(self, state: RunState, progress: bool, callbacks: Sequence[Any] = ()) -> None:
        """Train from ``state`` to the run's total, writing checkpoints, evaluations, logs and the final model, and
        ``state.json`` done at the end; ``callbacks`` (SB3 ``BaseCallback`` objects, SB3 backend only) run
        beside the run's own."""


class Backend(Protocol):
    """How runs of a family of algorithms are built, trained and loaded."""

    def check(self, config: TrainConfig, run: RunDir) -> None:
        """Refuse, before the run directory is checked or written, what this backend can tell is wrong."""

    def learner(
        self, config: TrainConfig, run: RunDir, state: RunState, trusted: bool
    ) -> AbstractContextManager[Learner]:
        """The learner of ``config`` from ``state`` (a fresh one, or the checkpoint's; nothing unpickled unless
        ``trusted``), closed on exit. It is built before anything is written, so a config error or a corrupt
        checkpoint raises here."""

    def load_policy(self, config: TrainConfig, run: RunDir, path: Path, device: str, trusted: bool) -> Policy:
        """The model file ``path`` of the run as a policy for the evaluation protocol."""


BACKENDS = {"sb3": "deniednav.training.backends.sb3", "sheeprl": "deniednav.training.backends.sheeprl"}
"""Each backend's module (imported when a run needs it: SB3 and sheeprl are heavy)."""


def backend_name(algo: str) -> str:
    """``sb3`` for the Stable-Baselines3 algorithms, ``sheeprl`` for DreamerV3."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGORITHMS)}")
    return "sb3" if algo in SB3_ALGORITHMS else "sheeprl"


def backend_for(algo: str) -> Backend:
    """The backend that trains ``algo``."""
    backend: Backend = importlib.import_module(BACKENDS[backend_name(algo)]).BACKEND
    return backend

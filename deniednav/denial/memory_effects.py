"""The effects of any sensor that replay what its history remembers (:mod:`deniednav.denial.history`).

``freeze`` repeats each row's last clean reading from before its zone; ``delay`` returns the reading of
``steps`` steps ago (the episode's first while the episode is younger). Both change the rows inside in place,
from the :class:`~deniednav.denial.history.History` the environment has pushed this step's readings into;
without one (a one-off reading, the viewer's) the clean readings are kept.
"""

from __future__ import annotations

import numpy as np

from deniednav.denial.context import Context
from deniednav.denial.effect_params import Delay, Freeze


def freeze(params: Freeze, readings: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """The rows inside get their environment's last reading from outside the zone."""
    if context.history is not None:
        context.history.fill_clean(readings, inside, context.envs)


def delay(params: Delay, readings: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """The rows inside get their environment's reading of ``params.steps`` steps ago."""
    if context.history is not None:
        context.history.fill_delayed(readings, inside, context.envs, params.steps)

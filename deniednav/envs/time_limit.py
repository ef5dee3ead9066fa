"""The episode limit, one number however it is given: ``max_steps``, or gymnasium's ``max_episode_steps``.

gymnasium has two ways to set an episode's length, and deniednav honours both as the same limit, so that the
truncation is always the environment's own (``Outcome.TIMEOUT``, a timeout returning exactly -1):

* ``gymnasium.make_vec(id, max_episode_steps=N)`` passes ``max_episode_steps`` to the vector entry point, which
  takes it for ``max_steps`` (:func:`episode_kwargs`);
* ``gymnasium.make(id, max_episode_steps=N)`` never tells the environment: it wraps it in
  ``gymnasium.wrappers.TimeLimit(env, N)``. The single environment looks, at each reset, for the ``TimeLimit``
  resetting it (:func:`wrapping_time_limit`) and takes the shortest one's limit for ``max_steps``. This holds for a
  ``TimeLimit`` applied by hand too.

Both given and different (``max_steps=30`` with ``max_episode_steps=100``) is refused: they name the same limit.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Any

from gymnasium.envs.registration import EnvSpec
from gymnasium.wrappers import TimeLimit

from deniednav.envs.config import MAX_STEPS
from deniednav.validation import check_integer


def episode_kwargs(kwargs: dict[str, Any], max_episode_steps: int | None) -> dict[str, Any]:
    """``kwargs`` with gymnasium's ``max_episode_steps`` given as ``max_steps``; a ``ValueError`` when both are
    given and differ."""
    if max_episode_steps is None:
        return kwargs
    check_integer("max_episode_steps", max_episode_steps, 1, MAX_STEPS)
    if "max_steps" in kwargs and kwargs["max_steps"] != max_episode_steps:
        raise ValueError(conflict(max_episode_steps, kwargs["max_steps"]))
    return {**kwargs, "max_steps": int(max_episode_steps)}


def conflict(max_episode_steps: int, max_steps: object) -> str:
    """The error of an episode limit given twice, differently."""
    return (
        f"max_episode_steps={max_episode_steps} and max_steps={max_steps!r} disagree: both are the episode limit "
        "(max_episode_steps is gymnasium's name for it); give one of them"
    )


def wrapping_time_limit(env: Any) -> int | None:
    """The shortest ``max_episode_steps`` of the ``gymnasium.wrappers.TimeLimit`` wrappers whose reset is resetting
    ``env`` now (None when there is none). Call it from ``env.reset``: it reads the frames of the resets under way
    (``gymnasium.make`` hands the limit only to the wrapper it adds, never to the environment)."""
    reset_code = TimeLimit.reset.__code__
    limits = []
    frame = inspect.currentframe()
    while frame is not None:
        if frame.f_code is reset_code:
            wrapper = frame.f_locals.get("self")
            if isinstance(wrapper, TimeLimit) and wrapper.unwrapped is env:
                limits.append(int(wrapper._max_episode_steps))
        frame = frame.f_back
    del frame
    return min(limits) if limits else None


def with_limit(spec: EnvSpec | None, max_steps: int) -> EnvSpec | None:
    """``spec`` (as ``gymnasium.make`` sets it) with ``max_episode_steps`` the environment's episode limit."""
    return None if spec is None else dataclasses.replace(spec, max_episode_steps=max_steps)

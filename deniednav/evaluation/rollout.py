"""Run a policy on a seeded set of episodes, split evenly across a batch of environments.

Episode ``j`` of a set seeded ``s`` is reset from its own seed, derived from ``(s, j)`` alone, so it has the same
spawn, goal and zones whatever the number of environments and whichever policy drives: comparisons are
paired. Episode ``j`` runs in environment ``j % num_envs``, so every environment runs the same number of
episodes and short (crashed) episodes are not over-sampled.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from deniednav.agents.vec_env import to_sb3_obs
from deniednav.envs.config import EnvConfig
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv


class Policy(Protocol):
    """Anything with SB3's ``predict``: observations in SB3's layout in, a batch of actions and a state out."""

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray, Any]: ...


@dataclass(frozen=True)
class EpisodeResults:
    """One entry per episode, in episode order."""

    outcome: np.ndarray
    """:class:`Outcome` of each episode (int8)."""
    returns: np.ndarray
    """Sum of rewards of each episode."""
    lengths: np.ndarray
    """Steps of each episode."""

    def rate(self, outcome: Outcome) -> float:
        """Fraction of the episodes that ended with ``outcome``."""
        return float(np.mean(self.outcome == outcome)) if len(self.outcome) else 0.0


def episode_seed(seed: int, episode: int) -> int:
    """The reset seed of episode ``episode`` of the set seeded ``seed``: a pure function of the two."""
    return int(np.random.SeedSequence([int(seed), int(episode)]).generate_state(1, np.uint64)[0])


def run_episodes(
    policy: Policy, config: EnvConfig, episodes: int, seed: int = 0, num_envs: int = 16, deterministic: bool = True
) -> EpisodeResults:
    """Run ``episodes`` episodes of ``config`` with ``policy`` and return their outcomes, returns and lengths."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    n = max(1, min(int(num_envs), episodes))
    env = DeniedNavVectorEnv(n, autoreset_mode="Disabled", **config.__dict__)
    outcome = np.zeros(episodes, dtype=np.int8)
    returns = np.zeros(episodes)
    lengths = np.zeros(episodes, dtype=np.int64)
    current = np.arange(n)  # the episode each environment runs; >= episodes once its share is done
    obs, _ = env.reset(seed=[episode_seed(seed, int(j)) for j in current])
    starts = np.ones(n, dtype=np.bool_)
    state = None
    while (current < episodes).any():
        actions, state = policy.predict(to_sb3_obs(obs), state=state, episode_start=starts, deterministic=deterministic)
        obs, reward, terminated, truncated, info = env.step(actions)
        running = current < episodes
        rows = current[running]
        returns[rows] += reward[running]
        lengths[rows] += 1
        done = (terminated | truncated) & running
        starts = done.copy()
        if not done.any():
            continue
        outcome[current[done]] = info["outcome"][done]
        current[done] += n
        reseed = done & (current < episodes)
        if reseed.any():
            seeds: list[int | None] = [
                episode_seed(seed, int(j)) if r else None for j, r in zip(current, reseed, strict=True)
            ]
            fresh, _ = env.reset(seed=seeds, options={"reset_mask": reseed})
            obs = _merge(obs, fresh, reseed)
    env.close()
    return EpisodeResults(outcome, returns, lengths)


def _merge(obs: Any, fresh: Any, mask: np.ndarray) -> Any:
    """The observations with the rows in ``mask`` taken from ``fresh``."""
    if isinstance(obs, dict):
        return {k: _merge(obs[k], fresh[k], mask) for k in obs}
    out = obs.copy()
    out[mask] = fresh[mask]
    return out

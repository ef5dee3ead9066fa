"""Run a policy on a seeded set of episodes, split evenly across a batch of environments.

Episode ``j`` of a set seeded ``s`` is reset from its own seed, derived from ``(s, j)`` alone, so it has the same
spawn, goal and zones whatever the number of environments and whichever policy drives: comparisons are
paired. Episode ``j`` runs in environment ``j % num_envs``, so every environment runs the same number of
episodes and short (crashed) episodes are not over-sampled.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from deniednav.envs.config import EnvConfig
from deniednav.envs.layout import to_sb3_obs
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.evaluation.spec import episode_seed
from deniednav.sensors.kinds import Sensor


class Policy(Protocol):
    """Anything with SB3's ``predict``: observations in SB3's layout in, a batch of actions and a state out."""

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray, Any]: ...


@dataclass(frozen=True)
class StepRecords:
    """One entry per step of every episode, in the order the steps were taken (see ``records.STEP_COLUMNS``)."""

    episode: np.ndarray
    """Index of the step's episode in the set."""
    step: np.ndarray
    """1 .. length: the state after the step's action."""
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    v: np.ndarray
    w: np.ndarray
    reward: np.ndarray
    in_lidar_zone: np.ndarray
    in_camera_zone: np.ndarray
    in_goal_zone: np.ndarray
    dist_to_goal: np.ndarray


@dataclass(frozen=True)
class EpisodeResults:
    """One entry per episode, in episode order."""

    outcome: np.ndarray
    """:class:`Outcome` of each episode (int8)."""
    returns: np.ndarray
    """Sum of rewards of each episode."""
    lengths: np.ndarray
    """Steps of each episode."""
    seeds: np.ndarray
    """The reset seed of each episode (uint64)."""
    spawn: np.ndarray
    """``x, y, yaw`` at the start, (episodes, 3)."""
    goal: np.ndarray
    """The goal, (episodes, 2)."""
    lidar_center: np.ndarray
    """Centre of the episode's Lidar zone, (episodes, 2)."""
    camera_center: np.ndarray
    """Centre of the episode's camera zone, (episodes, 2)."""
    goal_center: np.ndarray
    """Centre of the episode's goal zone, (episodes, 2)."""
    path_length: np.ndarray
    """Distance the reference point travelled [m]."""
    steps_in_lidar_zone: np.ndarray
    """Steps that ended inside the Lidar zone."""
    steps_in_camera_zone: np.ndarray
    """Steps that ended inside the camera zone."""
    steps_in_goal_zone: np.ndarray
    """Steps that ended inside the goal zone."""
    collision_in_zone: np.ndarray
    """The episode ended in a collision inside a zone (Lidar, camera or goal)."""
    trajectory: StepRecords | None = None
    """Every step, when asked for."""

    def rate(self, outcome: Outcome) -> float:
        """Fraction of the episodes that ended with ``outcome``."""
        return float(np.mean(self.outcome == outcome)) if len(self.outcome) else 0.0


def run_episodes(
    policy: Policy, config: EnvConfig, episodes: int, seed: int = 0, num_envs: int = 16, deterministic: bool = True
) -> EpisodeResults:
    """Run episodes ``0 .. episodes-1`` of the set seeded ``seed`` (see :func:`rollout`)."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    seeds = [episode_seed(seed, j) for j in range(episodes)]
    return rollout(policy, config, seeds, num_envs=num_envs, deterministic=deterministic)


def rollout(
    policy: Policy,
    config: EnvConfig,
    seeds: Sequence[int],
    num_envs: int = 16,
    deterministic: bool = True,
    record_steps: bool = False,
    progress: Callable[[int], object] | None = None,
) -> EpisodeResults:
    """Run one episode per reset seed with ``policy`` on ``config`` and return what happened in each.

    Episode ``j`` runs in environment ``j % num_envs``. ``progress(k)`` is called as ``k`` more episodes end.
    """
    seed_array = np.asarray(seeds, dtype=np.uint64)
    episodes = len(seed_array)
    if episodes < 1:
        raise ValueError("rollout needs at least one episode seed")
    n = max(1, min(int(num_envs), episodes))
    env = DeniedNavVectorEnv(n, autoreset_mode="Disabled", **config.kwargs())
    acc = _Accumulator(episodes, record_steps)
    current = np.arange(n)  # the episode each environment runs; >= episodes once its share is done
    obs, _ = env.reset(seed=[int(seed_array[j]) for j in current])
    acc.start(env, current, np.ones(n, dtype=np.bool_))
    starts = np.ones(n, dtype=np.bool_)
    state = None
    while (current < episodes).any():
        actions, state = policy.predict(to_sb3_obs(obs), state=state, episode_start=starts, deterministic=deterministic)
        obs, reward, terminated, truncated, info = env.step(actions)
        running = current < episodes
        acc.step(current, running, np.asarray(actions, dtype=np.float64), reward, info)
        done = (terminated | truncated) & running
        starts = done.copy()
        if not done.any():
            continue
        acc.finish(current, done, info)
        if progress is not None:
            progress(int(done.sum()))
        current[done] += n
        reseed = done & (current < episodes)
        if reseed.any():
            fresh, _ = env.reset(
                seed=[int(seed_array[j]) if r else None for j, r in zip(current, reseed, strict=True)],
                options={"reset_mask": reseed},
            )
            obs = _merge(obs, fresh, reseed)
            acc.start(env, current, reseed)
    env.close()
    return acc.results(seed_array)


class _Accumulator:
    """Per-episode sums and, optionally, the step records, filled as the batch steps."""

    def __init__(self, episodes: int, record_steps: bool) -> None:
        self.outcome = np.zeros(episodes, dtype=np.int8)
        self.returns = np.zeros(episodes)
        self.lengths = np.zeros(episodes, dtype=np.int64)
        self.spawn = np.zeros((episodes, 3))
        self.goal = np.zeros((episodes, 2))
        self.lidar_center = np.zeros((episodes, 2))
        self.camera_center = np.zeros((episodes, 2))
        self.goal_center = np.zeros((episodes, 2))
        self.path_length = np.zeros(episodes)
        self.in_lidar = np.zeros(episodes, dtype=np.int64)
        self.in_camera = np.zeros(episodes, dtype=np.int64)
        self.in_goal = np.zeros(episodes, dtype=np.int64)
        self.collision_in_zone = np.zeros(episodes, dtype=np.bool_)
        self.last_xy = np.zeros((episodes, 2))
        self.steps: list[dict[str, np.ndarray]] | None = [] if record_steps else None

    def start(self, env: DeniedNavVectorEnv, current: np.ndarray, mask: np.ndarray) -> None:
        rows = current[mask]
        state = env.state
        self.spawn[rows] = state.poses[mask]
        self.goal[rows] = state.goals[mask]
        self.lidar_center[rows] = state.centers[Sensor.LIDAR][mask]
        self.camera_center[rows] = state.centers[Sensor.CAMERA][mask]
        self.goal_center[rows] = state.centers[Sensor.GOAL][mask]
        self.last_xy[rows] = state.poses[mask, :2]

    def step(
        self, current: np.ndarray, running: np.ndarray, actions: np.ndarray, reward: np.ndarray, info: dict[str, Any]
    ) -> None:
        rows = current[running]
        xy = info["position"][running]
        self.returns[rows] += reward[running]
        self.lengths[rows] += 1
        self.path_length[rows] += np.hypot(*(xy - self.last_xy[rows]).T)
        self.last_xy[rows] = xy
        in_lidar, in_camera = info["in_lidar_zone"][running], info["in_camera_zone"][running]
        in_goal = info["in_goal_zone"][running]
        self.in_lidar[rows] += in_lidar
        self.in_camera[rows] += in_camera
        self.in_goal[rows] += in_goal
        if self.steps is not None:
            self.steps.append(
                {
                    "episode": rows,
                    "step": self.lengths[rows].copy(),
                    "x": xy[:, 0],
                    "y": xy[:, 1],
                    "yaw": info["yaw"][running],
                    "v": actions[running, 0],
                    "w": actions[running, 1],
                    "reward": reward[running],
                    "in_lidar_zone": in_lidar.copy(),
                    "in_camera_zone": in_camera.copy(),
                    "in_goal_zone": in_goal.copy(),
                    "dist_to_goal": info["dist_to_goal"][running],
                }
            )

    def finish(self, current: np.ndarray, done: np.ndarray, info: dict[str, Any]) -> None:
        rows = current[done]
        self.outcome[rows] = info["outcome"][done]
        inside = info["in_lidar_zone"][done] | info["in_camera_zone"][done] | info["in_goal_zone"][done]
        self.collision_in_zone[rows] = (info["outcome"][done] == Outcome.COLLISION) & inside

    def results(self, seeds: np.ndarray) -> EpisodeResults:
        trajectory = None
        if self.steps is not None:
            columns = {k: np.concatenate([s[k] for s in self.steps]) for k in self.steps[0]}
            order = np.lexsort((columns["step"], columns["episode"]))  # episode by episode, step by step
            trajectory = StepRecords(**{k: v[order] for k, v in columns.items()})
        return EpisodeResults(
            self.outcome,
            self.returns,
            self.lengths,
            seeds,
            self.spawn,
            self.goal,
            self.lidar_center,
            self.camera_center,
            self.goal_center,
            self.path_length,
            self.in_lidar,
            self.in_camera,
            self.in_goal,
            self.collision_in_zone,
            trajectory,
        )


def _merge(obs: Any, fresh: Any, mask: np.ndarray) -> Any:
    """The observations with the rows in ``mask`` taken from ``fresh``."""
    if isinstance(obs, dict):
        return {k: _merge(obs[k], fresh[k], mask) for k in obs}
    out = obs.copy()
    out[mask] = fresh[mask]
    return out

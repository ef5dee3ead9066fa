"""The evaluation protocol (SPEC 6): a policy on every condition of an :class:`EvalSpec`, as record tables.

Episode ``j`` of repeat ``r`` is reset from ``episode_seed(spec.seed, r, j)``, for every condition: the spawn and
goal of an episode are the same at every zone size and for every policy, and (with random placement) the zone
centre is the same for every policy. Comparisons are paired.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pandas as pd

from deniednav.envs.config import EnvConfig
from deniednav.envs.layout import channels_first
from deniednav.envs.observations import observation_space
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.evaluation.metrics import spl
from deniednav.evaluation.records import EPISODE_COLUMNS, STEP_COLUMNS
from deniednav.evaluation.rollout import EpisodeResults, Policy, rollout
from deniednav.evaluation.spec import EvalSpec, episode_seed
from deniednav.progress import Progress


@dataclass(frozen=True)
class PolicyInfo:
    """What the records say about the policy being evaluated."""

    policy_id: str
    """Its name in the records and the report."""
    env: EnvConfig
    """The task it was trained on (its modality decides the observations)."""
    train_config: dict[str, Any] | None = None
    """The full training config (``TrainConfig.to_dict()``), when known."""

    def columns(self) -> dict[str, Any]:
        """The policy columns of an episode row (``records.POLICY_COLUMNS``)."""
        t = self.train_config or {}
        params = t.get("params") or {}
        return {
            "policy_id": self.policy_id,
            "algo": t.get("algo", ""),
            "modality": self.env.modality,
            "preset": t.get("preset", ""),
            "train_steps": int(t.get("steps", -1)),
            "train_seed": int(t.get("seed", -1)),
            "learning_rate": float(params.get("learning_rate", np.nan)),
            "train_map": self.env.map,
            "train_goal": self.env.goal,
            "train_lidar_zone": float(self.env.lidar_zone),
            "train_camera_zone": float(self.env.camera_zone),
            "train_goal_zone": float(self.env.goal_zone),
            "train_config": json.dumps(t, sort_keys=True) if t else "",
        }


@dataclass(frozen=True)
class Records:
    """The result of one evaluation: episode rows and step rows (see ``records``)."""

    episodes: pd.DataFrame
    steps: pd.DataFrame


def conditions(spec: EvalSpec, trained: EnvConfig) -> list[EnvConfig]:
    """The task of every zone size of the spec, each checked by building it (a zone larger than the map, an
    unknown map or effect is a ``ValueError`` here, before any episode runs)."""
    configs = [spec.condition(trained, float(zone)) for zone in spec.zones]
    for config in configs:
        DeniedNavVectorEnv(1, **asdict(config)).close()
    return configs


def check_policy_space(policy: Policy, trained: EnvConfig) -> None:
    """A policy that knows its observation space must expect the observations of ``trained``'s modality."""
    space = getattr(policy, "observation_space", None)
    if space is None:
        return
    expected = channels_first(observation_space(trained))
    if space != expected:
        raise ValueError(
            f"the policy expects observations {space}, but modality {trained.modality!r} with image size "
            f"{trained.image_size} gives {expected}: it was trained on another modality or image size"
        )


def evaluate_policy(
    policy: Policy,
    info: PolicyInfo,
    spec: EvalSpec,
    num_envs: int = 100,
    record_steps: bool = True,
    progress: bool = True,
) -> Records:
    """Run ``policy`` on every condition and repeat of ``spec`` and return the records."""
    check_policy_space(policy, info.env)
    configs = conditions(spec, info.env)
    total = len(configs) * spec.repeats * spec.episodes
    episode_frames, step_frames = [], []
    with Progress(total, desc=f"evaluate {info.policy_id}", unit="episode", enabled=progress) as bar:
        for zone, config in zip(spec.zones, configs, strict=True):
            for repeat in range(spec.repeats):
                seeds = [episode_seed(spec.seed, repeat, j) for j in range(spec.episodes)]
                res = rollout(
                    policy,
                    config,
                    seeds,
                    num_envs=num_envs,
                    deterministic=spec.deterministic,
                    record_steps=record_steps,
                    progress=bar.advance,
                )
                episode_frames.append(episode_frame(res, info, spec, config, float(zone), repeat))
                if res.trajectory is not None:
                    step_frames.append(step_frame(res, info.policy_id, float(zone), repeat))
    steps = pd.concat(step_frames, ignore_index=True) if step_frames else pd.DataFrame(columns=list(STEP_COLUMNS))
    return Records(pd.concat(episode_frames, ignore_index=True), steps)


def episode_frame(
    res: EpisodeResults, info: PolicyInfo, spec: EvalSpec, config: EnvConfig, zone: float, repeat: int
) -> pd.DataFrame:
    """The episode rows of one condition and repeat, in ``EPISODE_COLUMNS`` order."""
    n = len(res.outcome)
    straight = np.hypot(*(res.goal - res.spawn[:, :2]).T)
    success = res.outcome == Outcome.SUCCESS
    condition = {
        "eval_map": config.map,
        "eval_goal": config.goal,
        "zone_placement": config.zone_placement,
        "denied": spec.denied_sensor(config.modality),
        "eval_zone": zone,
        "lidar_effect": config.lidar_effect,
        "camera_effect": config.camera_effect,
        "goal_effect": config.goal_effect,
        "eval_config": json.dumps(asdict(config), sort_keys=True),
    }
    columns: dict[str, Any] = {
        **info.columns(),
        **condition,
        "spec_seed": spec.seed,
        "repeat": repeat,
        "episode": np.arange(n),
        "episode_seed": res.seeds,
        "outcome": [Outcome(int(o)).name for o in res.outcome],
        "steps": res.lengths,
        "return": res.returns,
        "path_length": res.path_length,
        "straight_line": straight,
        "spl": spl(success, straight - config.goal_radius, res.path_length),
        "steps_in_lidar_zone": res.steps_in_lidar_zone,
        "steps_in_camera_zone": res.steps_in_camera_zone,
        "steps_in_goal_zone": res.steps_in_goal_zone,
        "collision_in_zone": res.collision_in_zone,
        "start_x": res.spawn[:, 0],
        "start_y": res.spawn[:, 1],
        "start_yaw": res.spawn[:, 2],
        "goal_x": res.goal[:, 0],
        "goal_y": res.goal[:, 1],
        "lidar_zone": float(config.lidar_zone),
        "lidar_zone_x": res.lidar_center[:, 0],
        "lidar_zone_y": res.lidar_center[:, 1],
        "camera_zone": float(config.camera_zone),
        "camera_zone_x": res.camera_center[:, 0],
        "camera_zone_y": res.camera_center[:, 1],
        "goal_zone": float(config.goal_zone),
        "goal_zone_x": res.goal_center[:, 0],
        "goal_zone_y": res.goal_center[:, 1],
    }
    frame = pd.DataFrame({k: np.repeat(v, n) if np.ndim(v) == 0 else v for k, v in columns.items()})
    return frame[list(EPISODE_COLUMNS)]


def step_frame(res: EpisodeResults, policy_id: str, zone: float, repeat: int) -> pd.DataFrame:
    """The step rows of one condition and repeat, in ``STEP_COLUMNS`` order."""
    t = res.trajectory
    assert t is not None
    columns = {k: getattr(t, k) for k in STEP_COLUMNS if hasattr(t, k)}
    frame = pd.DataFrame({"policy_id": policy_id, "eval_zone": zone, "repeat": repeat, **columns})
    return frame[list(STEP_COLUMNS)]

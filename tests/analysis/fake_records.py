"""Hand-made results directories with the exact record columns, for the analysis tests (no environment runs)."""

from __future__ import annotations

import json
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from deniednav.evaluation.records import EPISODE_COLUMNS, STEP_COLUMNS
from deniednav.io import write_atomic, write_text_atomic

OUTCOME_CYCLE = ("SUCCESS", "SUCCESS", "COLLISION", "TIMEOUT", "SUCCESS", "COLLISION", "SUCCESS")
"""Episode e of a repeat and zone index ends OUTCOME_CYCLE[(e + repeat + 3 zone index) % 7]: rates vary."""


@dataclass(frozen=True)
class FakePolicy:
    """One policy's results directory."""

    policy_id: str
    algo: str = "ppo"
    modality: str = "lidar"
    train_lidar_zone: float = 0.0
    train_camera_zone: float = 0.0
    train_goal_zone: float = 0.0
    learning_rate: float = 3e-3
    train_goal: str = "random"
    train_steps: int = 1000
    seed: int = 0
    zones: tuple[float, ...] = (0.0, 3.0)
    repeats: int = 2
    episodes: int = 5
    steps: int = 4
    eval_map: str = "td3"
    zone_placement: str = "random"
    denied: str = "lidar"
    lidar_effect: str = "gaussian"
    camera_effect: str = "blackout"
    goal_effect: str = "goal_noise"
    train_env: dict[str, object] = field(default_factory=dict)
    """Further training EnvConfig fields (effects, ...)."""
    curriculum_steps: int = 0
    training_log: bool = True
    params: dict[str, object] = field(default_factory=lambda: {"n_steps": 64})
    always: str | None = None
    """Every episode ends so (``COLLISION``: a 0 % success policy); None = OUTCOME_CYCLE."""

    @property
    def train_config(self) -> dict[str, object]:
        env = {
            "modality": self.modality,
            "map": "td3",
            "goal": self.train_goal,
            "lidar_zone": self.train_lidar_zone,
            "camera_zone": self.train_camera_zone,
            "goal_zone": self.train_goal_zone,
            **self.train_env,
        }
        return {
            "algo": self.algo,
            "env": env,
            "params": {**self.params, "learning_rate": self.learning_rate},
            "steps": self.train_steps,
            "seed": self.seed,
            "preset": "cpu",
            "curriculum_steps": self.curriculum_steps,
        }


def outcome(episode: int, repeat: int, zone_index: int) -> str:
    return OUTCOME_CYCLE[(episode + repeat + 3 * zone_index) % len(OUTCOME_CYCLE)]


def episode_frames(p: FakePolicy) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``episodes.parquet`` and ``steps.parquet`` frames: straight paths from spawn towards the goal."""
    rng = np.random.default_rng(zlib.crc32(p.policy_id.encode()))
    episodes, steps = [], []
    for zi, zone in enumerate(p.zones):
        for repeat in range(p.repeats):
            for e in range(p.episodes):
                row = _episode_row(p, zone, repeat, e, p.always or outcome(e, repeat, zi), rng)
                episodes.append(row)
                xs = np.linspace(row["start_x"], row["goal_x"], p.steps + 1)[1:]
                ys = np.linspace(row["start_y"], row["goal_y"], p.steps + 1)[1:]
                steps += [_step_row(p, zone, repeat, e, k, xs[k], ys[k]) for k in range(p.steps)]
    ep, st = pd.DataFrame(episodes), pd.DataFrame(steps)
    assert list(ep.columns) == list(EPISODE_COLUMNS) and list(st.columns) == list(STEP_COLUMNS)
    return ep, st


def _step_row(p: FakePolicy, zone: float, repeat: int, e: int, k: int, x: float, y: float) -> dict:
    """Step ``k`` of an episode: driving at 0.5 m/s, outside every zone."""
    return {
        "policy_id": p.policy_id,
        "eval_zone": zone,
        "repeat": repeat,
        "episode": e,
        "step": k + 1,
        "x": x,
        "y": y,
        "yaw": 0.0,
        "v": 0.5,
        "w": 0.0,
        "reward": -0.02,
        "in_lidar_zone": False,
        "in_camera_zone": False,
        "in_goal_zone": False,
        "dist_to_goal": 1.0,
    }


def _episode_row(p: FakePolicy, zone: float, repeat: int, e: int, out: str, rng: np.random.Generator) -> dict:
    sx, sy, gx, gy = rng.uniform(-4, 4, size=4)
    centre = (0.0, 0.0) if p.zone_placement == "static" else tuple(rng.uniform(-5 + zone / 2, 5 - zone / 2, 2))
    lidar = zone if p.denied in ("lidar", "both") else 0.0
    camera = zone if p.denied in ("camera", "both") else 0.0
    goal = zone if p.denied == "goal" else 0.0
    success = out == "SUCCESS"
    return {
        "policy_id": p.policy_id,
        "algo": p.algo,
        "modality": p.modality,
        "preset": "cpu",
        "train_steps": p.train_steps,
        "train_seed": p.seed,
        "learning_rate": p.learning_rate,
        "train_map": "td3",
        "train_goal": p.train_goal,
        "train_lidar_zone": p.train_lidar_zone,
        "train_camera_zone": p.train_camera_zone,
        "train_goal_zone": p.train_goal_zone,
        "train_config": json.dumps(p.train_config),
        "eval_map": p.eval_map,
        "eval_goal": p.train_goal,
        "zone_placement": p.zone_placement,
        "denied": p.denied,
        "eval_zone": zone,
        "lidar_effect": p.lidar_effect,
        "camera_effect": p.camera_effect,
        "goal_effect": p.goal_effect,
        "eval_config": json.dumps({"map": p.eval_map}),
        "spec_seed": 0,
        "repeat": repeat,
        "episode": e,
        "episode_seed": 1000 * repeat + e,
        "outcome": out,
        "steps": p.steps,
        "return": 0.9 if success else -1.0,
        "path_length": 5.0,
        "straight_line": 4.0,
        "spl": 0.7 if success else 0.0,
        "steps_in_lidar_zone": 0,
        "steps_in_camera_zone": 0,
        "steps_in_goal_zone": 0,
        "collision_in_zone": False,
        "start_x": sx,
        "start_y": sy,
        "start_yaw": 0.0,
        "goal_x": gx,
        "goal_y": gy,
        "lidar_zone": lidar,
        "lidar_zone_x": centre[0],
        "lidar_zone_y": centre[1],
        "camera_zone": camera,
        "camera_zone_x": centre[0],
        "camera_zone_y": centre[1],
        "goal_zone": goal,
        "goal_zone_x": centre[0],
        "goal_zone_y": centre[1],
    }


def training_frame(p: FakePolicy, episodes: int = 60) -> pd.DataFrame:
    """A rising training curve: ``episodes`` rows over ``train_steps`` steps."""
    step = np.linspace(p.train_steps / episodes, p.train_steps, episodes).astype(int)
    ret = np.linspace(-1.0, 0.8, episodes) * (1.0 if p.learning_rate < 0.01 else 0.3)
    out = np.where(ret > 0, "SUCCESS", "COLLISION")
    return pd.DataFrame({"step": step, "env": np.arange(episodes) % 4, "return": ret, "length": 20, "outcome": out})


def write_fake_results(folder: Path, p: FakePolicy) -> Path:
    """A complete results directory for ``p`` at ``folder``; returns ``folder``."""
    episodes, steps = episode_frames(p)
    spec = {
        "zones": list(p.zones),
        "denied": p.denied,
        "map": p.eval_map,
        "goal": p.train_goal,
        "zone_placement": p.zone_placement,
        "zone_center": [0.0, 0.0],
        "lidar_effect": p.lidar_effect,
        "lidar_effect_std": 3.0,
        "camera_effect": p.camera_effect,
        "goal_effect": p.goal_effect,
        "episodes": p.episodes,
        "repeats": p.repeats,
        "seed": 0,
        "deterministic": True,
    }
    evaluation = {
        "policy_id": p.policy_id,
        "run_dir": f"runs/{p.policy_id}",
        "model": "model.zip",
        "train_config": p.train_config,
        "spec": spec,
        "num_envs": 4,
        "wall_s": 1.5,
        "version": "0.1.0",
    }
    write_text_atomic(yaml.safe_dump(evaluation, sort_keys=False), folder / "evaluation.yaml")
    if p.training_log:
        write_atomic(training_frame(p), folder / "training_episodes.csv")
    write_atomic(steps, folder / "steps.parquet")
    write_atomic(episodes, folder / "episodes.parquet")
    return folder


LIDAR_STUDY = (
    FakePolicy("ppo-lidar-z0", algo="ppo"),
    FakePolicy("td3-lidar-z0", algo="td3", learning_rate=3e-4),
    FakePolicy("ppo-lidar-z3", algo="ppo", train_lidar_zone=3.0),
)
"""Two regimes (clean, 3x3), two zones each: the Lidar noise study in miniature."""

LR_STUDY = (
    FakePolicy("ppo-lidar-lr3e-2", learning_rate=3e-2, zones=(0.0,)),
    FakePolicy("ppo-lidar-lr3e-4", learning_rate=3e-4, zones=(0.0,)),
)
"""With LIDAR_STUDY's ppo-lidar-z0 (lr 3e-3): three PPO Lidar runs that differ only in learning rate."""

CAMERA_EMPTY = FakePolicy(
    "ppo-camera-z0-empty",
    modality="camera",
    train_goal="static",
    eval_map="empty",
    zone_placement="static",
    denied="camera",
    params={"n_steps": 32},
)
"""A camera policy on the empty map with a static zone."""


def write_study(root: Path, policies: tuple[FakePolicy, ...]) -> Path:
    """One results directory per policy under ``root``; returns ``root``."""
    for p in policies:
        write_fake_results(root / p.policy_id, p)
    return root

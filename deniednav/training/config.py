"""One training run as a typed, frozen dataclass, built from a preset plus overrides, and its YAML form."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from deniednav.agents.params import AlgoParams, build_params, params_class
from deniednav.envs.config import MODALITIES, EnvConfig
from deniednav.training.presets import preset_overlay
from deniednav.validation import MAX_SEED, check_fields, check_integer, plain

_ENV_FIELDS = {f.name for f in dataclasses.fields(EnvConfig)}
MAX_STEPS = 10**12
"""Most training steps, and the most steps between checkpoints or evaluations, or of a curriculum."""
MAX_EVAL_EPISODES = 1_000_000
"""Most episodes of a periodic evaluation."""
PAPER_GOAL = {"lidar": "random", "camera": "static", "fusion": "random"}
"""The goal mode of each modality in the paper's experiments, used when none is given."""


@dataclass(frozen=True)
class TrainConfig:
    """Everything that defines a training run. Built by :func:`make_train_config`; saved as ``config.yaml``."""

    algo: str
    """``td3``, ``ppo``, ``recurrent_ppo`` or ``dreamerv3``."""
    env: EnvConfig
    """The training task: modality, map, goal mode, zones and effects."""
    params: AlgoParams
    """The algorithm's hyper-parameters, preset and overrides resolved."""
    steps: int
    """Environment steps to train for, summed over the batch, 1 to 10**12."""
    seed: int = 0
    """Seed of the environments, the networks and the exploration, 0 to 4294967295 (NumPy's global seeding)."""
    preset: str = "cpu"
    """The preset the parameters started from (``paper``, ``cpu`` or ``smoke``)."""
    checkpoint_every: int = 50_000
    """Save a checkpoint (model, and replay buffer for TD3) about every this many steps, 1 to 10**12."""
    eval_every: int = 50_000
    """Evaluate deterministically about every this many steps (up to 10**12), keeping the best model; 0 = never."""
    eval_episodes: int = 50
    """Episodes of each periodic evaluation (a fixed seeded set, the same every time), 1 to 1000000."""
    curriculum_steps: int = 0
    """Grow the training zones linearly from nothing to their full side over this many steps; 0 = full size from
    the start (SB3 algorithms)."""
    curriculum_start: int = 0
    """Steps before the zones start to grow (none until then): the run is the clean run up to there, so the
    curriculum adapts a policy that has learned the task (needs ``curriculum_steps``)."""
    out: str = ""
    """The run directory; empty = ``runs/<algo>-<modality>-<preset>-seed<seed>``."""

    def __post_init__(self) -> None:
        params_class(self.algo)
        if not isinstance(self.params, params_class(self.algo)):
            raise ValueError(
                f"algo {self.algo!r} needs {params_class(self.algo).__name__}, got {type(self.params).__name__}"
            )
        for name in ("steps", "checkpoint_every"):
            check_integer(name, getattr(self, name), 1, MAX_STEPS)
        check_integer("eval_episodes", self.eval_episodes, 1, MAX_EVAL_EPISODES)
        for name in ("eval_every", "curriculum_steps", "curriculum_start"):
            check_integer(name, getattr(self, name), 0, MAX_STEPS)
        if self.curriculum_start and not self.curriculum_steps:
            raise ValueError("curriculum_start delays a curriculum: it needs curriculum_steps > 0")
        if self.curriculum_steps and self.env.zones:
            raise ValueError(
                "curriculum_steps grows the square zones (lidar_zone, camera_zone, goal_zone); it does "
                "not scale further zones (env.zones): drop one of them"
            )
        if self.curriculum_steps and self.algo == "dreamerv3":
            raise ValueError("curriculum_steps is for the SB3 algorithms (td3, ppo, recurrent_ppo), not dreamerv3")
        check_integer("seed", self.seed, 0, MAX_SEED)

    def zone_scale(self, step: int) -> float:
        """The curriculum's zone scale at ``step``: 0 until ``curriculum_start``, then growing linearly to 1 over
        ``curriculum_steps``, in 1 % increments (1 without a curriculum)."""
        if not self.curriculum_steps:
            return 1.0
        return round(min(1.0, max(0.0, (step - self.curriculum_start) / self.curriculum_steps)), 2)

    @property
    def run_dir(self) -> Path:
        """Where the run writes everything."""
        return Path(self.out or f"runs/{self.algo}-{self.env.modality}-{self.preset}-seed{self.seed}")

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, not tuples) for YAML."""
        return plain(dataclasses.asdict(self))

    def same_run(self, other: TrainConfig) -> bool:
        """Whether two configs describe the same run (the output directory aside)."""
        mine, theirs = self.to_dict(), other.to_dict()
        mine.pop("out")
        theirs.pop("out")
        return mine == theirs

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """The inverse of :meth:`to_dict`, naming any unknown or missing key."""
        if not isinstance(data, dict):
            raise ValueError(f"a training config must be a mapping, got {type(data).__name__}")
        check_fields(cls, data, "training config key(s)")
        missing = sorted({"algo", "env", "params", "steps"} - set(data))
        if missing:
            raise ValueError(f"training config lacks {missing}")
        values = dict(data)
        env = dict(data["env"] or {})
        if set(env) == _ENV_FIELDS - {"goal_reference"}:  # every field but one: written before goal_reference
            env["goal_reference"] = "spawn"  # existed, when every goal kept 4 m from the spawn
        values["env"] = EnvConfig.from_kwargs(**env)
        values["params"] = build_params(data["algo"], data["params"] or {})
        return cls(**values)

    def save(self, path: Path) -> None:
        path.write_text(yaml.safe_dump(self.to_dict(), sort_keys=False))

    @classmethod
    def load(cls, path: Path) -> TrainConfig:
        """Read ``config.yaml``; a broken file is a ``ValueError`` naming it."""
        try:
            data = yaml.safe_load(Path(path).read_text())
            return cls.from_dict(data)
        except (yaml.YAMLError, TypeError, ValueError) as exc:
            raise ValueError(f"{path} is not a valid training config: {exc}") from exc


def make_train_config(
    algo: str,
    modality: str = "lidar",
    *,
    steps: int,
    preset: str = "cpu",
    seed: int = 0,
    env: dict[str, Any] | None = None,
    params: dict[str, Any] | None = None,
    **run: Any,
) -> TrainConfig:
    """A run of ``algo`` on ``modality``: the preset's values, then ``env`` and ``params`` overrides on top.

    ``env`` holds :class:`EnvConfig` fields (the goal mode defaults to the paper's for the modality);
    ``params`` holds fields of the algorithm's hyper-parameter class, ``learning_rate`` for instance (DreamerV3's
    ``sheeprl`` overrides are appended to the preset's);
    ``run`` holds the other :class:`TrainConfig` fields (``out``, ``checkpoint_every``, ...).
    """
    if modality not in MODALITIES:
        raise ValueError(f"unknown modality {modality!r}; choose one of {list(MODALITIES)}")
    params_class(algo)
    overlay = preset_overlay(preset, algo, modality)
    env_values = {"goal": PAPER_GOAL[modality], **overlay.get("env", {}), **(env or {}), "modality": modality}
    param_values = {**overlay.get("params", {}), **(params or {})}
    if "sheeprl" in overlay.get("params", {}) and "sheeprl" in (params or {}):  # Hydra overrides: later ones win
        param_values["sheeprl"] = (*overlay["params"]["sheeprl"], *params["sheeprl"])  # type: ignore[index]
    return TrainConfig(
        algo=algo,
        env=EnvConfig.from_kwargs(**env_values),
        params=build_params(algo, param_values),
        steps=steps,
        seed=seed,
        preset=preset,
        **run,
    )

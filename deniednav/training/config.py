"""One training run as a typed, frozen dataclass, built from a preset plus overrides (or from a config file plus
overrides), and its YAML form."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from deniednav.agents.params import ALGORITHMS, AlgoParams, build_params, params_class
from deniednav.envs.config import MODALITIES, EnvConfig
from deniednav.envs.profiles import profile_values
from deniednav.training.presets import preset_overlay, preset_steps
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
        policy = getattr(self.params, "sb3_kwargs", {}).get("policy_kwargs", {})
        if "features_extractor_kwargs" in policy and self.env.modality == "lidar":
            raise ValueError(
                "policy_kwargs.features_extractor_kwargs is for the camera and fusion extractors; the Lidar's "
                "vector goes to the MLP as it is"
            )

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
        values["env"] = EnvConfig.from_kwargs(**_migrated_env(data["env"]))
        values["params"] = build_params(data["algo"], data["params"] or {})
        return cls(**values)

    def save(self, path: Path) -> None:
        """Write ``config.yaml``: plain YAML data, which :meth:`load` and :func:`load_train_config` read."""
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
    steps: int | None = None,
    preset: str = "cpu",
    seed: int = 0,
    env: dict[str, Any] | None = None,
    params: dict[str, Any] | None = None,
    **run: Any,
) -> TrainConfig:
    """A run of ``algo`` on ``modality``: the preset's values, then ``env`` and ``params`` overrides on top.

    ``steps`` defaults to the preset's length for the algorithm and sensor (``smoke``: 512,
    :data:`~deniednav.training.presets.PRESET_STEPS`);
    ``env`` holds :class:`EnvConfig` fields (the goal mode defaults to the paper's for the modality);
    ``params`` holds fields of the algorithm's hyper-parameter class, ``learning_rate`` for instance, and for the
    SB3 algorithms any keyword of the SB3 class or of its policy (``use_sde``, ``policy_kwargs``, ...; kept in
    ``sb3_kwargs``); DreamerV3's ``sheeprl`` overrides are appended to the preset's;
    ``run`` holds the other :class:`TrainConfig` fields (``out``, ``checkpoint_every``, ...).
    """
    if modality not in MODALITIES:
        raise ValueError(f"unknown modality {modality!r}; choose one of {list(MODALITIES)}")
    params_class(algo)
    overlay = preset_overlay(preset, algo, modality)
    env_values = {"goal": PAPER_GOAL[modality], **overlay.get("env", {}), **(env or {}), "modality": modality}
    return TrainConfig(
        algo=algo,
        env=EnvConfig.from_kwargs(**env_values),
        params=build_params(algo, _overridden(overlay.get("params", {}), params or {})),
        steps=preset_steps(preset, algo, modality) if steps is None else steps,
        seed=seed,
        preset=preset,
        **run,
    )


def load_train_config(
    path: Path | str,
    *,
    algo: str | None = None,
    preset: str | None = None,
    steps: int | None = None,
    seed: int | None = None,
    env: dict[str, Any] | None = None,
    params: dict[str, Any] | None = None,
    **run: Any,
) -> TrainConfig:
    """A run from a config file, a run's ``config.yaml`` or one written by hand, with overrides on top: what
    ``deniednav train --config FILE`` trains.

    The file is YAML data, read with ``yaml.safe_load`` (nothing in it runs), with the keys of a saved
    ``config.yaml``: ``algo`` is required; ``env`` and ``params`` may hold only some fields, the rest coming from
    the file's ``preset`` (``cpu`` if none) as in :func:`make_train_config`, and so do ``steps`` and ``seed``. A
    saved ``config.yaml`` gives back exactly its run. ``steps``, ``seed`` and the ``run`` fields (``out``,
    ``eval_every``, ...) replace the file's; ``env`` and ``params`` replace single fields (``sheeprl`` options are
    appended to the file's). ``algo`` and ``preset``, when given, must be the file's: the file is the start.
    A file that is not a deniednav training config is a ``ValueError`` that names the file and the problem.

    >>> config = load_train_config("runs/ppo-l3/config.yaml", seed=1, out="runs/ppo-l3-seed1")  # doctest: +SKIP
    """
    data = read_config_file(path)
    mine = data["algo"]
    for name, value, theirs in (("algo", algo, mine), ("preset", preset, data.get("preset", "cpu"))):
        if value is not None and value != theirs:
            raise ValueError(
                f"{name} {value!r}: {path} is a {theirs!r} config, and a config file is the start of the run; "
                f"drop {name} to train from the file, or the file to start from {name} {value!r}"
            )
    start = data.get("preset", "cpu")
    base = _migrated_env(data.get("env"))
    overrides = dict(env or {})
    if "profile" in overrides:  # the profile's fields, unless given beside it, replace the file's
        for key in profile_values(overrides["profile"]):
            base.pop(key, None)
    modality = overrides.get("modality", base.get("modality", "lidar"))
    file_params = data.get("params") or {}
    try:
        params_class(mine)
        if modality not in MODALITIES:
            raise ValueError(f"unknown modality {modality!r}; choose one of {list(MODALITIES)}")
        if not isinstance(file_params, dict):
            raise ValueError(f"params must be a mapping of hyper-parameters, got {file_params!r}")
        overlay = preset_overlay(start, mine, modality)
        env_values = {"goal": PAPER_GOAL[modality], **overlay.get("env", {}), **base, **overrides}
        param_values = _overridden({**overlay.get("params", {}), **file_params}, params or {})
        values = {k: data[k] for k in _RUN_KEYS if k in data}
        config = TrainConfig(
            algo=mine,
            env=EnvConfig.from_kwargs(**{**env_values, "modality": modality}),
            params=build_params(mine, param_values),
            steps=data.get("steps", preset_steps(start, mine, modality)) if steps is None else steps,
            seed=data.get("seed", 0) if seed is None else seed,
            preset=start,
            **{**values, **run},
        )
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from exc
    return config


def read_config_file(path: Path | str) -> dict[str, Any]:
    """The mapping a training config file holds, read with ``yaml.safe_load``; a ``ValueError`` (or
    ``FileNotFoundError``) names the file and why it is not a deniednav training config."""
    file = Path(path)
    if file.is_dir():
        hint = f" (the run's config is {file / 'config.yaml'})" if (file / "config.yaml").is_file() else ""
        raise ValueError(f"{file} is a directory, not a training config file{hint}")
    if not file.is_file():
        raise FileNotFoundError(f"no training config file at {file}")
    try:
        data = yaml.safe_load(file.read_text())
    except UnicodeDecodeError as exc:
        raise ValueError(f"{file} is not a text file, so not a deniednav training config ({exc.reason})") from exc
    except yaml.YAMLError as exc:  # a python/object tag too: safe YAML builds no objects
        raise ValueError(f"{file} is not a deniednav training config: not plain YAML data ({exc})") from exc
    keys = [f.name for f in dataclasses.fields(TrainConfig)]
    if not isinstance(data, dict):
        raise ValueError(
            f"{file} is not a deniednav training config: it holds {type(data).__name__} {data!r:.60}, not a mapping "
            f"with the keys of a run's config.yaml ({keys})"
        )
    unknown = sorted(str(k) for k in data if k not in keys)
    if unknown:
        raise ValueError(f"{file} is not a deniednav training config: unknown keys {unknown}; a config.yaml has {keys}")
    if "algo" not in data:
        raise ValueError(f"{file} is not a deniednav training config: it names no algo ({list(ALGORITHMS)})")
    return data


_RUN_KEYS = ("checkpoint_every", "eval_every", "eval_episodes", "curriculum_steps", "curriculum_start", "out")
"""The fields of :class:`TrainConfig` that describe the run itself, beyond the task and the hyper-parameters."""


def _overridden(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``base`` hyper-parameters with ``overrides`` on top; DreamerV3's ``sheeprl`` Hydra overrides are appended
    (the later ones win in Hydra)."""
    values = {**base, **overrides}
    if "sheeprl" in base and "sheeprl" in overrides:
        values["sheeprl"] = (*base["sheeprl"], *overrides["sheeprl"])
    return values


def _migrated_env(env: Any) -> dict[str, Any]:
    """A config's ``env`` mapping, as today's :class:`EnvConfig` reads it."""
    if env is not None and not isinstance(env, dict):
        raise ValueError(f"env must be a mapping of environment fields, got {env!r}")
    values = dict(env or {})
    if set(values) == _ENV_FIELDS - {"goal_reference"}:  # every field but one: written before goal_reference
        values["goal_reference"] = "spawn"  # existed, when every goal kept 4 m from the spawn
    return values

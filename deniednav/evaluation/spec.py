"""What an evaluation is: a typed, frozen spec of conditions (zone sizes on a map) and seeded episode sets."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from deniednav.envs.config import EnvConfig
from deniednav.validation import check_fields, check_integer

DENIED = ("auto", "lidar", "camera", "both")
MODALITY_DENIED = {"lidar": "lidar", "camera": "camera", "fusion": "both"}
"""The sensor an evaluation zone denies by default: the one the policy sees."""


@dataclass(frozen=True)
class EvalSpec:
    """One evaluation of one policy: every zone size x ``repeats`` episode sets of ``episodes`` episodes."""

    zones: tuple[float, ...] = (0.0, 3.0, 5.0, 7.0)
    """Side of the evaluation denial zone, one condition per entry [m]; 0 = clean."""
    denied: str = "auto"
    """The sensor the zone denies: ``auto`` (the policy's: Lidar, camera, both for fusion), ``lidar``, ``camera``,
    ``both``."""
    map: str | None = None
    """The evaluation map (a name or a map file); None = the training map."""
    goal: str | None = None
    """``random`` or ``static`` goals; None = as in training."""
    zone_placement: str = "random"
    """``random``: a new zone centre every episode; ``static``: at ``zone_center``."""
    zone_center: tuple[float, float] = (0.0, 0.0)
    """Centre of static zones [m]."""
    lidar_effect: str | None = None
    """What the Lidar zone does; None = as in training."""
    lidar_effect_std: float | None = None
    """Standard deviation of the Lidar zone noise [m]; None = as in training."""
    camera_effect: str | None = None
    """What the camera zone does; None = as in training."""
    episodes: int = 100
    """Episodes per repeat."""
    repeats: int = 5
    """Episode sets, each seeded differently; rates are averaged across them."""
    seed: int = 0
    """Seed of the episode sets: episode ``j`` of repeat ``r`` is reset from ``(seed, r, j)`` alone."""
    deterministic: bool = True
    """Deterministic actions (the protocol); False samples from the policy."""

    def __post_init__(self) -> None:
        zones = self.zones
        if not isinstance(zones, tuple) or not zones:
            raise ValueError(f"zones must be a non-empty tuple of zone sides [m], got {zones!r}")
        for z in zones:
            if isinstance(z, bool) or not isinstance(z, (int, float)) or not math.isfinite(z) or z < 0:
                raise ValueError(f"zones must be finite numbers >= 0 [m], got {z!r} in {zones!r}")
        if len(set(zones)) != len(zones):
            raise ValueError(f"zones must not repeat a size, got {zones!r}")
        if self.denied not in DENIED:
            raise ValueError(f"denied={self.denied!r} is not allowed; choose one of {list(DENIED)}")
        for name in ("episodes", "repeats"):
            check_integer(name, getattr(self, name), 1)
        check_integer("seed", self.seed, 0)
        if not isinstance(self.deterministic, bool):
            raise ValueError(f"deterministic must be true or false, got {self.deterministic!r}")

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EvalSpec:
        """Build from keyword arguments (lists become tuples), naming any that is not a field."""
        check_fields(cls, kwargs, "evaluation argument(s)", TypeError)
        for key in ("zones", "zone_center"):
            if isinstance(kwargs.get(key), (list, int, float)):
                value = kwargs[key]
                kwargs[key] = tuple(value) if isinstance(value, list) else (value,)
        if "zones" in kwargs:
            kwargs["zones"] = tuple(float(z) if isinstance(z, int) and not isinstance(z, bool) else z
                                    for z in kwargs["zones"])  # fmt: skip
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, not tuples) for YAML."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}

    def denied_sensor(self, modality: str) -> str:
        """``lidar``, ``camera`` or ``both``: ``denied`` with ``auto`` resolved for a policy's modality."""
        return MODALITY_DENIED[modality] if self.denied == "auto" else self.denied

    def condition(self, trained: EnvConfig, zone: float) -> EnvConfig:
        """The task of one condition: the training task with the evaluation's map, goal, zone and effects."""
        denied = self.denied_sensor(trained.modality)
        changes: dict[str, Any] = {
            "lidar_zone": zone if denied in ("lidar", "both") else 0.0,
            "camera_zone": zone if denied in ("camera", "both") else 0.0,
            "zone_placement": self.zone_placement,
            "zone_center": self.zone_center,
        }
        for name in ("map", "goal", "lidar_effect", "lidar_effect_std", "camera_effect"):
            if getattr(self, name) is not None:
                changes[name] = getattr(self, name)
        return dataclasses.replace(trained, **changes)


def episode_seed(seed: int, *index: int) -> int:
    """The reset seed of the episode at ``index`` (``repeat, episode``, or just ``episode``) of the sets seeded
    ``seed``: a pure function of its arguments."""
    entropy = [int(seed), *(int(i) for i in index)]
    return int(np.random.SeedSequence(entropy).generate_state(1, np.uint64)[0])

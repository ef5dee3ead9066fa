"""What an evaluation is: a typed, frozen spec of conditions (zone sizes on a map) and seeded episode sets."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from deniednav.denial.effect_params import preset
from deniednav.envs.config import EnvConfig, parse_sensor_effect
from deniednav.sensors.kinds import SENSOR_NAMES
from deniednav.validation import MAX_SEED, check_fields, check_integer, is_number, plain_scalar

DENIED = ("auto", "lidar", "camera", "both", "goal")
MODALITY_DENIED = {"lidar": "lidar", "camera": "camera", "fusion": "both"}
"""The sensor an evaluation zone denies by default: the one the policy sees."""
EFFECT_SENSORS = SENSOR_NAMES
"""The sensors whose zone effect an evaluation may set (``<sensor>_effect``)."""
MAX_EPISODES = 1_000_000
"""Most episodes per repeat."""
MAX_REPEATS = 10_000
"""Most repeats (episode sets)."""


@dataclass(frozen=True)
class EvalSpec:
    """One evaluation of one policy: every zone size x ``repeats`` episode sets of ``episodes`` episodes."""

    zones: tuple[float, ...] = (0.0, 3.0, 5.0, 7.0)
    """Side of the evaluation denial zone, one condition per entry [m]; 0 = clean."""
    denied: str = "auto"
    """The sensor the zone denies: ``auto`` (the policy's: Lidar, camera, both for fusion), ``lidar``, ``camera``,
    ``both`` (Lidar and camera) or ``goal`` (the goal vector, GNSS denied; Lidar and fusion policies)."""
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
    goal_effect: str | None = None
    """What the goal zone does (``goal_noise``, ``goal_freeze``, with parameters); None = as in training."""
    episodes: int = 100
    """Episodes per repeat, 1 to 1000000."""
    repeats: int = 5
    """Episode sets, each seeded differently, 1 to 10000; rates are averaged across them."""
    seed: int = 0
    """Seed of the episode sets, 0 to 4294967295: episode ``j`` of repeat ``r`` is reset from ``(seed, r, j)``
    alone."""
    deterministic: bool = True
    """Deterministic actions (the protocol); False samples from the policy."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # numpy scalars as Python numbers: the spec stays plain data
            value = getattr(self, f.name)
            plain = tuple(map(plain_scalar, value)) if isinstance(value, tuple) else plain_scalar(value)
            object.__setattr__(self, f.name, plain)
        zones = self.zones
        if not isinstance(zones, tuple) or not zones:
            raise ValueError(f"zones must be a non-empty tuple of zone sides [m], got {zones!r}")
        for z in zones:
            if not is_number(z) or z < 0:
                raise ValueError(f"zones must be finite numbers >= 0 [m], got {z!r} in {zones!r}")
        if len(set(zones)) != len(zones):
            raise ValueError(f"zones must not repeat a size, got {zones!r}")
        if self.denied not in DENIED:
            raise ValueError(f"denied={self.denied!r} is not allowed; choose one of {list(DENIED)}")
        for sensor in EFFECT_SENSORS:
            _check_effect(sensor, getattr(self, f"{sensor}_effect"))
        check_integer("episodes", self.episodes, 1, MAX_EPISODES)
        check_integer("repeats", self.repeats, 1, MAX_REPEATS)
        check_integer("seed", self.seed, 0, MAX_SEED)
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
            kwargs["zones"] = tuple(_float_if_int(z) for z in kwargs["zones"])
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, not tuples) for YAML."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}

    def denied_sensor(self, modality: str) -> str:
        """``lidar``, ``camera``, ``both`` or ``goal``: ``denied`` with ``auto`` resolved for a policy's modality."""
        return MODALITY_DENIED[modality] if self.denied == "auto" else self.denied

    def condition(self, trained: EnvConfig, zone: float) -> EnvConfig:
        """The task of one condition: the training task with the evaluation's map, goal, zone and effects.

        The zone of size ``zone`` denies the sensor(s) :meth:`denied_sensor` names; the other square zones are 0
        (clean). An effect the spec sets applies even where the training task's ``denial_preset`` set that
        sensor's (see :func:`_preset_written_out`). Denying the goal vector of a camera policy, whose observations
        carry none, is a ``ValueError``.
        """
        denied = self.denied_sensor(trained.modality)
        if denied == "goal" and trained.modality == "camera":
            raise ValueError(
                "denied='goal' denies the goal vector, which the camera modality's observations do not carry: "
                "evaluate lidar or fusion policies (in a suite: modalities = ['lidar', 'fusion'])"
            )
        changes: dict[str, Any] = {
            "lidar_zone": zone if denied in ("lidar", "both") else 0.0,
            "camera_zone": zone if denied in ("camera", "both") else 0.0,
            "goal_zone": zone if denied == "goal" else 0.0,
            "zone_placement": self.zone_placement,
            "zone_center": self.zone_center,
        }
        overridden = {sensor for sensor in EFFECT_SENSORS if getattr(self, f"{sensor}_effect") is not None}
        changes.update(_preset_written_out(trained.denial_preset, overridden))
        for name in ("map", "goal", "lidar_effect", "lidar_effect_std", "camera_effect", "goal_effect"):
            if getattr(self, name) is not None:
                changes[name] = getattr(self, name)
        return dataclasses.replace(trained, **changes)


def _check_effect(sensor: str, text: object) -> None:
    """``<sensor>_effect`` must be None (as in training) or an effect of that sensor that parses, with valid
    parameters; else a ``ValueError`` naming the field, as :class:`EnvConfig` words it."""
    if text is not None:
        parse_sensor_effect(sensor, text)


def _preset_written_out(name: str, overridden: set[str]) -> dict[str, Any]:
    """A preset sets its sensors' effects in place of ``*_effect``, so an evaluation's effect for one of them would
    be ignored (and the records would name an effect that never applied). When the evaluation sets the effect of
    a sensor the training task's preset ``name`` touches, the preset is dropped and each effect it set is written
    out as ``<sensor>_effect`` text (``goal_noise(distance_std=2.0, angle_std=1.0)``), the same effect; else no
    change."""
    if not name:
        return {}
    effects = preset(name).effects
    if not overridden & {sensor for sensor, _, _ in effects}:
        return {}
    changes: dict[str, Any] = {"denial_preset": ""}
    for sensor, effect, values in effects:
        arguments = ", ".join(f"{key}={value!r}" for key, value in values)
        changes[f"{sensor}_effect"] = f"{effect}({arguments})" if arguments else effect
    return changes


def episode_seed(seed: int, *index: int) -> int:
    """The reset seed of the episode at ``index`` (``repeat, episode``, or just ``episode``) of the sets seeded
    ``seed``: a pure function of its arguments."""
    entropy = [int(seed), *(int(i) for i in index)]
    return int(np.random.SeedSequence(entropy).generate_state(1, np.uint64)[0])


def _float_if_int(z: object) -> object:
    """An int zone side as a float (``3`` -> ``3.0``), so that specs from TOML and YAML compare equal; bools and
    other values unchanged."""
    return float(z) if isinstance(z, int) and not isinstance(z, bool) else z

"""The environment's keyword arguments as one typed, validated, frozen dataclass (SPEC 2 to 4)."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any, ClassVar

from deniednav.denial.registry import parse_effect, preset_effects
from deniednav.denial.shapes import Zone
from deniednav.envs.profiles import DEFAULT_PROFILE, PROFILES, profile_of, profile_values
from deniednav.sensors.kinds import SENSOR_NAMES
from deniednav.validation import check_fields, check_integer, is_integer, is_number, plain_scalar

MODALITIES = ("lidar", "camera", "fusion")
GOAL_MODES = ("random", "static")
GOAL_REFERENCES = ("spawn", "previous_pose")
ZONE_PLACEMENTS = ("random", "static")
MIN_IMAGE_SIZE = 8
MAX_IMAGE_SIZE = 1024
"""Largest side of the camera image [px]."""
MAX_DT = 1.0
"""Longest control step [s]: the swept collision checks a step in chords of at most 0.05 rad of heading, so a
step of hours would never end (the profiles use 0.2 and 0.4 s)."""
MAX_STEPS = 1_000_000
"""Longest episode [steps] (the kernels count steps in 64-bit integers; the paper's is 50)."""
MAX_LIDAR_RAYS = 3600
"""Most Lidar rays over 180 degrees (0.05 degree apart)."""
MAX_NUM_ENVS = 10_000
"""Most environments in one batch (a vector env, SB3's ``n_envs``, ``--num-envs``)."""
MAX_LENGTH = 100.0
"""Most metres a zone side, a goal distance or a noise std takes (the maps are 10 m across)."""
MAX_GOAL_RADIUS = 5.0
"""Largest goal radius [m]: half the map."""


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines one deniednav task. Every field is a keyword argument of the environments."""

    CLI_EXTRAS: ClassVar[dict[str, str]] = {
        "profile": f"a task profile, {' or '.join(sorted(PROFILES))}: sets the fields it bundles (dt, goal_reference), "
        f"and the flags given beside it win (default: {DEFAULT_PROFILE})"
    }
    """Keyword arguments of :meth:`from_kwargs` that are not fields, as command-line flags with their help."""

    modality: str = "lidar"
    """Observation: ``lidar`` (24-vector), ``camera`` (RGB image) or ``fusion`` (both in a Dict)."""
    map: str = "td3"
    """A built-in map name (``td3``, ``empty``) or the path of a TOML / YAML map file."""
    goal: str = "random"
    """``random``: a new goal every episode; ``static``: always at ``goal_position``."""
    goal_position: tuple[float, float] = (0.0, 0.0)
    """The static goal [m]."""
    goal_min_distance: float = 4.0
    """Random goals are at least this far from the point ``goal_reference`` names [m], up to 100."""
    goal_reference: str = PROFILES[DEFAULT_PROFILE]["goal_reference"]
    """What a random goal keeps ``goal_min_distance`` from: ``spawn`` (the new episode's spawn) or ``previous_pose``
    (the reference's rule: where the environment's previous episode ended, so the new goal may lie near the new
    spawn; an environment's first episode after seeding measures from its spawn)."""
    goal_radius: float = 0.5
    """Success when the reference point is closer than this to the goal [m], up to 5."""
    spawn_pose: tuple[float, float, float] | None = None
    """A static spawn ``(x, y, yaw)`` [m, m, rad]; ``None`` samples one every episode."""
    lidar_zone: float = 0.0
    """Side of the square Lidar denial zone [m]; 0 = none."""
    camera_zone: float = 0.0
    """Side of the square camera denial zone [m]; 0 = none."""
    goal_zone: float = 0.0
    """Side of the square goal-vector (GNSS) denial zone [m]; 0 = none. Lidar and fusion modalities only."""
    zone_placement: str = "random"
    """``random``: zone centres drawn every episode; ``static``: at ``zone_center``."""
    zone_center: tuple[float, float] = (0.0, 0.0)
    """Centre of static zones [m]."""
    zone_falloff: bool = False
    """Whether the square zones' severity falls off from 1 at the centre to 0 at the edge (else it is 1 inside):
    the graded effects scale their strength by it. The camera ``gaussian`` always falls off (the reference's)."""
    lidar_effect: str = "gaussian"
    """What a Lidar zone does: ``gaussian`` (the reference point-cloud noise), ``range_gaussian``, ``dropout``,
    ``spoof``, ``freeze``, ``delay``, optionally with parameters: ``dropout(probability=0.3)`` (docs/denial.md)."""
    lidar_effect_std: float = 3.0
    """Standard deviation of the ``gaussian`` and ``range_gaussian`` Lidar noise, unless the effect sets std [m]."""
    camera_effect: str = "blackout"
    """What a camera zone does: ``blackout`` (every pixel 0), ``gaussian``, ``random_erase``, ``blur``,
    ``brightness_contrast``, ``jpeg``, ``freeze``, ``delay``, optionally with parameters: ``jpeg(quality=5)``."""
    goal_effect: str = "goal_noise"
    """What a goal zone does to the goal distance and angle: ``goal_noise`` or ``goal_freeze``, with parameters."""
    denial_preset: str = ""
    """A named failure, ``fog``, ``sun_glare``, ``glass_walls`` or ``gnss_jamming``: it sets the effect of each sensor
    it touches, in place of ``*_effect`` (the zones still come from ``*_zone`` and ``zones``); empty = none."""
    zones: tuple[Zone, ...] = ()
    """Further denial zones beyond the square ones: rectangles and circles, random, static or from a list,
    intermittent or moving (:class:`deniednav.denial.shapes.Zone`; docs/denial.md)."""
    health_flags: bool = False
    """Append to the vector one flag per sensor it carries, 1 while that sensor is denied: Lidar and goal for
    ``lidar``, Lidar, camera and goal for ``fusion`` (for agents that may know their sensors are failing)."""
    lidar_noise_std: float = 0.0
    """Everyday range noise on every sector, outside zones too [m]; the reference option is 0.008."""
    image_size: int | tuple[int, int] = 160
    """Camera image ``size`` or ``(height, width)`` [px], 8 to 1024 on each side."""
    max_steps: int = 50
    """Steps after which an episode is truncated (TIMEOUT), 1 to 1000000; gymnasium's ``max_episode_steps`` sets
    it too (:mod:`deniednav.envs.time_limit`)."""
    dt: float = PROFILES[DEFAULT_PROFILE]["dt"]
    """Simulated time of one control step [s], in (0, 1] (the ``reference`` profile's is calibrated from the
    reference's episode lengths; docs/fidelity.md)."""
    wheel_ramp: bool = True
    """Limit each wheel's acceleration to 1.8 m/s^2."""
    lidar_rays: int = 360
    """Rays cast over the Lidar's 180 degrees, a multiple of 20 from 20 to 3600."""

    def __post_init__(self) -> None:
        self._plain_numbers()
        _choice("modality", self.modality, MODALITIES)
        _choice("goal", self.goal, GOAL_MODES)
        _choice("goal_reference", self.goal_reference, GOAL_REFERENCES)
        _choice("zone_placement", self.zone_placement, ZONE_PLACEMENTS)
        if not isinstance(self.zones, tuple) or not all(isinstance(z, Zone) for z in self.zones):
            raise ValueError(f"zones must be a tuple of Zone, got {self.zones!r}")
        if self.modality == "camera" and any(z.sensor == "goal" for z in self.zones):
            raise ValueError("a goal zone needs a goal vector: the camera modality's observations carry none")
        for flag in ("health_flags", "zone_falloff"):
            if not isinstance(getattr(self, flag), bool):
                raise ValueError(f"{flag} must be true or false, got {getattr(self, flag)!r}")
        if self.health_flags and self.modality == "camera":
            raise ValueError(
                "health_flags needs a vector to carry them: the camera modality is an image alone; use fusion"
            )
        if self.goal_zone and self.modality == "camera":
            raise ValueError("goal_zone must be 0 for the camera modality: its observations carry no goal vector")
        if not isinstance(self.map, str) or not self.map:
            raise ValueError(f"map must be a map name or a file path, got {self.map!r}")
        _point("goal_position", self.goal_position, 2)
        _point("zone_center", self.zone_center, 2)
        if self.spawn_pose is not None:
            _point("spawn_pose", self.spawn_pose, 3)
        lengths = ("lidar_zone", "camera_zone", "goal_zone", "lidar_effect_std", "lidar_noise_std", "goal_min_distance")
        for name in lengths:
            _non_negative(name, getattr(self, name), MAX_LENGTH)
        _positive("goal_radius", self.goal_radius, MAX_GOAL_RADIUS)
        if not isinstance(self.denial_preset, str):
            raise ValueError(f"denial_preset must be a preset name, got {self.denial_preset!r}")
        self.effects  # noqa: B018 (parses and checks the preset and every effect)
        if _number("dt", self.dt) <= 0 or self.dt > MAX_DT:
            raise ValueError(f"dt must be in (0, {MAX_DT:g}] s, got {self.dt!r}")
        check_integer("max_steps", self.max_steps, 1, MAX_STEPS)
        if not is_integer(self.lidar_rays) or not 20 <= self.lidar_rays <= MAX_LIDAR_RAYS or self.lidar_rays % 20:
            raise ValueError(f"lidar_rays must be a multiple of 20 in [20, {MAX_LIDAR_RAYS}], got {self.lidar_rays!r}")
        h, w = self.image_shape
        if not (MIN_IMAGE_SIZE <= h <= MAX_IMAGE_SIZE and MIN_IMAGE_SIZE <= w <= MAX_IMAGE_SIZE):
            raise ValueError(
                f"image_size must be in [{MIN_IMAGE_SIZE}, {MAX_IMAGE_SIZE}] pixels on each side, got "
                f"{self.image_size!r}"
            )

    def _plain_numbers(self) -> None:
        """numpy scalars given as numbers (``np.int64(3)``, ``np.float32(0.2)``) become the Python numbers they
        hold, in tuples too, so that a config is plain data (YAML, TOML, JSON) whatever built it."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple) and f.name != "zones":
                object.__setattr__(self, f.name, tuple(plain_scalar(v) for v in value))
            else:
                object.__setattr__(self, f.name, plain_scalar(value))

    def effect(self, sensor: str) -> tuple[str, Any]:
        """``(name, parameters)`` of ``sensor``'s zone effect (see :attr:`effects`)."""
        return self.effects[sensor]

    @functools.cached_property
    def effects(self) -> dict[str, tuple[str, Any]]:
        """``{sensor: (name, parameters)}`` for ``lidar``, ``camera`` and ``goal``, parsed once: the
        ``denial_preset``'s for the sensors it touches, else the sensor's ``*_effect``."""
        chosen: dict[str, tuple[str, Any]] = {}
        if self.denial_preset:
            try:
                chosen = preset_effects(self.denial_preset)
            except ValueError as exc:
                raise ValueError(f"denial_preset={self.denial_preset!r} is not allowed: {exc}") from exc
        return {sensor: chosen.get(sensor) or self._parse_effect(sensor) for sensor in SENSOR_NAMES}

    def _parse_effect(self, sensor: str) -> tuple[str, Any]:
        """``(name, parameters)`` of ``sensor``'s own ``*_effect`` (``lidar``, ``camera`` or ``goal``), parsed and
        checked; the Lidar's ``gaussian`` and ``range_gaussian`` take ``lidar_effect_std`` unless they set std."""
        name, params, given = parse_sensor_effect(sensor, getattr(self, f"{sensor}_effect"))
        if sensor == "lidar" and name in ("gaussian", "range_gaussian") and "std" not in given:
            params = dataclasses.replace(params, std=self.lidar_effect_std)
        return name, params

    @property
    def flagged_sensors(self) -> tuple[str, ...]:
        """The sensors whose health flags end the vector, in order (none unless ``health_flags``)."""
        if not self.health_flags:
            return ()
        return ("lidar", "goal") if self.modality == "lidar" else ("lidar", "camera", "goal")

    @property
    def image_shape(self) -> tuple[int, int]:
        """``(height, width)`` of the camera image [px]."""
        size = self.image_size
        if is_integer(size):
            return int(size), int(size)
        if isinstance(size, (tuple, list)) and len(size) == 2 and all(is_integer(v) for v in size):
            return int(size[0]), int(size[1])
        raise ValueError(f"image_size must be an int or a (height, width) pair of ints, got {size!r}")

    @property
    def step_penalty(self) -> float:
        """Reward of a step that ends nothing: ``-1 / max_steps``, so a timeout returns exactly -1."""
        return -1.0 / self.max_steps

    @property
    def profile(self) -> str:
        """The profile (:mod:`deniednav.envs.profiles`) whose every field this config has, or ``custom``."""
        return profile_of(self.kwargs())

    def kwargs(self) -> dict[str, Any]:
        """The fields as keyword arguments of the environments (shallow: zones stay :class:`Zone` objects)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Build from keyword arguments, naming any that is not a field. ``profile=NAME`` sets the fields of that
        profile (:mod:`deniednav.envs.profiles`); fields given beside it win."""
        if "profile" in kwargs:
            kwargs = {**profile_values(kwargs.pop("profile")), **kwargs}
        check_fields(cls, kwargs, "environment argument(s) (besides profile)", TypeError)
        for key in ("goal_position", "zone_center", "spawn_pose", "image_size"):
            if isinstance(kwargs.get(key), list):
                kwargs[key] = tuple(kwargs[key])
        if isinstance(kwargs.get("zones"), (list, tuple)):
            kwargs["zones"] = tuple(_zone(k, z) for k, z in enumerate(kwargs["zones"]))
        return cls(**kwargs)


def parse_sensor_effect(sensor: str, text: object) -> tuple[str, Any, frozenset[str]]:
    """:func:`~deniednav.denial.registry.parse_effect` of the field ``<sensor>_effect``, its error naming the
    field: ``lidar_effect='dropout(probability=2)' is not allowed: ...``."""
    try:
        return parse_effect(sensor, text)
    except ValueError as exc:
        raise ValueError(f"{sensor}_effect={text!r} is not allowed: {exc}") from exc


def _zone(k: int, data: Any) -> Zone:
    try:
        return Zone.from_dict(data)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"zones[{k}]: {exc}") from exc


def _choice(name: str, value: object, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name}={value!r} is not allowed; choose one of {list(allowed)}")


def _number(name: str, value: object) -> float:
    if not is_number(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _non_negative(name: str, value: object, maximum: float) -> None:
    number = _number(name, value)
    if number < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    if number > maximum:
        raise ValueError(f"{name} must be in [0, {maximum:g}] m, got {value!r}")


def _positive(name: str, value: object, maximum: float) -> None:
    number = _number(name, value)
    if number <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if number > maximum:
        raise ValueError(f"{name} must be in (0, {maximum:g}] m, got {value!r}")


def _point(name: str, value: object, n: int) -> None:
    if not isinstance(value, (tuple, list)) or len(value) != n:
        raise ValueError(f"{name} must be a sequence of {n} numbers, got {value!r}")
    for v in value:
        _number(name, v)

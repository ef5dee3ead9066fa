"""What each denial effect does and with which parameters, as typed frozen dataclasses, and named presets.

Every effect of every sensor has one parameter class here; its fields (with units) are the effect's whole
configuration, each checked on construction so that a bad value is a ``ValueError`` naming the parameter and what
is allowed. :func:`effect_params` builds one from a name and a mapping (a config file, a command line).
The functions that apply them are in :mod:`deniednav.denial.lidar_effects`, :mod:`~deniednav.denial.camera_effects`
and :mod:`~deniednav.denial.goal_effects`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from deniednav.sensors.lidar import LidarConfig
from deniednav.validation import check_fields, check_integer, is_number

MAX_DELAY = 50
"""The most steps a ``delay`` effect may look back: the length of the kept history (an episode's length)."""
N_SECTORS = LidarConfig().n_sectors
"""The Lidar's sectors in the observation."""


def _number(name: str, value: object, low: float, high: float = math.inf, *, open_low: bool = False) -> None:
    if not is_number(value) or not (low < value <= high if open_low else low <= value <= high):
        upper = "∞)" if math.isinf(high) else f"{high:g}]"
        raise ValueError(f"{name} must be a number in {'(' if open_low else '['}{low:g}, {upper}, got {value!r}")


# --------------------------------------------------------------------------------------------------- Lidar


@dataclass(frozen=True)
class LidarGaussian:
    """The reference effect: N(0, std) on x, y and z of every point of the 16-beam point cloud, then sectors."""

    std: float = 3.0
    """Standard deviation of the point noise [m]."""

    def __post_init__(self) -> None:
        _number("std", self.std, 0.0)


@dataclass(frozen=True)
class RangeGaussian:
    """N(0, std) on each sector's range, clipped to [0, max range]."""

    std: float = 3.0
    """Standard deviation of the range noise [m]."""

    def __post_init__(self) -> None:
        _number("std", self.std, 0.0)


@dataclass(frozen=True)
class Dropout:
    """Each sector independently reads the maximum range (no return: glass, absorbing surfaces)."""

    probability: float = 0.5
    """Chance that a sector drops out, at each step."""

    def __post_init__(self) -> None:
        _number("probability", self.probability, 0.0, 1.0)


@dataclass(frozen=True)
class Spoof:
    """A phantom obstacle: the sectors ``first`` to ``last`` (inclusive) read ``distance`` (if nearer than real)."""

    distance: float = 0.5
    """Range of the phantom [m]."""
    first: int = 8
    """First spoofed sector (0 = the robot's right, 19 = its left)."""
    last: int = 11
    """Last spoofed sector."""

    def __post_init__(self) -> None:
        _number("distance", self.distance, 0.0, open_low=True)
        check_integer("first", self.first, 0)
        check_integer("last", self.last, self.first if isinstance(self.first, int) else 0)
        if self.last >= N_SECTORS:
            raise ValueError(f"last must be a sector in [first, {N_SECTORS - 1}], got {self.last}")


@dataclass(frozen=True)
class Freeze:
    """The sensor repeats its last reading from before the zone, for as long as the zone is active."""


@dataclass(frozen=True)
class Delay:
    """The sensor returns the reading of ``steps`` steps ago (the episode's first one until there is such a step)."""

    steps: int = 3
    """How old the readings are [steps]."""

    def __post_init__(self) -> None:
        check_integer("steps", self.steps, 1)
        if self.steps > MAX_DELAY:
            raise ValueError(f"steps must be at most {MAX_DELAY} (the history kept), got {self.steps}")


# -------------------------------------------------------------------------------------------------- camera


@dataclass(frozen=True)
class Blackout:
    """The reference ``fail`` effect: every pixel is 0."""


@dataclass(frozen=True)
class CameraGaussian:
    """N(0, std) on every channel of every pixel, std growing linearly from 0 at the zone's edge to ``std`` at its
    centre (the reference's alternative camera effect)."""

    std: float = 80.0
    """Standard deviation at the zone's centre [intensity levels of 0..255]."""

    def __post_init__(self) -> None:
        _number("std", self.std, 0.0)


@dataclass(frozen=True)
class RandomErase:
    """One rectangle of the image, at a random place each step, is set to ``value`` (an occluded lens)."""

    fraction: float = 0.25
    """Area of the rectangle as a share of the image's (its sides keep the image's aspect ratio)."""
    value: int = 0
    """Intensity of the erased pixels (0..255)."""

    def __post_init__(self) -> None:
        _number("fraction", self.fraction, 0.0, 1.0, open_low=True)
        check_integer("value", self.value, 0)
        if self.value > 255:
            raise ValueError(f"value must be an integer in [0, 255], got {self.value}")


@dataclass(frozen=True)
class Blur:
    """Gaussian blur (defocus, rain on the lens)."""

    sigma: float = 2.0
    """Standard deviation of the blur kernel [pixels]."""

    def __post_init__(self) -> None:
        _number("sigma", self.sigma, 0.0, 32.0, open_low=True)


@dataclass(frozen=True)
class BrightnessContrast:
    """``out = (in / 255 - 0.5) * contrast + 0.5 + brightness``, clipped to [0, 1], times 255."""

    brightness: float = 0.0
    """Added brightness, -1 (black) to 1 (white)."""
    contrast: float = 1.0
    """Contrast factor: 1 unchanged, 0 flat grey."""

    def __post_init__(self) -> None:
        _number("brightness", self.brightness, -1.0, 1.0)
        _number("contrast", self.contrast, 0.0, 10.0)


@dataclass(frozen=True)
class Jpeg:
    """Real JPEG compression artefacts (Pillow's encoder) at ``quality``."""

    quality: int = 10
    """JPEG quality, 1 (worst) to 100."""

    def __post_init__(self) -> None:
        check_integer("quality", self.quality, 1)
        if self.quality > 100:
            raise ValueError(f"quality must be an integer in [1, 100], got {self.quality}")


# ---------------------------------------------------------------------------------------------- goal vector


@dataclass(frozen=True)
class GoalNoise:
    """GNSS degraded: N(0, std) on the goal distance and on the angle to the goal, every step."""

    distance_std: float = 1.0
    """Standard deviation of the distance noise [m]."""
    angle_std: float = 0.5
    """Standard deviation of the angle noise [rad]."""

    def __post_init__(self) -> None:
        _number("distance_std", self.distance_std, 0.0)
        _number("angle_std", self.angle_std, 0.0)


EFFECTS: dict[str, dict[str, type]] = {
    "lidar": {"gaussian": LidarGaussian, "range_gaussian": RangeGaussian, "dropout": Dropout, "spoof": Spoof,
              "freeze": Freeze, "delay": Delay},
    "camera": {"blackout": Blackout, "gaussian": CameraGaussian, "random_erase": RandomErase, "freeze": Freeze,
               "delay": Delay, "blur": Blur, "brightness_contrast": BrightnessContrast, "jpeg": Jpeg},
    "goal": {"goal_noise": GoalNoise, "goal_freeze": Freeze},
}  # fmt: skip
"""Every effect, by sensor and name: its parameter class."""

GRADED: dict[str, frozenset[str]] = {
    "lidar": frozenset({"gaussian", "range_gaussian", "dropout"}),
    "camera": frozenset({"gaussian", "random_erase", "brightness_contrast", "blur", "jpeg"}),
    "goal": frozenset({"goal_noise"}),
}
"""The effects whose strength scales with a zone's severity (how deep inside a zone that falls off the robot is);
the others (``blackout``, ``spoof``, ``freeze``, ``delay``, ``goal_freeze``) act fully anywhere inside."""


def effect_params(sensor: str, name: str, values: Mapping[str, Any] | None = None) -> Any:
    """The parameters of ``sensor``'s effect ``name`` from ``values``, or a ``ValueError`` naming what is wrong."""
    if sensor not in EFFECTS:
        raise ValueError(f"unknown sensor {sensor!r}; choose one of {list(EFFECTS)}")
    if name not in EFFECTS[sensor]:
        raise ValueError(f"unknown {sensor} effect {name!r}; choose one of {sorted(EFFECTS[sensor])}")
    cls = EFFECTS[sensor][name]
    check_fields(cls, values or {}, f"parameter(s) of the {sensor} effect {name!r}")
    try:
        return cls(**(values or {}))
    except ValueError as exc:
        raise ValueError(f"{sensor} effect {name!r}: {exc}") from exc


_SPEC = re.compile(r"^\s*([a-z_]+)\s*(?:\((.*)\))?\s*$")
_ARGUMENT = re.compile(r"^\s*([a-z_]+)\s*=\s*([^=]+?)\s*$")


def parse_effect(sensor: str, text: object) -> tuple[str, Any, frozenset[str]]:
    """``name`` or ``name(key=value, ...)`` (numbers, ``true``, ``false``) -> ``(name, parameters, keys given)``.

    Nothing is evaluated: the text is matched against that grammar, and each value must be a number or a bool.
    """
    match = _SPEC.match(text) if isinstance(text, str) else None
    if match is None:
        raise ValueError(f"a {sensor} effect is NAME or NAME(key=value, ...), got {text!r}")
    name, body = match.group(1), match.group(2)
    values: dict[str, Any] = {}
    for part in (body.split(",") if body and body.strip() else []):
        argument = _ARGUMENT.match(part)
        if argument is None:
            raise ValueError(f"{sensor} effect {text!r}: {part.strip()!r} is not key=value")
        key, raw = argument.groups()
        values[key] = _value(raw, f"{sensor} effect {text!r}: {key}")
    return name, effect_params(sensor, name, values), frozenset(values)


def _value(raw: str, where: str) -> Any:
    if raw in ("true", "false"):
        return raw == "true"
    for kind in (int, float):
        try:
            return kind(raw)
        except ValueError:
            continue
    raise ValueError(f"{where}={raw!r} must be a number, true or false")


@dataclass(frozen=True)
class Preset:
    """A named real-world failure: an effect on each sensor it touches."""

    description: str
    """What it imitates."""
    effects: tuple[tuple[str, str, tuple[tuple[str, Any], ...]], ...]
    """``(sensor, effect, parameters)`` for each sensor it touches."""

    def params(self) -> dict[str, tuple[str, Any]]:
        """``{sensor: (effect name, parameters)}``, each built and checked by :func:`effect_params`."""
        return {sensor: (name, effect_params(sensor, name, dict(values))) for sensor, name, values in self.effects}


PRESETS: dict[str, Preset] = {
    "fog": Preset("dense fog: the camera sees a washed-out, low-contrast image; Lidar returns scatter",
                  (("camera", "brightness_contrast", (("brightness", 0.25), ("contrast", 0.35))),
                   ("lidar", "range_gaussian", (("std", 0.5),)))),
    "sun_glare": Preset("the sun in the lens: the camera image is nearly white",
                        (("camera", "brightness_contrast", (("brightness", 0.6), ("contrast", 0.3))),)),
    "glass_walls": Preset("glass walls: most Lidar beams pass through and return nothing",
                          (("lidar", "dropout", (("probability", 0.7),)),)),
    "gnss_jamming": Preset("GNSS jamming: the goal distance and angle wander",
                           (("goal", "goal_noise", (("distance_std", 2.0), ("angle_std", 1.0))),)),
}  # fmt: skip
"""Named failures built from the effects above."""


def preset(name: str) -> Preset:
    """The preset called ``name``, or a ``ValueError`` naming the presets."""
    if name not in PRESETS:
        raise ValueError(f"unknown denial preset {name!r}; choose one of {sorted(PRESETS)}")
    return PRESETS[name]

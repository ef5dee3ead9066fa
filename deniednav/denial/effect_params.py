"""What each denial effect does and with which parameters, as typed frozen dataclasses, and named presets.

Every effect of every sensor has one parameter class here; its fields (with units) are the effect's whole
configuration, each checked on construction so that a bad value is a ``ValueError`` naming the parameter and what
is allowed. Which effect of which sensor takes which class is the registry's
(:mod:`deniednav.denial.registry`), which also builds one from a name and a mapping (a config file, a command
line). The functions that apply them are in :mod:`deniednav.denial.lidar_effects`,
:mod:`~deniednav.denial.camera_effects`, :mod:`~deniednav.denial.goal_effects` and
:mod:`~deniednav.denial.memory_effects`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from deniednav.sensors.lidar import LidarConfig
from deniednav.validation import check_integer, is_number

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
    """``out = (in / 255 - 0.5) * contrast + 0.5 + brightness``, clipped to [0, 1], times 255. The defaults are a
    glare: a bright, washed-out image in which the walls still show faintly (``brightness=0, contrast=1`` is the
    image unchanged)."""

    brightness: float = 0.4
    """Added brightness, -1 (black) to 1 (white)."""
    contrast: float = 0.4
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


@dataclass(frozen=True)
class Preset:
    """A named real-world failure: an effect on each sensor it touches."""

    description: str
    """What it imitates."""
    effects: tuple[tuple[str, str, tuple[tuple[str, Any], ...]], ...]
    """``(sensor, effect, parameters)`` for each sensor it touches; built and checked by
    :func:`deniednav.denial.registry.preset_effects`."""


PRESETS: dict[str, Preset] = {
    "fog": Preset(
        "dense fog: the camera sees a washed-out, low-contrast image; Lidar returns scatter",
        (
            ("camera", "brightness_contrast", (("brightness", 0.25), ("contrast", 0.35))),
            ("lidar", "range_gaussian", (("std", 0.5),)),
        ),
    ),
    "sun_glare": Preset(
        "the sun in the lens: the camera image is nearly white",
        (("camera", "brightness_contrast", (("brightness", 0.6), ("contrast", 0.3))),),
    ),
    "glass_walls": Preset(
        "glass walls: most Lidar beams pass through and return nothing",
        (("lidar", "dropout", (("probability", 0.7),)),),
    ),
    "gnss_jamming": Preset(
        "GNSS jamming: the goal distance and angle wander",
        (("goal", "goal_noise", (("distance_std", 2.0), ("angle_std", 1.0))),),
    ),
}
"""Named failures built from the effects above."""


def preset(name: str) -> Preset:
    """The preset called ``name``, or a ``ValueError`` naming the presets."""
    if name not in PRESETS:
        raise ValueError(f"unknown denial preset {name!r}; choose one of {sorted(PRESETS)}")
    return PRESETS[name]

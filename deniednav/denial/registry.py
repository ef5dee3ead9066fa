"""Every denial effect, one record per (sensor, name): its parameter class, the function that applies it, and
whether it is graded and whether it remembers. Everything that asks "which effects exist", "what does this one
take" or "apply it" asks here.

A new effect is one parameter class (:mod:`deniednav.denial.effect_params`), one function
``apply(params, readings, inside, context) -> None`` that changes the rows inside in place (in
``<sensor>_effects.py``; :class:`~deniednav.denial.context.Context` is what it may read), and one line in
:data:`EFFECTS` below. ``<sensor>_effect = "name(key=value)"`` then works in every config, suite and command line.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from deniednav.denial import camera_effects, goal_effects, lidar_effects
from deniednav.denial.context import Context
from deniednav.denial.effect_params import (
    Blackout,
    Blur,
    BrightnessContrast,
    CameraGaussian,
    Delay,
    Dropout,
    Freeze,
    GoalNoise,
    Jpeg,
    LidarGaussian,
    RandomErase,
    RangeGaussian,
    Spoof,
    preset,
)
from deniednav.denial.memory_effects import delay, freeze
from deniednav.sensors.kinds import SENSOR_NAMES, Sensor
from deniednav.validation import check_fields

Apply = Callable[[Any, np.ndarray, np.ndarray, Context], None]
"""``apply(params, readings, inside, context)``: the effect on the rows inside, in place."""


@dataclass(frozen=True)
class Effect:
    """One denial effect of one sensor."""

    sensor: Sensor
    """The sensor whose readings it changes."""
    name: str
    """Its name in configs (``lidar_effect = "dropout(probability=0.5)"``)."""
    params: type
    """Its parameter class (:mod:`deniednav.denial.effect_params`): the effect's whole configuration."""
    apply: Apply
    """The function that applies it to the rows inside a zone, in place."""
    graded: bool = False
    """Whether its strength scales with a zone's severity (how deep inside a zone that falls off the robot is);
    the others act fully anywhere inside."""
    remembers: bool = False
    """Whether it reads the sensor's recent clean readings (the environment then keeps a history of them)."""


LIDAR, CAMERA, GOAL = Sensor.LIDAR, Sensor.CAMERA, Sensor.GOAL
EFFECTS: tuple[Effect, ...] = (
    Effect(LIDAR, "gaussian", LidarGaussian, lidar_effects.gaussian, graded=True),
    Effect(LIDAR, "range_gaussian", RangeGaussian, lidar_effects.range_gaussian, graded=True),
    Effect(LIDAR, "dropout", Dropout, lidar_effects.dropout, graded=True),
    Effect(LIDAR, "spoof", Spoof, lidar_effects.spoof),
    Effect(LIDAR, "freeze", Freeze, freeze, remembers=True),
    Effect(LIDAR, "delay", Delay, delay, remembers=True),
    Effect(CAMERA, "blackout", Blackout, camera_effects.blackout),
    Effect(CAMERA, "gaussian", CameraGaussian, camera_effects.gaussian, graded=True),
    Effect(CAMERA, "random_erase", RandomErase, camera_effects.random_erase, graded=True),
    Effect(CAMERA, "freeze", Freeze, freeze, remembers=True),
    Effect(CAMERA, "delay", Delay, delay, remembers=True),
    Effect(CAMERA, "blur", Blur, camera_effects.blur, graded=True),
    Effect(CAMERA, "brightness_contrast", BrightnessContrast, camera_effects.brightness_contrast, graded=True),
    Effect(CAMERA, "jpeg", Jpeg, camera_effects.jpeg, graded=True),
    Effect(GOAL, "goal_noise", GoalNoise, goal_effects.goal_noise, graded=True),
    Effect(GOAL, "goal_freeze", Freeze, freeze, remembers=True),
)
"""Every effect of every sensor."""

REGISTRY: dict[tuple[str, str], Effect] = {(e.sensor, e.name): e for e in EFFECTS}
""":data:`EFFECTS` by ``(sensor, name)``."""


def names(sensor: str) -> tuple[str, ...]:
    """The names of ``sensor``'s effects, in :data:`EFFECTS`' order, or a ``ValueError`` naming the sensors."""
    if sensor not in SENSOR_NAMES:
        raise ValueError(f"unknown sensor {sensor!r}; choose one of {list(SENSOR_NAMES)}")
    return tuple(e.name for e in EFFECTS if e.sensor == sensor)


def effect(sensor: str, name: str) -> Effect:
    """``sensor``'s effect ``name``, or a ``ValueError`` naming the sensors or that sensor's effects."""
    found = REGISTRY.get((sensor, name))  # a Sensor hashes as its name
    if found is None:  # names() names the sensors for one that is not a sensor
        raise ValueError(f"unknown {sensor} effect {name!r}; choose one of {sorted(names(sensor))}")
    return found


def is_graded(sensor: str, name: str) -> bool:
    """Whether ``sensor``'s effect ``name`` scales its strength by a zone's severity (see :attr:`Effect.graded`)."""
    return effect(sensor, name).graded


def apply_effect(
    sensor: str, name: str, params: Any, readings: np.ndarray, inside: np.ndarray, context: Context
) -> None:
    """In place: ``sensor``'s effect ``name`` with its ``params`` on the rows of ``readings`` inside a zone."""
    effect(sensor, name).apply(params, readings, inside, context)


def effect_params(sensor: str, name: str, values: Mapping[str, Any] | None = None) -> Any:
    """The parameters of ``sensor``'s effect ``name`` from ``values``, or a ``ValueError`` naming what is wrong."""
    cls = effect(sensor, name).params
    check_fields(cls, values or {}, f"parameter(s) of the {sensor} effect {name!r}")
    try:
        return cls(**(values or {}))
    except ValueError as exc:
        raise ValueError(f"{sensor} effect {name!r}: {exc}") from exc


def preset_effects(name: str) -> dict[str, tuple[str, Any]]:
    """``{sensor: (effect name, parameters)}`` of the preset ``name``, each built and checked by
    :func:`effect_params` (a ``ValueError`` names an unknown preset)."""
    effects = preset(name).effects
    return {sensor: (effect, effect_params(sensor, effect, dict(values))) for sensor, effect, values in effects}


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
    for part in body.split(",") if body and body.strip() else []:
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

"""Checks shared by every typed config: a mapping's keys against a dataclass's fields, numbers, integers; plain
data."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from typing import Any, TypeGuard

import numpy as np


def check_fields(cls: type, keys: Iterable[str], what: str, error: type[Exception] = ValueError) -> None:
    """Raise ``error`` naming the ``keys`` that are not fields of ``cls`` (``what``: how they are called, e.g.
    ``"environment argument(s)"``), with the allowed ones."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(map(str, set(keys) - names))
    if unknown:
        raise error(f"unknown {what} {unknown}; allowed: {sorted(names)}")


def is_number(value: object) -> TypeGuard[float]:
    """Whether ``value`` is a finite real number: an int or float (numpy's too), not a bool, not NaN or inf."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        return False
    return math.isfinite(value)


def check_integer(name: str, value: object, minimum: int) -> None:
    """A ``ValueError`` unless ``value`` is an integer (not a bool) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")


def check_members(name: str, values: object, allowed: Iterable[str], empty: bool = False) -> None:
    """A ``ValueError`` unless ``values`` is a tuple (non-empty unless ``empty``) of members of ``allowed``."""
    allowed = tuple(allowed)
    if not isinstance(values, tuple) or (not values and not empty):
        raise ValueError(f"{name} must be a non-empty list, got {values!r}")
    unknown = [v for v in values if v not in allowed]
    if unknown:
        raise ValueError(f"unknown {name} {unknown}; allowed: {sorted(allowed)}")


def plain(value: Any) -> Any:
    """Mappings and sequences as dicts and lists, all the way down (for YAML, TOML and JSON)."""
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    return value

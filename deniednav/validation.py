"""Checks shared by every typed config: a mapping's keys against a dataclass's fields, numbers, integers, output
directories; plain data.

Numbers are accepted as any real (:class:`numbers.Real`) or integral (:class:`numbers.Integral`) type, numpy's
included, never a bool; :func:`plain_scalar` turns numpy scalars into Python ones so that configs stay plain data.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np

MAX_SEED = 2**32 - 1
"""The largest seed: what NumPy's global seeding takes (Stable-Baselines3 seeds it, ``np.random.seed``)."""


def check_fields(cls: type, keys: Iterable[str], what: str, error: type[Exception] = ValueError) -> None:
    """Raise ``error`` naming the ``keys`` that are not fields of ``cls`` (``what``: how they are called, e.g.
    ``"environment argument(s)"``), with the allowed ones."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(map(str, set(keys) - names))
    if unknown:
        raise error(f"unknown {what} {unknown}; allowed: {sorted(names)}")


def is_number(value: object) -> TypeGuard[float]:
    """Whether ``value`` is a finite real number: an int or float (numpy's too), not a bool, not NaN or inf."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return False
    return math.isfinite(value)


def is_integer(value: object) -> TypeGuard[int]:
    """Whether ``value`` is an integer: a Python or numpy integer, not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def plain_scalar(value: Any) -> Any:
    """A numpy scalar as the Python number it holds (``np.int64(3)`` -> ``3``); anything else as it is."""
    return value.item() if isinstance(value, np.generic) else value


def check_integer(name: str, value: object, minimum: int, maximum: int | None = None) -> None:
    """A ``ValueError`` unless ``value`` is an integer (not a bool) in ``[minimum, maximum]``."""
    if not is_integer(value) or value < minimum or (maximum is not None and value > maximum):
        allowed = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise ValueError(f"{name} must be an integer {allowed}, got {value!r}")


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


class NotWritableError(ValueError):
    """An output directory that cannot be written, found before any work starts; the message names the flag."""


def check_writable(directory: Path | str, flag: str, value: Path | str | None = None) -> None:
    """Refuse, before any work, a ``directory`` that files cannot be created in: the directory itself when it
    exists, else the nearest ancestor that exists (the one it will be created in). That ancestor must be a
    directory, writable by ``os.access``, and must take a real probe file (a read-only mount or a full quota
    fails there), which is removed at once. ``flag`` names the option the path came from, e.g. ``--out``, and
    ``value`` what was given to it (default: ``directory``)."""
    given = f"{flag} {directory if value is None else value}"
    existing = Path(directory).absolute()
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise NotWritableError(f"{given}: {existing} is a file, not a directory; pick another {flag}")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise NotWritableError(f"{given}: {existing} is not writable (permission denied); pick another {flag}")
    try:
        fd, probe = tempfile.mkstemp(prefix=".deniednav-probe-", dir=existing)
    except OSError as exc:
        raise NotWritableError(
            f"{given}: cannot create a file in {existing} ({exc.strerror}); pick another {flag}"
        ) from exc
    os.close(fd)
    os.unlink(probe)

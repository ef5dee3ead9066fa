"""Checks shared by every typed config: a mapping's keys against a dataclass's fields."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable


def check_fields(cls: type, keys: Iterable[str], what: str, error: type[Exception] = ValueError) -> None:
    """Raise ``error`` naming the ``keys`` that are not fields of ``cls`` (``what``: how they are called, e.g.
    ``"environment argument(s)"``), with the allowed ones."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(keys) - names)
    if unknown:
        raise error(f"unknown {what} {unknown}; allowed: {sorted(names)}")

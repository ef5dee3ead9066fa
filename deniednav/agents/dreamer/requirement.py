"""The sheeprl release deniednav's DreamerV3 is written against, and a clear error when another one is installed."""

from __future__ import annotations

import importlib
from importlib import metadata

SHEEPRL_VERSION = "0.8.4"
"""The sheeprl release deniednav is tested with (``pip install 'deniednav[dreamer]'`` installs it)."""
SHEEPRL_SERIES = (0, 8)
"""Releases of this minor series from :data:`SHEEPRL_VERSION` on share the configuration and checkpoint layout
deniednav relies on."""
INSTALL = f"pip install 'sheeprl=={SHEEPRL_VERSION}' 'torch==2.13.0'"


class SheeprlMissing(ImportError):
    """sheeprl is not installed, or at a release deniednav does not support."""


def sheeprl_version() -> str:
    """The installed sheeprl release, or :class:`SheeprlMissing` saying which one to install."""
    try:
        version = metadata.version("sheeprl")
    except metadata.PackageNotFoundError:
        raise SheeprlMissing(
            f"DreamerV3 needs sheeprl {SHEEPRL_VERSION}, which is not installed: {INSTALL} "
            "(or install deniednav with its [dreamer] extra)"
        ) from None
    check_version(version)
    try:
        importlib.import_module("sheeprl")
    except ImportError as exc:
        raise SheeprlMissing(f"sheeprl {version} is installed but cannot be imported ({exc}): {INSTALL}") from exc
    return version


def check_version(version: str) -> str:
    """``version`` if it is of the supported series, else :class:`SheeprlMissing` naming the one to install."""
    try:
        release = tuple(int(part) for part in version.split(".")[:3])
    except ValueError:
        release = ()
    oldest = tuple(int(part) for part in SHEEPRL_VERSION.split("."))
    if release[:2] != SHEEPRL_SERIES or release < oldest:
        wanted = ".".join(map(str, SHEEPRL_SERIES))
        raise SheeprlMissing(
            f"DreamerV3 needs sheeprl {wanted}.x from {SHEEPRL_VERSION} on, but {version} is installed: {INSTALL}"
        )
    return version

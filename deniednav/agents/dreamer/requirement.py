"""The sheeprl release deniednav's DreamerV3 is written against, and a clear error when another one is installed."""

from __future__ import annotations

from importlib import metadata

SHEEPRL_VERSION = "0.8.4"
"""The sheeprl release deniednav is tested with (``pip install 'deniednav[dreamer]'`` installs it)."""
SHEEPRL_SERIES = (0, 8)
"""Releases of this minor series share the configuration and checkpoint layout deniednav relies on."""
INSTALL = f"pip install 'sheeprl=={SHEEPRL_VERSION}' 'torch==2.13.0'"


class SheeprlMissing(ImportError):
    """sheeprl is not installed, or at a release deniednav does not support."""


def sheeprl_version() -> str:
    """The installed sheeprl release, or :class:`SheeprlMissing` saying which one to install."""
    try:
        version = metadata.version("sheeprl")
    except metadata.PackageNotFoundError:
        raise SheeprlMissing(f"DreamerV3 needs sheeprl {SHEEPRL_VERSION}, which is not installed: {INSTALL} "
                             "(or install deniednav with its [dreamer] extra)") from None  # fmt: skip
    return check_version(version)


def check_version(version: str) -> str:
    """``version`` if it is of the supported series, else :class:`SheeprlMissing` naming the one to install."""
    try:
        series = tuple(int(part) for part in version.split(".")[:2])
    except ValueError:
        series = ()
    if series != SHEEPRL_SERIES:
        wanted = ".".join(map(str, SHEEPRL_SERIES))
        raise SheeprlMissing(f"DreamerV3 needs sheeprl {wanted}.x (tested with {SHEEPRL_VERSION}), but {version} is "
                             f"installed: {INSTALL}")  # fmt: skip
    return version

"""One line for an error of the operating system: what failed, the path and the system's reason."""

from __future__ import annotations

import argparse
import errno

_WRITING = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EFBIG}


def describe_os_error(exc: OSError, output: str | None = None, kept: str = "") -> str:
    """``<what failed> (<path>): <strerror>`` for an error of the operating system, the message for deniednav's
    own (which carry no errno). An error that names no path (a write to an open file) names the command's
    ``output`` instead; a full disk says how to go on: ``kept``, what the command keeps (its Ctrl-C line), or
    running it again."""
    if exc.errno is None or exc.strerror is None:
        return str(exc)
    what = "could not write" if exc.errno in _WRITING else "could not access"
    paths = " -> ".join(str(p) for p in (exc.filename, exc.filename2) if p is not None)
    where = f" ({paths})" if paths else f" (under {output})" if output else ""
    full = exc.errno in (errno.ENOSPC, errno.EDQUOT)
    again = f"free some space, then: {kept}" if kept else "free some space and run the command again"
    hint = f"; {again}" if full else ""
    return f"{what}{where}: {exc.strerror}{hint}"


def output_of(ns: argparse.Namespace) -> str | None:
    """Where the command writes: its run directory, ``--out`` or ``--store`` (None if it writes nothing)."""
    for name in ("output", "out", "store"):
        value = getattr(ns, name, None)
        if value:
            return str(value)
    return None

"""Where a run or an evaluation came from: deniednav's version and, when deniednav runs from a git checkout, the
commit of that checkout and whether it had uncommitted changes.

The commit is asked of git once per process (``git -C <package dir>``, with a timeout); it is None when git is
missing, slow or fails, or when the package is not a tracked file of a checkout (an installed wheel, or a copy
inside some other repository).
"""

from __future__ import annotations

import functools
import re
import subprocess
from pathlib import Path
from typing import Any

from deniednav.version import __version__

PACKAGE_DIR = Path(__file__).resolve().parent
GIT_TIMEOUT_S = 5.0
"""The longest a git query may take before the commit is recorded as unknown [s]."""


def _git(*args: str, cwd: Path = PACKAGE_DIR) -> str | None:
    """The stripped output of ``git -C cwd args``, or None when git is missing, fails or times out."""
    try:
        done = subprocess.run(
            ["git", "-C", str(cwd), *args], capture_output=True, text=True, timeout=GIT_TIMEOUT_S, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_state(package_dir: Path = PACKAGE_DIR) -> tuple[str | None, bool | None]:
    """The commit of the checkout that holds ``package_dir`` and whether its tracked files have uncommitted changes,
    or ``(None, None)`` when ``package_dir`` is not tracked in a git checkout (its ``__init__.py`` must be a tracked
    file, so that a copy of the package inside another repository does not report that repository's commit)."""
    if _git("ls-files", "--error-unmatch", "__init__.py", cwd=package_dir) is None:
        return None, None
    commit = _git("rev-parse", "HEAD", cwd=package_dir)
    if commit is None:
        return None, None
    status = _git("status", "--porcelain", "--untracked-files=no", cwd=package_dir)
    return commit, None if status is None else bool(status)


@functools.cache
def provenance() -> dict[str, Any]:
    """``{"version": ..., "commit": ..., "dirty": ...}`` of the running deniednav (commit and dirty None when it
    does not run from a git checkout). Asked of git once per process."""
    commit, dirty = git_state()
    return {"version": __version__, "commit": commit, "dirty": dirty}


def provenance_comment() -> str:
    """The provenance as YAML comment lines, put at the top of a run's ``config.yaml`` (a comment, so that every
    reader of the file, older deniednav versions included, reads the config as before)."""
    info = provenance()
    if info["commit"] is None:
        source = "not from a git checkout"
    else:
        source = f"git commit {info['commit']}" + (" with uncommitted changes" if info["dirty"] else "")
    return f"# written by deniednav {info['version']}, {source}\n"


_COMMENT = re.compile(
    r"# written by deniednav (?P<version>\S+), "
    r"(?:not from a git checkout|git commit (?P<commit>[0-9a-f]+)(?P<dirty> with uncommitted changes)?)$"
)


def read_provenance(text: str) -> dict[str, Any] | None:
    """The provenance :func:`provenance_comment` wrote at the top of ``text`` (a ``config.yaml``), or None if the
    file has none (written by hand, or before deniednav recorded it)."""
    match = _COMMENT.match(text.split("\n", 1)[0])
    if match is None:
        return None
    commit = match["commit"]
    return {"version": match["version"], "commit": commit, "dirty": None if commit is None else bool(match["dirty"])}

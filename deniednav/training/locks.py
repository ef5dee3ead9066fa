"""An exclusive, non-blocking lock on a file (``fcntl.flock``), as the results store takes for its suite process:
the holder writes ``pid N on HOST`` into the file, so that the process it keeps out can name it."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


class LockedError(ValueError):
    """Another process holds the lock."""

    def __init__(self, message: str, holder: str) -> None:
        super().__init__(message)
        self.holder = holder
        """``pid N on HOST`` of the process that holds it (``unknown process`` if it wrote nothing)."""


def holder_text() -> str:
    """What this process writes into a lock file it holds."""
    return f"pid {os.getpid()} on {os.uname().nodename}"


@contextmanager
def exclusive_lock(path: Path, busy: str) -> Iterator[None]:
    """Hold an exclusive lock on ``path`` (created if missing) for the ``with`` block.

    If another process holds it, a :class:`LockedError` with the message ``busy.format(holder=...)`` is raised at
    once, before the block runs. The file itself is left in place."""
    lock = open(path, "a+")  # noqa: SIM115 (closed by the with below)
    with lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as exc:
            lock.seek(0)
            holder = lock.read().strip() or "unknown process"
            raise LockedError(busy.format(holder=holder), holder) from exc
        lock.seek(0)
        lock.truncate()
        lock.write(holder_text())
        lock.flush()
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)

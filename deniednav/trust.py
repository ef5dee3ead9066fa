"""What deniednav trusts when it reads a file (docs/security.md).

A file is data. Loading a model, a checkpoint, a replay buffer, a suite or a config never runs code from it,
unless the user says that whoever wrote the file is trusted: ``--trust-model`` on the command line,
``trusted=True`` in Python. Only files that hold pickled Python objects need that (models written by other
tools, or by deniednav before it stopped pickling); everything deniednav writes now loads without it.
"""

from __future__ import annotations

from pathlib import Path

TRUST_FLAG = "--trust-model"
"""The command-line flag that lets deniednav unpickle a file."""


class UntrustedFileError(ValueError):
    """A file would run code when loaded, and the user has not said it is trusted."""

    def __init__(self, path: Path | str, what: str) -> None:
        self.path = Path(path)
        super().__init__(
            f"{path} holds {what}, which runs Python code when it is loaded; deniednav loads it only if you trust "
            f"whoever wrote the file: pass {TRUST_FLAG} (trusted=True in Python). See docs/security.md"
        )

"""Files written whole or not at all, and JSON read from records, for every package of deniednav.

A writer writes to a temporary name beside the target, then renames it into place: a reader, or a run stopped
mid-write, never sees half a file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd


def write_atomic(frame: pd.DataFrame, path: Path) -> None:
    """Write a DataFrame (Parquet or CSV by suffix) to a temporary name, then rename it into place."""
    path = Path(path)
    data = frame.to_parquet(index=False) if path.suffix == ".parquet" else frame.to_csv(index=False).encode()
    write_bytes_atomic(data, path)


def write_text_atomic(text: str, path: Path) -> None:
    """Write a text file to a temporary name, then rename it into place."""
    write_bytes_atomic(text.encode(), path)


def write_bytes_atomic(data: bytes, path: Path) -> None:
    """Write a binary file to a temporary name, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def parse_json(text: object) -> Any:
    """A JSON column's value (``train_config``, ``eval_config``) parsed, or None where it is empty or broken."""
    try:
        return json.loads(text) if isinstance(text, str) and text else None
    except json.JSONDecodeError:
        return None

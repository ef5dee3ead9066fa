"""The evaluation records of a results store, comparable across stores (its own path taken out)."""

from pathlib import Path

import pandas as pd


def store_records(root: Path) -> dict[str, tuple[pd.DataFrame, pd.DataFrame]]:
    """``{results directory relative to the store: (episodes, steps)}`` with the run directories' paths written
    relative to their store (``STORE/runs/...``)."""
    root = Path(root).absolute()
    found = {}
    for episodes_file in sorted((root / "results").rglob("episodes.parquet")):
        if any(part.startswith(".") for part in episodes_file.relative_to(root).parts):
            continue
        episodes = pd.read_parquet(episodes_file)
        episodes["train_config"] = episodes["train_config"].str.replace(
            r'"out": "[^"]*/runs/', '"out": "STORE/runs/', regex=True
        )
        steps = pd.read_parquet(episodes_file.parent / "steps.parquet")
        found[str(episodes_file.parent.relative_to(root))] = (episodes, steps)
    return found


def assert_same_records(a: Path, b: Path) -> None:
    left, right = store_records(a), store_records(b)
    assert sorted(left) == sorted(right)
    for key in left:
        pd.testing.assert_frame_equal(left[key][0], right[key][0], obj=f"{key} episodes")
        pd.testing.assert_frame_equal(left[key][1], right[key][1], obj=f"{key} steps")

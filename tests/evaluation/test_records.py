"""Result files: checked reading, and writing that leaves no half-written file behind."""

from pathlib import Path

import pandas as pd
import pytest

from deniednav.evaluation.records import EPISODE_COLUMNS, STEP_COLUMNS, read_records, write_atomic


def test_reading_names_missing_empty_corrupt_and_foreign_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="no records file"):
        read_records(tmp_path / "steps.parquet", STEP_COLUMNS)
    (tmp_path / "empty.parquet").write_bytes(b"")
    with pytest.raises(ValueError, match="is empty"):
        read_records(tmp_path / "empty.parquet", STEP_COLUMNS)
    (tmp_path / "bad.parquet").write_bytes(b"PAR1 this is not parquet")
    with pytest.raises(ValueError, match="not a readable Parquet file"):
        read_records(tmp_path / "bad.parquet", STEP_COLUMNS)
    write_atomic(pd.DataFrame({"x": [1.0]}), tmp_path / "other.parquet")
    with pytest.raises(ValueError, match="lacks the column"):
        read_records(tmp_path / "other.parquet", STEP_COLUMNS)
    write_atomic(pd.DataFrame({c: [] for c in STEP_COLUMNS}), tmp_path / "none.parquet")
    with pytest.raises(ValueError, match="holds no records"):
        read_records(tmp_path / "none.parquet", STEP_COLUMNS)


def test_a_failed_write_leaves_neither_the_file_nor_a_temporary(tmp_path):
    frame = pd.DataFrame({"mixed": [1, "a", 2.5]})  # pyarrow cannot type this column
    with pytest.raises(Exception):  # noqa: B017 - whatever pyarrow raises
        write_atomic(frame, tmp_path / "episodes.parquet")
    assert list(tmp_path.iterdir()) == []


def test_a_write_replaces_the_file_whole(tmp_path):
    path = tmp_path / "summary.csv"
    write_atomic(pd.DataFrame({"a": [1, 2]}), path)
    write_atomic(pd.DataFrame({"a": [3]}), path)
    assert pd.read_csv(path)["a"].tolist() == [3] and [p.name for p in tmp_path.iterdir()] == ["summary.csv"]


def test_the_docs_describe_every_column():
    docs = (Path(__file__).parents[2] / "docs" / "evaluation.md").read_text()
    for column in (*EPISODE_COLUMNS, *STEP_COLUMNS):
        assert f"| `{column}` |" in docs, column

"""A results directory is written whole or not at all, and never over someone else's files."""

import pandas as pd
import pytest

from deniednav.evaluation.results_dir import check_out, write_results

from .test_metrics import records


def write(out, outcomes, steps=None):
    episodes = records([outcomes])
    steps = pd.DataFrame({"x": [0.0]}) if steps is None else steps
    return write_results(out, episodes, steps, {"policy_id": "p"})


def test_a_second_write_replaces_the_first_whole(tmp_path):
    out = tmp_path / "res"
    write(out, ["SUCCESS", "COLLISION"])
    write(out, ["TIMEOUT"])
    assert pd.read_parquet(out / "episodes.parquet")["outcome"].tolist() == ["TIMEOUT"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]  # no temporary or old copy left


def test_a_failed_write_keeps_the_earlier_evaluation(tmp_path):
    out = tmp_path / "res"
    write(out, ["SUCCESS", "COLLISION"])
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(Exception):  # noqa: B017 - whatever pyarrow raises for an untypable column
        write(out, ["TIMEOUT"], steps=pd.DataFrame({"mixed": [1, "a", 2.5]}))
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


def test_check_out_refuses_evaluations_files_and_foreign_folders(tmp_path):
    check_out(tmp_path / "new", force=False)  # nothing there: fine
    write(tmp_path / "res", ["SUCCESS"])
    with pytest.raises(FileExistsError, match="--force"):
        check_out(tmp_path / "res", force=False)
    check_out(tmp_path / "res", force=True)
    (tmp_path / "res" / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="holds other files"):
        check_out(tmp_path / "res", force=True)
    (tmp_path / "file").write_text("x")
    with pytest.raises(FileExistsError, match="is a file"):
        check_out(tmp_path / "file", force=True)

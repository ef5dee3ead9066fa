"""A results directory is written whole or not at all, and never over someone else's files."""

import os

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


def dead_pid():
    """The id of a process that has ended."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    return int(proc.stdout)


def test_temporaries_of_a_killed_write_are_removed_and_do_not_make_the_directory_foreign(tmp_path):
    out = tmp_path / "res"
    write(out, ["SUCCESS"])
    pid = dead_pid()
    (tmp_path / f".res.tmp{pid}").mkdir()  # what a killed evaluation leaves beside out ...
    (tmp_path / f".res.tmp{pid}" / "episodes.parquet").write_bytes(b"half")
    (out / f".summary.csv.tmp{pid}").write_text("half")  # ... and inside it
    (tmp_path / f".other.tmp{pid}").mkdir()  # another directory's: not touched
    live = tmp_path / f".res.tmp{os.getpid()}"  # a write in progress (this process): not touched
    live.mkdir()
    check_out(out, force=True)  # no "holds other files"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([".other.tmp" + str(pid), live.name, "res"])
    assert f".summary.csv.tmp{pid}" not in {p.name for p in out.iterdir()}
    live.rmdir()
    write(out, ["TIMEOUT"])
    assert sorted(p.name for p in tmp_path.iterdir()) == [f".other.tmp{pid}", "res"]


def test_an_evaluation_a_killed_swap_moved_aside_is_put_back(tmp_path):
    out = tmp_path / "res"
    write(out, ["SUCCESS", "COLLISION"])
    pid = dead_pid()
    os.replace(out, tmp_path / f".res.old{pid}")  # killed between the two renames of write_results
    (tmp_path / f".res.tmp{pid}").mkdir()
    with pytest.raises(FileExistsError, match="already holds an evaluation"):
        check_out(out, force=False)
    assert pd.read_parquet(out / "episodes.parquet")["outcome"].tolist() == ["SUCCESS", "COLLISION"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]

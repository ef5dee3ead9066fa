"""The results store: who owns it, its lock, its index and how the index catches up with the directories."""

import pytest

from deniednav.experiments.jobs import expand
from deniednav.experiments.store import JobIndex, ResultsStore, StoreError
from deniednav.experiments.suite import load_suite


@pytest.fixture(scope="module")
def paper():
    return load_suite("paper")


def test_a_store_belongs_to_one_suite_at_one_budget(tmp_path, paper):
    store = ResultsStore(tmp_path / "store")
    with store.open(paper, "smoke", []):
        pass
    store.check(paper, "smoke")
    with pytest.raises(StoreError, match="belongs to suite 'paper' at budget 'smoke', not 'paper' at 'cpu'"):
        store.check(paper, "cpu")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(StoreError, match="is not empty and is not a deniednav store"):
        ResultsStore(tmp_path / "other").check(paper, "smoke")


def test_two_processes_cannot_share_a_store(tmp_path, paper):
    store = ResultsStore(tmp_path / "store")
    second = ResultsStore(tmp_path / "store").open(paper, "smoke", [])
    with store.open(paper, "smoke", []), pytest.raises(StoreError, match=r"another deniednav run \(pid \d+"), second:
        pass


def test_index_rows_follow_the_directories(tmp_path, paper):
    jobs = expand(paper, "smoke")[:3]
    store = ResultsStore(tmp_path)
    index = JobIndex(store)
    states = index.sync(jobs, {j.id: False for j in jobs})
    assert set(states.values()) == {"pending"}
    index.mark(jobs[0].id, "running")
    index.mark(jobs[1].id, "done", wall_s=1.0)
    again = JobIndex(store)  # read back from jobs.parquet
    assert again.rows[jobs[0].id]["attempts"] == 1 and again.rows[jobs[0].id]["started"]
    states = again.sync(jobs, {jobs[0].id: False, jobs[1].id: False, jobs[2].id: True})
    assert states == {jobs[0].id: "pending", jobs[1].id: "pending", jobs[2].id: "done"}  # died; gone; found
    assert len(store.read_index()) == 3


def test_a_corrupt_index_is_a_clear_error(tmp_path):
    store = ResultsStore(tmp_path)
    store.index_file.write_bytes(b"not parquet")
    with pytest.raises(StoreError, match=r"jobs\.parquet is not a readable index"):
        JobIndex(store)

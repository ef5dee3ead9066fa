"""The results store: who owns it, its lock, its index and how the index catches up with the directories."""

import pytest

from deniednav.suites.jobs import expand
from deniednav.suites.spec import load_suite
from deniednav.suites.store import JobIndex, ResultsStore, StoreError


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
    (tmp_path / "other" / "runs" / "ppo-x").mkdir(parents=True)
    (tmp_path / "other" / "runs" / "ppo-x" / "config.yaml").write_text("not a job's directory without job.json")
    with pytest.raises(StoreError, match="is not empty and is not a deniednav store"):
        ResultsStore(tmp_path / "other").check(paper, "smoke")
    (tmp_path / "other" / "runs" / "ppo-x" / "job.json").write_text('{"id": "0123456789abcdef"}')
    ResultsStore(tmp_path / "other").check(paper, "smoke")  # a store that lost store.yaml and jobs.parquet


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


def test_the_index_reads_whole_while_the_suite_rewrites_it(tmp_path, paper):
    """The suite replaces jobs.parquet atomically, but pyarrow opens a path twice (a read of the path failed 70
    times in 1,075 under this load): the index is read in one go."""
    import threading
    import time

    jobs = expand(paper, "smoke")
    store = ResultsStore(tmp_path)
    index = JobIndex(store)
    index.sync(jobs, {j.id: False for j in jobs})
    stop = threading.Event()

    def rewrite() -> None:
        k = 0
        while not stop.is_set():
            k += 1
            index.mark(jobs[k % len(jobs)].id, "running", error="x" * (k % 97))  # files of changing sizes

    writer = threading.Thread(target=rewrite)
    writer.start()
    try:
        deadline, reads = time.monotonic() + 2.0, 0
        while time.monotonic() < deadline:
            assert len(store.read_index()) == len(jobs)
            reads += 1
    finally:
        stop.set()
        writer.join()
    assert reads > 20


def test_a_corrupt_index_is_a_clear_error(tmp_path):
    store = ResultsStore(tmp_path)
    store.index_file.write_bytes(b"not parquet")
    with pytest.raises(StoreError, match=r"jobs\.parquet is not a readable index"):
        JobIndex(store)


def test_local_executor_gives_each_gpu_job_one_gpu_and_cpu_jobs_none(tmp_path, paper):
    """Two evaluation jobs whose runs do not exist: they fail at once, after the log says what they could see."""
    import dataclasses

    from deniednav.suites.executors import LocalExecutor

    evaluations = [j for j in expand(paper, "smoke") if j.kind == "evaluate"][:3]
    jobs = [dataclasses.replace(evaluations[0], gpus=1), dataclasses.replace(evaluations[1], gpus=1), evaluations[2]]
    executor = LocalExecutor(str(tmp_path), workers=3, gpus=["5", "7"])
    try:
        for job in jobs:
            assert executor.has_room(job)
            executor.start(job)
        assert not executor.has_room(jobs[0]) and executor.free_gpus == []  # both GPUs held
        results = []
        while executor.running:
            results += executor.wait(1.0)
    finally:
        executor.close()
    assert {o.state for o in results} == {"failed"} and sorted(executor.free_gpus) == ["5", "7"]
    seen = [(tmp_path / "logs" / f"{j.id}.log").read_text().splitlines()[0].split(", ")[2] for j in jobs]
    assert seen == ["CUDA_VISIBLE_DEVICES='5'", "CUDA_VISIBLE_DEVICES='7'", "CUDA_VISIBLE_DEVICES=''"]

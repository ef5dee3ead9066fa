"""``deniednav run``: a suite at a budget, into a results store, on an executor.

Re-running the same command skips the jobs that are done, resumes the ones a dead process left running (a
training run continues from its last checkpoint), and retries the ones that failed, once per run: a job that
fails is recorded with its traceback and reported, while the others go on. A job is done only if its directory
holds its finished output and its own id (``job.json``); a store's directories without one (a store written
before job identity files) are first taken over by the jobs they hold (:mod:`deniednav.suites.migrate`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from deniednav.progress import Progress
from deniednav.suites.executors import Executor, make_executor
from deniednav.suites.jobs import Job, JobResult, expand
from deniednav.suites.migrate import adopt
from deniednav.suites.spec import Suite
from deniednav.suites.store import JobIndex, ResultsStore
from deniednav.suites.worker import is_complete

POLL_S = 0.5
"""How often the scheduler looks at its jobs [s]."""


@dataclass(frozen=True)
class SuiteRun:
    """What one ``deniednav run`` did."""

    jobs: int
    """Jobs in the suite."""
    skipped: int
    """Already done when it started."""
    done: int
    """Done at the end, the skipped ones included."""
    failed: tuple[tuple[str, str], ...]
    """``(job name, last line of its error)`` of every job that failed."""
    adopted: int = 0
    """Finished jobs found in directories without ``job.json`` (a store written before them), and kept."""


def run_suite(
    suite: Suite,
    budget: str,
    store_dir: Path | str,
    *,
    executor: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: bool = True,
) -> SuiteRun:
    """Run every job of ``suite`` at ``budget`` that the store does not hold yet.

    Every check (the suite's values, the store's owner, the executor's address and GPUs) is done before the first
    job starts. :func:`deniednav.analysis.store_report.write_store_report` then writes the report of the store
    (``deniednav run`` does).
    """
    jobs = expand(suite, budget)
    store = ResultsStore(Path(store_dir).absolute())
    store.check(suite, budget)
    runner = make_executor(executor, str(store.root), jobs, workers, address)
    try:
        with store.open(suite, budget, [j.id for j in jobs]):
            index = JobIndex(store)
            adopted = adopt(store.root, jobs)
            states = index.sync(jobs, _complete(jobs, store.root))
            skipped = sum(s == "done" for s in states.values())
            scheduler = _Scheduler(jobs, states, index, runner)
            try:
                scheduler.run(f"{suite.name} ({budget})", progress)
            finally:
                runner.close()  # every job stopped while the store is still locked
    finally:
        runner.close()
    failed = tuple((j.name, _last_line(str(index.rows[j.id]["error"]))) for j in jobs if j.id in scheduler.failed)
    return SuiteRun(len(jobs), skipped, len(scheduler.done), failed, len(adopted))


def done_jobs(jobs: list[Job], store_dir: Path | str) -> set[str] | None:
    """The ids of the jobs the store holds done (as :func:`run_suite` would find them, before it takes over
    directories without ``job.json``), or None where there is no store yet. Reads only: for ``run --dry-run``."""
    root = Path(store_dir).absolute()
    if not root.is_dir():
        return None
    return {i for i, complete in _complete(jobs, root).items() if complete}


def _complete(jobs: list[Job], root: Path) -> dict[str, bool]:
    """Which jobs hold their finished output; an evaluation only if its training run does too (a run trained
    again after its directory was lost must be evaluated again)."""
    complete = {j.id: is_complete(j, root) for j in jobs}
    return {j.id: complete[j.id] and (j.needs is None or complete.get(j.needs, False)) for j in jobs}


class _Scheduler:
    """Starts each job once its training job is done and the executor has room; records every change."""

    def __init__(self, jobs: list[Job], states: dict[str, str], index: JobIndex, executor: Executor) -> None:
        self.jobs, self.index, self.executor = jobs, index, executor
        self.done = {i for i, s in states.items() if s == "done"}
        self.todo = [j for j in jobs if j.id not in self.done]
        self.failed: set[str] = set()
        self.names = {j.id: j.name for j in jobs}

    def run(self, title: str, progress: bool) -> None:
        bar = Progress(len(self.jobs), initial=len(self.done), desc=f"suite {title}", unit="job", enabled=progress)
        try:  # on an exception (Ctrl-C included) run_suite closes the executor: no job is left behind
            while self.todo or self.executor.running:
                self._start_ready()
                for result in self.executor.wait(POLL_S):
                    self._record(result)
                bar.note(f"done {len(self.done)}, running {self.executor.running}, failed {len(self.failed)}")
                bar.goto(len(self.done) + len(self.failed))
        finally:
            bar.close()

    def _start_ready(self) -> None:
        for job in list(self.todo):
            if job.needs in self.failed:
                self.todo.remove(job)
                self.failed.add(job.id)
                self.index.mark(job.id, "failed", error=f"not run: its training job {self.names[job.needs]} failed")
            elif (job.needs is None or job.needs in self.done) and self.executor.has_room(job):
                self.todo.remove(job)
                self.executor.start(job)
                self.index.mark(job.id, "running")
        if self.todo and not self.executor.running:
            raise RuntimeError(f"{len(self.todo)} jobs can never start (they need more than the executor has): a bug")

    def _record(self, result: JobResult) -> None:
        wall = round(result.wall_s, 2)
        if result.state == "done":
            self.done.add(result.job_id)
            self.index.mark(result.job_id, "done", wall_s=wall, error="")
        else:
            self.failed.add(result.job_id)
            self.index.mark(result.job_id, "failed", wall_s=wall, error=result.error)


def _last_line(error: str) -> str:
    lines = [line for line in error.strip().splitlines() if line.strip()]
    return lines[-1] if lines else "unknown error"

"""The results store of a suite: a directory tree of run and results directories, and an index of its jobs.

::

    STORE/
      store.yaml          the suite and budget this store belongs to, the suite as it was last run, its job ids,
                          and the store's format (FORMAT_VERSION)
      jobs.parquet        the index: one row per job (INDEX_COLUMNS), rewritten atomically on every change
      runs/<policy>-<id8>/                            a training job's run directory (deniednav train's layout)
      results/<policy>-<train id8>/<evaluation>-<id8>/  an evaluation job's results directory (deniednav evaluate's)
      logs/<job id>.log   what a job printed
      report.html         the report of every evaluation of the suite (with report.md and report_figures/)

Every run and results directory holds its job's ``job.json`` (:mod:`deniednav.suites.identity`), so what is
done is known from the directories alone. Only the process that runs the suite writes the index and
``store.yaml``; jobs write their own directories, each atomically or resumably, so a store on shared storage can
be written by jobs on many machines. One lock file keeps two suite processes off one store.

A store whose ``store.yaml`` is lost or moved away (a corrupt one is an error saying so) is taken over by the
next ``deniednav run`` if it still holds a readable ``jobs.parquet``, or, with that lost or moved away too, a
``job.json`` in a run or results directory: the finished jobs are recognised by their ``job.json`` and the index
is rebuilt. The directories of a store written before job identity files (no ``format`` in ``store.yaml``)
are migrated by :mod:`deniednav.suites.migrate`.
"""

from __future__ import annotations

import fcntl
import io
import json
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from deniednav.io import write_atomic, write_text_atomic
from deniednav.suites.identity import FORMAT_VERSION, stored_id
from deniednav.suites.identity import IDENTITY_FILE as JOB_FILE
from deniednav.suites.jobs import Job
from deniednav.suites.spec import Suite

STATES = ("pending", "running", "done", "failed")
INDEX_COLUMNS = {
    "job_id": "content hash of the job's identity (its resolved config less defaults)",
    "kind": "train or evaluate",
    "name": "the policy id, or <policy>/<evaluation>",
    "studies": "the studies that ask for it, comma-separated",
    "needs": "the id of the job it waits for ('' for none)",
    "state": "pending, running, done or failed",
    "attempts": "times it was started, over every run of the suite",
    "error": "the traceback of its last failure ('' unless failed)",
    "started": "UTC time its last attempt started ('' if never)",
    "finished": "UTC time its last attempt ended ('' if not yet)",
    "wall_s": "wall time of its last attempt [s]",
    "output": "its directory, relative to the store",
    "cpus": "CPU cores it asks for",
    "gpus": "GPUs it asks for",
    "config": "its resolved config as JSON",
}
"""The columns of ``jobs.parquet``."""
IDENTITY_FILE = "store.yaml"
INDEX_FILE = "jobs.parquet"
LOCK_FILE = ".lock"
"""Held (exclusively) by the suite's process for as long as it runs."""
JOBS_LOCK_FILE = ".jobs.lock"
"""Held (shared) by every running job; the suite's process takes it exclusively once before it starts jobs."""
JOBS_GONE_S = 30.0
"""How long a new suite process waits for the jobs of a dead one to exit [s]."""


class StoreError(ValueError):
    """The store cannot take this suite: it belongs to another, or another process is using it."""


class ResultsStore:
    """Paths, identity, lock and index of one store directory."""

    def __init__(self, root: Path | str) -> None:
        self.root = Path(root)
        self.identity = self.root / IDENTITY_FILE
        self.index_file = self.root / INDEX_FILE

    def log(self, job: Job) -> Path:
        return self.root / "logs" / f"{job.id}.log"

    def check(self, suite: Suite, budget: str) -> None:
        """A ``StoreError`` unless the store is new, empty, or holds ``suite`` at ``budget``. Writes nothing."""
        if self.root.exists() and not self.root.is_dir():
            raise StoreError(f"--store {self.root} is a file, not a store directory")
        if not self.identity.is_file():
            if self.root.is_dir() and any(p.name not in (LOCK_FILE, JOBS_LOCK_FILE) for p in self.root.iterdir()):
                if self.index_file.is_file():
                    self.read_index()  # a store whose store.yaml was moved away: taken over if its index reads
                elif not self.job_dirs():
                    raise StoreError(
                        f"{self.root} is not empty and is not a deniednav store (no {IDENTITY_FILE}, "
                        f"no {INDEX_FILE}, no runs/*/{JOB_FILE} or results/*/*/{JOB_FILE}); pick "
                        "another --store"
                    )
            return
        data = self.read_identity()
        owner, at = data["suite"], data["budget"]
        if (owner, at) != (suite.name, budget):
            raise StoreError(
                f"{self.root} belongs to suite {owner!r} at budget {at!r}, not {suite.name!r} at "
                f"{budget!r}: pick another --store (a store holds one suite at one budget)"
            )

    def job_dirs(self) -> list[Path]:
        """The run and results directories that hold a ``job.json``: a store that lost ``store.yaml`` and
        ``jobs.parquet`` is still known as one by them."""
        return sorted(
            p.parent
            for pattern in (f"runs/*/{JOB_FILE}", f"results/*/*/{JOB_FILE}")
            for p in self.root.glob(pattern)
            if p.is_file()
        )

    def read_identity(self) -> dict[str, Any]:
        """``store.yaml``: ``suite``, ``budget``, ``jobs`` (the current job ids), ``definition`` and ``format``
        (absent in stores written before job identity files)."""
        try:
            data = yaml.safe_load(self.identity.read_text())
            if not isinstance(data, dict) or not {"suite", "budget", "jobs"} <= set(data):
                raise KeyError("it needs the keys suite, budget and jobs")
            if not isinstance(data["jobs"], list):
                raise KeyError("jobs must be a list of job ids")
            if not isinstance(data["suite"], str) or not isinstance(data["budget"], str):
                raise KeyError("suite and budget must be names")
        except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError) as exc:
            raise StoreError(
                f"{self.identity} is not a valid store file ({exc}). To recover the store, move it "
                f"away (mv {self.identity} {self.identity}.broken) and run the same deniednav run "
                f"command again: it writes a new {IDENTITY_FILE} and keeps every finished job (each "
                "directory's job.json says which job it holds)"
            ) from exc
        return data

    @contextmanager
    def open(self, suite: Suite, budget: str, job_ids: list[str]) -> Iterator[None]:
        """Create the store if needed and hold its lock; a ``StoreError`` if another process holds it.

        ``store.yaml`` records the suite's definition, its ``job_ids`` (the jobs of the suite as it is now: the
        index also keeps the rows of jobs that an earlier version of the suite had) and the store's format."""
        self.check(suite, budget)
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            lock = open(self.root / LOCK_FILE, "a+")  # noqa: SIM115 (closed by the with below)
        except OSError as exc:
            raise StoreError(f"cannot create the store {self.root}: {exc}") from exc
        with lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError as exc:
                lock.seek(0)
                raise StoreError(
                    f"another deniednav run ({lock.read().strip() or 'unknown process'}) is using "
                    f"{self.root}; wait for it or pick another --store"
                ) from exc
            lock.seek(0)
            lock.truncate()
            lock.write(f"pid {os.getpid()} on {os.uname().nodename}")
            lock.flush()
            self.check(suite, budget)  # again, now that no other suite process can write it
            self._wait_for_old_jobs()
            identity = {
                "suite": suite.name,
                "budget": budget,
                "format": FORMAT_VERSION,
                "jobs": job_ids,
                "definition": suite.to_dict(),
            }
            write_text_atomic(yaml.safe_dump(identity, sort_keys=False), self.identity)
            try:
                yield
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)

    def _wait_for_old_jobs(self) -> None:
        """The jobs of a suite process that died (SIGKILL) exit within a second; wait for them."""
        with open(self.root / JOBS_LOCK_FILE, "a+") as lock:
            deadline = time.monotonic() + JOBS_GONE_S
            while True:
                try:
                    fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError as exc:
                    if time.monotonic() > deadline:
                        raise StoreError(
                            f"jobs of an earlier run still write to {self.root} after {JOBS_GONE_S:g} "
                            "s; stop them, then run again"
                        ) from exc
                    time.sleep(0.1)
            fcntl.flock(lock, fcntl.LOCK_UN)

    @contextmanager
    def job_lock(self) -> Iterator[None]:
        """Held by a job while it runs (shared: the jobs of one suite run side by side)."""
        with open(self.root / JOBS_LOCK_FILE, "a+") as lock:
            fcntl.flock(lock, fcntl.LOCK_SH)
            try:
                yield
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)

    def read_index(self) -> pd.DataFrame:
        """``jobs.parquet``, or an empty index; a corrupt file is a ``StoreError`` naming it."""
        if not self.index_file.is_file():
            return pd.DataFrame({c: pd.Series(dtype=_dtype(c)) for c in INDEX_COLUMNS})
        try:  # one read of the bytes: the suite may replace the file meanwhile, and pyarrow opens a path twice
            frame = pd.read_parquet(io.BytesIO(self.index_file.read_bytes()))
        except Exception as exc:  # pyarrow raises several kinds
            raise StoreError(
                f"{self.index_file} is not a readable index ({exc}); move it away to rebuild it "
                "(finished jobs are recognised from their directories)"
            ) from exc
        missing = sorted(set(INDEX_COLUMNS) - set(frame.columns))
        if missing:
            raise StoreError(f"{self.index_file} lacks the column(s) {missing}: it is not a deniednav job index")
        return frame[list(INDEX_COLUMNS)]


class JobIndex:
    """The index rows in memory, written to ``jobs.parquet`` after every change."""

    def __init__(self, store: ResultsStore) -> None:
        self.store = store
        self.rows: dict[str, dict[str, Any]] = {r["job_id"]: r for r in store.read_index().to_dict("records")}

    def sync(self, jobs: list[Job], complete: dict[str, bool]) -> dict[str, str]:
        """Add the suite's new jobs as pending and bring every row up to date with its directory.

        ``complete`` says, per job id, whether its directory holds its finished output. A job marked done whose
        output is gone, or one left running by a process that died, is pending again. The row of a job that is no
        longer in the suite is dropped once its directory is gone or holds another job's id (as after a
        migration moved it). Returns each job's state.
        """
        current = {j.id for j in jobs}
        for job_id, row in list(self.rows.items()):
            if job_id in current:
                continue
            out = self.store.root / str(row["output"])
            if not out.is_dir() or stored_id(out) not in (None, job_id):
                del self.rows[job_id]  # its directory is gone (deleted, or moved by a migration) or another job's
            elif row["state"] == "running":
                row["state"] = "pending"  # left behind by a dead process; no longer part of the suite
        for job in jobs:
            row = self.rows.setdefault(job.id, _new_row(job))
            row.update(name=job.name, studies=",".join(job.studies), output=job.output)
            if complete[job.id]:
                row["state"] = "done"
                row["error"] = ""
            elif row["state"] in ("done", "running"):
                row["state"] = "pending"
        self.write()
        return {job.id: str(self.rows[job.id]["state"]) for job in jobs}

    def mark(self, job_id: str, state: str, **fields: Any) -> None:
        """Set a job's state (and other columns), stamping the start or end time; write the index."""
        row = self.rows[job_id]
        row["state"] = state
        now = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        if state == "running":
            row.update(started=now, finished="", attempts=int(row["attempts"]) + 1, error="")
        elif state in ("done", "failed"):
            row["finished"] = now
        row.update(fields)
        self.write()

    def write(self) -> None:
        frame = pd.DataFrame(list(self.rows.values()), columns=list(INDEX_COLUMNS))
        write_atomic(frame.astype({c: _dtype(c) for c in INDEX_COLUMNS}), self.store.index_file)


def _new_row(job: Job) -> dict[str, Any]:
    return {
        "job_id": job.id,
        "kind": job.kind,
        "name": job.name,
        "studies": ",".join(job.studies),
        "needs": job.needs or "",
        "state": "pending",
        "attempts": 0,
        "error": "",
        "started": "",
        "finished": "",
        "wall_s": float("nan"),
        "output": job.output,
        "cpus": job.cpus,
        "gpus": job.gpus,
        "config": json.dumps(dict(job.config), sort_keys=True),
    }


def _dtype(column: str) -> str:
    return {"attempts": "int64", "cpus": "int64", "gpus": "int64", "wall_s": "float64"}.get(column, "object")

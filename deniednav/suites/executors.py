"""Where a suite's jobs run: ``local`` (worker processes on this machine) or ``ray`` (tasks on a Ray cluster).

Both run :func:`deniednav.suites.worker.execute` with each job in a process of its own and hand back its
:class:`~deniednav.suites.jobs.JobResult`; the suite's process decides what runs when and keeps the index.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
import socket
import threading
import time
import warnings
from multiprocessing.connection import Connection
from multiprocessing.connection import wait as wait_for
from multiprocessing.process import BaseProcess
from typing import Any, Protocol

from deniednav.cores import Cores, OversubscribedWarning, oversubscription, usable_cores
from deniednav.suites.jobs import Job, JobResult

EXECUTORS = ("local", "ray")
EXIT_S = 10.0
"""How long a job's process may take to exit after it reported [s]."""
PRELOAD = ["deniednav.training.train", "deniednav.training.evaluate", "deniednav.suites.worker"]
"""Imported once by the local executor's fork server, so a job's process starts with PyTorch and SB3 loaded."""


class Executor(Protocol):
    """What the scheduler needs from an executor."""

    def has_room(self, job: Job) -> bool:
        """Whether ``job`` can start now without waiting for cores or GPUs."""
        ...

    def start(self, job: Job) -> None: ...

    def wait(self, timeout: float) -> list[JobResult]:
        """The jobs that ended within ``timeout`` seconds (maybe none)."""
        ...

    @property
    def running(self) -> int: ...

    def close(self) -> None:
        """Stop every job still running."""
        ...


def make_executor(
    name: str, root: str, jobs: list[Job], workers: int | None = None, address: str | None = None
) -> Executor:
    """The executor ``name``, checked against what ``jobs`` need (GPUs, for one) before any job starts."""
    if name not in EXECUTORS:
        raise ValueError(f"unknown executor {name!r}; choose one of {list(EXECUTORS)}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"--workers must be an integer >= 1, got {workers!r}")
    if name == "local":
        if address is not None:
            raise ValueError("--address is for --executor ray; the local executor runs on this machine")
        cores = usable_cores()
        workers = workers or cores
        threads = max((j.cpus for j in jobs), default=1)
        side_by_side = max(1, min(workers, len(jobs)))
        remedy = "run fewer jobs at once (--workers)"
        if (message := oversubscription(threads, side_by_side, Cores(cores, 0), remedy)) is not None:
            warnings.warn(message, OversubscribedWarning, stacklevel=2)
        return LocalExecutor(root, workers, _local_gpus(jobs))
    if address is None:
        raise ValueError("--executor ray needs --address HOST:PORT of the cluster's head (or 'auto' on a node)")
    return RayExecutor(root, address, jobs, workers)


def _local_gpus(jobs: list[Job]) -> list[str]:
    """The GPUs this process may use, as ``CUDA_VISIBLE_DEVICES`` names them (a scheduler's, MIG ids), or ``[]``."""
    needing = sum(1 for j in jobs if j.gpus)
    if not needing:
        return []
    import torch

    count = torch.cuda.device_count()
    if count == 0:
        raise ValueError(
            f"{needing} jobs run on a CUDA GPU (see the budget's gpu_jobs), but PyTorch "
            "sees none here: run them on a GPU machine or a Ray cluster with GPUs, or use --budget "
            "cpu"
        )
    visible = [d.strip() for d in os.environ.get("CUDA_VISIBLE_DEVICES", "").split(",") if d.strip()]
    return visible[:count] if visible else [str(i) for i in range(count)]


# -------------------------------------------------------------------------------------------------- local


class LocalExecutor:
    """Up to ``workers`` jobs at once (and one per GPU), each in a fresh process forked from a fork server."""

    def __init__(self, root: str, workers: int, gpus: list[str] | None = None) -> None:
        self.root, self.workers = root, workers
        self.free_gpus = list(gpus or [])
        """The GPUs no job holds (``CUDA_VISIBLE_DEVICES`` names); a GPU job gets one as its only visible device,
        a CPU job none."""
        self.context = mp.get_context("forkserver")
        self.context.set_forkserver_preload(PRELOAD)
        self.jobs: dict[str, tuple[Job, BaseProcess, Connection, str | None]] = {}

    @property
    def running(self) -> int:
        return len(self.jobs)

    def has_room(self, job: Job) -> bool:
        return self.running < self.workers and job.gpus <= len(self.free_gpus)

    def start(self, job: Job) -> None:
        gpu = self.free_gpus.pop(0) if job.gpus else None
        receive, send = self.context.Pipe(duplex=False)
        try:
            process = self.context.Process(target=_child, args=(job, self.root, send, os.getpid(), gpu), name=job.name)
            process.start()
        except BaseException:
            receive.close()
            if gpu is not None:
                self.free_gpus.append(gpu)
            raise
        finally:
            send.close()
        self.jobs[job.id] = (job, process, receive, gpu)

    def wait(self, timeout: float) -> list[JobResult]:
        if not self.jobs:
            time.sleep(timeout)
            return []
        handles = [h for _, process, receive, _ in self.jobs.values() for h in (process.sentinel, receive)]
        ready = set(wait_for(handles, timeout))
        ended = [i for i, (_, p, r, _) in self.jobs.items() if p.sentinel in ready or r in ready]
        return [self._collect(job_id) for job_id in ended]

    def _collect(self, job_id: str) -> JobResult:
        job, process, receive, gpu = self.jobs.pop(job_id)
        try:
            result = receive.recv() if receive.poll() else None
        except (EOFError, OSError):
            result = None
        receive.close()
        process.join(EXIT_S)
        if process.is_alive():  # it reported but does not exit (a stuck thread): it is done with the store
            process.kill()
            process.join()
        code = process.exitcode
        process.close()
        if gpu is not None:
            self.free_gpus.append(gpu)
        if isinstance(result, JobResult):
            return result
        return JobResult(
            job.id,
            "failed",
            0.0,
            f"the job's process ended with exit code {code} before reporting "
            "(killed, out of memory, or crashed); see its log",
        )

    def close(self) -> None:
        for _, process, receive, _ in self.jobs.values():
            process.kill()
            process.join()
            process.close()
            receive.close()
        self.jobs.clear()


def _child(job: Job, root: str, send: Connection, suite_pid: int, gpu: str | None) -> None:
    """A job's process: run it, send the result; exit at once if the suite's process dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the suite's to handle: it stops its jobs
    threading.Thread(target=_exit_with, args=(suite_pid,), daemon=True).start()
    # before anything initialises CUDA: a GPU job sees its GPU as cuda:0, a CPU job sees none
    os.environ["CUDA_VISIBLE_DEVICES"] = gpu if gpu is not None else ""
    from deniednav.suites.worker import execute  # preloaded by the fork server

    send.send(execute(job, root))
    send.close()


def _exit_with(pid: int) -> None:
    """The suite's process can die without a word (SIGKILL): its jobs must not write on after it."""
    parent = os.getppid()
    while True:
        time.sleep(0.5)
        if os.getppid() != parent or not _alive(pid):
            os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


# ---------------------------------------------------------------------------------------------------- ray


class RayExecutor:
    """Each job a Ray task that declares its cores and GPUs, in a worker process of its own (``max_calls=1``)."""

    def __init__(self, root: str, address: str, jobs: list[Job], workers: int | None = None) -> None:
        try:
            import ray
        except ImportError as exc:
            raise ValueError("--executor ray needs Ray: pip install 'deniednav[cluster]'") from exc
        _check_reachable(address)
        self.ray = ray
        try:
            ray.init(address=address, log_to_driver=False, logging_level=logging.ERROR, configure_logging=False)
        except (ConnectionError, RuntimeError) as exc:
            raise ValueError(f"could not join the Ray cluster at {address!r}: {exc}") from exc
        resources = ray.cluster_resources()
        self.cpus, self.gpus = int(resources.get("CPU", 0)), int(resources.get("GPU", 0))
        if self.cpus < max((j.cpus for j in jobs), default=1):
            ray.shutdown()
            raise ValueError(
                f"the Ray cluster at {address} offers {self.cpus} CPUs; its jobs need at least one "
                "each: start its nodes with --num-cpus"
            )
        needing = sum(1 for j in jobs if j.gpus)
        if needing and not self.gpus:
            ray.shutdown()
            raise ValueError(
                f"{needing} jobs need a GPU (see the budget's gpu_jobs), but the Ray "
                f"cluster at {address} has none: add GPU nodes, or use --budget cpu"
            )
        self.slots = min(workers or self.cpus, self.cpus)
        self.root = root
        from deniednav.suites.worker import execute

        self.task = ray.remote(max_calls=1, max_retries=0)(execute)
        self.refs: dict[Any, Job] = {}

    @property
    def running(self) -> int:
        return len(self.refs)

    def has_room(self, job: Job) -> bool:
        cpus = sum(j.cpus for j in self.refs.values())
        gpus = sum(j.gpus for j in self.refs.values())
        return cpus + job.cpus <= self.slots and gpus + job.gpus <= self.gpus

    def start(self, job: Job) -> None:
        ref = self.task.options(num_cpus=job.cpus, num_gpus=job.gpus, name=job.name).remote(job, self.root)
        self.refs[ref] = job

    def wait(self, timeout: float) -> list[JobResult]:
        if not self.refs:
            time.sleep(timeout)
            return []
        ready, _ = self.ray.wait(list(self.refs), num_returns=len(self.refs), timeout=timeout)
        results = []
        for ref in ready:
            job = self.refs.pop(ref)
            try:
                results.append(self.ray.get(ref))
            except self.ray.exceptions.RayError as exc:  # the task's worker or node died
                results.append(JobResult(job.id, "failed", 0.0, f"the Ray task failed: {exc}"))
        return results

    def close(self) -> None:
        for ref in self.refs:
            self.ray.cancel(ref, force=True)
        self.refs.clear()
        if self.ray.is_initialized():
            self.ray.shutdown()


def _check_reachable(address: str) -> None:
    """A ``HOST:PORT`` nobody listens on is an error in seconds (Ray itself would retry for a minute)."""
    if address == "auto" or address.startswith("ray://"):
        return
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit():
        raise ValueError(
            f"--address must be HOST:PORT (the head's GCS port, 6379 by default), 'auto' or "
            f"ray://HOST:PORT, got {address!r}"
        )
    try:
        socket.create_connection((host, int(port)), timeout=5).close()
    except OSError as exc:
        raise ValueError(
            f"no Ray cluster answers at {address} ({exc}); start one with 'ray start --head' or check --address"
        ) from exc

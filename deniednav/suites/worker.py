"""One job, run in its own process: a training run (resumed if interrupted) or an evaluation of a trained policy.

The same :func:`execute` runs under both executors, a local process or a Ray task: it writes only the job's own
directory (and its log) in the store, and returns a :class:`~deniednav.suites.jobs.JobResult` instead of
raising, with the traceback of a failure, so that the process running the suite records it and carries on with
the other jobs.

Once its output is whole a job writes ``job.json`` (:mod:`deniednav.suites.identity`) into its directory:
a directory is the job's output only if the id there is the job's (:func:`is_complete`). Anything else is never
reused: a training run there is continued only if it holds this job's config and no other job's id, and is
otherwise started over (deleting only the files a run writes); an evaluation is replaced as a whole.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
import traceback
from collections.abc import Iterator
from pathlib import Path

import yaml

from deniednav.evaluation.spec import EvalSpec
from deniednav.suites.identity import IDENTITY_FILE, stored_id, write_identity
from deniednav.suites.jobs import EVAL_NUM_ENVS, Job, JobResult
from deniednav.suites.store import ResultsStore
from deniednav.training.config import TrainConfig
from deniednav.training.run_dir import RunDir


def execute(job: Job, root: str) -> JobResult:
    """Run ``job`` against the store at ``root``, its output going to ``logs/<id>.log``; never raises an Exception.

    The job holds a shared lock on the store's ``.jobs.lock`` while it runs: a new suite process waits for the jobs
    of a dead one to be gone before it starts its own."""
    start = time.perf_counter()
    store = ResultsStore(root)
    log = store.log(job)
    try:
        with store.job_lock(), _output_to(log):
            gpus = os.environ.get("CUDA_VISIBLE_DEVICES")
            print(
                f"--- {job.kind} {job.name} ({job.id}), pid {os.getpid()}, CUDA_VISIBLE_DEVICES={gpus!r}, "
                f"{time.strftime('%Y-%m-%d %H:%M:%S')}"
            )
            _limit_threads(job.cpus)
            run_job(job, Path(root))
    except (Exception, SystemExit):  # a library's sys.exit is a failure of the job, not of the suite
        error = traceback.format_exc()
        with contextlib.suppress(OSError), open(log, "a") as f:
            f.write(error)
        return JobResult(job.id, "failed", time.perf_counter() - start, error)
    return JobResult(job.id, "done", time.perf_counter() - start)


def run_job(job: Job, root: Path) -> Path:
    """Train or evaluate, in this process, then write the job's identity file; return the job's directory."""
    from deniednav.training.evaluate import evaluate
    from deniednav.training.train import train

    out = root / job.output
    if job.kind == "train":
        config = TrainConfig.from_dict({**job.config, "out": str(out)})
        resume = _resumable(job, config, RunDir(out, config.algo))  # an interrupted run continues
        if not resume and stored_id(out) is not None:
            (out / IDENTITY_FILE).unlink()  # another job's (ours is written once the run is done)
        train(config, resume=resume, force=not resume, progress=False)
    else:
        spec = EvalSpec.from_kwargs(**job.config["spec"])
        evaluate(
            root / job.run_output,
            spec,
            out,
            model=job.config["model"],
            policy_id=job.config["policy_id"],
            num_envs=EVAL_NUM_ENVS,
            device="cuda" if job.gpus else "cpu",
            force=True,
            progress=False,
        )
    write_identity(out, job.id, job.kind, job.name, job.identity, job.config)
    return out


def _resumable(job: Job, config: TrainConfig, run: RunDir) -> bool:
    """Whether ``run`` holds this job's run, unfinished or finished: its config, and no other job's id."""
    if not run.is_run() or stored_id(run.path) not in (None, job.id):
        return False
    try:
        return TrainConfig.load(run.config).same_run(config)
    except (OSError, ValueError):
        return False


def is_complete(job: Job, root: Path) -> bool:
    """Whether the job's directory holds its finished output: its own id in ``job.json``, a run trained to the end
    or a whole evaluation, and its ``config.yaml`` or ``evaluation.yaml`` still describing the job (see
    :func:`describes`)."""
    out = root / job.output
    return stored_id(out) == job.id and holds_output(job, out) and describes(job, out)


def describes(job: Job, out: Path) -> bool:
    """Whether the config file in ``out`` is the job's: a run's ``config.yaml`` is ``job.config`` (``out`` aside),
    an evaluation's ``evaluation.yaml`` holds ``job.config["spec"]``. A map's path is not compared (it may differ
    after the suite moved; its content is in the job's id). A file edited since the job wrote it would make a later
    evaluation or ``--resume`` compute something else than the job's id says, so the job runs again."""
    try:
        if job.kind == "train":
            mine = TrainConfig.from_dict(dict(job.config)).to_dict()
            theirs = TrainConfig.load(out / "config.yaml").to_dict()
            for config in (mine, theirs):
                config.pop("out")
                config["env"].pop("map")
        else:
            meta = yaml.safe_load((out / "evaluation.yaml").read_text())
            mine = EvalSpec.from_kwargs(**job.config["spec"]).to_dict()
            theirs = EvalSpec.from_kwargs(**meta["spec"]).to_dict()
            for spec in (mine, theirs):
                spec.pop("map")
    except (OSError, ValueError, TypeError, KeyError, AttributeError, yaml.YAMLError):
        return False
    return bool(mine == theirs)


def holds_output(job: Job, out: Path) -> bool:
    """Whether ``out`` holds the job's whole output, whoever wrote it: a run trained to the end with its final
    model, an evaluation's records."""
    if job.kind == "evaluate":
        return (out / "episodes.parquet").is_file() and (out / "evaluation.yaml").is_file()
    run = RunDir(out, str(job.config["algo"]))
    if not (run.is_run() and run.state_file.is_file() and run.final_model.is_file()):
        return False
    try:
        return run.read_state().status == "done"
    except (OSError, ValueError):
        return False


@contextlib.contextmanager
def _output_to(log: Path) -> Iterator[None]:
    """Send this process's stdout and stderr (Python's and the C libraries') to ``log``."""
    log.parent.mkdir(parents=True, exist_ok=True)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(log, "a") as f:
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def _limit_threads(cpus: int) -> None:
    """PyTorch uses the job's declared cores, no more: jobs side by side do not oversubscribe the machine, and a
    job's numbers do not depend on which executor ran it."""
    import torch

    torch.set_num_threads(cpus)

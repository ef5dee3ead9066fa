"""Directories without ``job.json``, taken over by the job they hold: the migration of stores written before job
identity files, and the recovery of a job killed between its output and its identity file.

A directory's job is derived from its own files, never from its name: a run directory's ``config.yaml``, a
results directory's ``evaluation.yaml`` (the training config, spec, model and policy id it was evaluated with).
Their identity (:mod:`deniednav.suites.identity`) gives the job id they hold; when that is the id of a job of
the suite, the directory is moved to that job's output (if nothing is there yet) and, when it holds the finished
output, given its ``job.json``; a ``results/<policy>-<id8>/`` folder left empty is removed. So exactly the jobs
whose identity is unchanged are reused, and every other directory stays where it is, untouched. Directories of runs
or evaluations on a map *file* are not taken over: their files name the map's path, not its content at the time, so
they run again.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from deniednav.evaluation.spec import EvalSpec
from deniednav.suites.identity import (
    IDENTITY_FILE,
    eval_identity,
    is_map_file,
    job_id,
    train_identity,
    write_identity,
)
from deniednav.suites.jobs import Job
from deniednav.suites.worker import holds_output
from deniednav.training.config import TrainConfig


def adopt(root: Path, jobs: list[Job]) -> list[Job]:
    """Give the suite's ``jobs`` the directories of ``root`` (a store) that hold them without ``job.json``;
    return the jobs whose finished output was found so."""
    wanted = {j.id: j for j in jobs}
    found = []
    for pattern, derive in (("runs/*/config.yaml", _train_id), ("results/*/*/evaluation.yaml", _eval_id)):
        for file in sorted(root.glob(pattern)):
            folder = file.parent
            if any(p.startswith(".") for p in folder.relative_to(root).parts) or (folder / IDENTITY_FILE).exists():
                continue
            job = wanted.get(derive(file) or "")
            target = root / job.output if job is not None else folder
            if job is None or (target != folder and target.exists()):
                continue
            if target != folder:
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(folder, target)
                _remove_if_empty(folder.parent, root)
            if holds_output(job, target):
                write_identity(target, job.id, job.kind, job.name, job.identity, job.config)
                found.append(job)
    return found


def _train_id(config_file: Path) -> str | None:
    """The id of the training job a run directory holds; None if it cannot be told."""
    try:
        config = TrainConfig.load(config_file).to_dict()
    except (OSError, ValueError, TypeError):
        return None
    if is_map_file(config["env"]["map"]):
        return None
    return job_id("train", train_identity(config))


def _eval_id(meta_file: Path) -> str | None:
    """The id of the evaluation job a results directory holds; None if it cannot be told."""
    try:
        meta: Any = yaml.safe_load(meta_file.read_text())
        train = TrainConfig.from_dict(dict(meta["train_config"])).to_dict()
        spec = EvalSpec.from_kwargs(**meta["spec"]).to_dict()
        model, policy_id = Path(str(meta["model"])).stem, meta["policy_id"]
    except (OSError, ValueError, TypeError, KeyError, AttributeError, yaml.YAMLError):
        return None
    if (
        model != "final_model"
        or not isinstance(policy_id, str)
        or is_map_file(train["env"]["map"])
        or is_map_file(spec["map"])
    ):
        return None
    train_id = job_id("train", train_identity(train))
    return job_id("evaluate", eval_identity(train_id, policy_id, spec, "final"))


def _remove_if_empty(parent: Path, root: Path) -> None:
    """Remove an old ``results/<policy>-<id8>/`` that the migration emptied (``runs/`` and ``results/`` stay)."""
    if parent not in (root / "runs", root / "results") and parent.is_dir() and not any(parent.iterdir()):
        parent.rmdir()

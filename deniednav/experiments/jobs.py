"""A suite at a budget, expanded into jobs: training runs and the evaluations of their policies.

Every job's id is the content hash of its resolved config (:func:`job_id`): the full :class:`TrainConfig` for a
training job (its output directory aside), and the training job's id plus the full :class:`EvalSpec` for an
evaluation job. A run that several studies ask for is therefore one job, and a store recognises, run after run,
which jobs it already holds.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from deniednav.envs.config import EnvConfig
from deniednav.evaluation.spec import MODALITY_DENIED
from deniednav.experiments.config import TrainConfig, make_train_config
from deniednav.experiments.suite import Budget, Evaluation, Suite, TrainGrid

KINDS = ("train", "evaluate")
ID_LENGTH = 16
"""Hex digits of a job id (64 bits of the SHA-256)."""
EVAL_NUM_ENVS = 100
"""Environments side by side in an evaluation job (the records do not depend on it)."""


@dataclass(frozen=True)
class Job:
    """One unit of work of a suite, run in its own process."""

    id: str
    """Content hash of ``config`` (see :func:`job_id`)."""
    kind: str
    """``train`` or ``evaluate``."""
    name: str
    """Readable and unique in the suite: the policy id (``ppo-lidar-random-z3-100k``), or ``<policy>/<evaluation>``."""
    studies: tuple[str, ...]
    """The studies that asked for it."""
    config: Mapping[str, Any]
    """A training job: ``TrainConfig.to_dict()`` without ``out``; an evaluation job: ``train`` (the training
    job's id), ``policy_id``, ``spec`` (``EvalSpec.to_dict()``) and ``model``."""
    needs: str | None = None
    """The id of the job that must be done first (an evaluation's training job)."""
    cpus: int = 1
    """CPU cores it asks for (and PyTorch threads it uses)."""
    gpus: int = 0
    """GPUs it asks for: 1 for jobs on a CUDA device."""

    @property
    def output(self) -> str:
        """Where it writes, relative to the store: ``runs/<name>-<id8>`` or ``results/<policy>-<id8>/<evaluation>``."""
        if self.kind == "train":
            return f"runs/{self.name}-{self.id[:8]}"
        policy, evaluation = self.name.split("/")
        return f"results/{policy}-{self.config['train'][:8]}/{evaluation}"


def job_id(kind: str, content: Mapping[str, Any]) -> str:
    """The content hash of a job: SHA-256 of its kind and config as canonical JSON (sorted keys, no spaces)."""
    text = json.dumps({"kind": kind, "config": content}, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:ID_LENGTH]


def expand(suite: Suite, budget_name: str) -> list[Job]:
    """Every job of ``suite`` at the budget ``budget_name``: training jobs first (in study order), then evaluations.

    A job several studies ask for appears once, with all of them in ``studies``. Different runs that would get the
    same name (grids that differ only in ``env`` or ``params``) are told apart by their id: ``<name>-<id6>``. Any
    bad value (an unknown algorithm, a zone larger than the map, a preset without the algorithm) is a
    ``ValueError`` naming the study.
    """
    budget = suite.budget(budget_name)
    trains: dict[str, Job] = {}
    wanted: list[tuple[str, str, Evaluation]] = []  # (training job id, study, evaluation)
    for study in suite.studies:
        for index, grid in enumerate(study.train):
            for config, name in _grid_configs(grid, budget, f"study {study.name!r}, train[{index}]"):
                train = _merge(trains, _train_job(config, name, study.name))
                wanted += [(train.id, study.name, e) for e in suite.evaluations_of(study)
                           if config.env.modality in e.modalities]  # fmt: skip
    _check_tasks(trains, wanted)
    named = _distinct_names(list(trains.values()))
    evaluations: dict[str, Job] = {}
    for train_id, asking, evaluation in wanted:
        _merge(evaluations, _eval_job(named[train_id], evaluation, budget, asking))
    return [*named.values(), *evaluations.values()]


def _grid_configs(grid: TrainGrid, budget: Budget, where: str) -> Iterator[tuple[TrainConfig, str]]:
    """Each run of the grid, with its name."""
    combos = itertools.product(grid.algos, grid.modalities, grid.goals or (None,), grid.zones,
                               grid.learning_rates or (None,), grid.seeds)  # fmt: skip
    for algo, modality, goal, zone, rate, seed in combos:
        denied = MODALITY_DENIED[modality]
        env = {**grid.env, "lidar_zone": zone if denied in ("lidar", "both") else 0.0,
               "camera_zone": zone if denied in ("camera", "both") else 0.0}  # fmt: skip
        if goal is not None:
            env["goal"] = goal
        image = modality != "lidar" or algo == "dreamerv3"
        params = {**grid.params, "device": budget.image_device if image else "cpu"}
        if rate is not None:
            params["learning_rate"] = rate
        steps = budget.steps(grid.steps_for(zone))
        try:
            config = make_train_config(
                algo, modality, steps=steps, preset=budget.preset, seed=seed, env=env, params=params,
                checkpoint_every=max(1, steps // budget.checkpoints),
                eval_every=steps // budget.evaluations if budget.evaluations else 0,
                eval_episodes=budget.eval_episodes,
            )  # fmt: skip
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where} ({algo}, {modality}, zone {zone:g}): {exc}") from exc
        yield config, train_name(config, rate)


def _check_tasks(trains: dict[str, Job], wanted: list[tuple[str, str, Evaluation]]) -> None:
    """Build every distinct training task and evaluation condition once: a zone larger than the map, a missing or
    broken map file, an unknown effect is an error here, naming the study, before any job starts."""
    from deniednav.envs.vector_env import DeniedNavVectorEnv

    seen: set[str] = set()
    tasks: list[tuple[EnvConfig, Evaluation | None, Job]] = [
        (EnvConfig.from_kwargs(**j.config["env"]), None, j) for j in trains.values()
    ]
    tasks += [(EnvConfig.from_kwargs(**trains[t].config["env"]), e, trains[t]) for t, _, e in wanted]
    for env, evaluation, job in tasks:
        conditions = [env] if evaluation is None else [evaluation.spec.condition(env, z) for z in evaluation.spec.zones]
        for config in conditions:
            key = json.dumps(dataclasses.asdict(config), sort_keys=True)
            if key in seen:
                continue
            seen.add(key)
            try:
                DeniedNavVectorEnv(1, **dataclasses.asdict(config)).close()
            except (TypeError, ValueError, OSError) as exc:
                what = f"evaluation {evaluation.name!r} of " if evaluation else ""
                raise ValueError(f"{what}{job.name} (studies {list(job.studies)}): {exc}") from exc


def _train_job(config: TrainConfig, name: str, study: str) -> Job:
    content = config.to_dict()
    content.pop("out")
    gpus = 1 if config.params.device.startswith("cuda") else 0
    return Job(job_id("train", content), "train", name, (study,), content, gpus=gpus)


def train_name(config: TrainConfig, learning_rate: float | None = None) -> str:
    """``<algo>-<modality>-<goal>-z<zone>[-lr<rate>]-<steps>[-s<seed>]``: the policy id of a suite's run
    (``lr`` only when the grid sets the rate)."""
    env = config.env
    zone = env.lidar_zone if env.modality == "lidar" else env.camera_zone
    parts = [config.algo, env.modality, env.goal, f"z{zone:g}"]
    if learning_rate is not None:
        parts.append(f"lr{learning_rate:g}")
    steps = config.steps
    parts.append(f"{steps // 1000}k" if steps % 1000 == 0 else str(steps))
    if config.seed:
        parts.append(f"s{config.seed}")
    return "-".join(parts)


def _eval_job(train: Job, evaluation: Evaluation, budget: Budget, study: str) -> Job:
    spec = dataclasses.replace(evaluation.spec, episodes=budget.episodes, repeats=budget.repeats)
    content = {"train": train.id, "policy_id": train.name, "spec": spec.to_dict(), "model": "final"}
    return Job(job_id("evaluate", content), "evaluate", f"{train.name}/{evaluation.name}", (study,), content,
               needs=train.id, gpus=train.gpus)  # fmt: skip


def _merge(jobs: dict[str, Job], job: Job) -> Job:
    """Add ``job``, or add its study to the same job already there; return the one kept."""
    have = jobs.get(job.id)
    if have is None:
        jobs[job.id] = job
        return job
    if job.studies[0] not in have.studies:
        have = dataclasses.replace(have, studies=(*have.studies, *job.studies))
        jobs[job.id] = have
    return have


def _distinct_names(jobs: list[Job]) -> dict[str, Job]:
    """The jobs by id, each name that several of them share suffixed with each one's id."""
    names = [j.name for j in jobs]
    return {j.id: dataclasses.replace(j, name=f"{j.name}-{j.id[:6]}") if names.count(j.name) > 1 else j
            for j in jobs}  # fmt: skip


def count_by_study(jobs: list[Job]) -> dict[str, dict[str, int]]:
    """``{study: {"train": n, "evaluate": m}}``: the jobs each study asked for (shared ones counted in each)."""
    counts: dict[str, dict[str, int]] = {}
    for job in jobs:
        for study in job.studies:
            counts.setdefault(study, dict.fromkeys(KINDS, 0))[job.kind] += 1
    return counts

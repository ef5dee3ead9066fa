"""A suite at a budget, expanded into jobs: training runs and the evaluations of their policies.

Every job's id is the content hash of its identity (:mod:`deniednav.suites.identity`): the values of its
resolved config that differ from their defaults, a map file's content hash in place of its path, and
:data:`~deniednav.suites.identity.BEHAVIOUR_VERSION`. For a training job that is its :class:`TrainConfig`
(its output directory aside), for an evaluation job its training job's id, policy id, model and
:class:`EvalSpec`. A run that several studies ask for is therefore one job, a store recognises, run after run,
which jobs it already holds, and a field added with a default that keeps today's behaviour changes no id.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from deniednav.envs.config import EnvConfig
from deniednav.evaluation.spec import MODALITY_DENIED
from deniednav.suites.budgets import Budget
from deniednav.suites.identity import ID_LENGTH, eval_identity, job_id, map_identity, train_identity
from deniednav.suites.spec import Evaluation, Suite, TrainGrid
from deniednav.training.config import TrainConfig, make_train_config

__all__ = ["ID_LENGTH", "Job", "JobResult", "count_by_study", "expand", "job_id", "train_name"]
KINDS = ("train", "evaluate")
EVAL_NUM_ENVS = 100
"""Environments side by side in an evaluation job (the records do not depend on it)."""


@dataclass(frozen=True)
class Job:
    """One unit of work of a suite, run in its own process."""

    id: str
    """Content hash of ``identity`` (see :func:`job_id`)."""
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
    identity: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """What ``id`` hashes (:mod:`deniednav.suites.identity`): ``config`` without its defaults, map files by
    content."""

    @property
    def output(self) -> str:
        """Where it writes, relative to the store: ``runs/<name>-<id8>``, or
        ``results/<policy>-<train id8>/<evaluation>-<id8>`` (two definitions of an evaluation never share one)."""
        if self.kind == "train":
            return f"runs/{self.name}-{self.id[:8]}"
        policy, evaluation = self.name.split("/")
        return f"results/{policy}-{self.config['train'][:8]}/{evaluation}-{self.id[:8]}"

    @property
    def run_output(self) -> str:
        """An evaluation job's training run directory, relative to the store (the ``output`` of its training job)."""
        return f"runs/{self.config['policy_id']}-{self.config['train'][:8]}"


@dataclass(frozen=True)
class JobResult:
    """How a job ended (``done`` or ``failed``): what the worker reports and the index records. Not an episode's
    :class:`~deniednav.envs.task.Outcome`."""

    job_id: str
    """The job."""
    state: str
    """``done`` or ``failed``."""
    wall_s: float
    """Its wall time [s]."""
    error: str = ""
    """The traceback, when it failed."""


def expand(suite: Suite, budget_name: str) -> list[Job]:
    """Every job of ``suite`` at the budget ``budget_name``: training jobs first (in study order), then evaluations.

    A job several studies ask for appears once, with all of them in ``studies``. Any bad value (an unknown
    algorithm, a zone larger than the map, a preset without the algorithm, two evaluations of one policy on the
    same condition) is a ``ValueError`` naming the study.
    """
    budget = suite.budget(budget_name)
    trains: dict[str, Job] = {}
    wanted: list[tuple[str, str, Evaluation]] = []  # (training job id, study, evaluation)
    for study in suite.studies:
        for index, grid in enumerate(study.train):
            for config, name, content in _grid_configs(grid, budget, f"study {study.name!r}, train[{index}]"):
                train = _merge(trains, _train_job(config, name, content, study.name))
                wanted += [
                    (train.id, study.name, e)
                    for e in suite.evaluations_of(study)
                    if config.env.modality in e.modalities
                ]
    _check_tasks(trains, wanted)
    evaluations: dict[str, Job] = {}
    for train_id, asking, evaluation in wanted:
        _merge(evaluations, _eval_job(trains[train_id], evaluation, budget, asking))
    jobs = [*trains.values(), *evaluations.values()]
    _check_names(jobs)
    return jobs


def _grid_configs(grid: TrainGrid, budget: Budget, where: str) -> Iterator[tuple[TrainConfig, str, dict[str, Any]]]:
    """Each run of the grid, with its name and identity."""
    combos = itertools.product(
        grid.algos, grid.modalities, grid.goals or (None,), grid.zones, grid.learning_rates or (None,), grid.seeds
    )
    for algo, modality, goal, zone, rate, seed in combos:
        denied = MODALITY_DENIED[modality]
        env = {
            **grid.env,
            "lidar_zone": zone if denied in ("lidar", "both") else 0.0,
            "camera_zone": zone if denied in ("camera", "both") else 0.0,
        }
        if goal is not None:
            env["goal"] = goal
        on_gpu = algo in budget.gpu_jobs or modality in budget.gpu_jobs
        params = {"device": "cuda" if on_gpu else "cpu", **grid.params}  # a grid may name its device
        if rate is not None:
            params["learning_rate"] = rate
        steps = budget.steps(grid.steps_for(zone), algo, modality)
        run = {
            "checkpoint_every": max(1, steps // budget.checkpoints),
            "eval_episodes": budget.eval_episodes,
            "eval_every": steps // budget.evaluations if budget.evaluations else 0,
            "curriculum_steps": round(grid.curriculum * steps) if zone else 0,
            "curriculum_start": round(grid.curriculum_start * steps) if zone and grid.curriculum else 0,
        }
        try:
            config = make_train_config(
                algo, modality, steps=steps, preset=budget.preset, seed=seed, env=env, params=params, **run
            )
            plain_env = {k: v for k, v in env.items() if k not in grid.env}
            plain_params = {k: v for k, v in params.items() if k not in grid.params}
            plain_params.setdefault("device", "cuda" if on_gpu else "cpu")
            base = make_train_config(
                algo, modality, steps=steps, preset=budget.preset, seed=seed, env=plain_env, params=plain_params, **run
            )
            overrides = _difference(base.to_dict(), config.to_dict())
            if "map" in overrides["env"]:  # by content, as in the id: the name does not depend on where it lies
                overrides["env"]["map"] = map_identity(overrides["env"]["map"])
            content = train_identity(config.to_dict())
        except (TypeError, ValueError, AttributeError, OSError) as exc:
            raise ValueError(f"{where} ({algo}, {modality}, zone {zone:g}): {exc}") from exc
        yield config, train_name(config, rate, overrides), content


def _difference(base: dict[str, Any], config: dict[str, Any]) -> dict[str, Any]:
    """The env and params values of ``config`` that differ from ``base`` (the run without the grid's overrides)."""
    return {part: {k: v for k, v in config[part].items() if base[part].get(k) != v} for part in ("env", "params")}


def _check_tasks(trains: dict[str, Job], wanted: list[tuple[str, str, Evaluation]]) -> None:
    """Build every distinct training task and evaluation condition once: a zone larger than the map, a missing or
    broken map file, an unknown effect is an error here, naming the study, before any job starts. Two evaluations
    that run one policy on the same condition are an error too: the report could not tell them apart."""
    built: set[str] = set()
    for job in trains.values():
        _build(EnvConfig.from_kwargs(**job.config["env"]), built, job.name, job.studies)
    owners: dict[tuple[str, str], str] = {}  # (training job, condition) -> the evaluation that runs it
    for train_id, _, evaluation in dict.fromkeys(wanted):
        job = trains[train_id]
        env = EnvConfig.from_kwargs(**job.config["env"])
        what = f"evaluation {evaluation.name!r} of {job.name}"
        for zone in evaluation.spec.zones:
            try:
                condition = evaluation.spec.condition(env, zone)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{what} (studies {list(job.studies)}): {exc}") from exc
            key = _build(condition, built, what, job.studies)
            denied = evaluation.spec.denied_sensor(env.modality)
            first = owners.setdefault((train_id, f"{key}|{denied}"), evaluation.name)
            if first != evaluation.name:
                raise ValueError(
                    f"evaluations {first!r} and {evaluation.name!r} both run {job.name} on zone "
                    f"{zone:g} of the same condition; drop the zone from one of them"
                )


def _build(config: EnvConfig, built: set[str], what: str, studies: tuple[str, ...]) -> str:
    """Build the task once and reset it, so that its spawn and goal sampling runs (``built`` holds the keys of
    those already built); return its key. A map on which no spawn and goal can be placed fails here."""
    from deniednav.envs.vector_env import DeniedNavVectorEnv

    key = json.dumps(dataclasses.asdict(config), sort_keys=True)
    if key not in built:
        try:
            env = DeniedNavVectorEnv(1, **dataclasses.asdict(config))
            try:
                env.reset(seed=0)
            finally:
                env.close()
        except (TypeError, ValueError, RuntimeError, OSError) as exc:
            raise ValueError(f"{what} (studies {list(studies)}): {exc}") from exc
        built.add(key)
    return key


def _train_job(config: TrainConfig, name: str, content: dict[str, Any], study: str) -> Job:
    resolved = config.to_dict()
    resolved.pop("out")
    gpus = 1 if config.params.device.startswith("cuda") else 0
    return Job(job_id("train", content), "train", name, (study,), resolved, gpus=gpus, identity=content)


def train_name(
    config: TrainConfig, learning_rate: float | None = None, overrides: Mapping[str, Mapping[str, Any]] | None = None
) -> str:
    """``<algo>-<modality>-<goal>-z<zone>[-lr<rate>]-<steps>[-s<seed>][-cur<share>[-at<share>]][-o<hash>]``: the
    policy id of a suite's run (``cur``: trained with a curriculum over that share of its steps, ``at``: starting
    at that share).

    ``lr`` only when the grid sets the rate; ``o`` and six hex digits of ``overrides`` (the values the grid's
    ``env`` and ``params`` change from the preset's) when there are any, so that runs differing only in those have
    different names, each a function of the run's config alone (adding or reordering runs renames nothing)."""
    env = config.env
    zone = env.lidar_zone if env.modality == "lidar" else env.camera_zone
    parts = [config.algo, env.modality, env.goal, f"z{zone:g}"]
    if learning_rate is not None:
        parts.append(f"lr{learning_rate:g}")
    steps = config.steps
    parts.append(f"{steps // 1000}k" if steps % 1000 == 0 else str(steps))
    if config.seed:
        parts.append(f"s{config.seed}")
    if config.curriculum_steps:
        parts.append(f"cur{config.curriculum_steps / config.steps:g}")
        if config.curriculum_start:
            parts.append(f"at{config.curriculum_start / config.steps:g}")
    if overrides and any(overrides.values()):
        parts.append(f"o{job_id('overrides', overrides)[:6]}")
    return "-".join(parts)


def _eval_job(train: Job, evaluation: Evaluation, budget: Budget, study: str) -> Job:
    spec = dataclasses.replace(evaluation.spec, episodes=budget.episodes, repeats=budget.repeats)
    values = spec.to_dict()
    config = {"train": train.id, "policy_id": train.name, "spec": values, "model": "final"}
    content = eval_identity(train.id, train.name, values, "final")
    return Job(
        job_id("evaluate", content),
        "evaluate",
        f"{train.name}/{evaluation.name}",
        (study,),
        config,
        needs=train.id,
        gpus=train.gpus,
        identity=content,
    )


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


def _check_names(jobs: list[Job]) -> None:
    """Names are unique by construction; a clash would merge two policies in the report, so it is an error."""
    seen: dict[str, Job] = {}
    for job in jobs:
        other = seen.setdefault(job.name, job)
        if other is not job:
            raise ValueError(
                f"two different jobs are both named {job.name!r} (studies {list(other.studies)} and "
                f"{list(job.studies)}); give their grids different values"
            )


def count_by_study(jobs: list[Job]) -> dict[str, dict[str, int]]:
    """``{study: {"train": n, "evaluate": m}}``: the jobs each study asked for (shared ones counted in each)."""
    counts: dict[str, dict[str, int]] = {}
    for job in jobs:
        for study in job.studies:
            counts.setdefault(study, dict.fromkeys(KINDS, 0))[job.kind] += 1
    return counts

"""``deniednav run``: an experiment suite (train, evaluate, report) into a resumable store."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from deniednav.cli.errors import describe_os_error
from deniednav.cli.flags import argument_group


def _run_command(ns: argparse.Namespace) -> int:
    from deniednav.suites.runner import run_suite
    from deniednav.suites.spec import load_suite

    suite = load_suite(ns.suite)
    store = ns.store or f"stores/{suite.name}-{ns.budget}"
    ns.output = store
    ns.interrupted = f"the finished jobs are kept in the store {store}; run the same command to continue"
    if ns.dry_run:
        _print_jobs(suite, ns.budget, store)
        return 0
    result = run_suite(
        suite,
        ns.budget,
        store,
        executor=ns.executor,
        workers=ns.workers,
        address=ns.address,
        progress=not ns.no_progress,
    )
    print(f"{result.done} of {result.jobs} jobs done ({result.skipped} were done before); store {store}")
    if result.adopted:
        print(
            f"{result.adopted} finished jobs were taken over from directories an earlier deniednav wrote "
            "(their identity is unchanged; docs/suites.md)"
        )
    for name, error in result.failed:
        print(f"  failed: {name}: {error}", file=sys.stderr)
    if result.failed:
        print(
            f"tracebacks: {store}/jobs.parquet (column error) and {store}/logs/; run the same command to retry",
            file=sys.stderr,
        )
    if not ns.no_report:
        return _write_report(store, failed=bool(result.failed), progress=not ns.no_progress)
    return 1 if result.failed else 0


def _print_jobs(suite: Any, budget: str, store: str) -> None:
    """``--dry-run``: every job the suite would run, once, under the first study that asks for it (a training job,
    then its evaluations), with what the store holds done; then the jobs per study and in all. Runs none."""
    from deniednav.suites.jobs import count_by_study, expand
    from deniednav.suites.runner import done_jobs

    jobs = expand(suite, budget)
    done = done_jobs(jobs, store)
    for line in job_table(suite, jobs, done):
        print(line)
    counts_of = count_by_study(jobs)
    for study, counts in ((s.name, counts_of[s.name]) for s in suite.studies):
        print(f"{study:>20}: {counts['train']:3d} training jobs, {counts['evaluate']:3d} evaluation jobs")
    trains = [j for j in jobs if j.kind == "train"]
    steps = sum(j.config["steps"] for j in trains)
    gpu_jobs = sum(1 for j in jobs if j.gpus)
    held = f", {sum(j.id in done for j in jobs)} of them done in the store" if done is not None else ""
    print(
        f"{suite.name} at {budget}: {len(jobs)} jobs ({len(trains)} training, {len(jobs) - len(trains)} "
        f"evaluation; shared runs counted once){held}, {steps:,} training steps, {gpu_jobs} jobs on a GPU; "
        f"store {store}"
    )


TABLE = ("job", "algorithm", "modality", "trained on", "seed", "steps", "policy", "")
"""The columns of a training job's row in ``--dry-run``; its evaluations follow it, indented."""


def job_table(suite: Any, jobs: list[Any], done: set[str] | None) -> list[str]:
    """The lines of the ``--dry-run`` table: per study, a row per training job it is the first to ask for (its
    id, algorithm, modality, training zone, seed, steps, policy id and whether the store holds it done), each
    followed by its evaluations (id, evaluation, zone sizes, episodes); ``done`` None when there is no store yet."""
    evaluations: dict[str, list[Any]] = {}
    for job in jobs:
        if job.kind == "evaluate":
            evaluations.setdefault(job.needs, []).append(job)
    lines: list[str] = []
    for study in suite.studies:
        rows = [_train_row(j, done) for j in jobs if j.kind == "train" and j.studies[0] == study.name]
        widths = [max(len(r[k]) for r in [TABLE, *rows]) for k in range(len(TABLE))]
        lines.append(f"study {study.name}:" if rows else f"study {study.name}: every job listed above")
        if rows:
            lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(TABLE, widths, strict=True)).rstrip())
        trains = [j for j in jobs if j.kind == "train" and j.studies[0] == study.name]
        for row, train in zip(rows, trains, strict=True):
            lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
            for evaluation in evaluations.get(train.id, []):
                lines.append(f"    {_eval_row(evaluation, done)}")
        also = sorted({j.name for j in jobs if study.name in j.studies[1:] and j.kind == "train"})
        if also:
            lines.append(f"  also this study's: {', '.join(also)} (listed under an earlier study)")
    return lines


def _state(job: Any, done: set[str] | None) -> str:
    return "" if done is None else "done" if job.id in done else "to run"


def _train_row(job: Any, done: set[str] | None) -> tuple[str, ...]:
    env = job.config["env"]
    zones = {"lidar": env["lidar_zone"], "camera": env["camera_zone"]}
    zone = max(zones.values()) if env["modality"] == "fusion" else zones.get(env["modality"], 0.0)
    trained = f"zone {zone:g} m" if zone else "clean"
    if env.get("goal_zone"):
        trained += f", goal zone {env['goal_zone']:g} m"
    if env.get("zones"):
        trained += f", +{len(env['zones'])} zones"
    steps = f"{job.config['steps']:,}"
    seed = str(job.config["seed"])
    return (job.id[:8], job.config["algo"], env["modality"], trained, seed, steps, job.name, _state(job, done))


def _eval_row(job: Any, done: set[str] | None) -> str:
    spec = job.config["spec"]
    zones = " ".join(f"{z:g}" for z in spec["zones"])
    name = job.name.split("/")[1]
    what = f"evaluate {name}: zones {zones} m, {spec['repeats']} x {spec['episodes']} episodes"
    state = _state(job, done)
    return f"{job.id[:8]}  {what}" + (f"  {state}" if state else "")


def _write_report(store: str, failed: bool, progress: bool) -> int:
    """The store's report after the jobs; the exit status of the command."""
    from deniednav.analysis.store_report import write_store_report

    try:
        html, _ = write_store_report(store, progress=progress)
        print(f"report: {html}")
    except FileNotFoundError as exc:
        print(f"no report: {describe_os_error(exc)}", file=sys.stderr)
        if exc.errno is None:  # deniednav's "no finished evaluation yet": nothing to report is no failure
            return 1 if failed else 0
        return 1
    except (OSError, ValueError, TypeError, KeyError) as exc:
        error = describe_os_error(exc) if isinstance(exc, OSError) else str(exc)
        print(f"no report: {error}; the jobs are kept: run `deniednav report {store}` once fixed", file=sys.stderr)
        return 1
    return 1 if failed else 0


def add_run_parser(sub: Any) -> None:
    from deniednav.suites.budgets import BUDGETS
    from deniednav.suites.executors import EXECUTORS
    from deniednav.suites.spec import shipped_suites

    budgets = "; ".join(f"{k}: {v.note}" for k, v in BUDGETS.items())
    p = sub.add_parser(
        "run",
        help="run an experiment suite (train, evaluate, report) into a resumable store",
        description="Expand a suite into training and evaluation jobs, run those the store does not "
        "hold yet, and write the report. Run the same command again to resume.",
    )
    shipped = ", ".join(shipped_suites())
    p.add_argument("suite", help=f"a shipped suite ({shipped}) or a suite file (.toml, .yaml)")
    p.add_argument("--budget", default="smoke", help=f"{budgets}; or one of the suite file's own (default: smoke)")
    out = argument_group(p, "output")
    out.add_argument("--store", help="the results store directory (default: stores/<suite>-<budget>)")
    out.add_argument("--dry-run", action="store_true", help="list the jobs (and which the store holds done) and stop")
    out.add_argument("--no-report", action="store_true", help="do not write the report at the end")
    out.add_argument("--no-progress", action="store_true", help="no progress bar")
    g = argument_group(p, "execution", "where the jobs run")
    g.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="local: worker processes here; ray: tasks on a Ray cluster (default: local)",
    )
    g.add_argument("--address", help="--executor ray: the cluster head's HOST:PORT, or 'auto' on a cluster node")
    g.add_argument("--workers", type=int, help="jobs at once (default: local, one per core; ray, the cluster's CPUs)")
    p.set_defaults(func=_run_command)

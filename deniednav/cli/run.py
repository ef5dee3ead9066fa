"""``deniednav run``: an experiment suite (train, evaluate, report) into a resumable store."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from deniednav.cli.errors import describe_os_error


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
    """``--dry-run``: the jobs per study and in all, without running any."""
    from deniednav.suites.jobs import count_by_study, expand

    jobs = expand(suite, budget)
    counts_of = count_by_study(jobs)
    for study, counts in ((s.name, counts_of[s.name]) for s in suite.studies):
        print(f"{study:>20}: {counts['train']:3d} training jobs, {counts['evaluate']:3d} evaluation jobs")
    trains = [j for j in jobs if j.kind == "train"]
    steps = sum(j.config["steps"] for j in trains)
    gpu_jobs = sum(1 for j in jobs if j.gpus)
    print(
        f"{suite.name} at {budget}: {len(jobs)} jobs ({len(trains)} training, {len(jobs) - len(trains)} "
        f"evaluation; shared runs counted once), {steps:,} training steps, {gpu_jobs} jobs on a GPU; store {store}"
    )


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
    p.add_argument("suite", help=f"a shipped suite {shipped_suites()} or a suite file (.toml, .yaml)")
    p.add_argument("--budget", default="smoke", help=f"{budgets}; or one of the suite file's own (default: smoke)")
    p.add_argument("--store", help="the results store directory (default: stores/<suite>-<budget>)")
    p.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="local: worker processes here; ray: tasks on a Ray cluster (default: local)",
    )
    p.add_argument("--address", help="--executor ray: the cluster head's HOST:PORT, or 'auto' on a cluster node")
    p.add_argument("--workers", type=int, help="jobs at once (default: local, one per core; ray, the cluster's CPUs)")
    p.add_argument("--dry-run", action="store_true", help="print the jobs per study and stop")
    p.add_argument("--no-report", action="store_true", help="do not write the report at the end")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_command)

"""The report of an experiment suite's results store, read from its files: ``store.yaml`` (the suite, its job ids)
and ``jobs.parquet`` (each job's state and directory). It covers the finished evaluations of the suite's current
jobs, and only directories whose ``job.json`` holds that job's id (never an earlier definition's records), opens
with its studies and the state of their jobs, and draws path plots for the policies of the studies that ask for
them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from deniednav.analysis.page import Table
from deniednav.analysis.report import DEFAULT_WINDOW, write_report
from deniednav.analysis.report_files import ReportFiles
from deniednav.analysis.studies import suite_studies
from deniednav.suites.identity import stored_id
from deniednav.suites.store import IDENTITY_FILE, ResultsStore


def is_store(path: Path | str) -> bool:
    """Whether ``path`` is a results store (written by ``deniednav run``)."""
    return (Path(path) / IDENTITY_FILE).is_file()


def write_store_report(
    store: Path | str, out: Path | str | None = None, window: int = DEFAULT_WINDOW, progress: bool = False
) -> tuple[Path, Path]:
    """Write the report of the store (to ``STORE/report.html`` unless ``out``); return ``(html, markdown)``.

    The store's own ``report.*`` (the layout reserves those names) written by a deniednav before report manifests
    is taken as the report's and replaced; once it has a manifest, only files it lists are replaced.

    A store with no finished evaluation is a ``FileNotFoundError``; a broken ``store.yaml`` or index a
    ``ValueError`` (:class:`~deniednav.suites.store.StoreError`) naming it.
    """
    store = Path(store)
    identity, jobs = _read(store)
    done = jobs[(jobs["kind"] == "evaluate") & (jobs["state"] == "done")]
    if "format" in identity:  # a store written before job.json files (not run since) is reported as it is
        done = done[[stored_id(store / p) == i for p, i in zip(done["output"], done["job_id"], strict=True)]]
    if done.empty:
        raise FileNotFoundError(f"{store} holds no finished evaluation yet: nothing to report")
    definition = identity.get("definition") or {}
    studies = definition.get("studies") or []
    asking = {s["name"] for s in studies if s.get("paths")}
    member = jobs["studies"].str.split(",").apply(lambda names: bool(asking & set(names)))
    paths = sorted(jobs.loc[(jobs["kind"] == "train") & member, "name"]) if asking else None
    caption = (
        f"Suite {identity['suite']!r} at budget {identity['budget']!r}: "
        f"{definition.get('description') or 'no description'}. A run that several studies share is trained "
        "and evaluated once."
    )
    if not out:
        ReportFiles(store / "report.html").adopt()
    return write_report(
        store / "results",
        Path(out) if out else store / "report.html",
        window=window,
        progress=progress,
        sources=[store / p for p in done["output"]],
        path_policies=paths,
        jobs=(caption, studies_table(studies, jobs)),
        studies=suite_studies(studies, jobs),
    )


def studies_table(studies: list[dict[str, Any]], jobs: pd.DataFrame) -> Table:
    """Per study: what it shows, its training and evaluation jobs done of all, and those that failed."""
    rows = []
    for study in studies:
        mine = jobs[jobs["studies"].str.split(",").apply(lambda names, s=study["name"]: s in names)]
        counts = [
            f"{int((of['state'] == 'done').sum())} / {len(of)}"
            for of in (mine[mine["kind"] == "train"], mine[mine["kind"] == "evaluate"])
        ]
        failed = ", ".join(sorted(mine.loc[mine["state"] == "failed", "name"])) or "none"
        rows.append((str(study["name"]), str(study.get("title", "")), *counts, failed))
    return Table(("study", "what it shows", "training jobs done", "evaluations done", "failed"), tuple(rows))


def _read(store: Path) -> tuple[dict[str, Any], pd.DataFrame]:
    """``store.yaml`` and the index rows of the suite's current jobs."""
    files = ResultsStore(store)
    identity = files.read_identity()
    jobs = files.read_index()
    return identity, jobs[jobs["job_id"].isin(set(identity["jobs"]))].reset_index(drop=True)

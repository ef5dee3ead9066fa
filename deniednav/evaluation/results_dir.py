"""Writing a results directory as a whole: into a temporary sibling, then swapped into place.

A failed or interrupted evaluation therefore leaves the directory as it was (an earlier evaluation in it
included), and never a mix of old and new files. A killed one leaves its temporaries (``.<out>.tmp<pid>`` and
``.<out>.old<pid>`` beside ``out``, ``.<file>.tmp<pid>`` inside): the next write into ``out`` removes those of
processes that are gone, and puts back an earlier evaluation the kill left as ``.<out>.old<pid>``. See
:mod:`deniednav.evaluation.records` for the layout.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from deniednav.evaluation.metrics import rates_per_repeat, summarize
from deniednav.evaluation.robustness import robustness_table
from deniednav.io import write_atomic, write_text_atomic

RESULT_FILES = (
    "episodes.parquet",
    "steps.parquet",
    "repeats.csv",
    "summary.csv",
    "robustness.csv",
    "evaluation.yaml",
    "training_episodes.csv",
    "job.json",
)
"""The files of a results directory (``job.json``: the identity of the suite's job that wrote it, written beside
the others by :mod:`deniednav.suites.worker`)."""
_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.(?P<kind>tmp|old)(?P<pid>[0-9]+)$")
"""``.<name>.tmp<pid>`` and ``.<name>.old<pid>``: what a write of ``name`` by process ``pid`` leaves if killed."""


def check_out(out: Path, force: bool) -> None:
    """Refuse, before any work, an ``out`` that holds an evaluation (unless ``force``) or anything else. What a
    killed write left is cleaned up first (:func:`clear_stale`), so it neither makes ``out`` look foreign nor
    hides an earlier evaluation."""
    out = Path(out)
    clear_stale(out)
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"--out {out} is a file, not a results directory")
    if not out.is_dir():
        return
    foreign = sorted(p.name for p in out.iterdir() if p.name not in RESULT_FILES and _temporary_of(p.name) is None)
    if foreign:
        raise FileExistsError(
            f"{out} holds other files ({foreign[:5]}); a results directory holds only "
            f"{list(RESULT_FILES)}: pick another --out"
        )
    if (out / "episodes.parquet").exists() and not force:
        raise FileExistsError(f"{out} already holds an evaluation; pass --force to replace it")


def write_results(
    out: Path, episodes: pd.DataFrame, steps: pd.DataFrame, meta: dict[str, Any], training_log: Path | None = None
) -> Path:
    """Write every file of a results directory into a temporary sibling, then put it in place of ``out``."""
    out = Path(out)
    check_out(out, force=True)
    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
    old = out.with_name(f".{out.name}.old{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        per_repeat = rates_per_repeat(episodes)
        write_atomic(episodes, tmp / "episodes.parquet")
        write_atomic(steps, tmp / "steps.parquet")
        write_atomic(per_repeat, tmp / "repeats.csv")
        write_atomic(summarize(per_repeat), tmp / "summary.csv")
        if (episodes["eval_zone"] == 0).any() and (episodes["eval_zone"] > 0).any():  # clean and denied
            robustness = robustness_table(episodes, steps).drop(columns="train_config")
            write_atomic(robustness, tmp / "robustness.csv")
        if training_log is not None and training_log.is_file():
            shutil.copyfile(training_log, tmp / "training_episodes.csv")
        write_text_atomic(yaml.safe_dump(meta, sort_keys=False), tmp / "evaluation.yaml")
        if out.exists():
            os.replace(out, old)
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    shutil.rmtree(old, ignore_errors=True)
    return out


def clear_stale(out: Path) -> None:
    """Clean up after writes into ``out`` whose process is gone: an earlier evaluation moved aside
    (``.<out>.old<pid>``) goes back into place if ``out`` is missing (else it is removed), and every
    ``.<out>.tmp<pid>`` beside ``out`` and ``.<file>.tmp<pid>`` of a result file inside it is removed. Those of
    live processes (another evaluation writing now) are left alone."""
    out = Path(out)
    parent = out.parent
    if not parent.is_dir():
        return
    for path in sorted(parent.iterdir()):
        match = _TEMPORARY.match(path.name)
        if match is None or match["name"] != out.name or _alive(int(match["pid"])):
            continue
        if match["kind"] == "old" and not out.exists() and path.is_dir():
            os.replace(path, out)
        else:
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    if out.is_dir():
        for path in out.iterdir():
            match = _TEMPORARY.match(path.name)
            if match is not None and _temporary_of(path.name) and path.is_file() and not _alive(int(match["pid"])):
                path.unlink()


def _temporary_of(name: str) -> str | None:
    """The result file that ``name`` is a temporary of (``.summary.csv.tmp123`` -> ``summary.csv``), or None."""
    match = _TEMPORARY.match(name)
    return match["name"] if match is not None and match["kind"] == "tmp" and match["name"] in RESULT_FILES else None


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (this one included)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except OverflowError:
        return False
    return True

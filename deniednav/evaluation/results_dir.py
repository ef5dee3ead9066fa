"""Writing a results directory as a whole: into a temporary sibling, then swapped into place.

A failed or interrupted evaluation therefore leaves the directory as it was (an earlier evaluation in it
included), and never a mix of old and new files. See :mod:`deniednav.evaluation.records` for the layout.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from deniednav.evaluation.metrics import rates_per_repeat, summarize
from deniednav.evaluation.records import write_atomic, write_text_atomic
from deniednav.evaluation.robustness import robustness_table

RESULT_FILES = ("episodes.parquet", "steps.parquet", "repeats.csv", "summary.csv", "robustness.csv",
                "evaluation.yaml", "training_episodes.csv", "job.json")  # fmt: skip
"""The files of a results directory (``job.json``: the identity of the suite's job that wrote it, written beside
the others by :mod:`deniednav.experiments.worker`)."""


def check_out(out: Path, force: bool) -> None:
    """Refuse, before any work, an ``out`` that holds an evaluation (unless ``force``) or anything else."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"--out {out} is a file, not a results directory")
    if not out.is_dir():
        return
    foreign = sorted(p.name for p in out.iterdir() if p.name not in RESULT_FILES)
    if foreign:
        raise FileExistsError(f"{out} holds other files ({foreign[:5]}); a results directory holds only "
                              f"{list(RESULT_FILES)}: pick another --out")  # fmt: skip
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

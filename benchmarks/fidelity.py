"""The fidelity ablation of docs/fidelity.md: arms x seeds, each trained and evaluated with the protocol.

Every arm is a training command (algorithm, preset, steps, task profile or single behaviours, training zone); each
seed of it is trained with ``deniednav train`` and evaluated with ``deniednav evaluate --zones 0 3 5 7 --episodes
100 --repeats 5`` (random zones, the reference ``gaussian``), as a new user would. Finished seeds are skipped, so
the script resumes. ``--jobs 2`` runs two at a time, each with one PyTorch thread. The table (success per
evaluation zone, mean ± sd over seeds, and each seed's clean success) goes to stdout and ``--out``/table.md.

Examples::

    python benchmarks/fidelity.py --list
    python benchmarks/fidelity.py --arms ppo-cpu-reference ppo-cpu-strict --seeds 0 1 2 --jobs 2
    python benchmarks/fidelity.py --table            # the table of whatever has finished
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

ZONES = ("0", "3", "5", "7")
STRICT = ("--profile", "strict")
REFERENCE = ("--profile", "reference")
DT_ONLY = ("--profile", "strict", "--dt", "0.4")
GOAL_ONLY = ("--profile", "strict", "--goal-reference", "previous_pose")

PPO_CPU = ("--algo", "ppo", "--preset", "cpu", "--steps", "500000")
PPO_PAPER = ("--algo", "ppo", "--preset", "paper", "--steps", "300000")
TD3_CPU = ("--algo", "td3", "--preset", "cpu", "--steps", "100000")
Z3 = ("--lidar-zone", "3")

ARMS: dict[str, tuple[str, ...]] = {
    # the reference profile, trained clean and on random 3 m zones (the main suite trains the PPO cpu ones)
    "ppo-cpu-reference": (*PPO_CPU, *REFERENCE),
    "ppo-cpu-reference-z3": (*PPO_CPU, *REFERENCE, *Z3),
    "td3-cpu-reference": (*TD3_CPU, *REFERENCE),
    "td3-cpu-reference-z3": (*TD3_CPU, *REFERENCE, *Z3),
    "ppo-paper-reference": (*PPO_PAPER, *REFERENCE),
    "ppo-paper-reference-z3": (*PPO_PAPER, *REFERENCE, *Z3),
    # each behaviour alone, and neither (the strict profile)
    "ppo-cpu-strict": (*PPO_CPU, *STRICT),
    "ppo-cpu-dt-only": (*PPO_CPU, *DT_ONLY),
    "ppo-cpu-goal-only": (*PPO_CPU, *GOAL_ONLY),
    "ppo-paper-strict": (*PPO_PAPER, *STRICT),
    "td3-cpu-strict": (*TD3_CPU, *STRICT),
    "td3-cpu-strict-z3": (*TD3_CPU, *STRICT, *Z3),
    # the PPO paper preset as released (n_steps 256), with the reference profile
    "ppo-paper-n256-reference": (*PPO_PAPER, *REFERENCE, "--hp", "n_steps=256"),
    # the dt calibration: the reference profile at the neighbouring steps (fidelity_lengths.py reads their lengths)
    "ppo-cpu-reference-dt0.3": (*PPO_CPU, *REFERENCE, "--dt", "0.3"),
    "ppo-cpu-reference-dt0.5": (*PPO_CPU, *REFERENCE, "--dt", "0.5"),
}


def run_seed(arm: str, seed: int, out: Path) -> str:
    """Train and evaluate one seed of an arm (skipping what is done); returns a line for the log."""
    run, results = out / "runs" / f"{arm}-s{seed}", out / "results" / f"{arm}-s{seed}"
    log = out / "logs" / f"{arm}-s{seed}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with log.open("a") as f:
        if not (run / "final_model.zip").is_file():
            train = [
                "deniednav",
                "train",
                *ARMS[arm],
                "--modality",
                "lidar",
                "--seed",
                str(seed),
                "--threads",
                "1",
                "--no-progress",
                "--eval-every",
                "50000",
                "--out",
                str(run),
                "--force",
            ]
            subprocess.run(train, stdout=f, stderr=subprocess.STDOUT, check=True)
        trained = time.perf_counter() - start
        if not (results / "summary.csv").is_file():
            evaluate = [
                "deniednav",
                "evaluate",
                str(run),
                "--zones",
                *ZONES,
                "--episodes",
                "100",
                "--repeats",
                "5",
                "--threads",
                "1",
                "--no-progress",
                "--out",
                str(results),
                "--force",
                "--policy-id",
                f"{arm}-s{seed}",
            ]
            subprocess.run(evaluate, stdout=f, stderr=subprocess.STDOUT, check=True)
    return f"{arm} seed {seed}: trained in {trained:.0f} s, done in {time.perf_counter() - start:.0f} s"


def table(out: Path) -> pd.DataFrame:
    """One row per arm: success per evaluation zone (mean ± sd over its finished seeds) and every seed's."""
    rows = []
    for arm in ARMS:
        seeds = sorted(out.glob(f"results/{arm}-s*/summary.csv"))
        if not seeds:
            continue
        frames = [pd.read_csv(s) for s in seeds]
        row: dict[str, object] = {"arm": arm, "seeds": len(frames)}
        for zone in map(float, ZONES):
            values = np.array([f.loc[f["eval_zone"] == zone, "success_mean"].iloc[0] for f in frames]) * 100
            sd = f" ± {values.std(ddof=1):.1f}" if len(values) > 1 else ""
            row[f"{zone:g} m"] = f"{values.mean():.1f}{sd}"
            if zone == 0:
                row["clean, per seed"] = " / ".join(f"{v:.1f}" for v in values)
        for outcome, name in (("collision", "crashes"), ("timeout", "timeouts")):
            at7 = [f.loc[f["eval_zone"] == 7.0, f"{outcome}_mean"].iloc[0] * 100 for f in frames]
            row[f"{name} at 7 m"] = f"{np.mean(at7):.1f}"
        rows.append(row)
    return pd.DataFrame(rows)


def markdown(frame: pd.DataFrame) -> str:
    """The frame as a Markdown table."""
    lines = ["| " + " | ".join(map(str, frame.columns)) + " |", "|" + "---|" * len(frame.columns)]
    lines += ["| " + " | ".join(map(str, row)) + " |" for row in frame.itertuples(index=False)]
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--arms", nargs="*", default=list(ARMS), choices=list(ARMS))
    p.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--out", default="runs/fidelity")
    p.add_argument("--list", action="store_true", help="print the arms and their commands")
    p.add_argument("--table", action="store_true", help="only print the table of what has finished")
    a = p.parse_args()
    out = Path(a.out)
    if a.list:
        for arm, flags in ARMS.items():
            print(f"{arm}: deniednav train {' '.join(flags)}")
        return
    if not a.table:
        work = [(arm, seed) for arm in a.arms for seed in a.seeds]
        with ThreadPoolExecutor(max_workers=a.jobs) as pool:
            for line in pool.map(lambda job: run_seed(*job, out), work):
                print(line, flush=True)
    frame = table(out)
    text = markdown(frame) if not frame.empty else "nothing has finished"
    print(text)
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(text + "\n")
    sys.stdout.flush()


if __name__ == "__main__":
    main()

"""Does the lean learner learn as SB3's did? Old and new runs, 3 seeds each: curves, evaluations, the protocol.

Train the runs first, one at a time, with the tree before the lean learners (OLD, e.g. a ``git worktree`` of
the commit before) and with this one::

    deniednav train --algo td3 --modality lidar --preset cpu --steps 60000 --seed S --threads 1 \\
        --eval-every 12000 --no-progress --out runs/td3-new-seedS            # and --out runs/td3-old-seedS in OLD

Then::

    python benchmarks/lean_learning.py runs td3 [--protocol] [--figure docs/figures/lean_td3.png]

prints, per arm (``old``, ``new``) and seed, the periodic 50-episode evaluations and the training success rate
per fifth of the run; ``--protocol`` also evaluates every final model with the protocol
(``deniednav evaluate RUN --episodes 100 --repeats 5``, clean) and prints its success rate; ``--figure`` draws
the training curves (episode return, rolling mean of 100 episodes), one panel per arm, one line per seed.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numpy as np
import pandas as pd

ARMS = ("old", "new")


def runs(root: Path, algo: str) -> dict[str, dict[int, Path]]:
    """``{arm: {seed: run directory}}`` of the finished runs named ``<algo>-<arm>-seed<S>``."""
    found: dict[str, dict[int, Path]] = {arm: {} for arm in ARMS}
    for arm in ARMS:
        for path in sorted(root.glob(f"{algo}-{arm}-seed*")):
            if path.is_dir() and '"done"' in (path / "state.json").read_text():
                found[arm][int(path.name.rsplit("seed", 1)[1])] = path
    return found


def training_success(path: Path, bins: int = 5) -> list[float]:
    """The training episodes' success rate in each of ``bins`` equal spans of the run's steps."""
    log = pd.read_csv(path / "episodes.csv")
    span = pd.cut(log["step"], bins=bins, labels=False)
    return [float((log["outcome"][span == b] == "SUCCESS").mean()) for b in range(bins)]


def protocol_success(path: Path, out: Path) -> float:
    """Success rate of the final model under the protocol, clean: 100 episodes x 5 repeats."""
    if not (out / "summary.csv").is_file():
        command = [sys.executable, "-m", "deniednav", "evaluate", str(path), "--model", "final", "--episodes", "100"]
        command += ["--repeats", "5", "--zones", "0", "--out", str(out), "--threads", "1", "--force"]
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    summary = pd.read_csv(out / "summary.csv")
    return float(summary["success_mean"].iloc[0])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("root", type=Path, help="folder of the runs <algo>-<old|new>-seed<S>")
    p.add_argument("algo")
    p.add_argument("--protocol", action="store_true", help="evaluate every final model with the protocol")
    p.add_argument("--figure", type=Path, default=None)
    a = p.parse_args()
    found = runs(a.root, a.algo)
    for arm in ARMS:
        print(f"\n{a.algo} {arm}: {len(found[arm])} finished seeds")
        finals = []
        for seed, path in found[arm].items():
            evals = pd.read_csv(path / "evaluations.csv")
            curve = " ".join(f"{int(s) // 1000}k:{v:.0%}" for s, v in zip(evals["step"], evals["success"], strict=True))
            train = " ".join(f"{v:.0%}" for v in training_success(path))
            line = f"  seed {seed}: evaluations {curve} | training success by fifth {train}"
            if a.protocol:
                finals.append(protocol_success(path, a.root / "protocol" / path.name))
                line += f" | protocol {finals[-1]:.1%}"
            print(line)
        if finals:
            print(
                f"  protocol success (final models): {np.mean(finals):.1%} +- {np.std(finals, ddof=1):.1%} over seeds"
            )
    if a.figure:
        from deniednav.analysis.curves import training_curves

        titles = {"old": f"SB3 {a.algo} (old)", "new": f"lean {a.algo} (new)"}
        panels = {
            titles[arm]: {f"seed {s}": pd.read_csv(path / "episodes.csv") for s, path in found[arm].items()}
            for arm in ARMS
        }
        fig = training_curves(panels, title=f"{a.algo} cpu, Lidar, training episodes", columns=2)
        fig.savefig(a.figure, dpi=110)
        print(f"figure: {a.figure}")


if __name__ == "__main__":
    main()

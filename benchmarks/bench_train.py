"""Learning checks of issue 3: train one run with ``deniednav.train`` and evaluate it on 100 fixed episodes.

Examples (the targets of issue 3)::

    python benchmarks/bench_train.py --algo ppo --modality lidar --preset paper --steps 500000   # >= 75 %
    python benchmarks/bench_train.py --algo ppo --modality lidar --preset cpu --steps 3000000 --minutes 10
    python benchmarks/bench_train.py --algo td3 --modality lidar --preset cpu --steps 300000     # >= 70 %
    python benchmarks/bench_train.py --algo ppo --modality camera --preset cpu --steps 150000   # reward > 0.3

``--minutes`` stops training at that wall time (the run stays resumable) and evaluates what it has. The
figures go to stdout and, with ``--json``, to a file.
"""

from __future__ import annotations

import argparse
import json
import os
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "passive")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algo", default="ppo")
    p.add_argument("--modality", default="lidar")
    p.add_argument("--preset", default="cpu")
    p.add_argument("--steps", type=int, default=500_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--goal", default=None, help="random or static (default: the paper's for the modality)")
    p.add_argument("--lr", type=float, default=None)
    p.add_argument("--minutes", type=float, default=None, help="stop training after this wall time")
    p.add_argument("--episodes", type=int, default=100, help="evaluation episodes (deterministic)")
    p.add_argument("--out", default=None, help="run directory (default: runs/bench-<algo>-<modality>-<preset>)")
    p.add_argument("--json", default=None)
    a = p.parse_args()

    import torch

    from deniednav.envs.task import Outcome
    from deniednav.evaluation.rollout import run_episodes
    from deniednav.training.backends.sb3_models import load_model
    from deniednav.training.config import make_train_config
    from deniednav.training.run_dir import RunDir
    from deniednav.training.train import train

    torch.set_num_threads(1)
    env = {"goal": a.goal} if a.goal else {}
    params = {"learning_rate": a.lr} if a.lr else {}
    out = a.out or f"runs/bench-{a.algo}-{a.modality}-{a.preset}"
    config = make_train_config(
        a.algo,
        a.modality,
        steps=a.steps,
        preset=a.preset,
        seed=a.seed,
        env=env,
        params=params,
        out=out,
        eval_every=max(a.steps // 10, 1),
    )
    if a.minutes:
        timer = threading.Timer(a.minutes * 60, _interrupt)
        timer.daemon = True
        timer.start()
    start = time.perf_counter()
    try:
        train(config, force=True)
        finished = True
    except KeyboardInterrupt:
        finished = False
    wall = time.perf_counter() - start
    run = RunDir(out)
    state = run.read_state()
    steps = _episode_log_steps(run) if not finished else state.steps
    figures: dict[str, object] = {
        "algo": a.algo,
        "modality": a.modality,
        "preset": a.preset,
        "goal": config.env.goal,
        "steps": steps,
        "finished": finished,
        "wall_s": round(wall, 1),
        "steps_per_s": round(steps / wall, 1),
    }
    models = {"final": run.final_model, "best": run.best_model}
    if not finished:
        models = {"last_checkpoint": run.path / state.checkpoint / "model.zip", "best": run.best_model}
    for name, path in models.items():
        if not path.is_file():
            continue
        model = load_model(config, path, device="cpu")
        res = run_episodes(model, config.env, a.episodes, seed=123_456, num_envs=16)
        figures[name] = {
            "success": res.rate(Outcome.SUCCESS),
            "collision": res.rate(Outcome.COLLISION),
            "timeout": res.rate(Outcome.TIMEOUT),
            "mean_return": round(float(np.mean(res.returns)), 4),
        }
    figures["train_mean_return_last_10pct"] = _late_training_return(run)
    print(json.dumps(figures, indent=2))
    if a.json:
        Path(a.json).write_text(json.dumps(figures, indent=2))


def _interrupt() -> None:
    import _thread

    _thread.interrupt_main()


def _episode_log_steps(run: Any) -> int:
    import pandas as pd

    log = pd.read_csv(run.episodes)
    return int(log["step"].max()) if len(log) else 0


def _late_training_return(run: Any) -> float | None:
    """Mean return of the training episodes of the last 10 % of steps."""
    import pandas as pd

    path = run.episodes
    if not path.is_file():
        return None
    log = pd.read_csv(path)
    if not len(log):
        return None
    late = log[log["step"] >= 0.9 * log["step"].max()]
    return round(float(late["return"].mean()), 4)


if __name__ == "__main__":
    main()

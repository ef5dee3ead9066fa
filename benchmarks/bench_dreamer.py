"""DreamerV3 (sheeprl) throughput and learning, through ``deniednav.train``.

``speed`` trains a fresh run of a preset and reads sheeprl's own timers from its TensorBoard log: environment
steps per second of interaction time (the player's forward pass and the env step) and gradient steps per
second of training time; it also gives both rates over the whole wall time. ``curve`` prints the training
episodes of a run directory as mean return per bin of environment steps, to check that the return rises.

Examples (the targets of issue 5)::

    python benchmarks/bench_dreamer.py speed --modality camera --preset cpu --steps 3000
    python benchmarks/bench_dreamer.py speed --modality lidar --preset cpu --steps 3000
    deniednav train --algo dreamerv3 --modality camera --goal static --preset cpu --steps 20000 --out runs/d20k \\
        --eval-every 5000 --eval-episodes 20 --checkpoint-every 5000 --threads 2
    python benchmarks/bench_dreamer.py curve runs/d20k --bins 8
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np


def speed(a: argparse.Namespace) -> dict[str, Any]:
    import torch
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from deniednav.training.config import make_train_config
    from deniednav.training.train import train

    torch.set_num_threads(a.threads)
    out = Path(a.out or f"runs/bench-dreamerv3-{a.modality}-{a.preset}")
    shutil.rmtree(out, ignore_errors=True)
    env = {"goal": a.goal} if a.goal else {}
    params = {"sheeprl": (f"metric.log_every={a.steps}",), "device": a.device}
    config = make_train_config(
        "dreamerv3",
        a.modality,
        steps=a.steps,
        preset=a.preset,
        env=env,
        params=params,
        out=str(out),
        eval_every=0,
        checkpoint_every=10 * a.steps,
    )
    start = time.perf_counter()
    train(config, progress=False)
    wall = time.perf_counter() - start
    scalars: dict[str, float] = {}
    for folder in sorted((out / "tb" / "dreamer_v3").iterdir()):
        events = EventAccumulator(str(folder))
        events.Reload()
        for tag in events.Tags()["scalars"]:
            scalars[tag] = events.Scalars(tag)[-1].value
    p = config.params
    trained_steps = max(a.steps - p.learning_starts, 0)  # type: ignore[attr-defined]
    gradient_steps = scalars.get("Params/replay_ratio", 0.0) * a.steps
    return {
        "modality": a.modality,
        "preset": a.preset,
        "steps": a.steps,
        "threads": a.threads,
        "device": a.device,
        "size": p.size,
        "replay_ratio": p.replay_ratio,
        "batch": [p.batch_size, p.sequence_length],  # type: ignore[attr-defined]
        "env_steps_per_s_interaction": round(scalars.get("Time/sps_env_interaction", float("nan")), 1),
        "gradient_steps_per_s_training": round(scalars.get("Time/sps_train", float("nan")), 3),
        "wall_s": round(wall, 1),
        "env_steps_per_s_wall": round(a.steps / wall, 1),
        "gradient_steps": round(gradient_steps),
        "gradient_steps_per_s_wall": round(gradient_steps / wall, 3),
        "steps_after_learning_starts_per_s_wall": round(trained_steps / wall, 1),
    }


def curve(a: argparse.Namespace) -> dict[str, Any]:
    with (Path(a.run_dir) / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{a.run_dir} has no training episodes yet")
    steps = np.array([int(r["step"]) for r in rows])
    returns = np.array([float(r["return"]) for r in rows])
    outcomes = np.array([r["outcome"] for r in rows])
    edges = np.linspace(0, steps.max(), a.bins + 1)
    bins = []
    for lo, hi in itertools.pairwise(edges):
        inside = (steps > lo) & (steps <= hi)
        if inside.any():
            bins.append(
                {
                    "steps": f"{int(lo)}-{int(hi)}",
                    "episodes": int(inside.sum()),
                    "mean_return": round(float(returns[inside].mean()), 3),
                    "success": round(float((outcomes[inside] == "SUCCESS").mean()), 3),
                    "collision": round(float((outcomes[inside] == "COLLISION").mean()), 3),
                }
            )
    return {"run_dir": a.run_dir, "episodes": len(rows), "bins": bins}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("speed", help="train a fresh run and report env-steps/s and gradient-steps/s")
    s.add_argument("--modality", default="camera")
    s.add_argument("--preset", default="cpu")
    s.add_argument("--steps", type=int, default=3000)
    s.add_argument("--goal", default="static")
    s.add_argument("--threads", type=int, default=2)
    s.add_argument("--device", default="auto")
    s.add_argument("--out", default=None)
    c = sub.add_parser("curve", help="mean training return per bin of environment steps of a run")
    c.add_argument("run_dir")
    c.add_argument("--bins", type=int, default=8)
    for q in (s, c):
        q.add_argument("--json", default=None, help="also write the figures to this file")
    a = p.parse_args()
    result = speed(a) if a.command == "speed" else curve(a)
    print(json.dumps(result, indent=2))
    if a.json:
        Path(a.json).write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()

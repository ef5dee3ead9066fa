"""Calibrating the control step: successful-episode lengths at several ``dt`` (docs/fidelity.md).

The reference's camera static-goal runs (random spawns, goal at the centre) succeed in about 4 to 36 steps, mostly
9 to 20. This prints, for each ``dt``, the quantiles of the successful lengths of the same task: random spawns,
static goal at (0, 0), on the main map. The task is run on the Lidar modality, whose episodes are the camera's
(same spawns, same goal), by two drivers:

* ``greedy``: a scripted driver that turns towards the goal and drives (it ignores obstacles, so it shows how
  short an episode can be; it crashes where a wall is in the way);
* any trained run directories given with ``--runs`` (their final models, deterministic), evaluated at the
  ``dt`` they were trained with.

Examples::

    python benchmarks/fidelity_lengths.py --dts 0.2 0.3 0.4 0.5
    python benchmarks/fidelity_lengths.py --runs runs/dt0.2 runs/dt0.3 runs/dt0.4 --json lengths.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

REFERENCE = "camera static goal in the reference: successes of about 4 to 36 steps, mostly 9 to 20"


class Greedy:
    """Turn towards the goal at up to 1 rad/s, driving at full speed once it lies within 60 degrees ahead."""

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        angle = np.asarray(observation)[:, 1] * 2.0 * math.pi - math.pi
        w = np.clip(2.0 * angle, -1.0, 1.0)
        v = np.clip(np.cos(angle) * 2.0 - 1.0, 0.0, 1.0)
        return np.stack([v, w], axis=1).astype(np.float32), state


def successful_lengths(policy: Any, dt: float, episodes: int, goal: str) -> tuple[np.ndarray, float]:
    """The lengths of ``policy``'s successful episodes on the task at ``dt``, and its success rate."""
    from deniednav.envs.config import EnvConfig
    from deniednav.envs.task import Outcome
    from deniednav.evaluation.rollout import run_episodes

    config = EnvConfig.from_kwargs(modality="lidar", goal=goal, dt=dt)
    res = run_episodes(policy, config, episodes, seed=2024, num_envs=100)
    return res.lengths[res.outcome == Outcome.SUCCESS], res.rate(Outcome.SUCCESS)


def describe(ok: np.ndarray, success: float) -> dict[str, Any]:
    """Quantiles of successful lengths and their share in the reference's 9 to 20 step band."""
    q = np.percentile(ok, [5, 25, 50, 75, 95]).round(1).tolist() if len(ok) else []
    share = round(float(np.mean((ok >= 9) & (ok <= 20))), 3) if len(ok) else None
    return {"success": round(success, 3), "successes": int(len(ok)), "p5_p25_median_p75_p95": q, "share_9_to_20": share}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dts", type=float, nargs="*", default=[0.2, 0.3, 0.4, 0.5])
    p.add_argument("--runs", nargs="*", default=[], help="trained run directories (final models)")
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--json", default=None)
    a = p.parse_args()

    import torch

    from deniednav.training.backends.sb3_models import load_model
    from deniednav.training.config import TrainConfig
    from deniednav.training.run_dir import RunDir

    torch.set_num_threads(1)
    rows = [
        {
            "driver": "greedy",
            "dt": dt,
            "goal": "static",
            **describe(*successful_lengths(Greedy(), dt, a.episodes, "static")),
        }
        for dt in a.dts
    ]
    pooled: dict[float, list[tuple[np.ndarray, float]]] = {}
    for run in a.runs:
        config = TrainConfig.load(Path(run) / "config.yaml")
        model = load_model(config, RunDir(run).final_model, device="cpu")
        ok, success = successful_lengths(model, config.env.dt, a.episodes, "static")
        pooled.setdefault(config.env.dt, []).append((ok, success))
        rows.append({"driver": str(run), "dt": config.env.dt, "goal": "static", **describe(ok, success)})
    for dt, results in sorted(pooled.items()):  # every run of one dt together: the seeds' pooled lengths
        ok = np.concatenate([r[0] for r in results])
        rows.append(
            {
                "driver": f"{len(results)} runs pooled",
                "dt": dt,
                "goal": "static",
                **describe(ok, float(np.mean([r[1] for r in results]))),
            }
        )
    print(REFERENCE)
    for row in rows:
        print(json.dumps(row))
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()

"""Success under the reference's own evaluation: episodes back to back, goals 4 m from the previous final pose.

The protocol resets every episode from its seed, so its goals keep 4 m from the spawn under either goal rule
(docs/fidelity.md). The reference evaluated by running episodes one after another in one environment, so its goals
kept 4 m from where the previous episode ended and about 40 % of them lay within 4 m of the new spawn. This drives
trained runs both ways on each zone size (random zones, the reference ``gaussian``) and prints the success rates::

    python benchmarks/fidelity_eval_rule.py runs/fidelity/runs/ppo-cpu-reference-s0 --episodes 500
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "passive")


def back_to_back(model: object, env_kwargs: dict[str, object], episodes: int, seed: int) -> float:
    """Success rate of ``episodes`` episodes run back to back in 100 environments side by side: each environment
    runs the same number (so short episodes are not over-sampled), after one warm-up episode that is dropped (an
    environment's first episode after seeding measures its goal from the spawn)."""
    from deniednav.envs.layout import to_sb3_obs
    from deniednav.envs.task import Outcome
    from deniednav.envs.vector_env import DeniedNavVectorEnv

    n = 100
    quota = -(-episodes // n)
    env = DeniedNavVectorEnv(n, autoreset_mode="SameStep", **{**env_kwargs, "goal_reference": "previous_pose"})
    obs, _ = env.reset(seed=seed)
    ended = np.zeros(n, dtype=np.int64)
    successes = np.zeros(n, dtype=np.int64)
    while (ended < quota + 1).any():
        actions, _ = model.predict(to_sb3_obs(obs), deterministic=True)  # type: ignore[attr-defined]
        obs, _, terminated, truncated, info = env.step(actions)
        done = terminated | truncated
        counted = done & (ended >= 1) & (ended < quota + 1)
        if counted.any():
            successes[counted] += info["final_info"]["outcome"][counted] == Outcome.SUCCESS
        ended += done
    return float(successes.sum() / (n * quota))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+")
    p.add_argument("--zones", type=float, nargs="*", default=[0.0, 3.0, 5.0, 7.0])
    p.add_argument("--episodes", type=int, default=500)
    a = p.parse_args()

    import torch

    from deniednav.envs.task import Outcome
    from deniednav.evaluation.rollout import run_episodes
    from deniednav.training.backends.sb3_models import load_model
    from deniednav.training.config import TrainConfig
    from deniednav.training.run_dir import RunDir

    torch.set_num_threads(1)
    print("run | zone [m] | protocol (goals 4 m from the spawn) | back to back (goals 4 m from the previous pose)")
    for run in a.runs:
        config = TrainConfig.load(Path(run) / "config.yaml")
        model = load_model(config, RunDir(run).final_model, device="cpu")
        for zone in a.zones:
            env = {**config.env.kwargs(), "lidar_zone": zone}
            protocol = run_episodes(model, config.env.__class__(**env), a.episodes, seed=7, num_envs=100)
            chained = back_to_back(model, env, a.episodes, seed=7)
            print(f"{Path(run).name} | {zone:g} | {100 * protocol.rate(Outcome.SUCCESS):.1f} % | {100 * chained:.1f} %")


if __name__ == "__main__":
    main()

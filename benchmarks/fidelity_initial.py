"""What PPO's initial policy finds under each goal rule and step (docs/fidelity.md).

SB3's PPO starts with a Gaussian of standard deviation 1 around a mean near 0, clipped to the action box. This
drives that policy for ``--episodes`` episodes of autoresets per (profile, dt) and prints the share that succeed,
the share that crash, and the share of new goals lying within 4 m of the new spawn::

    python benchmarks/fidelity_initial.py --episodes 10000
"""

from __future__ import annotations

import argparse
import os

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "passive")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=10_000)
    p.add_argument("--dts", type=float, nargs="*", default=[0.2, 0.4])
    a = p.parse_args()

    from deniednav import DeniedNavVectorEnv, Outcome

    for profile in ("strict", "reference"):
        for dt in a.dts:
            n = 500
            env = DeniedNavVectorEnv(n, profile=profile, dt=dt, autoreset_mode="SameStep")
            env.reset(seed=0)
            rng = np.random.default_rng(0)
            outcomes: list[int] = []
            near: list[bool] = []
            while len(outcomes) < a.episodes:
                actions = np.clip(rng.normal(0.0, 1.0, (n, 2)), [0.0, -1.0], [1.0, 1.0])
                _, _, terminated, truncated, info = env.step(actions)
                done = terminated | truncated
                if done.any():
                    outcomes += list(info["final_info"]["outcome"][done])
                    near += list(np.hypot(*(env.state.goals[done] - env.state.poses[done, :2]).T) < 4.0)
            o = np.array(outcomes)
            print(
                f"{profile:9s} dt {dt:.1f}: success {100 * np.mean(o == Outcome.SUCCESS):.2f} %, crash "
                f"{100 * np.mean(o == Outcome.COLLISION):.1f} %, new goals within 4 m of the new spawn "
                f"{100 * np.mean(near):.1f} % ({len(o)} episodes)"
            )


if __name__ == "__main__":
    main()

"""The Lidar env's rate at n=64 clean and with a random 5 m `gaussian` zone, and their ratio, in one process.

The cell of ``benchmarks/bench_env.py --quick`` that issue 18 targets (the zone rate at least a quarter of the
clean rate), alone: run it in two trees alternately to compare kernels, e.g.
``for t in /work/main . /work/main .; do PYTHONPATH=$t python benchmarks/bench_lidar_zone.py; done``.

Run: ``python benchmarks/bench_lidar_zone.py [--num-envs 64] [--seconds 0.5] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numpy as np

from deniednav import DeniedNavVectorEnv


def rate(kwargs: dict, num_envs: int, seconds: float, repeats: int) -> float:
    """Median env-steps/s of the batched env with random actions (as bench_env.vector_rate)."""
    env = DeniedNavVectorEnv(num_envs=num_envs, **kwargs)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform([0, -1], [1, 1], (64, num_envs, 2))
    for k in range(20):
        env.step(actions[k % 64])
    rates = []
    for _ in range(repeats):
        steps, t0 = 0, time.perf_counter()
        while (elapsed := time.perf_counter() - t0) < seconds:
            for k in range(10):
                env.step(actions[(steps + k) % 64])
            steps += 10
        rates.append(steps * num_envs / elapsed)
    env.close()
    return statistics.median(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--seconds", type=float, default=0.5, help="rough length of one timed repeat [s]")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per cell; the median is reported")
    args = parser.parse_args()
    clean = rate({"modality": "lidar"}, args.num_envs, args.seconds, args.repeats)
    zone = rate({"modality": "lidar", "lidar_zone": 5.0}, args.num_envs, args.seconds, args.repeats)
    print(f"lidar n={args.num_envs}: clean {clean:,.0f}  5 m gaussian zone {zone:,.0f}  ratio {zone / clean:.3f}")


if __name__ == "__main__":
    main()

"""Speed benchmark of the environments: env-steps per second on one core.

    python benchmarks/bench_env.py            # the full table (a few minutes)
    python benchmarks/bench_env.py --quick    # fewer sizes and repeats

For Lidar-only, camera 64x64 and camera 160x160, at num_envs 1, 16, 64 and 256, without and with denial
zones (5 m zones, random placement, the reference effects), it steps the batched env with random actions
(autoreset on) and prints the median env-steps/s over several repeats, then the single-env
``gymnasium.make`` step rate and the time a fresh process needs from ``import`` to its first step (numba's
on-disk cache makes that short after the first run). Timings on a shared machine are noisy: compare ratios
within one run, and quote medians.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import gymnasium as gym
import numpy as np

import deniednav  # noqa: F401  (registers the ids)
from deniednav import DeniedNavVectorEnv

SENSORS = {
    "lidar": ({"modality": "lidar"}, {"lidar_zone": 5.0}),
    "camera64": ({"modality": "camera", "image_size": 64}, {"camera_zone": 5.0}),
    "camera160": ({"modality": "camera", "image_size": 160}, {"camera_zone": 5.0}),
}


def vector_rate(num_envs: int, kwargs: dict, seconds: float, repeats: int) -> float:
    env = DeniedNavVectorEnv(num_envs=num_envs, **kwargs)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform([0, -1], [1, 1], (64, num_envs, 2))
    for k in range(20):  # warm-up (compilation is cached, this is for caches and allocators)
        env.step(actions[k % 64])
    rates = []
    for _ in range(repeats):
        steps, t0 = 0, time.perf_counter()
        while (elapsed := time.perf_counter() - t0) < seconds:
            for k in range(10):
                env.step(actions[(steps + k) % 64])
            steps += 10
        rates.append(steps * num_envs / elapsed)
    return statistics.median(rates)


def single_rate(seconds: float, repeats: int) -> float:
    env = gym.make("deniednav/Lidar-v0")
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform([0, -1], [1, 1], (64, 2)).astype(np.float32)
    rates = []
    for _ in range(repeats):
        steps, t0 = 0, time.perf_counter()
        while (elapsed := time.perf_counter() - t0) < seconds:
            for k in range(10):
                _, _, terminated, truncated, _ = env.step(actions[(steps + k) % 64])
                if terminated or truncated:
                    env.reset()
            steps += 10
        rates.append(steps / elapsed)
    return statistics.median(rates)


STARTUP = """
import time; t0 = time.perf_counter()
import gymnasium as gym, deniednav
env = gym.make("deniednav/Fusion-v0", image_size=64, lidar_zone=5)
env.reset(seed=0); env.step(env.action_space.sample())
print(time.perf_counter() - t0)
"""


def startup_seconds() -> float:
    """Seconds from a fresh interpreter's ``import`` to its first step (run twice: the first may compile)."""
    subprocess.run([sys.executable, "-c", STARTUP], check=True, capture_output=True)
    out = subprocess.run([sys.executable, "-c", STARTUP], check=True, capture_output=True, text=True)
    return float(out.stdout.strip())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="num_envs 1 and 64 only, fewer repeats")
    parser.add_argument("--seconds", type=float, default=1.0, help="rough length of one timed repeat [s]")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per cell; the median is reported")
    parser.add_argument("--json", type=Path, default=None, help="also write the results to this JSON file")
    args = parser.parse_args()
    sizes = (1, 64) if args.quick else (1, 16, 64, 256)
    repeats = 3 if args.quick else args.repeats
    seconds = args.seconds / 2 if args.quick else args.seconds
    results: dict[str, object] = {}
    header = f"{'sensor':<10} {'zones':<6}" + "".join(f"{f'n={n}':>12}" for n in sizes)
    print(f"env-steps/s (median of {repeats} repeats, one process)")
    print(header)
    for name, (kwargs, zone_kwargs) in SENSORS.items():
        for zoned in (False, True):
            kw = {**kwargs, **(zone_kwargs if zoned else {})}
            row = {n: vector_rate(n, kw, seconds, repeats) for n in sizes}
            results[f"{name}{'+zones' if zoned else ''}"] = row
            print(f"{name:<10} {'yes' if zoned else 'no':<6}" + "".join(f"{row[n]:>12,.0f}" for n in sizes))
    results["single_env_make_step"] = single_rate(seconds, repeats)
    print(f"single env gymnasium.make('deniednav/Lidar-v0').step: {results['single_env_make_step']:,.0f} steps/s")
    results["startup_s"] = startup_seconds()
    print(f"fresh process, import to first step (compiled kernels cached): {results['startup_s']:.2f} s")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()

"""What each denial effect costs, against a clean environment step on its sensor.

    python benchmarks/bench_effects.py              # 64 environments, 64 x 64 images
    python benchmarks/bench_effects.py --num-envs 256 --image-size 160 --json out.json

A clean step is the batched environment's ``step`` without zones (physics, task rules, sensor). An effect's cost
is the time of its function on the same batch with ``--inside`` of the environments inside its zone (1 by
default: the worst case; only the rows inside pay, and a 5 m zone on the 10 m map holds about a quarter).
The target is under 20 % of the clean step (JPEG and blur excepted).
Medians of ``--repeats`` timings of ``--steps`` calls each.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from deniednav.denial import camera_effects, goal_effects, lidar_effects
from deniednav.denial.effect_params import (
    Blur,
    BrightnessContrast,
    CameraGaussian,
    Dropout,
    GoalNoise,
    Jpeg,
    RandomErase,
    Spoof,
)
from deniednav.denial.history import History, delay, freeze
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.sim.rng import seed_streams


def timed(fn: Callable[[], object], steps: int, repeats: int) -> float:
    """Median seconds per call."""
    fn()  # compile, warm the caches
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            fn()
        runs.append((time.perf_counter() - start) / steps)
    return statistics.median(runs)


def clean_step(modality: str, n: int, image_size: int, steps: int, repeats: int) -> tuple[float, DeniedNavVectorEnv]:
    env = DeniedNavVectorEnv(num_envs=n, modality=modality, image_size=image_size)
    env.reset(seed=0)
    actions = np.tile([0.5, 0.1], (n, 1))
    return timed(lambda: env.step(actions), steps, repeats), env


Effects = dict[str, dict[str, Callable[[], object]]]


def effects(env_lidar: DeniedNavVectorEnv, env_camera: DeniedNavVectorEnv, share: float) -> Effects:
    """Each effect on the batch, with the first ``share`` of the environments inside its zone."""
    n = env_lidar.num_envs
    inside = np.arange(n) < round(share * n)
    stream = np.array([seed_streams(i)["sensor"] for i in range(n)], dtype=np.uint64)
    sensors, poses = env_lidar.sensors, env_lidar.poses
    readings = sensors.lidar_readings(poses, np.zeros(n, np.bool_), stream)
    images = env_camera.sensors.images(env_camera.poses, env_camera.goals, np.zeros(n, np.bool_))
    lidar_history = History(n, readings.shape[1:], readings.dtype, keep=3)
    camera_history = History(n, images.shape[1:], images.dtype, keep=3)
    max_range = sensors.lidar.max_range

    rows, fresh = np.arange(n), np.zeros(n, dtype=np.bool_)

    def with_history(history: History, values: np.ndarray, apply: Callable[[], object]) -> Callable[[], object]:
        def run() -> object:
            history.push(rows, values, inside, fresh)
            return apply()

        return run

    distance, angle = np.full(n, 5.0), np.zeros(n)
    return {
        "lidar": {
            "gaussian (reference)": lambda: lidar_effects.gaussian(
                readings, poses, inside, stream, 3.0, sensors.geometry
            ),
            "range_gaussian": lambda: lidar_effects.range_gaussian(readings, inside, stream, 3.0, max_range),
            "dropout": lambda: lidar_effects.dropout(readings, inside, stream, Dropout(0.5), max_range),
            "spoof": lambda: lidar_effects.spoof(readings, inside, Spoof()),
            "freeze": with_history(lidar_history, readings, lambda: freeze(readings, inside, lidar_history, rows)),
            "delay": with_history(lidar_history, readings, lambda: delay(readings, inside, lidar_history, rows, 3)),
        },
        "camera": {
            "blackout (reference)": lambda: camera_effects.blackout(images, inside),
            "gaussian": lambda: camera_effects.gaussian(images, inside, stream, CameraGaussian(), np.ones(n)),
            "random_erase": lambda: camera_effects.random_erase(images, inside, stream, RandomErase()),
            "brightness_contrast": lambda: camera_effects.brightness_contrast(images, inside, BrightnessContrast(0.3)),
            "freeze": with_history(camera_history, images, lambda: freeze(images, inside, camera_history, rows)),
            "delay": with_history(camera_history, images, lambda: delay(images, inside, camera_history, rows, 3)),
            "blur": lambda: camera_effects.blur(images, inside, Blur(2.0)),
            "jpeg": lambda: camera_effects.jpeg(images, inside, Jpeg(10)),
        },
        "goal": {
            "goal_noise": lambda: goal_effects.goal_noise(distance, angle, inside, stream, GoalNoise()),
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--image-size", type=int, default=64)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--inside", type=float, default=1.0,
                        help="share of the environments inside the zone (default: 1, the worst case; a 5 m zone "
                             "holds about a quarter of the robots)")  # fmt: skip
    parser.add_argument("--json", help="write the numbers to this file")
    ns = parser.parse_args()
    n = ns.num_envs
    lidar_s, env_lidar = clean_step("lidar", n, ns.image_size, ns.steps, ns.repeats)
    camera_s, env_camera = clean_step("camera", n, ns.image_size, max(ns.steps // 4, 10), ns.repeats)
    clean = {"lidar": lidar_s, "camera": camera_s, "goal": lidar_s}
    print(f"clean step, {n} envs: Lidar {lidar_s * 1e6:.0f} us, camera {ns.image_size}x{ns.image_size} "
          f"{camera_s * 1e6:.0f} us")  # fmt: skip
    rows = []
    for sensor, table in effects(env_lidar, env_camera, ns.inside).items():
        for name, fn in table.items():
            steps = ns.steps if name not in ("jpeg", "blur") else max(ns.steps // 10, 5)
            cost = timed(fn, steps, ns.repeats)
            share = cost / clean[sensor]
            rows.append({"sensor": sensor, "effect": name, "inside": ns.inside, "us": round(cost * 1e6, 1),
                         "of_clean_step": round(share, 3)})  # fmt: skip
            print(f"{sensor:>6} {name:>22}: {cost * 1e6:9.1f} us  = {100 * share:6.1f} % of a clean {sensor} step")
    if ns.json:
        Path(ns.json).write_text(json.dumps({"num_envs": n, "image_size": ns.image_size, "clean_step_s": clean,
                                             "effects": rows}, indent=2))  # fmt: skip


if __name__ == "__main__":
    main()

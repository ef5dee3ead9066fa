"""What each denial effect costs, against a clean environment step on its sensor.

    python benchmarks/bench_effects.py              # 64 environments, 64 x 64 images
    python benchmarks/bench_effects.py --num-envs 256 --image-size 160 --json out.json

Two measures, both against a clean step (the batched environment's ``step`` without zones: physics, task rules,
sensor):

* **in the environment** (the target's): the step of the same environment with a random 5 m zone of the effect
  on its sensor (about a quarter of the robots inside), timed alternately with the clean one; the cost is the
  extra time over the clean step. Everything the effect brings is in it: zone flags, history, the effect.
* **the function alone**: the effect as the environment applies it, in place on a batch with ``--inside`` of the
  environments inside its zone (1 by default: the worst case; only the rows inside pay).

The target is under 20 % of the clean step (JPEG and blur excepted). Medians of ``--repeats`` timings of
``--steps`` calls each.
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
    EFFECTS,
    Blur,
    BrightnessContrast,
    CameraGaussian,
    Dropout,
    GoalNoise,
    Jpeg,
    RandomErase,
    Spoof,
)
from deniednav.denial.history import History, delay_into, freeze_into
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
    sensors, poses = env_lidar.world.sensors, env_lidar.state.poses
    readings = sensors.lidar_readings(poses, np.zeros(n, np.bool_), stream)
    images = env_camera.world.sensors.images(env_camera.state.poses, env_camera.state.goals, np.zeros(n, np.bool_))
    lidar_freeze = History(n, readings.shape[1:], readings.dtype, keep=0)
    lidar_delay = History(n, readings.shape[1:], readings.dtype, keep=3, clean=False)
    camera_freeze = History(n, images.shape[1:], images.dtype, keep=0)
    camera_delay = History(n, images.shape[1:], images.dtype, keep=3, clean=False)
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
            "freeze": with_history(lidar_freeze, readings, lambda: freeze_into(readings, inside, lidar_freeze, rows)),
            "delay": with_history(lidar_delay, readings, lambda: delay_into(readings, inside, lidar_delay, rows, 3)),
        },
        "camera": {  # in place on the batch, as the environment applies them to the images it has just rendered
            "blackout (reference)": lambda: camera_effects.blackout_into(images, inside),
            "gaussian": lambda: camera_effects.gaussian_into(images, inside, stream, CameraGaussian(), np.ones(n)),
            "random_erase": lambda: camera_effects.random_erase_into(images, inside, stream, RandomErase()),
            "brightness_contrast": lambda: camera_effects.brightness_contrast_into(images, inside,
                                                                                   BrightnessContrast(0.3)),
            "freeze": with_history(camera_freeze, images, lambda: freeze_into(images, inside, camera_freeze, rows)),
            "delay": with_history(camera_delay, images, lambda: delay_into(images, inside, camera_delay, rows, 3)),
            "blur": lambda: camera_effects.blur_into(images, inside, Blur(2.0)),
            "jpeg": lambda: camera_effects.jpeg_into(images, inside, Jpeg(10)),
        },
        "goal": {
            "goal_noise": lambda: goal_effects.goal_noise(distance, angle, inside, stream, GoalNoise()),
        },
    }


ZONE_SIDE = 5.0
"""The zone of the in-environment measure [m]: about a quarter of the 10 m map."""
SLOW = ("jpeg", "blur", "gaussian (reference)")


def in_env(n: int, image_size: int, steps: int, repeats: int) -> list[dict[str, object]]:
    """Each effect's extra step time in the environment, with a random 5 m zone on its sensor, against the same
    environment's clean step, timed alternately (the machine's drift hits both)."""
    rows: list[dict[str, object]] = []
    actions = np.random.default_rng(0).uniform([0.0, -1.0], [1.0, 1.0], (64, n, 2))
    for sensor, names in EFFECTS.items():
        modality = "camera" if sensor == "camera" else "lidar"
        for name in names:
            label = f"{name} (reference)" if (sensor, name) in (("lidar", "gaussian"), ("camera", "blackout")) else name
            k = steps if label not in SLOW else max(steps // 20, 3)
            envs = [DeniedNavVectorEnv(num_envs=n, modality=modality, image_size=image_size, **zone)
                    for zone in ({}, {f"{sensor}_zone": ZONE_SIDE, f"{sensor}_effect": name})]  # fmt: skip
            for env in envs:
                env.reset(seed=0)
            times: list[list[float]] = [[], []]
            for r in range(repeats + 1):  # the first round compiles and warms up
                for which, env in enumerate(envs):
                    start = time.perf_counter()
                    for t in range(k):
                        env.step(actions[t % len(actions)])
                    if r:
                        times[which].append((time.perf_counter() - start) / k)
            clean_s, denied_s = statistics.median(times[0]), statistics.median(times[1])
            cost = denied_s / clean_s - 1
            rows.append({"sensor": sensor, "effect": label, "clean_us": round(clean_s * 1e6, 1),
                         "with_zone_us": round(denied_s * 1e6, 1), "cost": round(cost, 3)})  # fmt: skip
            print(f"{sensor:>6} {label:>22}: {clean_s * 1e6:8.0f} -> {denied_s * 1e6:8.0f} us per step = "
                  f"{100 * cost:+7.1f} %")  # fmt: skip
    return rows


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
    parser.add_argument("--skip-env", action="store_true", help="only the functions alone")
    ns = parser.parse_args()
    n = ns.num_envs
    env_rows = []
    if not ns.skip_env:
        print(f"in the environment: {n} envs, {ns.image_size}x{ns.image_size} images, a random {ZONE_SIDE:g} m zone")
        env_rows = in_env(n, ns.image_size, ns.steps, ns.repeats)
        print("the function alone:")
    lidar_s, env_lidar = clean_step("lidar", n, ns.image_size, ns.steps, ns.repeats)
    camera_s, env_camera = clean_step("camera", n, ns.image_size, max(ns.steps // 4, 10), ns.repeats)
    clean = {"lidar": lidar_s, "camera": camera_s, "goal": lidar_s}
    print(f"clean step, {n} envs: Lidar {lidar_s * 1e6:.0f} us, camera {ns.image_size}x{ns.image_size} "
          f"{camera_s * 1e6:.0f} us")  # fmt: skip
    rows = []
    for sensor, table in effects(env_lidar, env_camera, ns.inside).items():
        for name, fn in table.items():
            steps = ns.steps if name not in SLOW else max(ns.steps // 10, 5)
            cost = timed(fn, steps, ns.repeats)
            share = cost / clean[sensor]
            rows.append({"sensor": sensor, "effect": name, "inside": ns.inside, "us": round(cost * 1e6, 1),
                         "of_clean_step": round(share, 3)})  # fmt: skip
            print(f"{sensor:>6} {name:>22}: {cost * 1e6:9.1f} us  = {100 * share:6.1f} % of a clean {sensor} step")
    if ns.json:
        Path(ns.json).write_text(json.dumps({"num_envs": n, "image_size": ns.image_size, "clean_step_s": clean,
                                             "in_env": env_rows, "effects": rows}, indent=2))  # fmt: skip


if __name__ == "__main__":
    main()

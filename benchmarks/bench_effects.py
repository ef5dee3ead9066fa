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

from deniednav.denial.context import Context
from deniednav.denial.effect_params import (
    Blackout,
    Blur,
    BrightnessContrast,
    CameraGaussian,
    Delay,
    Dropout,
    Freeze,
    GoalNoise,
    Jpeg,
    LidarGaussian,
    RandomErase,
    RangeGaussian,
    Spoof,
)
from deniednav.denial.history import History
from deniednav.denial.registry import apply_effect, names
from deniednav.envs.vector_env import DeniedNavVectorEnv
from deniednav.sensors.kinds import SENSORS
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
    """Each effect on the batch, with the first ``share`` of the environments inside its zone, applied in place
    through the registry as the environment applies it to the readings it has just taken."""
    n = env_lidar.num_envs
    inside = np.arange(n) < round(share * n)
    stream = np.array([seed_streams(i)["sensor"] for i in range(n)], dtype=np.uint64)
    sensors, poses = env_lidar.world.sensors, env_lidar.state.poses
    readings = sensors.lidar_readings(poses, np.zeros(n, np.bool_), stream)
    images = env_camera.world.sensors.images(env_camera.state.poses, env_camera.state.goals, np.zeros(n, np.bool_))
    goal = np.stack([np.full(n, 5.0), np.zeros(n)], axis=1)
    rows, fresh = np.arange(n), np.zeros(n, dtype=np.bool_)
    context = Context(stream, rows, poses=poses, geometry=sensors.geometry, max_range=sensors.lidar.max_range)

    def run(sensor: str, name: str, params: object, values: np.ndarray) -> Callable[[], object]:
        return lambda: apply_effect(sensor, name, params, values, inside, context)

    def with_history(sensor: str, params: Freeze | Delay, values: np.ndarray) -> Callable[[], object]:
        steps = getattr(params, "steps", 0)
        history = History(n, values.shape[1:], values.dtype, keep=steps, clean=not steps)
        remembering = context._replace(history=history)

        def step() -> object:
            history.push(rows, values, inside, fresh)
            return apply_effect(sensor, "delay" if steps else "freeze", params, values, inside, remembering)

        return step

    return {
        "lidar": {
            "gaussian (reference)": run("lidar", "gaussian", LidarGaussian(3.0), readings),
            "range_gaussian": run("lidar", "range_gaussian", RangeGaussian(3.0), readings),
            "dropout": run("lidar", "dropout", Dropout(0.5), readings),
            "spoof": run("lidar", "spoof", Spoof(), readings),
            "freeze": with_history("lidar", Freeze(), readings),
            "delay": with_history("lidar", Delay(3), readings),
        },
        "camera": {
            "blackout (reference)": run("camera", "blackout", Blackout(), images),
            "gaussian": run("camera", "gaussian", CameraGaussian(), images),
            "random_erase": run("camera", "random_erase", RandomErase(), images),
            "brightness_contrast": run("camera", "brightness_contrast", BrightnessContrast(0.3), images),
            "freeze": with_history("camera", Freeze(), images),
            "delay": with_history("camera", Delay(3), images),
            "blur": run("camera", "blur", Blur(2.0), images),
            "jpeg": run("camera", "jpeg", Jpeg(10), images),
        },
        "goal": {
            "goal_noise": run("goal", "goal_noise", GoalNoise(), goal),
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
    for sensor in SENSORS:
        modality = "camera" if sensor == "camera" else "lidar"
        for name in names(sensor):
            label = f"{name} (reference)" if (sensor, name) in (("lidar", "gaussian"), ("camera", "blackout")) else name
            k = steps if label not in SLOW else max(steps // 20, 3)
            zones = ({}, {f"{sensor}_zone": ZONE_SIDE, f"{sensor}_effect": name})
            envs = [DeniedNavVectorEnv(num_envs=n, modality=modality, image_size=image_size, **zone) for zone in zones]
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
            row = {"sensor": sensor, "effect": label, "clean_us": round(clean_s * 1e6, 1)}
            rows.append({**row, "with_zone_us": round(denied_s * 1e6, 1), "cost": round(cost, 3)})
            clean_us, denied_us = clean_s * 1e6, denied_s * 1e6
            print(f"{sensor:>6} {label:>22}: {clean_us:8.0f} -> {denied_us:8.0f} us per step = {100 * cost:+7.1f} %")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--image-size", type=int, default=64)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--inside",
        type=float,
        default=1.0,
        help="share of the environments inside the zone (default: 1, the worst case; a 5 m zone holds about a "
        "quarter of the robots)",
    )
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
    size = f"{ns.image_size}x{ns.image_size}"
    print(f"clean step, {n} envs: Lidar {lidar_s * 1e6:.0f} us, camera {size} {camera_s * 1e6:.0f} us")
    rows = []
    for sensor, table in effects(env_lidar, env_camera, ns.inside).items():
        for name, fn in table.items():
            steps = ns.steps if name not in SLOW else max(ns.steps // 10, 5)
            cost = timed(fn, steps, ns.repeats)
            share = cost / clean[sensor]
            row = {"sensor": sensor, "effect": name, "inside": ns.inside, "us": round(cost * 1e6, 1)}
            rows.append({**row, "of_clean_step": round(share, 3)})
            print(f"{sensor:>6} {name:>22}: {cost * 1e6:9.1f} us  = {100 * share:6.1f} % of a clean {sensor} step")
    if ns.json:
        report = {"num_envs": n, "image_size": ns.image_size, "clean_step_s": clean, "in_env": env_rows}
        Path(ns.json).write_text(json.dumps({**report, "effects": rows}, indent=2))


if __name__ == "__main__":
    main()

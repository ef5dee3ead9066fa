"""Why the camera slows down more than the Lidar on a shared machine: the step, the renderer, and a neighbour.

    python benchmarks/bench_neighbours.py                  # no neighbour, a spinning one, a memory-streaming one
    python benchmarks/bench_neighbours.py --neighbours none memory --rounds 5

For each neighbour (``none``; ``spin``: a process that keeps the other core busy with arithmetic in registers;
``memory``: one that copies a 64 MB array back and forth, as another job streaming images or replay batches
would), the script times, alternating, at ``num_envs`` 64: the Lidar env step, the camera env step at 64x64 and
160x160, and the camera renderer alone on the same poses. It prints each rate and its ratio to the rate without
a neighbour, and the env step's rate as a share of the renderer's (how far the step's cost tracks the
renderer's own). The renderer runs twice: into a new batch of images per call, as the env step does, and into
one preallocated batch, to show what fresh memory (page faults) costs. Run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import time
from collections.abc import Callable

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numpy as np

from deniednav import DeniedNavVectorEnv
from deniednav.sensors.camera import render_camera

N = 64


def neighbour(kind: str, stop: mp.Event) -> None:  # type: ignore[valid-type]
    if kind == "spin":
        x = 1.0
        while not stop.is_set():  # type: ignore[attr-defined]
            for _ in range(100_000):
                x = x * 1.0000001 + 1e-9
    elif kind == "memory":
        a, b = np.ones(16_000_000, dtype=np.float32), np.empty(16_000_000, dtype=np.float32)
        while not stop.is_set():  # type: ignore[attr-defined]
            np.copyto(b, a)
            np.copyto(a, b)


def env_rate(env: DeniedNavVectorEnv, actions: np.ndarray, seconds: float) -> float:
    steps, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        env.step(actions[steps % len(actions)])
        steps += 1
    return steps * env.num_envs / elapsed


def cases(seconds: float) -> dict[str, Callable[[], float]]:
    """Name -> a callable that returns env-steps (or images) per second over ``seconds``."""
    actions = np.random.default_rng(0).uniform([0, -1], [1, 1], (64, N, 2))
    out: dict[str, Callable[[], float]] = {}
    lidar = DeniedNavVectorEnv(num_envs=N, modality="lidar")
    lidar.reset(seed=0)
    out["lidar step"] = lambda: env_rate(lidar, actions, seconds)
    for size in (64, 160):
        env = DeniedNavVectorEnv(num_envs=N, modality="camera", image_size=size)
        env.reset(seed=0)
        out[f"camera {size} step"] = lambda env=env: env_rate(env, actions, seconds)
        out[f"camera {size} renderer, new images"] = renderer_rate(env, seconds, reuse=False)
        out[f"camera {size} renderer, one buffer"] = renderer_rate(env, seconds, reuse=True)
    return out


def renderer_rate(env: DeniedNavVectorEnv, seconds: float, reuse: bool) -> Callable[[], float]:
    """The env's renderer alone on its current poses and goals: a new batch of images per call (as the env
    step), or one preallocated batch written over (``reuse``)."""
    sensors = env.world.sensors
    poses, goals = env.state.poses.copy(), env.state.goals.copy()
    out = render_camera(sensors.geometry, poses, goals, sensors.camera) if reuse else None

    def rate() -> float:
        calls, start = 0, time.perf_counter()
        while (elapsed := time.perf_counter() - start) < seconds:
            render_camera(sensors.geometry, poses, goals, sensors.camera, out)
            calls += 1
        return calls * N / elapsed

    return rate


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--neighbours", nargs="+", default=["none", "spin", "memory"], choices=("none", "spin", "memory"))
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--seconds", type=float, default=0.5)
    a = p.parse_args()
    timed = cases(a.seconds)
    for f in timed.values():
        f()  # warm-up
    rates: dict[tuple[str, str], list[float]] = {}
    for r in range(a.rounds):
        for kind in a.neighbours if r % 2 == 0 else list(reversed(a.neighbours)):
            stop = mp.Event()
            proc = mp.Process(target=neighbour, args=(kind, stop), daemon=True) if kind != "none" else None
            if proc:
                proc.start()
                time.sleep(0.5)
            for name, f in timed.items():
                rates.setdefault((kind, name), []).append(f())
            stop.set()
            if proc:
                proc.join()
    print(f"num_envs {N}, medians of {a.rounds} rounds; in brackets: the ratio to no neighbour")
    print("| case | " + " | ".join(a.neighbours) + " |\n|---|" + "---:|" * len(a.neighbours))
    med = {key: statistics.median(v) for key, v in rates.items()}
    for name in timed:
        base = med.get(("none", name))
        cells = [f"{med[(k, name)]:,.0f}" + (f" ({med[(k, name)] / base:.2f})" if base else "") for k in a.neighbours]
        print(f"| {name} | " + " | ".join(cells) + " |")
    for size in (64, 160):
        step, render = f"camera {size} step", f"camera {size} renderer, one buffer"
        shares = ", ".join(f"{k} {med[(k, step)] / med[(k, render)]:.2f}" for k in a.neighbours)
        print(f"camera {size}: step rate / renderer rate (one buffer) = {shares}")


if __name__ == "__main__":
    main()

"""Camera rendering speed: images per second on one core, td3 map, random free poses and goals.

    python benchmarks/bench_camera.py [--repeats 7] [--seconds 0.3]

For each image size and batch size N, a warm-up pass, then ``repeats`` timings of as many calls as fill
``seconds``; the median (and the best) is reported. The kernel is single-threaded.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # idle BLAS threads would spin on the second core

import argparse
import time

import numpy as np

from deniednav.sensors.camera import CameraConfig, render_camera
from deniednav.sim.geometry import compile_map, free_points
from deniednav.sim.maps import load_map

SIZES = (64, 160)
BATCHES = (1, 16, 64, 256)


def free_samples(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` points of the td3 map where a robot or a goal may be placed."""
    m = load_map("td3")
    points = np.empty((0, 2))
    while len(points) < n:
        xy = rng.uniform(-4.5, 4.5, (4 * n, 2))
        points = np.concatenate([points, xy[free_points(m, xy[:, 0], xy[:, 1])]])
    return points[:n]


def images_per_second(n: int, size: int, repeats: int, seconds: float, pool: int = 1024) -> tuple[float, float]:
    """(median, best) images per second rendering ``n`` images of ``size`` x ``size`` per call.

    Calls cycle through a fixed pool of ``pool`` robot poses and goals, so that every batch size sees the
    same mix of scenes (near walls, open views, goals in and out of view)."""
    rng = np.random.default_rng(0)
    geometry = compile_map(load_map("td3"))
    poses = np.c_[free_samples(rng, pool), rng.uniform(-np.pi, np.pi, pool)]
    goals = free_samples(rng, pool)
    config = CameraConfig(height=size, width=size)
    batches = [(poses[i : i + n], goals[i : i + n]) for i in range(0, pool - n + 1, n)]
    out = render_camera(geometry, *batches[0], config)  # warm-up (and compilation on the first call)
    start = time.perf_counter()
    for batch in batches:
        render_camera(geometry, *batch, config, out=out)
    calls = max(1, int(seconds / (time.perf_counter() - start) * len(batches)))
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        for j in range(calls):
            render_camera(geometry, *batches[j % len(batches)], config, out=out)
        rates.append(calls * n / (time.perf_counter() - start))
    return float(np.median(rates)), float(np.max(rates))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="timings per case")
    parser.add_argument("--seconds", type=float, default=0.3, help="length of one timing [s]")
    args = parser.parse_args()
    print(f"{'size':>9} {'N':>5} {'images/s (median)':>18} {'best':>10}")
    for size in SIZES:
        for n in BATCHES:
            median, best = images_per_second(n, size, args.repeats, args.seconds)
            print(f"{size:>4}x{size:<4} {n:>5} {median:>18,.0f} {best:>10,.0f}")


if __name__ == "__main__":
    main()

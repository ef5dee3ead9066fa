"""Cost of the reference Lidar denial (`gaussian`) per env-step inside a zone.

Times :func:`deniednav.denial.pointcloud.perturb_lidar_gaussian` with every env inside a zone, and its two parts:
the point generation (:func:`velodyne_points`) and the noise + sectoring (the rest), with the sectoring alone
(:func:`sectors_from_points` on already noisy clouds, one per env, so branch predictors cannot learn a repeated
cloud) to split noise draws from sectoring. Poses are random free poses of the chosen map.

Run: ``python benchmarks/bench_pointcloud.py [--map td3] [--num-envs 16]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from deniednav.denial.pointcloud_reference import perturb_lidar_gaussian_reference as perturb_lidar_gaussian
from deniednav.sensors.velodyne import VelodyneConfig, sectors_from_points, velodyne_points
from deniednav.sim.geometry import compile_map, free_points
from deniednav.sim.maps import load_map


def _median_seconds(fn: Callable[[], object], repeats: int) -> float:
    fn()  # compile / warm caches
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def _random_poses(map_name: str, n: int, rng: np.random.Generator) -> np.ndarray:
    m = load_map(map_name)
    poses: list[np.ndarray] = []
    while len(poses) < n:
        xy = rng.uniform(-4.5, 4.5, size=(4 * n, 2))
        xy = xy[free_points(m, xy[:, 0], xy[:, 1])]
        poses.extend(np.column_stack([xy, rng.uniform(-np.pi, np.pi, len(xy))]))
    return np.array(poses[:n])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="td3", help="built-in map name or map file")
    parser.add_argument("--num-envs", type=int, default=16, help="envs per call, all inside a zone")
    parser.add_argument("--repeats", type=int, default=30, help="timed calls; the median is reported")
    args = parser.parse_args()

    config = VelodyneConfig()
    geometry = compile_map(load_map(args.map))
    poses = _random_poses(args.map, args.num_envs, np.random.default_rng(0))
    stream = np.arange(args.num_envs, dtype=np.uint64)  # one sensor stream per env
    sectors = np.full((args.num_envs, config.n_sectors), config.sector_max)
    inside = np.ones(args.num_envs, dtype=bool)

    total = _median_seconds(lambda: perturb_lidar_gaussian(sectors, poses, inside, stream, geometry), args.repeats)
    points = _median_seconds(lambda: velodyne_points(geometry, poses, config), args.repeats)
    clouds = velodyne_points(geometry, poses, config)
    noisy = clouds + np.random.default_rng(1).normal(0.0, 3.0, clouds.shape)
    sectoring = _median_seconds(lambda: sectors_from_points(noisy, config), args.repeats)
    n = args.num_envs
    print(
        f"map={args.map} num_envs={n} rays/scan={config.n_points} obstacles={len(geometry.boxes)} boxes, "
        f"{len(geometry.circles)} circles"
    )
    print(f"perturb_lidar_gaussian   {1e6 * total / n:8.1f} us per env-step inside a zone")
    print(f"  point generation       {1e6 * points / n:8.1f} us")
    print(f"  noise + sectoring      {1e6 * (total - points) / n:8.1f} us  ({3 * config.n_points} normal draws)")
    print(f"    of which sectoring   {1e6 * sectoring / n:8.1f} us")


if __name__ == "__main__":
    main()

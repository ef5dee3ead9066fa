"""Cost of the reference Lidar denial (`gaussian`) per env-step inside a zone: the reference kernel and the fast one.

Times, with every env inside a zone, :func:`deniednav.denial.pointcloud_reference.perturb_lidar_gaussian_reference`
(the kernel that draws the noise of every point) and its parts: the point generation (:func:`velodyne_points`),
the noise + sectoring (the rest), with the sectoring alone (:func:`sectors_from_points` on already noisy clouds,
one per env, so branch predictors cannot learn a repeated cloud) to split noise draws from sectoring; then the
fast kernel :func:`deniednav.denial.pointcloud.perturb_lidar_gaussian` (same distribution), alternating with the
reference in one run. Poses are random free poses of the chosen map.

Run: ``python benchmarks/bench_pointcloud.py [--map td3] [--num-envs 16]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from deniednav.denial.pointcloud import perturb_lidar_gaussian
from deniednav.denial.pointcloud_reference import perturb_lidar_gaussian_reference
from deniednav.sensors.velodyne import VelodyneConfig, sectors_from_points, velodyne_points
from deniednav.sim.geometry import compile_map, free_points
from deniednav.sim.maps import load_map


def _median_seconds(fns: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Median time of each function, the functions called in turn (so drifts of a shared machine hit all)."""
    for fn in fns.values():
        fn()  # compile / warm caches
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(t)) for name, t in times.items()}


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
    clouds = velodyne_points(geometry, poses, config)
    noisy = clouds + np.random.default_rng(1).normal(0.0, 3.0, clouds.shape)

    t = _median_seconds(
        {
            "reference": lambda: perturb_lidar_gaussian_reference(sectors, poses, inside, stream, geometry),
            "fast": lambda: perturb_lidar_gaussian(sectors, poses, inside, stream, geometry),
            "points": lambda: velodyne_points(geometry, poses, config),
            "sectoring": lambda: sectors_from_points(noisy, config),
        },
        args.repeats,
    )
    n = args.num_envs
    print(
        f"map={args.map} num_envs={n} rays/scan={config.n_points} obstacles={len(geometry.boxes)} boxes, "
        f"{len(geometry.circles)} circles"
    )
    print(f"reference kernel         {1e6 * t['reference'] / n:8.1f} us per env-step inside a zone")
    print(f"  point generation       {1e6 * t['points'] / n:8.1f} us")
    noise = t["reference"] - t["points"]
    print(f"  noise + sectoring      {1e6 * noise / n:8.1f} us  ({3 * config.n_points} normal draws)")
    print(f"    of which sectoring   {1e6 * t['sectoring'] / n:8.1f} us")
    print(
        f"fast kernel              {1e6 * t['fast'] / n:8.1f} us per env-step inside a zone "
        f"({t['reference'] / t['fast']:.1f}x faster)"
    )


if __name__ == "__main__":
    main()

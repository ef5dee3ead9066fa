"""The fast `gaussian` Lidar kernel against the reference, in distribution: 10,000 noisy readings per sector.

At several fixed poses of the td3 map, inside a zone, draws ``--draws`` readings from each kernel (independent
sensor streams, seeded apart) and prints, per pose, the smallest two-sample Kolmogorov-Smirnov p-value over the
20 sectors (and its sector), and the mean and quantiles of the minimum over sectors for both kernels with the KS
p-value of that minimum. No sector may differ at p < 0.001. The suite's test (tests/denial/test_pointcloud_stats.py)
runs the same comparison with fewer draws.

Run: ``python benchmarks/ks_pointcloud.py [--draws 10000]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.stats import ks_2samp

from deniednav.denial.pointcloud import perturb_lidar_gaussian
from deniednav.denial.pointcloud_reference import perturb_lidar_gaussian_reference
from deniednav.sim.geometry import compile_map
from deniednav.sim.maps import load_map
from deniednav.sim.rng import seed_streams

POSES = [(0.5, -1.0, 0.3), (-3.0, 3.5, -1.2), (3.5, 0.5, 2.8), (-1.0, -3.5, 1.6), (2.0, 3.5, -2.0)]
QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def draws(kernel, geometry, pose, n: int, first_seed: int) -> np.ndarray:
    """``n`` readings (n, 20) of one pose, one fresh sensor stream each, in chunks."""
    out = []
    for start in range(0, n, 1000):
        rows = min(1000, n - start)
        stream = np.array([seed_streams(first_seed + start + k)["sensor"] for k in range(rows)], dtype=np.uint64)
        poses = np.tile(pose, (rows, 1))
        out.append(kernel(np.full((rows, 20), 10.0), poses, np.ones(rows, bool), stream, geometry))
    return np.concatenate(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=10_000, help="readings per pose and kernel")
    args = parser.parse_args()
    geometry = compile_map(load_map("td3"))
    n = args.draws
    print(f"td3, std 3 m, {n} readings per pose and kernel; min over sectors: mean, quantiles {QUANTILES}")
    worst = 1.0
    for k, pose in enumerate(POSES):
        t0 = time.perf_counter()
        fast = draws(perturb_lidar_gaussian, geometry, pose, n, 10 * k * n)
        t1 = time.perf_counter()
        ref = draws(perturb_lidar_gaussian_reference, geometry, pose, n, (10 * k + 5) * n)
        t2 = time.perf_counter()
        p = np.array([ks_2samp(fast[:, j], ref[:, j]).pvalue for j in range(20)])
        low_fast, low_ref = fast.min(axis=1), ref.min(axis=1)
        worst = min(worst, float(p.min()))
        print(
            f"pose {pose}: min sector p = {p.min():.3g} (sector {int(p.argmin())}); min over sectors p = "
            f"{ks_2samp(low_fast, low_ref).pvalue:.3g}; time fast {t1 - t0:.1f} s, reference {t2 - t1:.1f} s"
        )
        for name, low in (("fast", low_fast), ("reference", low_ref)):
            q = " ".join(f"{v:.3f}" for v in np.quantile(low, QUANTILES))
            print(f"    {name:<10} mean {low.mean():.4f} +- {low.std() / np.sqrt(n):.4f}  quantiles {q}")
    print(f"smallest per-sector p over all poses: {worst:.3g} ({'ok' if worst >= 0.001 else 'FAIL'}: >= 0.001)")


if __name__ == "__main__":
    main()

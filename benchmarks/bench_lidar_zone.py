"""The Lidar env's rate at n=64 clean and with a random 5 m `gaussian` zone, and their ratio, in one process.

The cell of ``benchmarks/bench_env.py --quick`` that issue 18 targets (the zone rate at least a quarter of the
clean rate), alone: run it in two trees alternately to compare kernels, e.g.
``for t in /work/main . /work/main .; do PYTHONPATH=$t python benchmarks/bench_lidar_zone.py; done``.

Run: ``python benchmarks/bench_lidar_zone.py [--num-envs 64] [--seconds 0.5] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

from bench_env import vector_rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--seconds", type=float, default=0.5, help="rough length of one timed repeat [s]")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per cell; the median is reported")
    args = parser.parse_args()
    clean = vector_rate(args.num_envs, {"modality": "lidar"}, args.seconds, args.repeats)
    zone = vector_rate(args.num_envs, {"modality": "lidar", "lidar_zone": 5.0}, args.seconds, args.repeats)
    print(f"lidar n={args.num_envs}: clean {clean:,.0f}  5 m gaussian zone {zone:,.0f}  ratio {zone / clean:.3f}")


if __name__ == "__main__":
    main()

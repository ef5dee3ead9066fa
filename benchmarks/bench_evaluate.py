"""Speed of the evaluation protocol (issue 4's target): a run's model on 4 zone sizes x 5 repeats x 100 episodes.

Example::

    deniednav train --algo ppo --preset cpu --steps 300000 --out runs/ppo-lidar
    python benchmarks/bench_evaluate.py runs/ppo-lidar --rounds 3          # target: under 60 s

Each round evaluates the same model on the same spec from scratch (records included) and checks that the
records are identical to the first round's. Prints the median wall time and episodes/s.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "passive")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--num-envs", type=int, default=100)
    p.add_argument("--threads", type=int, default=1, help="PyTorch CPU threads")
    a = p.parse_args()

    import pandas as pd
    import torch

    from deniednav.evaluation.spec import EvalSpec
    from deniednav.training.evaluate import evaluate

    torch.set_num_threads(a.threads)
    spec = EvalSpec()
    episodes = len(spec.zones) * spec.repeats * spec.episodes
    times, first = [], None
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(a.rounds):
            start = time.perf_counter()
            out = evaluate(a.run_dir, spec, Path(tmp) / f"r{k}", num_envs=a.num_envs, device="cpu", progress=False)
            times.append(time.perf_counter() - start)
            records = pd.read_parquet(out / "episodes.parquet")
            if first is None:
                first = records
            pd.testing.assert_frame_equal(first, records)  # identical records on every round
            print(f"round {k}: {times[-1]:.1f} s for {episodes} episodes")
        summary = pd.read_csv(out / "summary.csv")
    median = statistics.median(times)
    print(f"median {median:.1f} s = {episodes / median:.0f} episodes/s (num_envs={a.num_envs}); records identical")
    print(summary[["eval_zone", "success_mean", "success_se", "collision_mean", "timeout_mean"]].to_string(index=False))


if __name__ == "__main__":
    main()

"""How long a suite takes: the smoke suite end to end, and an estimate of a whole budget from measured rates.

    python benchmarks/bench_suite.py smoke                      # deniednav run paper --budget smoke, timed
    python benchmarks/bench_suite.py estimate --budget cpu      # each kind of training job probed, then summed
    python benchmarks/bench_suite.py estimate --budget paper --device cuda   # on a GPU machine

``estimate`` trains one job of each kind (algorithm x modality) of the suite for ``--probe`` steps (past the
learning start of the off-policy algorithms) in this process, measures its environment steps per second, and
multiplies out every training job of the suite. Evaluation jobs are timed from the smoke run (a few seconds each
at 100 environments side by side) and are small next to training. Numbers are for this machine, one job at a time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from deniednav.suites.jobs import Job, expand
from deniednav.suites.spec import load_suite
from deniednav.training.config import TrainConfig


def smoke(store: Path) -> float:
    start = time.perf_counter()
    subprocess.run(
        ["deniednav", "run", "paper", "--budget", "smoke", "--store", str(store), "--no-progress"], check=True
    )
    return time.perf_counter() - start


def kinds(jobs: list[Job]) -> dict[tuple[str, str], list[Job]]:
    out: dict[tuple[str, str], list[Job]] = {}
    for job in jobs:
        if job.kind == "train":
            out.setdefault((job.config["algo"], job.config["env"]["modality"]), []).append(job)
    return out


def probe(job: Job, steps: int, device: str, out: Path) -> tuple[float, int, float]:
    """``(seconds of the learning start, its steps, env-steps/s after it)`` of ``job``'s config on this machine.

    Off-policy runs act at random until ``learning_starts``, much faster than they learn after it, so both
    phases are timed: one run to the learning start, one ``steps`` past it."""
    from deniednav.training.train import train

    config = TrainConfig.from_dict({**job.config, "out": str(out)})
    start_steps = min(int(getattr(config.params, "learning_starts", 0) or 0), config.steps)
    params = dataclasses.replace(config.params, device=device)

    def timed(total: int) -> float:
        run = dataclasses.replace(config, params=params, steps=total, checkpoint_every=total, eval_every=0)
        begin = time.perf_counter()
        train(run, force=True, progress=False)
        return time.perf_counter() - begin

    warm = timed(start_steps) if start_steps else 0.0
    total = min(config.steps, start_steps + steps)
    return warm, start_steps, (total - start_steps) / max(timed(total) - warm, 1e-9)


def job_hours(job: Job, warm: float, start_steps: int, rate: float) -> float:
    return (warm + (int(job.config["steps"]) - start_steps) / rate) / 3600


def estimate(
    budget: str, steps: int, device: str, threads: int, modalities: list[str], algos: list[str]
) -> dict[str, object]:
    import torch

    torch.set_num_threads(threads)
    jobs = expand(load_suite("paper"), budget)
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for (algo, modality), group in sorted(kinds(jobs).items()):
            if modality not in modalities or algo not in algos:
                continue
            warm, start_steps, rate = probe(group[0], steps, device, Path(tmp) / f"{algo}-{modality}")
            total = sum(int(j.config["steps"]) for j in group)
            hours = sum(job_hours(j, warm, start_steps, rate) for j in group)
            rows.append(
                {
                    "algo": algo,
                    "modality": modality,
                    "jobs": len(group),
                    "steps": total,
                    "learning_start_s": round(warm, 1),
                    "env_steps_per_s": round(rate, 1),
                    "hours": round(hours, 2),
                }
            )
            print(
                f"{algo:>14} {modality:>7}: {len(group):2d} jobs, {total:>9,} steps, {rate:8.1f} env-steps/s "
                f"after a learning start of {warm:.0f} s, {hours:6.2f} h",
                flush=True,
            )
    hours = sum(float(r["hours"]) for r in rows)
    count = sum(int(r["jobs"]) for r in rows)
    print(f"budget {budget} on {device}: {count} training jobs, {hours:.1f} h one at a time")
    return {
        "budget": budget,
        "device": device,
        "threads": threads,
        "probe_steps": steps,
        "kinds": rows,
        "training_hours": round(hours, 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("smoke", help="time deniednav run paper --budget smoke in a fresh store")
    p.add_argument("--store", default=None, help="store directory (default: a temporary one)")
    p = sub.add_parser("estimate", help="probe each kind of training job, multiply out the suite")
    p.add_argument("--budget", default="cpu")
    p.add_argument("--probe", type=int, default=2000, help="steps per probe, past the learning start")
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=1, help="PyTorch threads (a suite job uses 1)")
    p.add_argument("--modalities", nargs="+", default=["lidar", "camera"], help="only these jobs (default: all)")
    p.add_argument(
        "--algos",
        nargs="+",
        default=["td3", "ppo", "recurrent_ppo", "dreamerv3"],
        help="only these algorithms (default: all)",
    )
    p.add_argument("--json", help="write the numbers to this file")
    ns = parser.parse_args()
    if ns.command == "smoke":
        with tempfile.TemporaryDirectory() as tmp:
            wall = smoke(Path(ns.store or Path(tmp) / "store"))
        print(f"deniednav run paper --budget smoke: {wall:.1f} s")
        return
    result = estimate(ns.budget, ns.probe, ns.device, ns.threads, ns.modalities, ns.algos)
    if ns.json:
        Path(ns.json).write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    sys.exit(main())

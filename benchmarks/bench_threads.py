"""The thread default's effect: TD3 ``cpu`` training with PyTorch's default threads and with deniednav's choice.

    python benchmarks/bench_threads.py                 # as the machine is now
    python benchmarks/bench_threads.py --busy 1        # with one busy-loop process started beside it

PyTorch's default is one thread per core of the machine; deniednav's (:mod:`deniednav.cores`) is the cores this
process may use minus those the load average says are busy. The script prints both choices, then trains one TD3
model in alternating timed chunks, switching the threads between chunks, and prints env-steps/s for each.
``--busy N`` starts N processes that spin on the CPU for the duration, the shared case of a suite or of a user
training while something else runs (start them a minute early with ``--settle`` so the load average sees them).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import time

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import torch as th
from bench_learners import models, timed

from deniednav.cores import current_cores, default_threads


def spin(seconds: float) -> None:
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--busy", type=int, default=0, help="busy-loop processes beside the training")
    p.add_argument("--settle", type=float, default=60.0, help="seconds the busy processes run before timing")
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--steps", type=int, default=1000, help="env-steps per chunk")
    a = p.parse_args()
    torch_default = th.get_num_threads()
    hogs = [mp.Process(target=spin, args=(3600.0,), daemon=True) for _ in range(a.busy)]
    for hog in hogs:
        hog.start()
    if hogs:
        time.sleep(a.settle)
    cores = current_cores()
    ours = default_threads(cores=cores)
    print(f"usable cores {cores.usable}, busy {cores.busy}: PyTorch's default {torch_default} threads, ours {ours}")
    model = models("td3", "cpu", "lidar", seed=0)["deniednav"]
    model.learn(model.learning_starts + 400)  # type: ignore[attr-defined]
    choices = {"pytorch": torch_default, "deniednav": ours}
    rates: dict[str, list[float]] = {name: [] for name in choices}
    for r in range(a.rounds):
        for name in choices if r % 2 == 0 else reversed(list(choices)):
            th.set_num_threads(choices[name])
            rates[name].append(timed(model, a.steps))
        print(f"round {r + 1}: " + "  ".join(f"{n} ({choices[n]} threads) {rates[n][-1]:.0f}" for n in rates))
    med = {name: statistics.median(v) for name, v in rates.items()}
    print(
        f"TD3 cpu, {a.busy} busy process(es): PyTorch's {torch_default} threads {med['pytorch']:.0f} env-steps/s, "
        f"deniednav's {ours} {med['deniednav']:.0f} (x{med['deniednav'] / med['pytorch']:.2f}, medians)"
    )
    for hog in hogs:
        hog.terminate()


if __name__ == "__main__":
    main()

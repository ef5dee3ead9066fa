"""The budgets an experiment suite runs at: the hyper-parameter preset, the share of the suite's steps, the
evaluation's size, and which jobs go on a GPU. Every suite has ``paper``, ``cpu`` and ``smoke``; a suite file may
add its own (:mod:`deniednav.suites.spec`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from deniednav.agents.params import ALGORITHMS
from deniednav.envs.config import MODALITIES
from deniednav.training.presets import PRESETS
from deniednav.validation import check_integer, check_members, is_number


def _pairs(value: Any) -> tuple[tuple[str, int], ...]:
    """A table ``{algorithm: steps}`` or a sequence of ``(algorithm, steps)`` pairs as sorted pairs."""
    if isinstance(value, Mapping):
        items = list(value.items())
    elif isinstance(value, (list, tuple)) and all(isinstance(v, (list, tuple)) and len(v) == 2 for v in value):
        items = [tuple(v) for v in value]
    else:
        raise ValueError(f"lidar_steps must be a table of algorithm = steps, got {value!r}")
    return tuple(sorted((str(algo), steps) for algo, steps in items))


@dataclass(frozen=True)
class Budget:
    """How big a suite runs: the hyper-parameter preset, the share of the suite's steps, the evaluation size."""

    preset: str
    """The hyper-parameter preset of every run (``paper``, ``cpu`` or ``smoke``)."""
    step_scale: float
    """Each run trains for this share of the steps the suite gives it (1 = the published budget)."""
    min_steps: int
    """But at least this many steps."""
    episodes: int
    """Evaluation episodes per repeat."""
    repeats: int
    """Evaluation repeats (episode sets), each seeded differently."""
    checkpoints: int
    """Checkpoints per run, evenly spaced; a run killed between two continues from the last."""
    evaluations: int
    """Periodic deterministic evaluations per run (they choose ``best_model``); 0 = none."""
    eval_episodes: int
    """Episodes of each periodic evaluation."""
    gpu_jobs: tuple[str, ...] = ()
    """The jobs that run on a CUDA GPU: those whose algorithm or modality is listed (``camera``, ``dreamerv3``,
    ...); the others run on CPUs."""
    note: str = ""
    """One line for the help text."""
    lidar_steps: tuple[tuple[str, int], ...] = ()
    """At least this many steps for every Lidar run of these algorithms, clean and zone-trained alike, whatever the
    scaled steps: what each needs to reach its plateau (docs/fidelity.md). Given as a table ``{ppo = 500000}`` (or
    ``(algorithm, steps)`` pairs); kept as sorted pairs."""

    def __post_init__(self) -> None:
        if not isinstance(self.preset, str) or self.preset not in PRESETS:
            raise ValueError(f"budget preset {self.preset!r} is unknown; choose one of {sorted(PRESETS)}")
        if not is_number(self.step_scale) or self.step_scale <= 0:
            raise ValueError(f"step_scale must be a number > 0, got {self.step_scale!r}")
        if not isinstance(self.note, str):
            raise ValueError(f"note must be a string, got {self.note!r}")
        for name in ("min_steps", "episodes", "repeats", "checkpoints", "eval_episodes"):
            check_integer(name, getattr(self, name), 1)
        check_integer("evaluations", self.evaluations, 0)
        check_members("gpu_jobs", self.gpu_jobs, (*ALGORITHMS, *MODALITIES), empty=True)
        object.__setattr__(self, "lidar_steps", _pairs(self.lidar_steps))
        check_members("lidar_steps", tuple(algo for algo, _ in self.lidar_steps), ALGORITHMS, empty=True)
        for algo, steps in self.lidar_steps:
            check_integer(f"lidar_steps.{algo}", steps, 1)

    def steps(self, paper_steps: int, algo: str = "", modality: str = "") -> int:
        """The steps of a run of ``algo`` on ``modality`` that the suite gives ``paper_steps`` at the published
        budget: the scaled steps, and at least ``lidar_steps``' for a Lidar run of an algorithm it names."""
        scaled = max(self.min_steps, round(paper_steps * self.step_scale))
        least = dict(self.lidar_steps).get(algo, 0) if modality == "lidar" else 0
        return max(scaled, least)


PAPER_GPU_JOBS = ("camera", "fusion", "dreamerv3", "td3")
"""At the paper budget: every image job, and TD3 on the Lidar too, whose 16,384-transition batches make one CPU core
train at 1.3 env-steps/s (254 h for the suite's 8 Lidar TD3 runs; ``benchmarks/bench_suite.py``)."""

CPU_LIDAR_STEPS = (("ppo", 500_000), ("recurrent_ppo", 500_000), ("td3", 100_000))
"""The ``cpu`` budget's Lidar runs, clean and zone-trained alike: PPO reaches its plateau by 500k steps and TD3 by
100k with the ``reference`` profile (docs/fidelity.md); RecurrentPPO gets PPO's."""

BUDGETS: dict[str, Budget] = {
    "paper": Budget(
        "paper",
        1.0,
        1,
        episodes=100,
        repeats=5,
        checkpoints=10,
        evaluations=10,
        eval_episodes=50,
        gpu_jobs=PAPER_GPU_JOBS,
        note="the published steps, episodes and repeats; camera, DreamerV3 and TD3 jobs on a GPU",
    ),
    "cpu": Budget(
        "cpu",
        0.2,
        1000,
        episodes=100,
        repeats=5,
        checkpoints=5,
        evaluations=5,
        eval_episodes=50,
        lidar_steps=CPU_LIDAR_STEPS,
        note="the CPU presets (not the paper's): Lidar runs to their plateau, "
        "image runs for a fifth of the steps, the full evaluation protocol",
    ),
    "smoke": Budget(
        "smoke",
        0.002,
        256,
        episodes=10,
        repeats=2,
        checkpoints=1,
        evaluations=0,
        eval_episodes=10,
        note="tiny networks and a few hundred steps per run, to check the whole pipeline in minutes",
    ),
}
"""The budgets every suite has; a suite file may add its own."""

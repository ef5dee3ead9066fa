"""deniednav: a benchmark for deep reinforcement learning navigation when sensors are denied."""

from typing import Any

import deniednav.cores  # noqa: F401  (first: OMP_WAIT_POLICY=passive before PyTorch or numba load OpenMP)
from deniednav.envs import DeniedNavEnv, DeniedNavVectorEnv, EnvConfig, Outcome
from deniednav.envs.registration import ENV_IDS, register_envs
from deniednav.sim.maps import load_map
from deniednav.version import __version__

register_envs()

_LAZY = {
    "train": "training.train",
    "TrainConfig": "training.config",
    "make_train_config": "training.config",
    "evaluate": "training.evaluate",
    "record": "training.evaluate",
    "EvalSpec": "evaluation.spec",
    "write_report": "analysis.report",
}
"""Training, evaluation and report names, imported on first use so that ``import deniednav`` does not load
PyTorch."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"deniednav.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'deniednav' has no attribute {name!r}")


__all__ = [
    "ENV_IDS",
    "DeniedNavEnv",
    "DeniedNavVectorEnv",
    "EnvConfig",
    "EvalSpec",
    "Outcome",
    "TrainConfig",
    "__version__",
    "evaluate",
    "load_map",
    "make_train_config",
    "record",
    "train",
    "write_report",
]

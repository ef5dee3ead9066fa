"""TD3's replay buffer as data: an ``.npz`` of its arrays and its position, loaded without pickle.

SB3's ``save_replay_buffer`` pickles the whole buffer object, and unpickling a crafted file runs code. deniednav
saves ``replay_buffer.npz`` instead: the filled rows of every array (``observations``, ``next_observations``,
``actions``, ``rewards``, ``dones``, ``timeouts``; ``observations.lidar``, ... for dict observations) plus the
buffer's state as 0-d arrays under ``state.*`` (``pos``, ``full``, ``buffer_size``, ``n_envs``,
``optimize_memory_usage``, ``handle_timeout_termination``). It is read with ``np.load(allow_pickle=False)`` into
the replay buffer that the loaded model already has, after every shape and dtype is checked against it. A
``replay_buffer.pkl`` that deniednav wrote before loads only when trusted. See docs/security.md.
"""

from __future__ import annotations

import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from deniednav.trust import UntrustedFileError

ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
"""The arrays of an SB3 replay buffer (``next_observations`` is None with ``optimize_memory_usage``)."""
STATE = ("pos", "full", "buffer_size", "n_envs", "optimize_memory_usage", "handle_timeout_termination")
"""The scalars of an SB3 replay buffer that say where it stands and how it was built."""


def _arrays(buffer: ReplayBuffer) -> Iterator[tuple[str, np.ndarray]]:
    """``(name, array)`` of every array of the buffer, dict observations as ``observations.KEY``."""
    for name in ARRAYS:
        value = getattr(buffer, name, None)
        if isinstance(value, dict):
            yield from ((f"{name}.{key}", array) for key, array in sorted(value.items()))
        elif value is not None:
            yield name, value


def _rows(buffer_size: int, pos: int, full: bool, optimize_memory_usage: bool) -> int:
    """How many leading rows hold data (all of them once full, or when the next observation is the next row)."""
    return buffer_size if full or optimize_memory_usage else pos


def save_replay_buffer(buffer: ReplayBuffer, path: Path) -> None:
    """Write the buffer's filled rows and its state to ``path`` (``np.savez``, no Python objects)."""
    rows = _rows(buffer.buffer_size, buffer.pos, buffer.full, buffer.optimize_memory_usage)
    entries = {f"state.{name}": np.asarray(getattr(buffer, name)) for name in STATE}
    entries.update((name, array[:rows]) for name, array in _arrays(buffer))
    with Path(path).open("wb") as f:
        np.savez(f, **entries)  # type: ignore[arg-type]


def load_replay_buffer(buffer: ReplayBuffer, path: Path) -> None:
    """Fill ``buffer`` (the loaded model's, built from the run's config) from ``path``, with a clear error naming
    the file when it is not one that :func:`save_replay_buffer` wrote for a buffer of this shape."""
    wrong = f"{path} is not a replay buffer of this run"
    try:
        with np.load(path, allow_pickle=False) as npz:
            saved = {name: npz[name] for name in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:  # ValueError: object arrays, not a npz
        raise ValueError(f"{wrong}: it cannot be read as plain arrays ({exc})") from exc
    missing = sorted({f"state.{name}" for name in STATE} - set(saved))
    if missing:
        raise ValueError(f"{wrong}: it lacks {missing}")
    state = {name: saved.pop(f"state.{name}") for name in STATE}
    for name, value in state.items():
        if value.shape != () or value.dtype.kind not in "biu":
            raise ValueError(f"{wrong}: state.{name} must be one integer or boolean, got {value.dtype} {value.shape}")
    for name in ("buffer_size", "n_envs", "optimize_memory_usage", "handle_timeout_termination"):
        if state[name].item() != getattr(buffer, name):
            raise ValueError(
                f"{wrong}: it was saved with {name}={state[name].item()}, the run's model has {getattr(buffer, name)}"
            )
    pos, full = int(state["pos"]), bool(state["full"])
    if not 0 <= pos < buffer.buffer_size:
        raise ValueError(f"{wrong}: state.pos={pos} is outside [0, {buffer.buffer_size})")
    rows = _rows(buffer.buffer_size, pos, full, buffer.optimize_memory_usage)
    targets = dict(_arrays(buffer))
    if set(saved) != set(targets):
        raise ValueError(f"{wrong}: it holds the arrays {sorted(saved)}, the run's model has {sorted(targets)}")
    for name, target in targets.items():
        value, shape = saved[name], (rows, *target.shape[1:])
        if value.shape != shape or value.dtype != target.dtype:
            raise ValueError(
                f"{wrong}: {name} is {value.dtype} {value.shape}, the run's model needs {target.dtype} {shape}"
            )
    for name, target in targets.items():
        target[:rows] = saved[name]
        target[rows:] = 0
    buffer.pos, buffer.full = pos, full


def load_buffer_file(model: OffPolicyAlgorithm, path: Path, trusted: bool = False) -> None:
    """Load a checkpoint's replay buffer into ``model``: the ``.npz`` as data; a legacy pickle only if
    ``trusted`` (SB3's ``load_replay_buffer``), else :class:`UntrustedFileError`."""
    path = Path(path)
    if path.suffix != ".pkl":
        assert model.replay_buffer is not None, "the loaded model has no replay buffer"
        load_replay_buffer(model.replay_buffer, path)
        return
    if not trusted:
        raise UntrustedFileError(path, "a pickled replay buffer (deniednav has saved replay_buffer.npz since)")
    try:
        model.load_replay_buffer(path)
    except Exception as exc:  # pickle raises many kinds
        raise ValueError(f"could not load the replay buffer {path}: {exc}") from exc

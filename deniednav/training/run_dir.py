"""The layout of a run directory, its state file and checkpoints. Every file that matters is written atomically.

::

    RUN/
      manifest.json       what the run writes: its files and the folders it created, all that --force deletes
      .lock               locked by the process that trains the run
      config.yaml         the resolved TrainConfig, after a comment with deniednav's version and git commit
      state.json          running | done, steps at the last checkpoint, best evaluation, wall time
      episodes.csv        one row per finished training episode: step, env, return, length, outcome
      evaluations.csv     one row per periodic deterministic evaluation (with the training wall time so far)
      tb/                 TensorBoard logs (SB3's logger; sheeprl's for DreamerV3)
      wandb/              a tracked run's W&B files (train(..., track=...), deniednav train --track)
      checkpoints/step_000050000/model.zip (+ replay_buffer.npz for TD3, kept at the latest checkpoint only)
      best_model.zip      the model of the best periodic evaluation
      final_model.zip     the model at the end of training

DreamerV3 runs save sheeprl checkpoints, ``.ckpt`` instead of ``.zip``, keep the replay buffer of the latest
checkpoint in ``checkpoints/checkpoint_buffers/`` (where sheeprl looks for it) and add ``sheeprl.yaml``, the
composed sheeprl configuration.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from deniednav.io import write_text_atomic
from deniednav.training.manifest import LOCK_FILE, MANIFEST_FILE

MODEL_SUFFIX = {"dreamerv3": ".ckpt"}
"""The model file suffix of the algorithms that do not save SB3 ``.zip`` files."""
BUFFER_FILE = "replay_buffer.npz"
"""The replay buffer file of an off-policy (TD3) checkpoint."""
LEGACY_BUFFER_FILE = "replay_buffer.pkl"
"""The pickled replay buffer of checkpoints written before deniednav saved ``.npz`` files."""
EPISODE_COLUMNS = ("step", "env", "return", "length", "outcome")
EVALUATION_COLUMNS = ("step", "wall_s", "episodes", "success", "collision", "timeout", "mean_return", "mean_length")


@dataclass(frozen=True)
class RunState:
    """What ``state.json`` holds."""

    status: str = "running"
    """``running`` (or killed) or ``done``."""
    steps: int = 0
    """Environment steps at the last checkpoint (or at the end, once done)."""
    checkpoint: str = ""
    """The last checkpoint directory, relative to the run directory; empty = none yet."""
    best_success: float = -1.0
    """Success rate of the best periodic evaluation so far; -1 = none yet."""
    best_return: float = float("-inf")
    """Mean return of that evaluation (breaks ties between equal success rates)."""
    wall_s: float = 0.0
    """Training wall time so far, over every session of the run [s]."""


class RunDir:
    """Paths and files of one run directory."""

    def __init__(self, path: Path | str, algo: str | None = None) -> None:
        self.path = Path(path)
        self.model_suffix = MODEL_SUFFIX.get(algo or "", ".zip")
        """``.zip`` (SB3) or ``.ckpt`` (sheeprl): the suffix of every model file of the run."""
        self.manifest = self.path / MANIFEST_FILE
        """What the run wrote (:mod:`~deniednav.training.manifest`): all that ``--force`` may delete."""
        self.lock_file = self.path / LOCK_FILE
        """Locked by the process training the run."""
        self.config = self.path / "config.yaml"
        self.state_file = self.path / "state.json"
        self.episodes = self.path / "episodes.csv"
        self.evaluations = self.path / "evaluations.csv"
        self.tensorboard = self.path / "tb"
        self.checkpoints = self.path / "checkpoints"
        self.best_model = self.path / f"best_model{self.model_suffix}"
        self.final_model = self.path / f"final_model{self.model_suffix}"
        self.sheeprl_config = self.path / "sheeprl.yaml"
        self.sheeprl_buffers = self.checkpoints / "checkpoint_buffers"
        """DreamerV3's replay buffer of the latest checkpoint (where sheeprl looks for it, beside the checkpoints)."""

    def is_run(self) -> bool:
        return self.config.is_file()

    def read_state(self) -> RunState:
        if not self.state_file.is_file():
            return RunState()
        try:
            return RunState(**json.loads(self.state_file.read_text()))
        except (json.JSONDecodeError, TypeError) as exc:
            raise ValueError(f"{self.state_file} is corrupt ({exc}); it is not a state file deniednav wrote") from exc

    def write_state(self, state: RunState) -> None:
        write_text_atomic(json.dumps(asdict(state), indent=2), self.state_file)

    def own_files(self) -> tuple[str, ...]:
        """The names of the files this run writes at the top of its directory (what its manifest lists)."""
        files = [self.config, self.state_file, self.episodes, self.evaluations, self.best_model, self.final_model]
        if self.model_suffix == MODEL_SUFFIX["dreamerv3"]:
            files.append(self.sheeprl_config)
        return tuple(path.name for path in files)

    # ----------------------------------------------------------- checkpoints

    def save_file(self, save: Any, path: Path) -> None:
        """``save(tmp)`` into a sibling temporary file, then moved over ``path``: a kill leaves the old file whole."""
        tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
        save(tmp)
        os.replace(tmp, path)

    def save_checkpoint(self, steps: int, state: RunState, write: Callable[[Path], None]) -> RunState:
        """Write ``checkpoints/step_N`` (``write(folder)`` puts the model there, and the replay buffer for
        off-policy algorithms) and point ``state.json`` at it. Only then are older replay buffers deleted."""
        name = f"step_{steps:09d}"
        tmp = self.checkpoints / f".{name}.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        write(tmp)
        final = self.checkpoints / name
        shutil.rmtree(final, ignore_errors=True)
        os.replace(tmp, final)
        state = replace(state, steps=steps, checkpoint=f"checkpoints/{name}")
        self.write_state(state)
        for buffer in (BUFFER_FILE, LEGACY_BUFFER_FILE):  # older checkpoints' buffers, pickled ones included
            for old in self.checkpoints.glob(f"step_*/{buffer}"):
                if old.parent != final:
                    old.unlink()
        return state

    def sheeprl_buffer(self, checkpoint: str) -> Path:
        """The replay buffer file of DreamerV3 checkpoint ``step_N``."""
        return self.sheeprl_buffers / f"{checkpoint}_buffer_rank_0.pt"

    def checkpoint_files(self, state: RunState) -> tuple[Path, Path | None]:
        """The model and (if any) replay buffer of the state's checkpoint, with a clear error if missing. The
        buffer is ``replay_buffer.npz``, or the ``replay_buffer.pkl`` of a checkpoint older deniednav wrote."""
        folder = self.path / state.checkpoint
        model = folder / f"model{self.model_suffix}"
        if not model.is_file():
            raise FileNotFoundError(f"the checkpoint {folder} named in {self.state_file} has no {model.name}")
        buffers = [folder / name for name in (BUFFER_FILE, LEGACY_BUFFER_FILE) if (folder / name).is_file()]
        return model, buffers[0] if buffers else None

    # ------------------------------------------------------------------ logs

    def append_rows(self, path: Path, columns: tuple[str, ...], rows: list[dict[str, Any]]) -> None:
        """Append rows to a CSV log, writing its header first if the file is new."""
        new = not path.is_file()
        with path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            if new:
                writer.writeheader()
            writer.writerows(rows)

    def truncate_logs(self, steps: int) -> None:
        """Drop log rows after ``steps`` (written after the checkpoint a resumed run starts from), and a last row
        cut short by a kill."""
        for path in (self.episodes, self.evaluations):
            if not path.is_file():
                continue
            with path.open(newline="") as f:
                reader = csv.DictReader(f)
                columns = reader.fieldnames or []
                kept = [
                    row
                    for row in reader
                    if None not in row.values() and "" not in row.values() and int(row["step"]) <= steps
                ]
            with _atomic_open(path) as f:
                writer = csv.DictWriter(f, fieldnames=columns)
                writer.writeheader()
                writer.writerows(kept)


class _atomic_open:
    """``with _atomic_open(path) as f``: write a sibling temporary file, then move it over ``path``."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.tmp = path.with_name(f".{path.name}.tmp")

    def __enter__(self) -> Any:
        self.file = self.tmp.open("w", newline="")
        return self.file

    def __exit__(self, exc_type: object, *args: object) -> None:
        self.file.close()
        if exc_type is None:
            os.replace(self.tmp, self.path)
        else:
            self.tmp.unlink(missing_ok=True)


def run_files() -> tuple[str, ...]:
    """The names of the files a run of any algorithm writes at the top of its directory (SB3's and DreamerV3's)."""
    return tuple(dict.fromkeys((*RunDir(".", "td3").own_files(), *RunDir(".", "dreamerv3").own_files())))

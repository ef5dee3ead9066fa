"""Before a run trains: its directory locked and checked against the request, and the device it asks for.

``train`` runs a session as::

    with RunSession(run) as session:                        # the directory locked (created if missing)
        start = session.check(config, resume=..., force=...)  # every refusal, nothing written
        ...                                                  # environments and model built: config errors here
        state = session.begin(config, start)                 # --force's clearing, manifest, config.yaml, state.json
        ...                                                  # training

A new run that fails before its first checkpoint is undone on the way out (its files deleted, the directory
removed if the session created it), so the corrected command starts afresh. A Ctrl-C keeps what was written:
``train --resume`` continues from it.
"""

from __future__ import annotations

import os
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import yaml

from deniednav.io import write_text_atomic
from deniednav.provenance import provenance_comment
from deniednav.training.config import TrainConfig
from deniednav.training.locks import exclusive_lock
from deniednav.training.manifest import (
    FOLDERS,
    LOCK_FILE,
    MANIFEST_FILE,
    RunManifest,
    clear,
    leftovers,
    read_manifest,
    write_manifest,
)
from deniednav.training.run_dir import RunDir, RunState, run_files
from deniednav.validation import check_writable


@dataclass(frozen=True)
class Start:
    """What :meth:`RunSession.check` found: where the session starts from."""

    state: RunState
    """The state to continue from (a new run's is the initial one)."""
    new: bool
    """A new run: nothing of it is written until :meth:`RunSession.begin`."""
    replaces: RunManifest | None = None
    """The manifest of the run that ``--force`` deletes first (None: nothing to delete)."""


class RunSession:
    """The lock on a run directory for one training session, the checks before it writes and its first writes."""

    def __init__(self, run: RunDir) -> None:
        self.run = run
        self.created: list[Path] = []
        """The directories this session created (the run directory and missing parents), deepest last."""
        self.started: RunManifest | None = None
        """The manifest of the new run this session began, if it began one."""
        self._lock_existed = False
        self._stack = ExitStack()

    def __enter__(self) -> RunSession:
        path = self.run.path
        if path.exists() and not path.is_dir():
            raise NotADirectoryError(f"the run directory {path} is a file")
        check_writable(path, "--out")  # an unwritable place is an error naming the run, before any training
        missing = [p for p in (path, *path.parents) if not p.exists()]
        path.mkdir(parents=True, exist_ok=True)
        self.created = missing[::-1]
        self._lock_existed = self.run.lock_file.exists()
        busy = (
            f"another deniednav process ({{holder}}) is training the run in {path}; wait for it to finish or stop "
            "it, then run again"
        )
        try:
            self._stack.enter_context(exclusive_lock(self.run.lock_file, busy))
        except BaseException:
            self._remove_created()
            raise
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        try:
            if exc_type is not None and not issubclass(exc_type, KeyboardInterrupt) and self._undo_wanted():
                assert self.started is not None
                clear(self.run.path, self.started)
            if not self._lock_existed and not self.run.manifest.exists():
                self.run.lock_file.unlink(missing_ok=True)  # no run lives here: leave the directory as it was
            self._remove_created()
        finally:
            self._stack.close()

    def check(self, config: TrainConfig, *, resume: bool, force: bool) -> Start:
        """Check the directory against the request; raise before anything is written if it cannot be served."""
        run = self.run
        for folder in (run.tensorboard, run.checkpoints):  # a run writes and deletes inside these: never via a link
            if folder.is_symlink():
                raise ValueError(
                    f"{folder} is a symbolic link (to {os.readlink(folder)}); a run writes and deletes "
                    "inside it, and deniednav does not follow links it did not make: remove the link, or "
                    "choose another output directory"
                )
        if run.is_run() and not force:
            saved = TrainConfig.load(run.config)
            if not saved.same_run(config):
                raise ValueError(
                    f"{run.path} holds a different run ({_differences(saved, config)}); choose another "
                    f"output directory{_force_hint(run)}"
                )
            if not resume:
                raise ValueError(f"{run.path} already holds this run; pass --resume to continue it{_force_hint(run)}")
            state = run.read_state()
            if state.checkpoint:
                run.checkpoint_files(state)  # a missing checkpoint is an error before anything is written
            return Start(state, new=False)
        if resume and not force:
            raise FileNotFoundError(f"there is no run to resume in {run.path} (no config.yaml)")
        foreign = [p.name for p in run.path.iterdir() if p.name != LOCK_FILE] if run.path.is_dir() else []
        if foreign and not force and not run.is_run():
            what = (
                "holds the start of a run that wrote no config.yaml yet"
                if run.manifest.is_file()
                else "is not empty and is not a deniednav run"
            )
            raise ValueError(
                f"{run.path} {what}; choose another output directory, or pass --force to start the run "
                f"there{_force_hint(run, start=True)}"
            )
        manifest = read_manifest(run.path, run_files())
        left = leftovers(run.path, run.own_files(), manifest)
        if left:
            why = (
                "has no manifest.json, so deniednav cannot tell whether it wrote them"
                if manifest is None
                else f"its {MANIFEST_FILE} does not list them"
            )
            raise ValueError(
                f"{run.path} holds {', '.join(_entries(run, left))}, which a new run would write over; "
                f"--force deletes only what a run's manifest lists and {run.path} {why}. Move them away "
                "yourself, or choose another output directory"
            )
        return Start(RunState(), new=True, replaces=manifest)

    def begin(self, config: TrainConfig, start: Start) -> RunState:
        """Start writing: for a new run, delete the run it replaces, then write the manifest, ``config.yaml`` and
        ``state.json``. Call it once everything the config could make fail has been built."""
        if not start.new:
            return start.state
        run = self.run
        kept = clear(run.path, start.replaces) if start.replaces is not None else ()
        folders = tuple(f for f in FOLDERS if f in kept or not (run.path / f).exists())
        self.started = RunManifest(run.own_files(), folders)
        write_manifest(run.path, self.started)  # before any file it lists
        write_config(config, run.config)
        run.write_state(start.state)
        return start.state

    def prepare(self, config: TrainConfig, *, resume: bool, force: bool) -> RunState:
        """:meth:`check`, then :meth:`begin`: for callers whose remaining checks write nothing."""
        return self.begin(config, self.check(config, resume=resume, force=force))

    def _undo_wanted(self) -> bool:
        """Whether this session began a new run that has no checkpoint yet (so nothing worth resuming)."""
        if self.started is None:
            return False
        try:
            return not self.run.read_state().checkpoint
        except ValueError:
            return True

    def _remove_created(self) -> None:
        for folder in reversed(self.created):
            if folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()


def write_config(config: TrainConfig, path: Path) -> None:
    """``config.yaml``: the config's YAML after a comment line with deniednav's version and git commit
    (:mod:`deniednav.provenance`; a comment, so that ``TrainConfig.load`` reads the file as it is)."""
    write_text_atomic(provenance_comment() + yaml.safe_dump(config.to_dict(), sort_keys=False), path)


def check_device(device: str) -> None:
    """A CUDA device on a machine without one is an error before the run directory is touched."""
    import torch

    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(f"device={device!r} was asked for, but PyTorch sees no CUDA GPU here; use cpu or auto")


def _force_hint(run: RunDir, start: bool = False) -> str:
    """What ``--force`` would delete, for the refusals that offer it."""
    manifest = read_manifest(run.path, run_files())
    if start:
        if manifest is None:
            return " beside those files (it deletes none of them)"
        return f" after deleting what its {MANIFEST_FILE} lists ({', '.join(_entries(run, manifest.listed()))})"
    if manifest is None:
        return f" (--force cannot replace it: it has no {MANIFEST_FILE}, so deniednav cannot tell what in it it wrote)"
    return (
        f", or pass --force to delete that run ({', '.join(_entries(run, manifest.listed()))}, the files its "
        f"{MANIFEST_FILE} lists; nothing else) and start over"
    )


def _entries(run: RunDir, names: list[str] | tuple[str, ...]) -> list[str]:
    """Names as shown in messages: folders end in ``/``, missing ones are left out."""
    return [f"{n}/" if (run.path / n).is_dir() else n for n in names if (run.path / n).exists()]


def _differences(a: TrainConfig, b: TrainConfig) -> str:
    da, db = a.to_dict(), b.to_dict()
    diffs = []
    for key in da:
        if key == "out":
            continue
        if isinstance(da[key], dict):
            diffs += [
                f"{key}.{k}: {da[key][k]!r} there, {db[key].get(k)!r} asked"
                for k in da[key]
                if da[key][k] != db[key].get(k)
            ]
        elif da[key] != db[key]:
            diffs.append(f"{key}: {da[key]!r} there, {db[key]!r} asked")
    return "; ".join(diffs[:4]) or "different"

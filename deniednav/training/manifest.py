"""A run's ``manifest.json``: what the run writes, so that ``--force`` deletes exactly that and nothing else.

The manifest is written before any file it lists (so a kill at any moment leaves every file of the run covered)
and names:

* ``files``: the run's files at the top of its directory (config.yaml, state.json, the logs, the model files and,
  for DreamerV3, sheeprl.yaml);
* ``folders``: those of ``tb/``, ``checkpoints/`` and ``wandb/`` (a tracked run's) that the run created.

Clearing a run deletes the listed files (and their temporaries, left by a kill mid-write), then inside each listed
folder the entries deniednav, SB3 and sheeprl write there (:data:`FOLDER_ENTRIES`), then the folder if that left it
empty. Anything else stays: files put beside a run, or into its folders, are never deleted. A directory without a
manifest (written by hand, or by deniednav before manifests) is never cleared: deniednav cannot tell what in it
is its own.
"""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from deniednav.io import write_text_atomic

MANIFEST_FILE = "manifest.json"
LOCK_FILE = ".lock"
"""Held by the process that trains the run; never listed, never deleted while a run lives there."""
FOLDERS = ("tb", "checkpoints", "wandb")
FOLDER_ENTRIES = {
    "tb": re.compile(r"train_\d+|dreamer_v3"),
    "checkpoints": re.compile(r"step_\d+|\.step_\d+\.tmp|checkpoint_buffers"),
    "wandb": re.compile(r"(offline-)?run-\d{8}_\d{6}-[a-z0-9]+|latest-run|debug(-internal|-core)?\.log"),
}
"""Per folder, the names of what a run writes inside it: SB3's TensorBoard runs (``train_N``), sheeprl's logs
(``dreamer_v3/``), checkpoints (``step_N/``, ``.step_N.tmp/`` mid-write), DreamerV3's replay buffers, and the W&B
files of a tracked run (``wandb/run-*``, ``wandb/offline-run-*`` and the links W&B puts beside them)."""
KIND = "deniednav run manifest"
VERSION = 1


@dataclass(frozen=True)
class RunManifest:
    """What ``manifest.json`` holds."""

    files: tuple[str, ...]
    """The run's files, relative to its directory."""
    folders: tuple[str, ...]
    """The folders the run created (of :data:`FOLDERS`)."""

    def listed(self) -> tuple[str, ...]:
        """Every top-level entry clearing the run may delete, the manifest itself last."""
        return (*self.files, *self.folders, MANIFEST_FILE)

    def owns(self, name: str) -> bool:
        """Whether clearing the run takes care of the top-level entry ``name``."""
        return name in self.listed()


def read_manifest(root: Path, own_files: tuple[str, ...]) -> RunManifest | None:
    """The manifest of the run in ``root``, or None if it has none; a broken one, or one listing a file other than
    ``own_files`` (what a run of any algorithm writes: ``run_dir.run_files``), is a ``ValueError`` naming it."""
    path = root / MANIFEST_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
        if not isinstance(data, dict) or data.get("kind") != KIND or data.get("version") != VERSION:
            raise ValueError(f"kind must be {KIND!r} and version {VERSION}")
        files, folders = data["files"], data["folders"]
        names = [*files, *folders]
        if not all(isinstance(n, str) and n and "/" not in n and n not in (".", "..") for n in names):
            raise ValueError("files and folders must be plain names inside the run directory")
        if not set(folders) <= set(FOLDERS):
            raise ValueError(f"folders must be among {list(FOLDERS)}")
        foreign = sorted(set(files) - set(own_files))
        if foreign:
            raise ValueError(f"it lists {foreign}, which a run never writes (its files are {list(own_files)})")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(
            f"{path} is not a run manifest deniednav wrote ({exc}); move it away to decide by hand what to delete"
        ) from exc
    return RunManifest(tuple(files), tuple(folders))


def write_manifest(root: Path, manifest: RunManifest) -> None:
    data = {"kind": KIND, "version": VERSION, "files": list(manifest.files), "folders": list(manifest.folders)}
    write_text_atomic(json.dumps(data, indent=2) + "\n", root / MANIFEST_FILE)


def leftovers(root: Path, names: tuple[str, ...], manifest: RunManifest | None) -> list[str]:
    """The entries of ``root`` among ``names`` (the files and folders a new run writes) that clearing the run of
    ``manifest`` (None: no run) would leave in place, so that the new run would write over or into them."""
    present = [name for name in (*names, *FOLDERS, MANIFEST_FILE) if (root / name).exists()]
    return [name for name in present if manifest is None or not manifest.owns(name)]


def clear(root: Path, manifest: RunManifest) -> tuple[str, ...]:
    """Delete what the run of ``manifest`` wrote in ``root``, and the manifest last; return the listed folders that
    are still there because they hold something else."""
    for name in manifest.files:
        path = root / name
        stem, suffix = path.stem, path.suffix
        for tmp in (*root.glob(f".{_glob_escape(name)}.tmp*"), root / f".{stem}.tmp{suffix}"):
            tmp.unlink(missing_ok=True)
        path.unlink(missing_ok=True)
    kept = []
    for name in manifest.folders:
        folder = root / name
        if not folder.is_dir():
            continue
        for entry in folder.iterdir():
            if FOLDER_ENTRIES[name].fullmatch(entry.name):
                if entry.is_dir() and not entry.is_symlink():
                    shutil.rmtree(entry)
                else:
                    entry.unlink()
        if any(folder.iterdir()):
            kept.append(name)
        else:
            folder.rmdir()
    (root / MANIFEST_FILE).unlink(missing_ok=True)
    return tuple(kept)


def _glob_escape(name: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", name)

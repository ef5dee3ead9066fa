"""The files of a report and its manifest: a report overwrites or deletes only files it wrote, unchanged since.

A report ``X.html`` writes ``X.html``, ``X.md`` and the figures ``X_figures/<name>.svg`` and ``.png``, and records
the SHA-256 of each in ``X_figures/manifest.json``. The next report at ``X.html`` may replace those files, and
delete the figures it no longer shows, but an existing file of one of those names that the manifest does not list,
or that was edited since, is a :class:`ForeignFileError` naming it, before anything is written. Other files in
``X_figures/`` are never touched.

Writes are ordered so that a kill leaves every file the report wrote listed: the manifest is first rewritten to
accept both the old and the new content of every file, then the files are replaced, then the manifest lists only
the new ones.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Iterable
from pathlib import Path

from deniednav.io import write_bytes_atomic, write_text_atomic

MANIFEST_NAME = "manifest.json"
KIND = "deniednav report manifest"
VERSION = 1


class ForeignFileError(FileExistsError):
    """A file the report would overwrite or delete was not written by deniednav's report, or edited since."""


def figures_dir(out: Path) -> Path:
    """Where the report at ``out`` keeps its figure files: ``<out stem>_figures/`` beside it."""
    return out.parent / f"{out.stem}_figures"


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class ReportFiles:
    """The files of the report at ``out`` (an ``.html`` path) and what its manifest says about them."""

    def __init__(self, out: Path) -> None:
        self.html = out
        self.markdown = out.with_suffix(".md")
        self.folder = figures_dir(out)
        self.manifest = self.folder / MANIFEST_NAME
        self.owned = self._read()
        """``{name: accepted SHA-256s}`` of the files the last report wrote, names relative to ``out.parent``."""

    def name(self, path: Path) -> str:
        return path.relative_to(self.html.parent).as_posix()

    def check(self, paths: Iterable[Path]) -> None:
        """A :class:`ForeignFileError` if one of ``paths`` exists but is not, unchanged, a file the report wrote."""
        for path in paths:
            if not path.exists() and not path.is_symlink():
                continue
            hashes = self.owned.get(self.name(path))
            if path.is_symlink() or not path.is_file():
                why = "is not a plain file"
            elif hashes is None:
                why = f"was not written by deniednav report (it is not listed in {self.manifest})"
            elif sha256(path) not in hashes:
                why = "was edited since deniednav report wrote it"
            else:
                continue
            raise ForeignFileError(
                f"{path} {why}; the report would overwrite or delete it. Move it away, or choose another --out"
            )

    def stale(self, figures: Iterable[Path]) -> list[Path]:
        """The figure files of the last report that the new one, with ``figures``, does not write again."""
        keep = {self.name(p) for p in (self.html, self.markdown, *figures)}
        return [self.html.parent / n for n in sorted(self.owned) if n not in keep and (self.html.parent / n).exists()]

    def replace(self, html: str, markdown: str, built: list[Path]) -> None:
        """Write the pages and move the ``built`` figure files (in a temporary folder) into place, deleting the
        stale figures of the last report; :meth:`check` every target first."""
        targets = [self.folder / p.name for p in built]
        stale = self.stale(targets)
        self.check([self.html, self.markdown, *targets, *stale])
        new = {self.name(self.html): _text_hash(html), self.name(self.markdown): _text_hash(markdown)}
        new.update({self.name(t): sha256(p) for t, p in zip(targets, built, strict=True)})
        transition = {
            n: sorted({*self.owned.get(n, []), *([new[n]] if n in new else [])})
            for n in {*new, *(self.name(p) for p in stale)}
        }
        self._write(transition)
        for path in stale:
            path.unlink()
        for target, path in zip(targets, built, strict=True):
            os.replace(path, target)
        write_text_atomic(html, self.html)
        write_text_atomic(markdown, self.markdown)
        self._write({n: [h] for n, h in new.items()})

    def adopt(self) -> list[Path]:
        """Take the files of a report written before report manifests (a store's ``report.*`` of an earlier
        deniednav) as the report's own: with no manifest yet, list the pages and the figures (``*.png``, ``*.svg``)
        that exist; return them. A report that has a manifest is left as it is."""
        if self.manifest.is_file():
            return []
        figures = sorted(self.folder.glob("*.png")) + sorted(self.folder.glob("*.svg")) if self.folder.is_dir() else []
        found = [p for p in (self.html, self.markdown, *figures) if p.is_file() and not p.is_symlink()]
        if found:
            self._write({self.name(p): [sha256(p)] for p in found})
        return found

    def _read(self) -> dict[str, list[str]]:
        if not self.manifest.is_file():
            return {}
        try:
            data = json.loads(self.manifest.read_text())
            if not isinstance(data, dict) or data.get("kind") != KIND or data.get("version") != VERSION:
                raise ValueError(f"kind must be {KIND!r} and version {VERSION}")
            files = data["files"]
            if not isinstance(files, dict) or not all(
                isinstance(h, list) and all(isinstance(x, str) for x in h) for h in files.values()
            ):
                raise ValueError("files must map names to lists of SHA-256 digests")
        except (OSError, ValueError, KeyError) as exc:
            raise ForeignFileError(
                f"{self.manifest} is not a report manifest deniednav wrote ({exc}); move it away, "
                "or choose another --out"
            ) from exc
        allowed = re.compile(rf"{re.escape(self.folder.name)}/[A-Za-z0-9_][A-Za-z0-9._-]*\.(svg|png)")
        for name in files:
            if name not in (self.name(self.html), self.name(self.markdown)) and not allowed.fullmatch(name):
                raise ForeignFileError(
                    f"{self.manifest} lists {name!r}, which is not a file of this report; move "
                    "the manifest away, or choose another --out"
                )
        return {str(k): list(v) for k, v in files.items()}

    def _write(self, files: dict[str, list[str]]) -> None:
        data = {"kind": KIND, "version": VERSION, "files": dict(sorted(files.items()))}
        write_bytes_atomic((json.dumps(data, indent=2) + "\n").encode(), self.manifest)


def _text_hash(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()

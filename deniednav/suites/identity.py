"""What a job's id hashes, and the identity file (``job.json``) that every job's directory holds.

A job's *identity* is the part of its resolved config that says what it computes: the values that differ from
their dataclass field defaults (recursively: :class:`TrainConfig`, :class:`EnvConfig`, the algorithm's params
class, :class:`Zone`, :class:`EvalSpec`), the required fields always, a custom map file's content hash in place of
its path, and :data:`BEHAVIOUR_VERSION`. Adding a field whose default keeps today's behaviour therefore keeps
every id; changing any value, or a map file's bytes, changes it. Moving a suite or a store keeps the ids (a map's
path is not hashed).

Each job writes ``job.json`` (its full id, kind, name, identity and resolved config, :data:`FORMAT_VERSION`) into
its directory once its output is whole; a directory counts as the job's output only if the id there is the job's.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from deniednav.agents.params import params_class
from deniednav.denial.shapes import Zone
from deniednav.envs.config import EnvConfig
from deniednav.evaluation.spec import EvalSpec
from deniednav.io import write_text_atomic
from deniednav.sim.maps import MapError, builtin_maps, resolve_map
from deniednav.validation import plain

BEHAVIOUR_VERSION = 1
"""Part of every job's identity. Bump it only when the meaning of a default changes (a field's default value, a
preset's or profile's value, a built-in map, what an effect does), so that every job runs again; adding a field
whose default keeps the old behaviour needs no bump."""
FORMAT_VERSION = 1
"""Of ``job.json`` and of the store layout (``store.yaml``'s ``format``); stores without it predate job identity
files and are migrated (:mod:`deniednav.suites.migrate`)."""
IDENTITY_FILE = "job.json"
"""The identity file of a job's directory."""
ID_LENGTH = 16
"""Hex digits of a job id (64 bits of the SHA-256)."""


def job_id(kind: str, content: Mapping[str, Any]) -> str:
    """The content hash of a job: SHA-256 of its kind and identity as canonical JSON (sorted keys, no spaces)."""
    text = json.dumps({"kind": kind, "config": content}, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:ID_LENGTH]


def map_identity(ref: str) -> str:
    """A built-in map's name, or ``sha256:<hex>`` of a map file's bytes (a ``MapError`` if it cannot be read)."""
    if ref in builtin_maps():
        return ref
    try:
        data = resolve_map(ref).read_bytes()
    except OSError as exc:
        raise MapError(f"map file {ref} cannot be read: {exc.strerror or exc}") from exc
    return f"sha256:{hashlib.sha256(data).hexdigest()}"


def is_map_file(ref: str | None) -> bool:
    """Whether ``ref`` names a map file (not a built-in map, not None)."""
    return ref is not None and ref not in builtin_maps()


@functools.cache
def field_defaults(cls: type) -> dict[str, Any]:
    """``{field: default as plain data}`` of a dataclass's fields that have a default (or a default factory)."""
    defaults = {}
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            defaults[f.name] = plain(f.default)
        elif f.default_factory is not dataclasses.MISSING:
            defaults[f.name] = plain(f.default_factory())
    return defaults


def without_defaults(data: Mapping[str, Any], cls: type) -> dict[str, Any]:
    """``data`` (plain) less the keys whose value equals ``cls``'s field default."""
    defaults = field_defaults(cls)
    return {k: v for k, v in plain(data).items() if k not in defaults or defaults[k] != v}


def env_identity(env: Mapping[str, Any]) -> dict[str, Any]:
    """An ``EnvConfig`` dict's identity: its map by name or content, its zones and itself without defaults."""
    values = dict(plain(env))
    if "map" in values:
        values["map"] = map_identity(values["map"])
    if values.get("zones"):
        values["zones"] = [without_defaults(z, Zone) for z in values["zones"]]
    return without_defaults(values, EnvConfig)


def train_identity(config: Mapping[str, Any]) -> dict[str, Any]:
    """What a training job's id hashes: ``TrainConfig.to_dict()`` (``out`` aside) without its defaults."""
    from deniednav.training.config import TrainConfig

    values = {k: v for k, v in plain(config).items() if k != "out"}
    values["env"] = env_identity(values["env"])
    values["params"] = without_defaults(values["params"], params_class(values["algo"]))
    return {**without_defaults(values, TrainConfig), "behaviour": BEHAVIOUR_VERSION}


def eval_identity(train: str, policy_id: str, spec: Mapping[str, Any], model: str) -> dict[str, Any]:
    """What an evaluation job's id hashes: its training job's id, policy id, model and spec without defaults."""
    values = dict(plain(spec))
    if is_map_file(values.get("map")):
        values["map"] = map_identity(values["map"])
    return {
        "train": train,
        "policy_id": policy_id,
        "model": model,
        "spec": without_defaults(values, EvalSpec),
        "behaviour": BEHAVIOUR_VERSION,
    }


def write_identity(
    out: Path, job_id_: str, kind: str, name: str, identity: Mapping[str, Any], config: Mapping[str, Any]
) -> None:
    """Write ``out/job.json`` atomically."""
    data = {
        "format": FORMAT_VERSION,
        "id": job_id_,
        "kind": kind,
        "name": name,
        "identity": dict(identity),
        "config": dict(config),
    }
    write_text_atomic(json.dumps(data, indent=2, sort_keys=True), Path(out) / IDENTITY_FILE)


def stored_id(out: Path) -> str | None:
    """The job id in ``out/job.json``; None if there is none or it is unreadable (the job then runs again)."""
    try:
        data = json.loads((Path(out) / IDENTITY_FILE).read_text())
    except (OSError, ValueError):
        return None
    value = data.get("id") if isinstance(data, dict) else None
    return value if isinstance(value, str) else None

"""Read an SB3 model file as data: its ``data`` JSON, its algorithm, and the objects that replace its pickles.

Stable-Baselines3 saves a model as a zip of PyTorch weights (``*.pth``, which it loads with
``torch.load(weights_only=True)``) and a ``data`` JSON of the algorithm's attributes. Attributes that JSON cannot
hold (the policy class, the spaces, the schedules, the action noise, the buffers' classes, the last observation,
...) are stored as ``{":serialized:": <base64 cloudpickle>}``, and ``BaseAlgorithm.load`` unpickles them: a crafted
file runs code. deniednav never lets it: every such entry is passed to ``load`` as a ``custom_objects`` value,
taken from a fresh model built from the run's ``config.yaml`` (the template), so ``json_to_data`` never calls
cloudpickle. An entry the template does not have is refused (:class:`~deniednav.trust.UntrustedFileError`).
See docs/security.md.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm

from deniednav.trust import UntrustedFileError

SERIALIZED = ":serialized:"
"""The key of a pickled entry in SB3's ``data`` JSON."""
WEIGHTS = "policy.pth"
"""The weights file every SB3 model zip holds."""


def read_model_data(path: Path) -> dict[str, Any]:
    """The ``data`` JSON of an SB3 model zip, read as plain JSON (nothing unpickled), with a clear error naming the
    file when it is missing, not a zip, truncated or emptied."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no model file at {path}")
    not_a_model = f"{path} is not a saved SB3 model"
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{not_a_model} (not a zip archive): the file is corrupt or truncated")
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            missing = sorted({"data", WEIGHTS} - names)
            if missing:
                raise ValueError(
                    f"{not_a_model}: the archive lacks {missing} (it is truncated, emptied or was "
                    f"written by another program)"
                )
            text = archive.read("data").decode()
    except (zipfile.BadZipFile, EOFError, OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{not_a_model}: the archive is corrupt ({exc})") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{not_a_model}: its 'data' entry is not JSON ({exc})") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{not_a_model}: its 'data' entry is a JSON {type(data).__name__}, not an object")
    return data


def serialized_keys(data: dict[str, Any]) -> list[str]:
    """The keys of ``data`` whose value SB3 would unpickle."""
    return [key for key, value in data.items() if isinstance(value, dict) and SERIALIZED in value]


def saved_algorithm(data: dict[str, Any]) -> str | None:
    """The deniednav algorithm a model's ``data`` belongs to (``td3``, ``ppo``, ``recurrent_ppo``), judged from
    keys only that algorithm saves and from the module of its policy class (read as text, not unpickled); None
    when it is none of them."""
    policy = data.get("policy_class")
    module = policy.get("__module__", "") if isinstance(policy, dict) else ""
    if "policy_delay" in data and "target_policy_noise" in data:
        return "td3"
    if "clip_range" in data and "n_epochs" in data:
        return "recurrent_ppo" if str(module).startswith("sb3_contrib.common.recurrent") else "ppo"
    return None


def check_algorithm(path: Path, data: dict[str, Any], algo: str) -> None:
    """A clear error naming both algorithms when the model file is not one of ``algo``."""
    saved = saved_algorithm(data)
    if saved == algo:
        return
    held = f"a {saved} model" if saved else "a model of none of td3, ppo and recurrent_ppo"
    raise ValueError(
        f"{path} holds {held}, but the run is {algo}: pick a {algo} model file (or a run of the "
        f"algorithm this file was trained with)"
    )


def save_keys(model: BaseAlgorithm) -> set[str]:
    """The attributes ``model.save`` writes to ``data`` (SB3's ``BaseAlgorithm.save``: every attribute but the
    excluded ones and those saved as PyTorch weights)."""
    exclude = set(model._excluded_save_params())
    state_dicts, torch_variables = model._get_torch_save_params()
    exclude.update(name.split(".")[0] for name in (*state_dicts, *torch_variables))
    return set(model.__dict__) - exclude


def custom_objects(path: Path, data: dict[str, Any], template: BaseAlgorithm) -> dict[str, Any]:
    """For every pickled entry of ``data``, the template's value of that attribute; an entry the template does
    not save is refused with :class:`UntrustedFileError` (it cannot be rebuilt, only unpickled)."""
    known = save_keys(template)
    unknown = [key for key in serialized_keys(data) if key not in known]
    if unknown:
        raise UntrustedFileError(
            path, f"pickled entries {unknown} that deniednav cannot rebuild from the run's config.yaml"
        )
    return {key: getattr(template, key) for key in serialized_keys(data)}

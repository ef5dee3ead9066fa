"""Any keyword of a Stable-Baselines3 algorithm or of its policy, beyond deniednav's typed hyper-parameters.

``--hp use_sde=true``, ``--hp target_kl=0.01`` or ``--hp "policy_kwargs={log_std_init: -1, ortho_init: false}"``
name keywords of ``stable_baselines3.PPO`` (``TD3``, ``sb3_contrib.RecurrentPPO``) and of its policy class. They
are checked against the real ``__init__`` signatures of those classes, so what SB3 takes is what deniednav takes,
and kept as plain data (``SB3Params.sb3_kwargs``), so that ``config.yaml`` stays data: a class is named by an
allowlisted name (``activation_fn: tanh``), never imported from a config. Keywords that deniednav sets itself
(the environment, the policy, the seed, the logs) are refused with the flag to use instead.
"""

from __future__ import annotations

import copy
import difflib
import inspect
import math
import types
import typing
from collections.abc import Collection, Mapping
from typing import Any

from deniednav.validation import plain_scalar

ACTIVATIONS = {
    "tanh": "Tanh",
    "relu": "ReLU",
    "elu": "ELU",
    "leaky_relu": "LeakyReLU",
    "gelu": "GELU",
    "silu": "SiLU",
    "selu": "SELU",
    "mish": "Mish",
    "softplus": "Softplus",
    "sigmoid": "Sigmoid",
}
"""``activation_fn`` by name: the ``torch.nn`` module each name stands for."""

POLICY = "policy_kwargs"
"""The keyword whose value is a mapping of the policy's keywords."""

_SET_BY_DENIEDNAV = {
    "policy": "deniednav picks the policy from --modality (MlpPolicy, CnnPolicy or MultiInputPolicy, their Lstm "
    "versions for recurrent_ppo)",
    "env": "the environment comes from the environment flags (--modality, --lidar-zone, ...)",
    "seed": "use --seed",
    "tensorboard_log": "TensorBoard logs go to the run directory's tb/ folder (--out)",
    "verbose": "deniednav reports progress itself (--no-progress to silence it)",
    "_init_setup_model": "it is internal to Stable-Baselines3",
    "action_noise": "use --hp action_noise_sigma=S (Gaussian noise of that std, 0 = none)",
    "observation_space": "Stable-Baselines3 sets it from the environment",
    "action_space": "Stable-Baselines3 sets it from the environment",
    "lr_schedule": "use --lr (or --hp learning_rate=...)",
    "features_extractor_class": "the modality picks it (the paper's CNN for camera, the fusion extractor for "
    "fusion); set its features_dim with policy_kwargs={features_extractor_kwargs: {features_dim: N}}",
    "optimizer_class": "deniednav trains with Adam; its settings go in policy_kwargs={optimizer_kwargs: {...}}",
}
"""Keywords deniednav sets itself, with what to use instead."""

_ADAM_SET = {"params": "it is the network's", "lr": "use --lr", "fused": "deniednav's lean learners use fused Adam"}
"""Adam keywords that ``optimizer_kwargs`` may not hold."""

_KIND_NAMES = {
    bool: "true or false",
    int: "an integer",
    float: "a number",
    str: "a string",
    type(None): "null",
    dict: "a mapping",
    list: "a list",
}
"""How an error names each plain-data type."""

_EXTRACTOR_KEYWORDS = ("features_dim",)
"""What the camera and fusion extractors of :mod:`deniednav.agents.features` take."""


def sb3_classes(algo: str) -> tuple[type, type]:
    """The Stable-Baselines3 (or sb3-contrib) algorithm class of ``algo`` and its policy class, whose signatures
    say what ``sb3_kwargs`` may hold (the Cnn and MultiInput policies take the same keywords)."""
    if algo == "td3":
        from stable_baselines3 import TD3
        from stable_baselines3.td3.policies import TD3Policy

        return TD3, TD3Policy
    if algo == "ppo":
        from stable_baselines3 import PPO
        from stable_baselines3.common.policies import ActorCriticPolicy

        return PPO, ActorCriticPolicy
    if algo == "recurrent_ppo":
        from sb3_contrib import RecurrentPPO
        from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

        return RecurrentPPO, RecurrentActorCriticPolicy
    raise ValueError(f"{algo!r} is not a Stable-Baselines3 algorithm (those are td3, ppo and recurrent_ppo)")


def keywords(cls: type) -> dict[str, Any]:
    """``{name: annotation}`` of the keyword parameters of ``cls.__init__`` (``Any`` where none is given)."""
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return {
        p.name: Any if p.annotation is inspect.Parameter.empty or isinstance(p.annotation, str) else p.annotation
        for p in inspect.signature(cls).parameters.values()  # the __init__ parameters, less self
        if p.name != "self" and p.kind in kinds
    }


def normalize(algo: str, values: Mapping[str, Any], fields: Collection[str], owner: str) -> dict[str, Any]:
    """``values`` as ``sb3_kwargs`` holds them: the algorithm's keywords, and its policy's under ``policy_kwargs``
    (a policy keyword given at the top is moved there), each checked against the signatures and kept as plain
    data, sorted by name. A ``ValueError`` names a keyword that is unknown (with close matches), set by
    deniednav, a field of ``owner`` (the params class, whose ``fields`` are set directly) or holding a value of
    the wrong kind."""
    if not isinstance(values, Mapping):
        raise ValueError(f"sb3_kwargs must be a mapping of keyword: value, got {values!r}")
    algo_cls, policy_cls = sb3_classes(algo)
    algo_keys, policy_keys = keywords(algo_cls), keywords(policy_cls)
    algo_name = f"{algo_cls.__module__.split('.')[0]}.{algo_cls.__name__}"
    top: dict[str, Any] = {}
    policy: dict[str, Any] = {}
    for key, value in values.items():
        key = str(key)
        if key == POLICY:
            if not isinstance(value, Mapping):
                raise ValueError(f"{POLICY} must be a mapping of {policy_cls.__name__} keywords, got {value!r}")
            policy.update({str(k): v for k, v in value.items()})
        elif key in algo_keys:
            top[key] = _checked(key, value, algo_keys[key], fields, owner)
        elif key in policy_keys:
            policy[key] = value
        else:
            allowed = {*fields, *_settable(algo_keys), *_settable(policy_keys), POLICY} - {"sb3_kwargs"}
            source = (
                f"the fields of {owner} and the keywords of {algo_name} and of its policy {policy_cls.__name__} "
                "(their __init__ signatures)"
            )
            raise ValueError(_unknown(f"{algo} hyper-parameter", key, allowed, source))
    on_policy = "use_sde" in algo_keys  # PPO and RecurrentPPO hand use_sde to their policy themselves
    for key, value in list(policy.items()):
        if key not in policy_keys:
            source = f"the keywords of {policy_cls.__name__}.__init__"
            raise ValueError(_unknown(f"{POLICY} keyword", key, _settable(policy_keys), source))
        if on_policy and key == "use_sde":
            raise ValueError(f"{POLICY}.use_sde is not allowed: use --hp use_sde=true ({algo} hands it over)")
        policy[key] = _checked(f"{POLICY}.{key}", value, policy_keys[key], fields, owner)
    if policy:
        top[POLICY] = dict(sorted(policy.items()))
    return dict(sorted(top.items()))


def resolve(sb3_kwargs: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The algorithm's keyword arguments and the policy's from normalized ``sb3_kwargs``: plain data, with
    ``activation_fn`` as the ``torch.nn`` class its name stands for."""
    from torch import nn

    values = copy.deepcopy(dict(sb3_kwargs))  # the model never shares a dict with the frozen params
    policy = values.pop(POLICY, {})
    if "activation_fn" in policy:
        policy["activation_fn"] = getattr(nn, ACTIVATIONS[policy["activation_fn"]])
    return values, policy


def _checked(name: str, value: Any, annotation: Any, fields: Collection[str], owner: str) -> Any:
    """``value`` of keyword ``name``, refused when deniednav sets it, when it is a field of ``owner``, when it is
    not plain data or when its kind is not what the annotation allows."""
    key = name.rpartition(".")[2]
    if key in fields:
        raise ValueError(f"{name} is a field of {owner}: set it directly, --hp {key}=...")
    if key in _SET_BY_DENIEDNAV:
        raise ValueError(f"{name} is set by deniednav: {_SET_BY_DENIEDNAV[key]}")
    value = _plain_copy(name, value)
    if key == "activation_fn":
        if value not in ACTIVATIONS:
            raise ValueError(f"{name} must name an activation, one of {sorted(ACTIVATIONS)}, got {value!r}")
        return value
    kinds = _plain_kinds(annotation)
    if not kinds or (value is not None and kinds == {type(None)}):
        what = "a class" if "type[" in str(annotation) else "an object"
        raise ValueError(
            f"{name} takes {what} ({annotation}), which a config cannot hold: a config is plain data, and "
            "deniednav never imports a name from it"
        )
    if not any(_is_kind(value, kind) for kind in kinds):
        allowed = " or ".join(sorted(_KIND_NAMES[k] for k in kinds))
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    if key == "optimizer_kwargs":
        _check_adam(name, value)
    if key == "features_extractor_kwargs":
        for extractor_key in value:
            if extractor_key not in _EXTRACTOR_KEYWORDS:
                source = "the keywords of deniednav's camera and fusion extractors (deniednav.agents.features)"
                raise ValueError(_unknown(name + " keyword", extractor_key, _EXTRACTOR_KEYWORDS, source))
    return value


def _check_adam(name: str, value: Mapping[str, Any]) -> None:
    """``optimizer_kwargs`` must be keywords of ``torch.optim.Adam``, the optimizer of every policy here."""
    from torch.optim import Adam

    allowed = set(inspect.signature(Adam.__init__).parameters) - {"self", *_ADAM_SET}
    for key in value:
        if key in _ADAM_SET:
            raise ValueError(f"{name}: {key} is not allowed there: {_ADAM_SET[key]}")
        if key not in allowed:
            raise ValueError(
                _unknown(name + " keyword", str(key), allowed, "the keywords of torch.optim.Adam.__init__")
            )


def _plain_kinds(annotation: Any) -> set[type]:
    """The plain-data types a parameter annotated ``annotation`` takes, ``{object}`` for ``Any``; empty when it
    takes only classes, functions or other objects, which a config cannot hold."""
    if annotation is Any:
        return {object}
    union = typing.get_origin(annotation) in (typing.Union, types.UnionType)
    kinds: set[type] = set()
    for member in typing.get_args(annotation) if union else (annotation,):
        base = typing.get_origin(member) or member
        if base in (bool, int, float, str, type(None)):
            kinds.add(base)
        elif base in (dict, Mapping):
            kinds.add(dict)
        elif base in (list, tuple):
            kinds.add(list)  # YAML has lists, not tuples
    return kinds


def _is_kind(value: Any, kind: type) -> bool:
    if kind is object:
        return True
    if kind is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if kind is type(None):
        return value is None
    return isinstance(value, kind)


def _plain_copy(name: str, value: Any) -> Any:
    """``value`` as plain data: a number, bool, string, null, or a list or mapping (string keys) of them, all the
    way down (numpy scalars as the Python numbers they hold, tuples as lists); anything else is refused."""
    value = plain_scalar(value)
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number, got {value!r}")
        return value
    if isinstance(value, (list, tuple)):
        return [_plain_copy(name, item) for item in value]
    if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
        return {k: _plain_copy(f"{name}.{k}", v) for k, v in value.items()}
    raise ValueError(
        f"{name} must be plain data (a number, bool, string, null, or a list or mapping of them), got "
        f"{type(value).__name__} {value!r}"
    )


def _unknown(what: str, key: str, allowed: Collection[str], source: str) -> str:
    """The error of an unknown keyword: the close matches, then every allowed name and where they come from."""
    close = difflib.get_close_matches(key, sorted(allowed), n=3)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else "."
    return f"unknown {what} {key!r}{hint} Allowed are {source}: {sorted(allowed)}"


def _settable(keys: Mapping[str, Any]) -> set[str]:
    """The keywords a config may set: not set by deniednav, and taking some plain data besides null."""
    return {
        k
        for k, annotation in keys.items()
        if k not in _SET_BY_DENIEDNAV and (k == "activation_fn" or _plain_kinds(annotation) - {type(None)})
    }

"""The extra sheeprl options a DreamerV3 run accepts (``DreamerV3Params.sheeprl``, docs/security.md).

They come from suite files, ``--sheeprl`` and a run's ``config.yaml``, and go to Hydra's compose of sheeprl's
configuration, from which sheeprl instantiates objects (``hydra.utils.instantiate``, ``get_class``). An option
could therefore name code to run: a node with ``_target_``, a class path, an interpolation whose resolver calls
code. So an option is data only when :func:`check_options` accepts it: one ``KEY=VALUE`` override, parsed by
Hydra's own override parser, whose ``KEY`` is on :data:`ALLOWED` (numbers, switches and names of sheeprl's
DreamerV3 recipe that a researcher tunes, never a class, a target, a path or a key deniednav sets) and whose
``VALUE`` is a plain scalar or a list of scalars without ``${...}``.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any, NoReturn

OWNED = {
    "seed": "--seed",
    "algo.total_steps": "--steps",
    "algo.per_rank_batch_size": "batch_size",
    "algo.per_rank_sequence_length": "sequence_length",
    "algo.replay_ratio": "replay_ratio",
    "algo.learning_starts": "learning_starts",
    "algo.gamma": "gamma",
    "algo.horizon": "horizon",
    "algo.world_model.optimizer.lr": "learning_rate",
    "algo.actor.optimizer.lr": "actor_lr",
    "algo.critic.optimizer.lr": "critic_lr",
    "algo.cnn_keys": "--modality",
    "algo.mlp_keys": "--modality",
    "algo.name": "--algo",
    "algo.run_test": None,
    "algo.normalize_actions": None,
    "buffer.size": "buffer_size",
    "buffer.checkpoint": None,
    "buffer.memmap": None,
    "fabric._target_": None,
    "env": "the environment flags",
    "checkpoint": "--checkpoint-every",
    "fabric.accelerator": "--device",
    "fabric.devices": "--device",
    "fabric.callbacks": None,
    "log_root": "--out",
    "root_dir": "--out",
    "run_name": "--out",
    "exp": None,
    "model_manager": None,
}
"""sheeprl keys deniednav sets, with the deniednav option that sets each (``None``: fixed by deniednav)."""

_SIZES = ("mlp_layers", "dense_units")
_OPTIMIZER = ("eps", "weight_decay", "betas", "fused")  # the learning rates are deniednav's fields
ALLOWED: frozenset[str] = frozenset(
    {
        # PyTorch's numerics and determinism
        "float32_matmul_precision",
        "torch_use_deterministic_algorithms",
        "torch_backends_cudnn_benchmark",
        "torch_backends_cudnn_deterministic",
        "cublas_workspace_config",
        "fabric.precision",
        # the recipe
        "algo.lmbda",
        "algo.per_rank_pretrain_steps",
        "algo.unimix",
        "algo.hafner_initialization",
        "algo.dense_units",
        "algo.mlp_layers",
        "algo.compile.enabled",
        "algo.compile.mode",
        "algo.compile.player",
        "algo.cnn_layer_norm.kw.eps",
        "algo.mlp_layer_norm.kw.eps",
        # the world model
        *(
            f"algo.world_model.{k}"
            for k in (
                "discrete_size",
                "stochastic_size",
                "kl_dynamic",
                "kl_representation",
                "kl_free_nats",
                "kl_regularizer",
                "continue_scale_factor",
                "clip_gradients",
                "decoupled_rssm",
                "learnable_initial_recurrent_state",
                "encoder.cnn_channels_multiplier",
                "recurrent_model.recurrent_state_size",
                "recurrent_model.dense_units",
                "transition_model.hidden_size",
                "representation_model.hidden_size",
                "observation_model.cnn_channels_multiplier",
                "reward_model.bins",
                "discount_model.learnable",
                *(
                    f"{part}.{size}"
                    for part in ("encoder", "observation_model", "reward_model", "discount_model")
                    for size in _SIZES
                ),
            )
        ),
        # the actor and the critic
        *(
            f"algo.actor.{k}"
            for k in (
                "ent_coef",
                "objective_mix",
                "min_std",
                "max_std",
                "init_std",
                "clip_gradients",
                "unimix",
                "action_clip",
                "moments.decay",
                "moments.max",
                "moments.percentile.low",
                "moments.percentile.high",
                *_SIZES,
            )
        ),
        *(
            f"algo.critic.{k}"
            for k in ("per_rank_target_network_update_freq", "tau", "bins", "clip_gradients", *_SIZES)
        ),
        *(f"algo.{part}.optimizer.{k}" for part in ("world_model", "actor", "critic") for k in _OPTIMIZER),
        # the replay buffer's sampling, the action distribution, the logging
        "buffer.validate_args",
        "buffer.from_numpy",
        "buffer.online",
        "distribution.type",
        "distribution.validate_args",
        "metric.log_every",
        "metric.disable_timer",
        "metric.log_level",
        "metric.sync_on_compute",
    }
)
"""The sheeprl keys an extra option may set. Left out on purpose: every ``_target_`` and class path (``algo.actor.cls``,
``algo.dense_act``, ``algo.*_layer_norm.cls``, the optimisers', loggers' and metrics' targets), every path
(``buffer.memmap_dir``, the logger's directories), ``dry_run`` and ``num_threads`` (deniednav's ``--threads``),
the distribution strategy, and :data:`OWNED`."""

SPECIAL_KEYS = ("_target_", "_partial_", "_args_", "_recursive_", "_convert_")
"""Hydra's instantiation keys: a node holding one is an object Hydra builds, i.e. code."""


def check_options(options: Sequence[str]) -> None:
    """Refuse every extra sheeprl option that is not one allowed ``KEY=VALUE`` with a plain value (the module's
    docstring), with a ``ValueError`` naming the option and what is allowed."""
    for option in options:
        check_option(option)


def check_option(option: str) -> None:
    """:func:`check_options` for one option."""
    override = _parse(option)
    key = override.key_or_group
    if override.is_delete():
        _refuse(option, "it deletes a node (~); options may only set values")
    if override.package is not None:
        _refuse(option, "it names a package (@); options may only set values")
    for owned, instead in OWNED.items():
        if key == owned or key.startswith(owned + "."):
            how = (
                "deniednav fixes it"
                if instead is None
                else f"set it with {instead}"
                if instead.startswith(("-", "the"))
                else f"set it with --hp {instead}=VALUE"
            )
            raise ValueError(f"sheeprl option {option!r}: deniednav sets {owned!r} itself ({how})")
    if any(part in SPECIAL_KEYS for part in key.split(".")):
        _refuse(option, f"{key!r} is a Hydra instantiation key, which makes sheeprl run code")
    from hydra.core.override_parser.types import ValueType

    if override.value_type != ValueType.ELEMENT:
        _refuse(option, "its value is a sweep; options take one value")
    _check_value(option, override.value())
    if key not in ALLOWED:
        near = difflib.get_close_matches(key, ALLOWED, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        new = override.is_add() or override.is_force_add()
        _refuse(
            option,
            f"{key!r} is not on deniednav's allowlist of sheeprl keys"
            f"{' (a new node, + or ++, is refused outside it)' if new else ''}{hint}",
        )


def _check_value(option: str, value: Any, nested: bool = False) -> None:
    """A scalar (number, bool, null, string without ``${``) or, at the top, a list of scalars."""
    if isinstance(value, dict):
        special = [k for k in value if str(k) in SPECIAL_KEYS]
        what = f"a node with {special[0]!r}, which makes sheeprl run code" if special else "a node (dict)"
        _refuse(option, f"its value is {what}")
    if isinstance(value, list):
        if nested:
            _refuse(option, "its value nests lists; options take a scalar or a list of scalars")
        for item in value:
            _check_value(option, item, nested=True)
    elif isinstance(value, str) and "${" in value:
        _refuse(option, "its value holds an interpolation ${...}, whose resolvers can run code")
    elif value is not None and not isinstance(value, (bool, int, float, str)):
        _refuse(option, f"its value is a {type(value).__name__}")


def _parse(option: str) -> Any:
    if not isinstance(option, str):
        _refuse(repr(option), "it is not a string KEY=VALUE")
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    try:
        (override,) = OverridesParser.create().parse_overrides([option])
    except HydraException as exc:
        _refuse(option, f"it is not a Hydra override KEY=VALUE ({str(exc).splitlines()[0]})")
    return override


def _refuse(option: str, why: str) -> NoReturn:
    raise ValueError(
        f"sheeprl option {option!r} is refused: {why}. An option is KEY=VALUE with KEY one of the sheeprl keys "
        "deniednav allows (deniednav.agents.dreamer.options.ALLOWED, listed in docs/dreamerv3.md) and VALUE a "
        "number, a bool, null, a string without ${...} or a list of them"
    )

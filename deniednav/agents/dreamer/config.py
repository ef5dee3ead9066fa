"""sheeprl's Hydra configuration of a DreamerV3 run, composed from deniednav's typed config.

The user never writes a sheeprl config: :func:`overrides` turns :class:`DreamerV3Params` and the task into
Hydra overrides of sheeprl's ``exp=dreamer_v3``, and :func:`compose` composes them with sheeprl's own config
files. Extra sheeprl options (``DreamerV3Params.sheeprl``) must pass :func:`check_options` (an allowlist of keys
with plain values, :mod:`deniednav.agents.dreamer.options`: no option names code to run), and are composed the same
way, so that a value sheeprl refuses is an error naming it before anything runs.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

from deniednav.agents.dreamer.options import check_options
from deniednav.agents.dreamer.requirement import sheeprl_version
from deniednav.agents.params import DreamerV3Params
from deniednav.envs.config import EnvConfig
from deniednav.envs.observations import IMAGE_KEY, VECTOR_KEY

SHEEPRL_ALGO = "dreamer_v3"
"""sheeprl's DreamerV3 of the 2023 paper (``dreamer_v3_5``, its Nature 2025 port, is not used)."""
SHEEPRL_EXP = "dreamer_v3"
"""The sheeprl experiment the configuration starts from: its default DreamerV3 recipe."""


def observation_keys(modality: str) -> tuple[list[str], list[str]]:
    """The CNN keys and the MLP keys of a modality's observation ``Dict``: the camera image under
    :data:`IMAGE_KEY` (sheeprl's CNN encoder and decoder), the 24-vector under :data:`VECTOR_KEY` (its MLP ones)."""
    return ([IMAGE_KEY] if modality != "lidar" else []), ([VECTOR_KEY] if modality != "camera" else [])


def compose_run(params: DreamerV3Params, env: EnvConfig, *, steps: int, seed: int, checkpoint_every: int) -> Any:
    """sheeprl's configuration of a run: deniednav's overrides, then the extra options ``params.sheeprl``."""
    return compose(overrides(params, env, steps=steps, seed=seed, checkpoint_every=checkpoint_every), params.sheeprl)


def overrides(params: DreamerV3Params, env: EnvConfig, *, steps: int, seed: int, checkpoint_every: int) -> list[str]:
    """deniednav's Hydra overrides of sheeprl's ``exp=dreamer_v3`` for a run (without ``params.sheeprl``)."""
    cnn, mlp = observation_keys(env.modality)
    height, width = env.image_shape
    if env.modality != "lidar" and (height != width or height < 8 or height & (height - 1)):
        raise ValueError(
            f"DreamerV3 needs square images with a power-of-two side >= 8 (64 in the paper), got "
            f"image_size={env.image_size!r}"
        )
    accelerator = "cuda" if params.device.startswith("cuda") else params.device
    devices = f"[{params.device.split(':')[1]}]" if ":" in params.device else "1"
    return [
        f"exp={SHEEPRL_EXP}",
        f"algo={SHEEPRL_ALGO}_{params.size}",
        "env=dummy",
        f"seed={seed}",
        f"algo.total_steps={steps}",
        f"algo.per_rank_batch_size={params.batch_size}",
        f"algo.per_rank_sequence_length={params.sequence_length}",
        f"algo.replay_ratio={params.replay_ratio}",
        f"algo.learning_starts={params.learning_starts}",
        f"algo.gamma={params.gamma}",
        f"algo.horizon={params.horizon}",
        f"algo.world_model.optimizer.lr={params.learning_rate}",
        f"algo.actor.optimizer.lr={params.actor_lr}",
        f"algo.critic.optimizer.lr={params.critic_lr}",
        f"algo.cnn_keys.encoder=[{','.join(cnn)}]",
        f"algo.cnn_keys.decoder=[{','.join(cnn)}]",
        f"algo.mlp_keys.encoder=[{','.join(mlp)}]",
        f"algo.mlp_keys.decoder=[{','.join(mlp)}]",
        "algo.run_test=False",
        f"env.id=deniednav_{env.modality}",
        f"env.num_envs={params.n_envs}",
        f"env.screen_size={height if env.modality != 'lidar' else 64}",
        "env.sync_env=True",
        "env.capture_video=False",
        "env.max_episode_steps=null",
        "env.frame_stack=1",
        "env.action_repeat=1",
        f"buffer.size={params.buffer_size}",
        "buffer.memmap=False",
        "buffer.checkpoint=True",
        f"checkpoint.every={checkpoint_every}",
        "checkpoint.save_last=True",
        "checkpoint.keep_last=null",
        f"fabric.accelerator={accelerator}",
        f"fabric.devices={devices}",
        "model_manager.disabled=True",
    ]


def compose(options: Sequence[str], extra: Sequence[str] = ()) -> Any:
    """sheeprl's configuration with ``options`` and then ``extra`` applied; an ``extra`` option that
    :func:`check_options` refuses, or that sheeprl does not know, is a ``ValueError`` naming it. Values are checked
    by :func:`resolve`."""
    check_options(extra)
    sheeprl_version()
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    errors = (HydraException, OmegaConfBaseException)
    with initialize_config_module(config_module="sheeprl.configs", version_base="1.3"):
        try:
            return hydra_compose(config_name="config", overrides=[*options, *extra])
        except errors as exc:
            bad = []
            for option in extra:  # the culprits: the extra options that fail on their own
                try:
                    hydra_compose(config_name="config", overrides=[*options, option])
                except errors:
                    bad.append(option)
            named = f"sheeprl does not know {bad}" if bad else "sheeprl rejected the configuration"
            raise ValueError(f"{named}: {str(exc).splitlines()[0]}") from exc


def resolve(cfg: Any) -> dict[str, Any]:
    """The composed configuration as plain data, interpolations resolved, checked by sheeprl's ``check_configs``
    (what its command line does before it runs); a broken value is a ``ValueError``."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException
    from sheeprl.cli import check_configs
    from sheeprl.utils.utils import dotdict

    try:
        resolved = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    except OmegaConfBaseException as exc:
        raise ValueError(f"the sheeprl configuration does not resolve: {str(exc).splitlines()[0]}") from exc
    assert isinstance(resolved, dict)
    check_configs(dotdict(copy.deepcopy(resolved)))
    return resolved  # type: ignore[return-value]

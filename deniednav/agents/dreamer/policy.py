"""A trained sheeprl DreamerV3 behind SB3's ``predict``, so that the evaluation protocol runs it like any policy.

The player's world-model state (recurrent state, stochastic state, last action) is carried across steps inside
the policy, one row per environment of the batch; ``episode_start`` resets the rows of the episodes that begin,
and a call with ``state=None`` (the first of a rollout) resets them all. Actions come out of the actor in
``[-1, 1]`` and are rescaled to the environment's bounds, as sheeprl's ``NormalizeAction`` does in training.

Deterministic acting takes the mode of the posterior where sheeprl's player samples it, and the median of the
actor's distribution (``tanh`` of its Normal's mean) where sheeprl's greedy action is the likeliest of 100 samples
(the actor's forward still draws one sample, inside a forked random stream that is then dropped): the
policy is then a function of the observations, and an evaluation's records do not depend on the number of
environments or on PyTorch's random stream. Stochastic acting is sheeprl's player step as it trains.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from deniednav.agents.dreamer.config import observation_keys
from deniednav.agents.dreamer.env import DictObservation, make_env, sheeprl_observation_space
from deniednav.agents.dreamer.files import load_checkpoint
from deniednav.agents.dreamer.requirement import sheeprl_version
from deniednav.envs.config import EnvConfig
from deniednav.envs.layout import channels_first
from deniednav.envs.observations import observation_space
from deniednav.envs.vector_env import ACTION_LOW
from deniednav.trust import UntrustedFileError

CODE_REFERENCES = frozenset(
    {
        "torch.nn.SiLU",
        "torch.optim.Adam",
        "sheeprl.models.models.LayerNorm",
        "sheeprl.models.models.LayerNormChannelLast",
        "sheeprl.algos.dreamer_v3.agent.Actor",
    }
)
"""The classes a run's ``sheeprl.yaml`` may name for its networks: those of sheeprl's DreamerV3 recipe, which
:data:`~deniednav.agents.dreamer.options.ALLOWED` does not let an option change."""
LAYOUT_KEY = "deniednav"
"""The entry of a checkpoint that names the observation layout it was trained on."""


def observation_layout(config: EnvConfig) -> dict[str, Any]:
    """What a checkpoint must match to act in ``config``: the modality and, with a camera, the image shape."""
    shape = None if config.modality == "lidar" else list(config.image_shape)
    return {"modality": config.modality, "image_shape": shape}


class DreamerV3Policy:
    """SB3's ``predict`` over a sheeprl ``PlayerDV3``. Stateful: one rollout at a time per policy object."""

    def __init__(self, player: Any, fabric: Any, config: EnvConfig) -> None:
        from sheeprl.envs.wrappers import NormalizeAction

        self.player, self.fabric, self.config = player, fabric, config
        self.observation_space = channels_first(observation_space(config))
        self.cnn_keys, self.mlp_keys = observation_keys(config.modality)
        env = make_env(config)
        self._normalize = NormalizeAction(env)  # the rescaling of training, applied to the batch
        env.close()

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray, Any]:
        """Actions for a batch of observations in SB3's layout; the returned state is the batch size."""
        import torch
        from sheeprl.algos.dreamer_v3.utils import prepare_obs

        obs = self._named(observation)
        n = len(next(iter(obs.values())))
        with torch.inference_mode():
            if state is None or self.player.num_envs != n:
                self.player.num_envs = n
                self.player.init_states()
            elif episode_start is not None and np.any(episode_start):
                self.player.init_states(np.flatnonzero(episode_start).tolist())
            torch_obs = prepare_obs(self.fabric, obs, cnn_keys=self.cnn_keys, num_envs=n)
            actions = self._mode_step(torch_obs) if deterministic else self.player.get_actions(torch_obs)
            normalized = torch.cat(actions, -1).reshape(n, -1).cpu().numpy()
        return self._normalize.action(normalized), n

    def _mode_step(self, obs: dict[str, Any]) -> Any:
        """sheeprl's ``PlayerDV3.get_actions`` with the posterior's mode and the actor's median, not samples."""
        import torch
        from sheeprl.algos.dreamer_v2.utils import compute_stochastic_state
        from sheeprl.algos.dreamer_v3.agent import clip_actions
        from torch.distributions import TransformedDistribution

        player, rssm = self.player, self.player.rssm
        embedded = player.encoder(obs)
        player.recurrent_state = rssm.recurrent_model(
            torch.cat((player.stochastic_state, player.actions), -1), player.recurrent_state
        )
        features = embedded if player.decoupled_rssm else torch.cat((player.recurrent_state, embedded), -1)
        logits = rssm._uniform_mix(rssm.representation_model(features))
        stochastic = compute_stochastic_state(logits, discrete=rssm.discrete, sample=False)
        player.stochastic_state = stochastic.view(*stochastic.shape[:-2], player.stochastic_size * player.discrete_size)
        latent = torch.cat((player.stochastic_state, player.recurrent_state), -1)
        with torch.random.fork_rng(devices=[self.fabric.device] if self.fabric.device.type == "cuda" else []):
            _, (distribution,) = player.actor(latent, False)  # the wrapped forward: Fabric's precision applies
        base: Any = distribution.base_dist  # Independent(Normal) or Independent(TransformedDistribution(Normal, tanh))
        normal: Any = base.base_dist if isinstance(base, TransformedDistribution) else base
        median = torch.tanh(normal.loc) if normal is not base else normal.loc
        player.actions = clip_actions(median, player.actor._action_clip)
        return [player.actions]

    def _named(self, observation: Any) -> dict[str, np.ndarray]:
        if isinstance(observation, dict):
            return {k: np.asarray(v) for k, v in observation.items()}
        key = DictObservation.key_of(self.config.modality)
        assert key is not None  # fusion observations are dicts
        return {key: np.asarray(observation)}


def policy_from_state(
    state: dict[str, Any], sheeprl_config: dict[str, Any], config: EnvConfig, device: str = "auto"
) -> DreamerV3Policy:
    """The policy of a checkpoint's state (``world_model`` and ``actor``), built as the run built it."""
    sheeprl_version()
    from lightning import Fabric
    from sheeprl.algos.dreamer_v3.agent import build_agent
    from sheeprl.utils.utils import dotdict

    cfg = dotdict(sheeprl_config)
    cfg.env.num_envs = 1
    cfg.algo.compile.enabled = False
    accelerator = "cuda" if device.startswith("cuda") else device
    fabric = Fabric(
        accelerator=accelerator,
        devices=[int(device.split(":")[1])] if ":" in device else 1,
        precision=cfg.fabric.precision,
    )
    try:
        _, _, _, _, player = build_agent(
            fabric, ACTION_LOW.shape, True, cfg, sheeprl_observation_space(config), state["world_model"], state["actor"]
        )
    except (KeyError, RuntimeError) as exc:
        raise ValueError(
            f"the checkpoint does not fit a DreamerV3 on {_describe(observation_layout(config))}: "
            f"{str(exc).splitlines()[0]}"
        ) from exc
    return DreamerV3Policy(player, fabric, config)


def load_policy(
    path: Path | str, config: EnvConfig, sheeprl_config: Path | str, device: str = "auto", *, trusted: bool = False
) -> DreamerV3Policy:
    """Load a DreamerV3 checkpoint (``model.ckpt``, ``best_model.ckpt`` or ``final_model.ckpt``) trained on
    ``config``'s observations, with the run's composed sheeprl configuration (``sheeprl.yaml``). Neither runs code
    from its file unless ``trusted`` (:func:`read_checkpoint`, :func:`check_code_references`)."""
    state = read_checkpoint(path, config, trusted=trusted)
    cfg = yaml.safe_load(Path(sheeprl_config).read_text())
    if not trusted:
        check_code_references(cfg, sheeprl_config)
    return policy_from_state(state, cfg, config, device)


def check_code_references(cfg: Any, path: Path | str) -> None:
    """Refuse a ``sheeprl.yaml`` whose networks name classes deniednav's configuration never names (sheeprl's
    ``build_agent`` locates every ``cls``, ``_target_`` and ``*_act`` of ``algo`` and calls it with the file's
    arguments), or that holds an interpolation ``${...}`` anywhere (deniednav writes the file resolved; an
    OmegaConf resolver such as ``oc.create`` builds ``_target_`` nodes); both are
    :class:`~deniednav.trust.UntrustedFileError`."""
    algo = cfg.get("algo") if isinstance(cfg, dict) else None
    if not isinstance(algo, dict):
        raise ValueError(f"{path} is not a sheeprl configuration: it has no algo section")
    stack: list[tuple[str, Any]] = [("", cfg)]
    while stack:
        where, node = stack.pop()
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for key, value in items:
            name = f"{where}.{key}" if where else str(key)
            if isinstance(value, (dict, list)):
                stack.append((name, value))
            elif isinstance(value, str) and "${" in value:  # deniednav writes it resolved: OmegaConf would run it
                raise UntrustedFileError(path, f"{name}: {value!r}, an interpolation (OmegaConf resolvers run code)")
            elif (
                name.startswith("algo.")
                and (key in ("cls", "_target_") or str(key).endswith("_act"))
                and value not in CODE_REFERENCES
            ):
                raise UntrustedFileError(path, f"{name}: {value!r}, a class to build that deniednav does not name")


def read_checkpoint(path: Path | str, config: EnvConfig, *, trusted: bool = False) -> dict[str, Any]:
    """A DreamerV3 checkpoint's contents, loaded with ``weights_only=True``, with a clear error when the file is
    missing, corrupt, not a DreamerV3 checkpoint, or trained on observations other than ``config``'s. A file that
    names other Python objects than tensors is an :class:`~deniednav.trust.UntrustedFileError`, loaded as a pickle
    only if ``trusted``."""
    sheeprl_version()
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no DreamerV3 checkpoint at {path}")
    try:
        state = load_checkpoint(path, trusted=trusted)
    except UntrustedFileError:
        raise
    except Exception as exc:  # torch.load raises many kinds on a corrupt or foreign file
        raise ValueError(f"{path} is not a DreamerV3 checkpoint (it cannot be read: {exc})") from exc
    if not isinstance(state, dict) or not {"world_model", "actor"} <= set(state):
        raise ValueError(f"{path} is not a DreamerV3 checkpoint: it has no world_model and actor")
    wanted, saved = observation_layout(config), state.get(LAYOUT_KEY)
    if saved is not None and saved != wanted:
        raise ValueError(f"{path} was trained on {_describe(saved)}; it cannot act on {_describe(wanted)}")
    return state


def _describe(layout: dict[str, Any]) -> str:
    shape = layout.get("image_shape")
    return f"{layout.get('modality')!r} observations" + (f" with {shape[0]}x{shape[1]} images" if shape else "")

"""Hyper-parameters of each algorithm as typed, frozen dataclasses. Defaults are the libraries' own.

A preset (:mod:`deniednav.experiments.presets`) is a named overlay on these; any field can then be overridden
by name, and an unknown name is an error that lists the allowed ones.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from typing import Any

from deniednav.validation import check_fields, is_number


@dataclass(frozen=True)
class AlgoParams:
    """What every algorithm has."""

    learning_rate: float = 3e-4
    """Adam step size, constant over training."""
    n_envs: int = 1
    """Robots simulated side by side in the one batched environment."""
    gamma: float = 0.99
    """Discount factor per step."""
    device: str = "auto"
    """PyTorch device: ``auto`` (CUDA when present), ``cpu`` or ``cuda``."""

    def __post_init__(self) -> None:
        _positive(self, "learning_rate", float)
        _positive(self, "n_envs", int)
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma!r}")
        if self.device not in ("auto", "cpu", "cuda") and not self.device.startswith("cuda:"):
            raise ValueError(f"device={self.device!r} is not allowed; choose 'auto', 'cpu', 'cuda' or 'cuda:N'")


@dataclass(frozen=True)
class SB3Params(AlgoParams):
    """What the Stable-Baselines3 algorithms have."""

    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer widths of the actor and of the critic MLPs (after the CNN for images)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.net_arch or any(isinstance(n, bool) or not isinstance(n, int) or n < 1 for n in self.net_arch):
            raise ValueError(f"net_arch must be a non-empty tuple of positive ints, got {self.net_arch!r}")


@dataclass(frozen=True)
class PPOParams(SB3Params):
    """Stable-Baselines3 ``PPO``."""

    n_steps: int = 2048
    """Steps per environment in each rollout; a rollout is ``n_steps * n_envs`` transitions."""
    batch_size: int = 64
    """Minibatch size [transitions]."""
    n_epochs: int = 10
    """Passes over each rollout."""
    gae_lambda: float = 0.95
    """GAE bias-variance trade-off."""
    clip_range: float = 0.2
    """PPO's probability-ratio clip."""
    ent_coef: float = 0.0
    """Entropy bonus weight."""
    vf_coef: float = 0.5
    """Value loss weight."""
    max_grad_norm: float = 0.5
    """Gradient clipping norm."""

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("n_steps", "batch_size", "n_epochs"):
            _positive(self, name, int)
        for name in ("gae_lambda", "clip_range", "max_grad_norm"):
            _positive(self, name, float)
        for name in ("ent_coef", "vf_coef"):
            _non_negative(self, name)


@dataclass(frozen=True)
class RecurrentPPOParams(PPOParams):
    """sb3-contrib ``RecurrentPPO``: PPO with an LSTM before the actor-critic MLP."""

    lstm_hidden_size: int = 256
    """Units of each LSTM layer."""
    n_lstm_layers: int = 1
    """Stacked LSTM layers."""
    enable_critic_lstm: bool = True
    """The critic has its own LSTM (otherwise it sees the features without memory)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive(self, "lstm_hidden_size", int)
        _positive(self, "n_lstm_layers", int)


@dataclass(frozen=True)
class TD3Params(SB3Params):
    """Stable-Baselines3 ``TD3``."""

    learning_rate: float = 1e-3
    """Adam step size of actor and critics, constant over training."""
    net_arch: tuple[int, ...] = (400, 300)
    """Hidden layer widths of the actor and of each critic (after the CNN for images)."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity [transitions]."""
    learning_starts: int = 100
    """Transitions collected with random actions before learning starts."""
    batch_size: int = 256
    """Minibatch size [transitions]."""
    tau: float = 0.005
    """Polyak coefficient of the target networks."""
    train_freq: int = 1
    """Collect this many steps of every environment between updates."""
    gradient_steps: int = 1
    """Gradient steps per update; -1 does as many as transitions were collected."""
    action_noise_sigma: float = 0.1
    """Std of the Gaussian exploration noise on each action [action units] (SB3 has none by default)."""
    policy_delay: int = 2
    """Critic updates per actor update."""
    target_policy_noise: float = 0.2
    """Std of the target policy smoothing noise."""
    target_noise_clip: float = 0.5
    """Clip of the target policy smoothing noise."""

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("buffer_size", "batch_size", "train_freq", "policy_delay"):
            _positive(self, name, int)
        if isinstance(self.gradient_steps, bool) or not isinstance(self.gradient_steps, int) or \
                not (self.gradient_steps >= 1 or self.gradient_steps == -1):  # fmt: skip
            raise ValueError(f"gradient_steps must be an integer >= 1 or -1, got {self.gradient_steps!r}")
        _non_negative(self, "learning_starts")
        _positive(self, "tau", float)
        for name in ("action_noise_sigma", "target_policy_noise", "target_noise_clip"):
            _non_negative(self, name)


DREAMER_SIZES = ("XS", "S", "M", "L", "XL")
"""sheeprl's DreamerV3 model sizes (``algo=dreamer_v3_<size>``), from about 8M to 200M parameters."""


@dataclass(frozen=True)
class DreamerV3Params(AlgoParams):
    """sheeprl ``dreamer_v3`` (DreamerV3, Hafner et al. 2023). The defaults are sheeprl's ``exp=dreamer_v3``."""

    learning_rate: float = 1e-4
    """Adam step size of the world model (``algo.world_model.optimizer.lr``)."""
    n_envs: int = 4
    """Environments played side by side (``env.num_envs``)."""
    gamma: float = 0.996996996996997
    """Discount factor per step (``algo.gamma``: DreamerV3's horizon of 333 steps)."""
    size: str = "S"
    """Model size, ``algo=dreamer_v3_<size>``: XS, S, M, L or XL."""
    actor_lr: float = 3e-5
    """Adam step size of the actor (``algo.actor.optimizer.lr``)."""
    critic_lr: float = 3e-5
    """Adam step size of the critic (``algo.critic.optimizer.lr``)."""
    replay_ratio: float = 1.0
    """Gradient steps per environment step (``algo.replay_ratio``)."""
    batch_size: int = 16
    """Sequences in each gradient step (``algo.per_rank_batch_size``)."""
    sequence_length: int = 64
    """Steps in each sequence (``algo.per_rank_sequence_length``)."""
    learning_starts: int = 1024
    """Environment steps of random actions before training starts (``algo.learning_starts``)."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity [steps] (``buffer.size``)."""
    horizon: int = 15
    """Imagination horizon of actor and critic [steps] (``algo.horizon``)."""
    sheeprl: tuple[str, ...] = ()
    """More sheeprl options as Hydra overrides, e.g. ``algo.world_model.kl_free_nats=0.5``."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.size not in DREAMER_SIZES:
            raise ValueError(f"size={self.size!r} is not a sheeprl DreamerV3 size; choose one of {list(DREAMER_SIZES)}")
        for name in ("actor_lr", "critic_lr", "replay_ratio"):
            _positive(self, name, float)
        for name in ("batch_size", "sequence_length", "buffer_size", "horizon"):
            _positive(self, name, int)
        _non_negative(self, "learning_starts")
        if isinstance(self.sheeprl, str) or any(not isinstance(o, str) or "=" not in o for o in self.sheeprl):
            raise ValueError(f"sheeprl must be a list of KEY=VALUE overrides, got {self.sheeprl!r}")
        if self.sheeprl and importlib.util.find_spec("hydra") is not None:  # without sheeprl's Hydra: at compose
            from deniednav.agents.dreamer.options import check_options  # an allowlist: no option names code to run

            check_options(self.sheeprl)


ALGORITHMS: dict[str, type[AlgoParams]] = {
    "td3": TD3Params, "ppo": PPOParams, "recurrent_ppo": RecurrentPPOParams, "dreamerv3": DreamerV3Params,
}  # fmt: skip
"""Every algorithm ``deniednav train`` knows, with its hyper-parameter class."""
SB3_ALGORITHMS = ("td3", "ppo", "recurrent_ppo")
"""The algorithms trained with Stable-Baselines3 / sb3-contrib (the others: ``dreamerv3``, with sheeprl)."""


def params_class(algo: str) -> type[AlgoParams]:
    """The hyper-parameter class of an algorithm, or a ``ValueError`` listing the known ones."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGORITHMS)}")
    return ALGORITHMS[algo]


def build_params(algo: str, values: dict[str, Any]) -> AlgoParams:
    """The algorithm's hyper-parameters from a mapping, naming any key the algorithm does not have."""
    cls = params_class(algo)
    check_fields(cls, values, f"{algo} hyper-parameter(s)")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    return cls(**values)


def _positive(obj: object, name: str, kind: type) -> None:
    value = getattr(obj, name)
    ok = not isinstance(value, bool) and isinstance(value, (int, float) if kind is float else int)
    if not ok or not math.isfinite(value) or value <= 0:
        what = "a positive integer" if kind is int else "a positive finite number"
        raise ValueError(f"{name} must be {what}, got {value!r}")


def _non_negative(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if not is_number(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")

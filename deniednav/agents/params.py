"""Hyper-parameters of each algorithm as typed, frozen dataclasses. Defaults are the libraries' own.

A preset (:mod:`deniednav.training.presets`) is a named overlay on these; any field can then be overridden
by name. For the Stable-Baselines3 algorithms, any other keyword of the SB3 class or of its policy is taken too
and kept, as plain data, in ``sb3_kwargs`` (checked against their signatures, :mod:`deniednav.agents.sb3_kwargs`);
an unknown name is an error that lists the close matches and the allowed ones.
"""

from __future__ import annotations

import dataclasses
import importlib.util
from dataclasses import dataclass, field
from typing import Any, ClassVar

from deniednav.envs.config import MAX_NUM_ENVS
from deniednav.validation import check_fields, check_integer, is_integer, is_number, plain_scalar

MAX_WIDTH = 16_384
"""Widest hidden layer, and most LSTM units."""
MAX_LAYERS = 16
"""Most hidden layers, and most stacked LSTM layers."""
MAX_COUNT = 1_000_000
"""Most steps per rollout, transitions per minibatch, passes, and steps between updates."""
MAX_BUFFER = 100_000_000
"""Largest replay buffer [transitions or steps]."""
MAX_LEARNING_STARTS = 1_000_000_000
"""Most steps of random actions before learning starts."""
MAX_SEQUENCE = 10_000
"""Most sequences per batch, steps per sequence and imagined steps (DreamerV3)."""
MAX_REPLAY_RATIO = 1_000.0
"""Most gradient steps per environment step (DreamerV3)."""


@dataclass(frozen=True)
class AlgoParams:
    """What every algorithm has."""

    learning_rate: float = 3e-4
    """Adam step size, constant over training."""
    n_envs: int = 1
    """Robots simulated side by side in the one batched environment, 1 to 10000."""
    gamma: float = 0.99
    """Discount factor per step."""
    device: str = "auto"
    """PyTorch device: ``auto`` (CUDA when present), ``cpu`` or ``cuda``."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # numpy scalars as Python numbers: params stay plain data
            value = getattr(self, f.name)
            plain = tuple(map(plain_scalar, value)) if isinstance(value, tuple) else plain_scalar(value)
            object.__setattr__(self, f.name, plain)
        _positive(self, "learning_rate", float)
        _positive(self, "n_envs", int, MAX_NUM_ENVS)
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma!r}")
        if self.device not in ("auto", "cpu", "cuda") and not self.device.startswith("cuda:"):
            raise ValueError(f"device={self.device!r} is not allowed; choose 'auto', 'cpu', 'cuda' or 'cuda:N'")


@dataclass(frozen=True)
class SB3Params(AlgoParams):
    """What the Stable-Baselines3 algorithms have."""

    algo: ClassVar[str] = ""
    """The algorithm's name in :data:`ALGORITHMS`, whose SB3 class and policy say what ``sb3_kwargs`` takes."""

    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer widths of the actor and of the critic MLPs (after the CNN for images): 1 to 16 layers of 1 to
    16384 units."""
    sb3_kwargs: dict[str, Any] = field(default_factory=dict, hash=False)
    """Any other keyword of the SB3 algorithm (``use_sde``, ``target_kl``, ...) and, under ``policy_kwargs``, of its
    policy (``log_std_init``, ``activation_fn`` by name, ...), as plain data; ``--hp KEY=VALUE`` puts them here."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.sb3_kwargs or not isinstance(self.sb3_kwargs, dict):
            from deniednav.agents.sb3_kwargs import normalize  # imports SB3: only when there is something to check

            fields = {f.name for f in dataclasses.fields(self)}
            object.__setattr__(self, "sb3_kwargs", normalize(self.algo, self.sb3_kwargs, fields, type(self).__name__))
        arch = self.net_arch
        if (
            not isinstance(arch, tuple)
            or not 1 <= len(arch) <= MAX_LAYERS
            or any(not is_integer(n) or not 1 <= n <= MAX_WIDTH for n in arch)
        ):
            raise ValueError(
                f"net_arch must be 1 to {MAX_LAYERS} layer widths, each an integer in [1, {MAX_WIDTH}], got {arch!r}"
            )


@dataclass(frozen=True)
class PPOParams(SB3Params):
    """Stable-Baselines3 ``PPO``."""

    algo: ClassVar[str] = "ppo"

    n_steps: int = 2048
    """Steps per environment in each rollout, up to 1000000; a rollout is ``n_steps * n_envs`` transitions."""
    batch_size: int = 64
    """Minibatch size [transitions], up to 1000000."""
    n_epochs: int = 10
    """Passes over each rollout, up to 1000000."""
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
            _positive(self, name, int, MAX_COUNT)
        for name in ("gae_lambda", "clip_range", "max_grad_norm"):
            _positive(self, name, float)
        for name in ("ent_coef", "vf_coef"):
            _non_negative(self, name)


@dataclass(frozen=True)
class RecurrentPPOParams(PPOParams):
    """sb3-contrib ``RecurrentPPO``: PPO with an LSTM before the actor-critic MLP."""

    algo: ClassVar[str] = "recurrent_ppo"

    lstm_hidden_size: int = 256
    """Units of each LSTM layer, up to 16384."""
    n_lstm_layers: int = 1
    """Stacked LSTM layers, up to 16."""
    enable_critic_lstm: bool = True
    """The critic has its own LSTM (otherwise it sees the features without memory)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive(self, "lstm_hidden_size", int, MAX_WIDTH)
        _positive(self, "n_lstm_layers", int, MAX_LAYERS)


@dataclass(frozen=True)
class TD3Params(SB3Params):
    """Stable-Baselines3 ``TD3``."""

    algo: ClassVar[str] = "td3"

    learning_rate: float = 1e-3
    """Adam step size of actor and critics, constant over training."""
    net_arch: tuple[int, ...] = (400, 300)
    """Hidden layer widths of the actor and of each critic (after the CNN for images)."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity [transitions], up to 100000000."""
    learning_starts: int = 100
    """Transitions collected with random actions before learning starts, up to 1000000000."""
    batch_size: int = 256
    """Minibatch size [transitions], up to 1000000."""
    tau: float = 0.005
    """Polyak coefficient of the target networks."""
    train_freq: int = 1
    """Collect this many steps of every environment between updates, up to 1000000."""
    gradient_steps: int = 1
    """Gradient steps per update, up to 1000000; -1 does as many as transitions were collected."""
    action_noise_sigma: float = 0.1
    """Std of the Gaussian exploration noise on each action [action units] (SB3 has none by default)."""
    policy_delay: int = 2
    """Critic updates per actor update, up to 1000000."""
    target_policy_noise: float = 0.2
    """Std of the target policy smoothing noise."""
    target_noise_clip: float = 0.5
    """Clip of the target policy smoothing noise."""

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive(self, "buffer_size", int, MAX_BUFFER)
        for name in ("batch_size", "train_freq", "policy_delay"):
            _positive(self, name, int, MAX_COUNT)
        steps = self.gradient_steps
        if not is_integer(steps) or not (1 <= steps <= MAX_COUNT or steps == -1):
            raise ValueError(f"gradient_steps must be an integer in [1, {MAX_COUNT}] or -1, got {steps!r}")
        check_integer("learning_starts", self.learning_starts, 0, MAX_LEARNING_STARTS)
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
    """Gradient steps per environment step (``algo.replay_ratio``), in (0, 1000]."""
    batch_size: int = 16
    """Sequences in each gradient step (``algo.per_rank_batch_size``), up to 10000."""
    sequence_length: int = 64
    """Steps in each sequence (``algo.per_rank_sequence_length``), up to 10000."""
    learning_starts: int = 1024
    """Environment steps of random actions before training starts (``algo.learning_starts``), up to 1000000000."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity [steps] (``buffer.size``), up to 100000000."""
    horizon: int = 15
    """Imagination horizon of actor and critic [steps] (``algo.horizon``), up to 10000."""
    sheeprl: tuple[str, ...] = ()
    """More sheeprl options as Hydra overrides, e.g. ``algo.world_model.kl_free_nats=0.5``."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.size not in DREAMER_SIZES:
            raise ValueError(f"size={self.size!r} is not a sheeprl DreamerV3 size; choose one of {list(DREAMER_SIZES)}")
        for name in ("actor_lr", "critic_lr"):
            _positive(self, name, float)
        _positive(self, "replay_ratio", float, MAX_REPLAY_RATIO)
        for name in ("batch_size", "sequence_length", "horizon"):
            _positive(self, name, int, MAX_SEQUENCE)
        _positive(self, "buffer_size", int, MAX_BUFFER)
        check_integer("learning_starts", self.learning_starts, 0, MAX_LEARNING_STARTS)
        if isinstance(self.sheeprl, str) or any(not isinstance(o, str) or "=" not in o for o in self.sheeprl):
            raise ValueError(f"sheeprl must be a list of KEY=VALUE overrides, got {self.sheeprl!r}")
        if self.sheeprl and importlib.util.find_spec("hydra") is not None:  # without sheeprl's Hydra: at compose
            from deniednav.agents.dreamer.options import check_options  # an allowlist: no option names code to run

            check_options(self.sheeprl)


ALGORITHMS: dict[str, type[AlgoParams]] = {
    "td3": TD3Params,
    "ppo": PPOParams,
    "recurrent_ppo": RecurrentPPOParams,
    "dreamerv3": DreamerV3Params,
}
"""Every algorithm ``deniednav train`` knows, with its hyper-parameter class."""
SB3_ALGORITHMS = ("td3", "ppo", "recurrent_ppo")
"""The algorithms trained with Stable-Baselines3 / sb3-contrib (the others: ``dreamerv3``, with sheeprl)."""


def params_class(algo: str) -> type[AlgoParams]:
    """The hyper-parameter class of an algorithm, or a ``ValueError`` listing the known ones."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGORITHMS)}")
    return ALGORITHMS[algo]


def build_params(algo: str, values: dict[str, Any]) -> AlgoParams:
    """The algorithm's hyper-parameters from a mapping. For the SB3 algorithms a key that is not a field goes to
    ``sb3_kwargs`` (over the ones ``values`` gives there), where it is checked against SB3's signatures; for
    DreamerV3 (whose sheeprl options go in ``sheeprl``) it is an error naming the allowed fields."""
    cls = params_class(algo)
    names = {f.name for f in dataclasses.fields(cls)}
    extra = {k: v for k, v in values.items() if k not in names}
    if algo not in SB3_ALGORITHMS:
        check_fields(cls, values, f"{algo} hyper-parameter(s)")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items() if k in names}
    if extra:
        given = values.get("sb3_kwargs") or {}
        if not isinstance(given, dict):
            raise ValueError(f"sb3_kwargs must be a mapping of keyword: value, got {given!r}")
        values["sb3_kwargs"] = {**given, **extra}
    return cls(**values)


def _positive(obj: object, name: str, kind: type, maximum: float | None = None) -> None:
    """``obj.name`` must be a positive integer (``kind`` int) or a positive finite number, at most ``maximum``."""
    value = getattr(obj, name)
    ok = is_integer(value) if kind is int else is_number(value)
    if not ok or value <= 0 or (maximum is not None and value > maximum):
        what = "a positive integer" if kind is int else "a positive finite number"
        limit = "" if maximum is None else f" <= {maximum:g}" if kind is float else f" <= {maximum}"
        raise ValueError(f"{name} must be {what}{limit}, got {value!r}")


def _non_negative(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if not is_number(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")

"""Named presets: overlays of hyper-parameters (and the image size) per algorithm and sensor kind, and a default
length, as data.

``paper`` is the paper's reference settings, one environment, 160 x 160 images, with PPO's Lidar rollout of
2048 steps that the paper's runs used (docs/fidelity.md). They were run on a
GPU. ``cpu`` is not the paper's: the same algorithms with batched environments, smaller batches and fewer
gradient steps, and 64 x 64 images, so that a run trains in minutes on a laptop CPU. ``smoke`` is tiny networks
and 32 x 32 images, to check that a pipeline runs end to end in seconds; it learns nothing.

DreamerV3's ``paper`` is sheeprl's default recipe, ``exp=dreamer_v3``, untouched (size S, replay ratio 1,
16 sequences of 64 steps, 4 environments) with 64 x 64 images, as the paper asks ("the library's default model
and hyper-parameters, no tuning"), and the random goal of the paper's DreamerV3 camera runs. Its ``cpu`` is the
smallest size, XS, with a replay ratio of 0.1 and 8 sequences of 32 steps.

Keys are ``(algorithm, sensor kind)``, where the kind is ``vector`` for the Lidar modality and ``image`` for
the camera and fusion modalities (both go through the paper's CNN). Every value is validated against the
algorithm's dataclass in :mod:`deniednav.agents.params` when a config is built.

Each preset also says how long a run trains when no length is given (:data:`PRESET_STEPS`): ``smoke`` 512 steps,
``paper`` the paper's 500k, ``cpu`` what each algorithm needed to learn in deniednav's measurements.
"""

from __future__ import annotations

from typing import Any

Overlay = dict[str, dict[str, Any]]
"""``{"params": {...}, "env": {...}}``: fields of the algorithm's params and of :class:`EnvConfig`."""

_PPO_PAPER_VECTOR = {"learning_rate": 3e-3, "n_steps": 256, "batch_size": 256, "net_arch": (64, 64)}
_PPO_PAPER_LIDAR = {**_PPO_PAPER_VECTOR, "n_steps": 2048}
"""PPO and RecurrentPPO on the Lidar as the paper's runs used them: the reference's evaluation config records
n_steps 2048 with batch 256 for both, and its learning-rate script notes that the PPO "batch size" was raised from
the 256 of the released ``rl_config.yaml``; with 256 PPO collapses into crashing here (docs/fidelity.md)."""
_PPO_PAPER_IMAGE = {"learning_rate": 3e-4, "n_steps": 256, "batch_size": 256, "net_arch": (64, 64)}
_PAPER_IMAGE_ENV = {"image_size": 160}
_CPU_IMAGE_ENV = {"image_size": 64}
_SMOKE_IMAGE_ENV = {"image_size": 32}
_DREAMER_IMAGE_ENV = {"image_size": 64, "goal": "random"}  # the paper's DreamerV3 drove to random goals by camera
_DREAMER_CPU = {"size": "XS", "replay_ratio": 0.1, "batch_size": 8, "sequence_length": 32, "buffer_size": 300_000}
_DREAMER_SMOKE = {
    "size": "XS",
    "n_envs": 2,
    "replay_ratio": 0.25,
    "batch_size": 2,
    "sequence_length": 8,
    "learning_starts": 32,
    "buffer_size": 2000,
    "horizon": 4,
    "sheeprl": (
        "algo.dense_units=16",
        "algo.mlp_layers=1",
        "algo.world_model.encoder.cnn_channels_multiplier=2",
        "algo.world_model.recurrent_model.recurrent_state_size=16",
        "algo.world_model.transition_model.hidden_size=16",
        "algo.world_model.representation_model.hidden_size=16",
        "algo.world_model.discrete_size=4",
        "algo.world_model.stochastic_size=4",
        "algo.world_model.reward_model.bins=15",
        "algo.critic.bins=15",
    ),
}
_SMOKE_PPO = {"n_envs": 4, "n_steps": 32, "batch_size": 64, "n_epochs": 2, "net_arch": (16, 16)}

PRESETS: dict[str, dict[tuple[str, str], Overlay]] = {
    "paper": {
        ("td3", "vector"): {
            "params": {
                "learning_rate": 3e-4,
                "batch_size": 16384,
                "buffer_size": 1_000_000,
                "learning_starts": 5000,
                "tau": 0.005,
                "gamma": 0.99,
                "action_noise_sigma": 0.3,
                "net_arch": (400, 300),
            }
        },
        ("td3", "image"): {
            "env": _PAPER_IMAGE_ENV,
            "params": {
                "learning_rate": 3e-4,
                "batch_size": 256,
                "buffer_size": 1000,
                "learning_starts": 2500,
                "action_noise_sigma": 0.3,
                "net_arch": (400, 300),
            },
        },
        ("ppo", "vector"): {"params": _PPO_PAPER_LIDAR},
        ("ppo", "image"): {"env": _PAPER_IMAGE_ENV, "params": _PPO_PAPER_IMAGE},
        ("recurrent_ppo", "vector"): {"params": {**_PPO_PAPER_LIDAR, "lstm_hidden_size": 256, "n_lstm_layers": 1}},
        ("recurrent_ppo", "image"): {
            "env": _PAPER_IMAGE_ENV,
            "params": {**_PPO_PAPER_IMAGE, "lstm_hidden_size": 256, "n_lstm_layers": 1},
        },
        ("dreamerv3", "vector"): {"params": {}},
        ("dreamerv3", "image"): {"env": _DREAMER_IMAGE_ENV, "params": {}},
    },
    "cpu": {
        ("td3", "vector"): {
            "params": {
                "learning_rate": 1e-3,
                "n_envs": 4,
                "batch_size": 256,
                "buffer_size": 300_000,
                "learning_starts": 5000,
                "train_freq": 1,
                "gradient_steps": 1,
                "action_noise_sigma": 0.2,
                "net_arch": (256, 256),
            }
        },
        ("td3", "image"): {
            "env": _CPU_IMAGE_ENV,
            "params": {  # at lr 3e-4 the actor's tanh saturates by 20k steps
                "learning_rate": 1e-4,
                "n_envs": 4,
                "batch_size": 64,
                "buffer_size": 50_000,
                "learning_starts": 2500,
                "train_freq": 1,
                "gradient_steps": 1,
                "action_noise_sigma": 0.3,
                "net_arch": (256, 256),
            },
        },
        ("ppo", "vector"): {
            "params": {
                "learning_rate": 1e-3,
                "n_envs": 16,
                "n_steps": 128,
                "batch_size": 512,
                "n_epochs": 10,
                "net_arch": (64, 64),
            }
        },
        ("ppo", "image"): {
            "env": _CPU_IMAGE_ENV,
            "params": {
                "learning_rate": 3e-4,
                "n_envs": 16,
                "n_steps": 128,
                "batch_size": 256,
                "n_epochs": 4,
                "net_arch": (64, 64),
            },
        },
        ("recurrent_ppo", "vector"): {
            "params": {
                "learning_rate": 1e-3,
                "n_envs": 16,
                "n_steps": 128,
                "batch_size": 512,
                "n_epochs": 10,
                "net_arch": (64, 64),
                "lstm_hidden_size": 64,
            }
        },
        ("recurrent_ppo", "image"): {
            "env": _CPU_IMAGE_ENV,
            "params": {
                "learning_rate": 3e-4,
                "n_envs": 16,
                "n_steps": 128,
                "batch_size": 256,
                "n_epochs": 4,
                "net_arch": (64, 64),
                "lstm_hidden_size": 128,
            },
        },
        ("dreamerv3", "vector"): {"params": _DREAMER_CPU},
        ("dreamerv3", "image"): {"env": _DREAMER_IMAGE_ENV, "params": _DREAMER_CPU},
    },
    "smoke": {
        ("td3", "vector"): {
            "params": {"n_envs": 4, "batch_size": 32, "buffer_size": 2000, "learning_starts": 64, "net_arch": (16, 16)}
        },
        ("td3", "image"): {
            "env": _SMOKE_IMAGE_ENV,
            "params": {"n_envs": 4, "batch_size": 32, "buffer_size": 2000, "learning_starts": 64, "net_arch": (16, 16)},
        },
        ("ppo", "vector"): {"params": _SMOKE_PPO},
        ("ppo", "image"): {"env": _SMOKE_IMAGE_ENV, "params": _SMOKE_PPO},
        ("recurrent_ppo", "vector"): {"params": {**_SMOKE_PPO, "lstm_hidden_size": 16}},
        ("recurrent_ppo", "image"): {"env": _SMOKE_IMAGE_ENV, "params": {**_SMOKE_PPO, "lstm_hidden_size": 16}},
        ("dreamerv3", "vector"): {"params": _DREAMER_SMOKE},
        ("dreamerv3", "image"): {"env": {**_DREAMER_IMAGE_ENV, **_SMOKE_IMAGE_ENV}, "params": _DREAMER_SMOKE},
    },
}

SMOKE_STEPS = 512
"""The ``smoke`` preset's length: four PPO rollouts of its 4 x 32 steps, past TD3's 64 random steps and
DreamerV3's 32, then the final evaluation; seconds for every algorithm but DreamerV3."""
PAPER_STEPS = 500_000
"""The ``paper`` preset's length: the paper's budget of its clean baselines and its algorithm comparison."""

PRESET_STEPS: dict[str, dict[tuple[str, str], int]] = {
    "paper": {(algo, kind): PAPER_STEPS for algo, kind in PRESETS["paper"]},
    "cpu": {
        ("td3", "vector"): 100_000,  # 98.8 % clean success over 3 seeds (docs/training.md, reference profile)
        ("td3", "image"): 100_000,  # 93 % on the camera, static goal
        ("ppo", "vector"): 500_000,  # its plateau: 94.8 % over 3 seeds
        ("ppo", "image"): 150_000,  # 92 % on the camera, static goal
        ("recurrent_ppo", "vector"): 500_000,  # PPO's
        ("recurrent_ppo", "image"): 150_000,  # 90 % on the camera, static goal
        ("dreamerv3", "vector"): 20_000,  # docs/dreamerv3.md's CPU run, about 10 steps/s once it trains
        ("dreamerv3", "image"): 20_000,
    },
    "smoke": {(algo, kind): SMOKE_STEPS for algo, kind in PRESETS["smoke"]},
}
"""Steps a run of each preset trains when none are given (``--steps``, ``make_train_config(steps=...)``)."""


def _lengths(preset: str) -> str:
    """The default lengths of a preset in words: ``512 steps``, or ``td3 100k, ppo 500k or 150k on images steps``."""
    table = PRESET_STEPS[preset]
    if len(set(table.values())) == 1:
        return f"{next(iter(table.values())):,} steps"
    parts = []
    for algo in dict.fromkeys(a for a, _ in table):
        vector, image = table[(algo, "vector")], table[(algo, "image")]
        parts.append(f"{algo} {vector // 1000}k" + ("" if image == vector else f" or {image // 1000}k on images"))
    return ", ".join(parts) + " steps"


PRESET_NOTES = {
    "paper": "the paper's reference hyper-parameters (PPO's Lidar rollout as in the paper's runs), one environment, "
    f"160 x 160 images, meant for a GPU ({_lengths('paper')} unless --steps)",
    "cpu": "NOT the paper's: batched environments, smaller batches, 64 x 64 images, to train on a CPU "
    f"({_lengths('cpu')} unless --steps)",
    "smoke": "tiny networks and 32 x 32 images, to check a pipeline end to end in seconds; learns nothing "
    f"({_lengths('smoke')} unless --steps)",
}
"""One line per preset, for ``deniednav train --help``."""


def sensor_kind(modality: str) -> str:
    """``vector`` for the Lidar modality, ``image`` for the camera and fusion modalities."""
    return "vector" if modality == "lidar" else "image"


def preset_overlay(preset: str, algo: str, modality: str) -> Overlay:
    """The overlay of a preset for an algorithm and modality, or a ``ValueError`` naming what is allowed."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose one of {sorted(PRESETS)}")
    key = (algo, sensor_kind(modality))
    if key not in PRESETS[preset]:
        known = sorted({a for a, _ in PRESETS[preset]})
        raise ValueError(f"preset {preset!r} has no settings for algorithm {algo!r}; it has {known}")
    return PRESETS[preset][key]


def preset_steps(preset: str, algo: str, modality: str) -> int:
    """How many steps a run of ``algo`` on ``modality`` trains with ``preset`` when no length is given."""
    preset_overlay(preset, algo, modality)  # names the known presets and algorithms
    return PRESET_STEPS[preset][(algo, sensor_kind(modality))]

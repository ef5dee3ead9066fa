"""Named presets: overlays of hyper-parameters (and the image size) per algorithm and sensor kind, as data.

``paper`` is SPEC 5 exactly: the reference's settings, one environment, 160 x 160 images. They were run on a
GPU. ``cpu`` is not the paper's: the same algorithms with batched environments, smaller batches and fewer
gradient steps, and 64 x 64 images, so that a run trains in minutes on a laptop CPU.

Keys are ``(algorithm, sensor kind)``, where the kind is ``vector`` for the Lidar modality and ``image`` for
the camera and fusion modalities (both go through the paper's CNN). Every value is validated against the
algorithm's dataclass in :mod:`deniednav.agents.params` when a config is built.
"""

from __future__ import annotations

from typing import Any

Overlay = dict[str, dict[str, Any]]
"""``{"params": {...}, "env": {...}}``: fields of the algorithm's params and of :class:`EnvConfig`."""

_PPO_PAPER_VECTOR = {"learning_rate": 3e-3, "n_steps": 256, "batch_size": 256, "net_arch": (64, 64)}
_PPO_PAPER_IMAGE = {"learning_rate": 3e-4, "n_steps": 256, "batch_size": 256, "net_arch": (64, 64)}
_PAPER_IMAGE_ENV = {"image_size": 160}
_CPU_IMAGE_ENV = {"image_size": 64}

PRESETS: dict[str, dict[tuple[str, str], Overlay]] = {
    "paper": {
        ("td3", "vector"): {"params": {
            "learning_rate": 3e-4, "batch_size": 16384, "buffer_size": 1_000_000, "learning_starts": 5000,
            "tau": 0.005, "gamma": 0.99, "action_noise_sigma": 0.3, "net_arch": (400, 300)}},
        ("td3", "image"): {"env": _PAPER_IMAGE_ENV, "params": {
            "learning_rate": 3e-4, "batch_size": 256, "buffer_size": 1000, "learning_starts": 2500,
            "action_noise_sigma": 0.3, "net_arch": (400, 300)}},
        ("ppo", "vector"): {"params": _PPO_PAPER_VECTOR},
        ("ppo", "image"): {"env": _PAPER_IMAGE_ENV, "params": _PPO_PAPER_IMAGE},
        ("recurrent_ppo", "vector"): {"params": {**_PPO_PAPER_VECTOR, "lstm_hidden_size": 256, "n_lstm_layers": 1}},
        ("recurrent_ppo", "image"): {"env": _PAPER_IMAGE_ENV, "params": {
            **_PPO_PAPER_IMAGE, "lstm_hidden_size": 256, "n_lstm_layers": 1}},
    },
    "cpu": {
        ("td3", "vector"): {"params": {
            "learning_rate": 1e-3, "n_envs": 4, "batch_size": 256, "buffer_size": 300_000, "learning_starts": 5000,
            "train_freq": 1, "gradient_steps": 1, "action_noise_sigma": 0.2, "net_arch": (256, 256)}},
        ("td3", "image"): {"env": _CPU_IMAGE_ENV, "params": {  # at lr 3e-4 the actor's tanh saturates by 20k steps
            "learning_rate": 1e-4, "n_envs": 4, "batch_size": 64, "buffer_size": 50_000, "learning_starts": 2500,
            "train_freq": 1, "gradient_steps": 1, "action_noise_sigma": 0.3, "net_arch": (256, 256)}},
        ("ppo", "vector"): {"params": {
            "learning_rate": 1e-3, "n_envs": 16, "n_steps": 128, "batch_size": 512, "n_epochs": 10,
            "net_arch": (64, 64)}},
        ("ppo", "image"): {"env": _CPU_IMAGE_ENV, "params": {
            "learning_rate": 3e-4, "n_envs": 16, "n_steps": 128, "batch_size": 256, "n_epochs": 4,
            "net_arch": (64, 64)}},
        ("recurrent_ppo", "vector"): {"params": {
            "learning_rate": 1e-3, "n_envs": 16, "n_steps": 128, "batch_size": 512, "n_epochs": 10,
            "net_arch": (64, 64), "lstm_hidden_size": 64}},
        ("recurrent_ppo", "image"): {"env": _CPU_IMAGE_ENV, "params": {
            "learning_rate": 3e-4, "n_envs": 16, "n_steps": 128, "batch_size": 256, "n_epochs": 4,
            "net_arch": (64, 64), "lstm_hidden_size": 128}},
    },
}  # fmt: skip

PRESET_NOTES = {
    "paper": "SPEC 5 exactly: the reference's hyper-parameters, one environment, 160 x 160 images (meant for a GPU)",
    "cpu": "NOT the paper's: batched environments, smaller batches, 64 x 64 images, to train in minutes on a CPU",
}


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

"""Build the SB3 models of TD3, PPO and RecurrentPPO on any modality, from their typed hyper-parameters and any
further SB3 keywords they hold (``sb3_kwargs``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.vec_env import VecEnv

from deniednav.agents.features import FusionExtractor, PaperCNN
from deniednav.agents.lean import FUSED_ADAM, LeanPPO, LeanTD3
from deniednav.agents.params import (
    SB3_ALGORITHMS,
    AlgoParams,
    PPOParams,
    RecurrentPPOParams,
    SB3Params,
    TD3Params,
    params_class,
)
from deniednav.agents.sb3_kwargs import resolve

POLICIES = {
    "lidar": ("MlpPolicy", "MlpLstmPolicy"),
    "camera": ("CnnPolicy", "CnnLstmPolicy"),
    "fusion": ("MultiInputPolicy", "MultiInputLstmPolicy"),
}
"""SB3's policy name per modality: (feed-forward, recurrent)."""


def algorithm_class(algo: str) -> type[BaseAlgorithm]:
    """The SB3 / sb3-contrib class of an algorithm name: TD3 and PPO are the lean subclasses of
    :mod:`deniednav.agents.lean` (SB3's updates, less overhead; they read and write SB3's model files)."""
    params_class(algo)  # names the known algorithms if this one is not
    if algo not in SB3_ALGORITHMS:
        raise ValueError(f"{algo!r} is not a Stable-Baselines3 algorithm (those are {list(SB3_ALGORITHMS)})")
    if algo == "recurrent_ppo":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    return LeanTD3 if algo == "td3" else LeanPPO


def policy_kwargs(params: SB3Params, modality: str) -> dict[str, Any]:
    """Network shapes and, for images, the paper's CNN as the features extractor; then the policy keywords of
    ``params.sb3_kwargs`` (their ``optimizer_kwargs`` over deniednav's fused Adam)."""
    arch = list(params.net_arch)
    kwargs: dict[str, Any] = {
        "net_arch": {"pi": arch, "qf": arch} if isinstance(params, TD3Params) else {"pi": arch, "vf": arch}
    }
    if modality == "camera":
        kwargs["features_extractor_class"] = PaperCNN
    elif modality == "fusion":
        kwargs["features_extractor_class"] = FusionExtractor
    if isinstance(params, TD3Params):
        kwargs["optimizer_kwargs"] = dict(FUSED_ADAM)
    elif not isinstance(params, RecurrentPPOParams):  # SB3's ActorCriticPolicy default eps, kept
        kwargs["optimizer_kwargs"] = {"eps": 1e-5, **FUSED_ADAM}
    if isinstance(params, RecurrentPPOParams):
        kwargs.update(
            lstm_hidden_size=params.lstm_hidden_size,
            n_lstm_layers=params.n_lstm_layers,
            enable_critic_lstm=params.enable_critic_lstm,
        )
    extra = resolve(params.sb3_kwargs)[1]  # features_extractor_kwargs on the Lidar: refused by TrainConfig
    if "optimizer_kwargs" in extra:
        extra["optimizer_kwargs"] = {**kwargs.get("optimizer_kwargs", {}), **extra["optimizer_kwargs"]}
    return {**kwargs, **extra}


def algorithm_kwargs(params: AlgoParams) -> dict[str, Any]:
    """The constructor arguments of the SB3 class that the hyper-parameters map to one to one, then the
    algorithm keywords of ``params.sb3_kwargs``."""
    if not isinstance(params, SB3Params):
        raise TypeError(f"no SB3 mapping for {type(params).__name__}")
    return {**_typed_kwargs(params), **resolve(params.sb3_kwargs)[0]}


def _typed_kwargs(params: SB3Params) -> dict[str, Any]:
    """The constructor arguments of the typed fields."""
    common = {"learning_rate": params.learning_rate, "gamma": params.gamma, "device": params.device}
    if isinstance(params, PPOParams):
        return {
            **common,
            "n_steps": params.n_steps,
            "batch_size": params.batch_size,
            "n_epochs": params.n_epochs,
            "gae_lambda": params.gae_lambda,
            "clip_range": params.clip_range,
            "ent_coef": params.ent_coef,
            "vf_coef": params.vf_coef,
            "max_grad_norm": params.max_grad_norm,
        }
    if isinstance(params, TD3Params):
        sigma = params.action_noise_sigma
        noise = NormalActionNoise(np.zeros(2), np.full(2, sigma)) if sigma > 0 else None
        return {
            **common,
            "buffer_size": params.buffer_size,
            "learning_starts": params.learning_starts,
            "batch_size": params.batch_size,
            "tau": params.tau,
            "train_freq": params.train_freq,
            "gradient_steps": params.gradient_steps,
            "action_noise": noise,
            "policy_delay": params.policy_delay,
            "target_policy_noise": params.target_policy_noise,
            "target_noise_clip": params.target_noise_clip,
        }
    raise TypeError(f"no SB3 mapping for {type(params).__name__}")


def build_model(
    algo: str, params: AlgoParams, env: VecEnv, modality: str, seed: int, tensorboard_log: str | None = None
) -> BaseAlgorithm:
    """A new, untrained SB3 model of ``algo`` on ``env``."""
    if not isinstance(params, params_class(algo)):
        raise TypeError(f"{algo} needs {params_class(algo).__name__}, got {type(params).__name__}")
    if modality not in POLICIES:
        raise ValueError(f"unknown modality {modality!r}; choose one of {sorted(POLICIES)}")
    policy = POLICIES[modality][algo == "recurrent_ppo"]
    cls = algorithm_class(algo)
    assert isinstance(params, SB3Params)
    return cls(
        policy,
        env,
        policy_kwargs=policy_kwargs(params, modality),
        seed=seed,
        verbose=0,
        tensorboard_log=tensorboard_log,
        **algorithm_kwargs(params),
    )

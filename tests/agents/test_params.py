"""Hyper-parameters: every size and count has an upper bound named in its error; numpy numbers are accepted."""

import numpy as np
import pytest
import yaml

from deniednav.agents.params import DreamerV3Params, PPOParams, RecurrentPPOParams, TD3Params, build_params
from deniednav.validation import plain


@pytest.mark.parametrize(
    ("cls", "values", "message"),
    [
        (TD3Params, {"buffer_size": 10**12}, r"buffer_size must be a positive integer <= 100000000, got 10+"),
        (TD3Params, {"batch_size": 10**9}, r"batch_size must be a positive integer <= 1000000"),
        (TD3Params, {"gradient_steps": 10**9}, r"gradient_steps must be an integer in \[1, 1000000\] or -1"),
        (TD3Params, {"learning_starts": 10**12}, r"learning_starts must be an integer in \[0, 1000000000\]"),
        (TD3Params, {"learning_starts": 2.5}, r"learning_starts must be an integer"),
        (TD3Params, {"n_envs": 10**6}, r"n_envs must be a positive integer <= 10000"),
        (TD3Params, {"net_arch": (10**6,)}, r"net_arch must be 1 to 16 layer widths, each an integer in \[1, 16384\]"),
        (TD3Params, {"net_arch": (8,) * 40}, r"net_arch must be 1 to 16 layer widths"),
        (PPOParams, {"n_steps": 10**9}, r"n_steps must be a positive integer <= 1000000"),
        (PPOParams, {"n_epochs": 10**9}, r"n_epochs must be a positive integer <= 1000000"),
        (RecurrentPPOParams, {"lstm_hidden_size": 10**6}, r"lstm_hidden_size must be a positive integer <= 16384"),
        (RecurrentPPOParams, {"n_lstm_layers": 100}, r"n_lstm_layers must be a positive integer <= 16"),
        (DreamerV3Params, {"buffer_size": 10**12}, r"buffer_size must be a positive integer <= 100000000"),
        (DreamerV3Params, {"sequence_length": 10**6}, r"sequence_length must be a positive integer <= 10000"),
        (DreamerV3Params, {"batch_size": 10**6}, r"batch_size must be a positive integer <= 10000"),
        (DreamerV3Params, {"horizon": 10**6}, r"horizon must be a positive integer <= 10000"),
        (DreamerV3Params, {"replay_ratio": 1e6}, r"replay_ratio must be a positive finite number <= 1000"),
        (PPOParams, {"batch_size": True}, r"batch_size must be a positive integer"),
    ],
)
def test_sizes_and_counts_have_upper_bounds_named_in_the_error(cls, values, message):
    with pytest.raises(ValueError, match=message):
        cls(**values)


def test_numpy_numbers_are_accepted_and_stored_as_python_numbers():
    params = build_params(
        "td3",
        {
            "buffer_size": np.int64(5000),
            "batch_size": np.int32(64),
            "learning_rate": np.float32(0.5),
            "net_arch": [np.int64(32), 16],
        },
    )
    assert (params.buffer_size, params.batch_size, params.net_arch) == (5000, 64, (32, 16))
    assert type(params.buffer_size) is int and type(params.net_arch[0]) is int and type(params.learning_rate) is float
    yaml.safe_dump(vars(params))  # plain data
    assert PPOParams(n_steps=np.int64(128)).n_steps == 128


def test_any_sb3_keyword_goes_to_sb3_kwargs_and_policy_keywords_under_policy_kwargs():
    params = build_params(
        "ppo",
        {
            "batch_size": 32,
            "use_sde": True,
            "sde_sample_freq": 4,
            "target_kl": np.float64(0.01),
            "ortho_init": False,
            "policy_kwargs": {"log_std_init": -1, "activation_fn": "tanh"},
        },
    )
    assert params.batch_size == 32  # a field stays a field
    assert params.sb3_kwargs == {
        "policy_kwargs": {"activation_fn": "tanh", "log_std_init": -1, "ortho_init": False},
        "sde_sample_freq": 4,
        "target_kl": 0.01,
        "use_sde": True,
    }
    assert type(params.sb3_kwargs["target_kl"]) is float
    assert build_params("ppo", yaml.safe_load(yaml.safe_dump(plain(vars(params))))) == params  # plain data
    assert PPOParams().sb3_kwargs == {} and hash(params) == hash(params)


@pytest.mark.parametrize(
    ("algo", "values", "message"),
    [
        ("ppo", {"target_k": 0.01}, r"unknown ppo hyper-parameter 'target_k'; did you mean 'target_kl'\? .*PPO"),
        ("td3", {"use_sde": True}, r"unknown td3 hyper-parameter 'use_sde'\. Allowed are .*stable_baselines3\.TD3"),
        ("ppo", {"seed": 1}, r"seed is set by deniednav: use --seed"),
        ("ppo", {"tensorboard_log": "x"}, r"tensorboard_log is set by deniednav: .*--out"),
        ("ppo", {"policy": "MlpPolicy"}, r"policy is set by deniednav: .*--modality"),
        ("td3", {"action_noise": 0.1}, r"action_noise is set by deniednav: use --hp action_noise_sigma"),
        ("ppo", {"sb3_kwargs": {"learning_rate": 1.0}}, r"learning_rate is a field of PPOParams"),
        ("ppo", {"policy_kwargs": {"net_arch": [8]}}, r"policy_kwargs\.net_arch is a field of PPOParams"),
        ("recurrent_ppo", {"policy_kwargs": {"lstm_hidden_size": 8}}, r"lstm_hidden_size is a field of Recurrent"),
        ("ppo", {"policy_kwargs": {"use_sde": True}}, r"policy_kwargs\.use_sde is not allowed: use --hp use_sde"),
        ("ppo", {"policy_kwargs": {"ortho_int": False}}, r"unknown policy_kwargs keyword 'ortho_int'; did you"),
        ("ppo", {"activation_fn": "torch.nn.Tanh"}, r"activation_fn must name an activation, one of \['elu'"),
        ("ppo", {"policy_kwargs": {"optimizer_class": "Adam"}}, r"optimizer_class is set by deniednav"),
        ("ppo", {"rollout_buffer_class": "RolloutBuffer"}, r"rollout_buffer_class takes a class .*plain data"),
        ("td3", {"replay_buffer_class": "x.Y"}, r"replay_buffer_class takes a class"),
        ("ppo", {"target_kl": "0.01x"}, r"target_kl must be a number or null, got '0.01x'"),
        ("ppo", {"normalize_advantage": 1}, r"normalize_advantage must be true or false, got 1"),
        ("ppo", {"target_kl": float("nan")}, r"target_kl must be a finite number"),
        ("ppo", {"rollout_buffer_kwargs": {"a": object()}}, r"rollout_buffer_kwargs\.a must be plain data"),
        ("td3", {"policy_kwargs": {"optimizer_kwargs": {"lr": 1.0}}}, r"lr is not allowed there: use --lr"),
        ("td3", {"optimizer_kwargs": {"wieght_decay": 1.0}}, r"'wieght_decay'; did you mean 'weight_decay'\?"),
        ("ppo", {"features_extractor_kwargs": {"dim": 3}}, r"unknown .*features_extractor_kwargs keyword 'dim'"),
        ("ppo", {"sb3_kwargs": [("use_sde", True)]}, r"sb3_kwargs must be a mapping"),
        ("dreamerv3", {"use_sde": True}, r"unknown dreamerv3 hyper-parameter\(s\) \['use_sde'\]"),
    ],
)
def test_sb3_keywords_are_checked_against_the_signatures(algo, values, message):
    with pytest.raises(ValueError, match=message):
        build_params(algo, values)


def test_td3_and_recurrent_ppo_take_their_own_keywords():
    td3 = build_params("td3", {"n_critics": 3, "stats_window_size": 10})
    assert td3.sb3_kwargs == {"policy_kwargs": {"n_critics": 3}, "stats_window_size": 10}
    rppo = build_params("recurrent_ppo", {"shared_lstm": True, "enable_critic_lstm": False, "target_kl": 0.02})
    assert rppo.enable_critic_lstm is False  # the field
    assert rppo.sb3_kwargs == {"policy_kwargs": {"shared_lstm": True}, "target_kl": 0.02}

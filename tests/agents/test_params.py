"""Hyper-parameters: every size and count has an upper bound named in its error; numpy numbers are accepted."""

import numpy as np
import pytest
import yaml

from deniednav.agents.params import DreamerV3Params, PPOParams, RecurrentPPOParams, TD3Params, build_params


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

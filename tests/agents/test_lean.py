"""The lean learners make SB3's updates: from the same weights and batches, the same parameters after N updates
(within float tolerance: fused Adam and foreach sums round differently), and files plain SB3 reads."""

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO, TD3
from stable_baselines3.common.logger import configure

from deniednav.agents.builders import algorithm_kwargs, build_model
from deniednav.agents.lean import LEAN_ATTRIBUTES, LeanPPO, LeanTD3, frozen, polyak
from deniednav.agents.model_files import read_model_data
from deniednav.agents.params import build_params
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.envs.config import EnvConfig

CONFIG = EnvConfig(map="empty", goal="random")
ARCH = (32, 32)


def pair(algo: str, values: dict) -> tuple:
    """Plain SB3 and deniednav's model of ``algo``, the plain one with the lean one's initial weights."""
    params = build_params(algo, {"net_arch": ARCH, "n_envs": 2, **values})
    lean = build_model(algo, params, DeniedNavSB3VecEnv(CONFIG, 2), "lidar", seed=3)
    arch = {"pi": list(ARCH), "qf": list(ARCH)} if algo == "td3" else {"pi": list(ARCH), "vf": list(ARCH)}
    cls = TD3 if algo == "td3" else PPO
    plain = cls(
        "MlpPolicy", DeniedNavSB3VecEnv(CONFIG, 2), policy_kwargs={"net_arch": arch}, seed=3, **algorithm_kwargs(params)
    )
    plain.policy.load_state_dict(lean.policy.state_dict())
    for model in (lean, plain):
        model.set_logger(configure(None, []))
    return lean, plain


def assert_same_parameters(lean, plain, rtol=1e-4, atol=1e-6) -> None:
    lean_state, plain_state = lean.policy.state_dict(), plain.policy.state_dict()
    assert lean_state.keys() == plain_state.keys()
    for key, value in plain_state.items():
        np.testing.assert_allclose(lean_state[key].numpy(), value.numpy(), rtol=rtol, atol=atol, err_msg=key)


def fill(buffer, rng: np.random.Generator, n: int = 300) -> None:
    obs_size = buffer.obs_shape[0]
    for _ in range(n):
        obs, next_obs = rng.standard_normal((2, 2, obs_size)).astype(np.float32)
        action = rng.uniform(-1, 1, (2, 2)).astype(np.float32)
        buffer.add(obs, next_obs, action, rng.standard_normal(2), rng.random(2) < 0.1, [{}, {}])


def test_lean_td3_makes_sb3_td3_updates():
    lean, plain = pair("td3", {"batch_size": 64, "buffer_size": 1000, "learning_starts": 0})
    assert isinstance(lean, LeanTD3) and type(plain) is TD3
    for model in (lean, plain):
        fill(model.replay_buffer, np.random.default_rng(5))
    moved = {k: v.clone() for k, v in plain.policy.state_dict().items()}
    for model in (lean, plain):
        np.random.seed(11)  # the replay samples
        th.manual_seed(11)  # the target policy noise
        model.train(gradient_steps=30, batch_size=64)
    assert_same_parameters(lean, plain)
    changed = [k for k, v in plain.policy.state_dict().items() if not th.equal(v, moved[k])]
    assert any(k.startswith("actor.") for k in changed) and any(k.startswith("critic_target.") for k in changed)


def test_lean_ppo_makes_sb3_ppo_updates():
    lean, plain = pair("ppo", {"n_steps": 64, "batch_size": 32, "n_epochs": 3})
    assert isinstance(lean, LeanPPO) and type(plain) is PPO
    for model in (lean, plain):  # one rollout from the same seeded envs, weights and draws, then one train()
        th.manual_seed(11)  # the actions
        np.random.seed(11)  # the minibatches
        model.learn(128)
    assert_same_parameters(lean, plain)
    np.testing.assert_allclose(lean.rollout_buffer.actions, plain.rollout_buffer.actions, rtol=1e-5)


def test_lean_ppo_restores_distribution_checks():
    lean, _ = pair("ppo", {"n_steps": 16, "batch_size": 32, "n_epochs": 1})
    before = th.distributions.Distribution._validate_args
    lean.learn(32)
    assert th.distributions.Distribution._validate_args == before


def test_plain_sb3_loads_a_lean_model(tmp_path):
    lean, plain = pair("td3", {"batch_size": 32, "buffer_size": 100, "learning_starts": 0})
    lean.save(tmp_path / "model.zip")
    plain.save(tmp_path / "plain.zip")
    data = read_model_data(tmp_path / "model.zip")
    assert data.keys() == read_model_data(tmp_path / "plain.zip").keys()  # nothing of the lean class is saved
    assert not set(LEAN_ATTRIBUTES) & data.keys()
    loaded = TD3.load(tmp_path / "model.zip", device="cpu")
    assert type(loaded) is TD3
    obs = np.zeros((1, *lean.observation_space.shape), dtype=np.float32)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], lean.predict(obs, deterministic=True)[0])


def test_polyak_and_frozen():
    sources, targets = [th.ones(3), th.full((2,), 2.0)], [th.zeros(3), th.zeros(2)]
    polyak(sources, targets, 0.25)
    np.testing.assert_allclose(targets[0], 0.25)
    np.testing.assert_allclose(targets[1], 0.5)
    w = th.ones(2, requires_grad=True)
    with frozen([w]):
        assert not w.requires_grad
    assert w.requires_grad
    with pytest.raises(RuntimeError), frozen([w]):  # restored after an error too
        raise RuntimeError
    assert w.requires_grad

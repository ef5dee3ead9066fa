"""``--hp`` takes any keyword of the SB3 algorithm and of its policy: they reach the model, and gSDE trains."""

import pytest
from torch import nn

from deniednav.agents.builders import build_model
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.cli.main import build_parser
from deniednav.cli.train import _new_config
from deniednav.training.backends.sb3_models import load_model
from deniednav.training.config import TrainConfig, make_train_config
from deniednav.training.run_dir import RunDir
from deniednav.training.train import train

PPO_KEYWORDS = {
    "target_kl": 0.01,
    "normalize_advantage": False,
    "sde_sample_freq": 4,
    "use_sde": True,
    "policy_kwargs": {
        "log_std_init": -1,
        "ortho_init": False,
        "activation_fn": "tanh",
        "optimizer_kwargs": {"weight_decay": 1e-5},
    },
}


def _model(config):
    env = DeniedNavSB3VecEnv(config.env, config.params.n_envs)
    try:
        return build_model(config.algo, config.params, env, config.env.modality, config.seed)
    finally:
        env.close()


def test_sb3_keywords_reach_the_ppo_model_and_its_policy(tmp_path):
    config = make_train_config("ppo", "lidar", preset="smoke", params=PPO_KEYWORDS)
    config.save(tmp_path / "config.yaml")
    assert TrainConfig.load(tmp_path / "config.yaml") == config  # config.yaml stays plain data
    model = _model(config)
    assert (model.target_kl, model.normalize_advantage, model.use_sde, model.sde_sample_freq) == (0.01, False, True, 4)
    policy = model.policy
    assert policy.ortho_init is False and policy.activation_fn is nn.Tanh and policy.use_sde
    assert float(policy.log_std.detach().mean()) == pytest.approx(-1.0)
    group = policy.optimizer.param_groups[0]
    assert group["weight_decay"] == 1e-5 and group["fused"] and group["eps"] == 1e-5  # deniednav's Adam kept
    assert any(isinstance(m, nn.Tanh) for m in policy.mlp_extractor.modules())


def test_sb3_keywords_reach_td3_and_recurrent_ppo():
    td3 = _model(make_train_config("td3", "lidar", preset="smoke", params={"n_critics": 3, "activation_fn": "elu"}))
    assert len(td3.policy.critic.q_networks) == 3 and td3.policy.actor.activation_fn is nn.ELU
    rppo = make_train_config(
        "recurrent_ppo",
        "lidar",
        preset="smoke",
        params={"target_kl": 0.02, "shared_lstm": True, "enable_critic_lstm": False},
    )
    model = _model(rppo)
    assert model.target_kl == 0.02 and model.policy.shared_lstm


def test_the_cli_hp_flags_build_the_same_config():
    ns = build_parser().parse_args(
        [
            "train",
            "--algo",
            "ppo",
            "--preset",
            "smoke",
            "--hp",
            "use_sde=true",
            "--hp",
            "target_kl=0.01",
            "--hp",
            "policy_kwargs={log_std_init: -1, ortho_init: false, activation_fn: tanh}",
        ]
    )
    config = _new_config(ns)
    assert config.params.sb3_kwargs == {
        "policy_kwargs": {"activation_fn": "tanh", "log_std_init": -1, "ortho_init": False},
        "target_kl": 0.01,
        "use_sde": True,
    }


def test_ppo_with_gsde_trains_saves_and_reloads(tmp_path):
    params = {"use_sde": True, "sde_sample_freq": 4, "policy_kwargs": {"log_std_init": -1.0}}
    config = make_train_config(
        "ppo",
        "lidar",
        steps=256,
        preset="smoke",
        params=params,
        out=str(tmp_path / "run"),
        eval_every=0,
        checkpoint_every=128,
    )
    run = RunDir(train(config, progress=False))
    assert run.read_state().status == "done" and run.read_state().steps == 256
    model = load_model(config, run.final_model, device="cpu")  # rebuilt from config.yaml, nothing unpickled
    assert model.use_sde and model.sde_sample_freq == 4

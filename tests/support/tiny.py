"""Tiny training configs for the tests: real SB3 classes, budgets of a few hundred steps."""

from deniednav.training.config import make_train_config

TINY_PARAMS = {
    "ppo": {"n_envs": 4, "n_steps": 32, "batch_size": 64, "n_epochs": 2, "net_arch": (16, 16)},
    "recurrent_ppo": {
        "n_envs": 4,
        "n_steps": 32,
        "batch_size": 64,
        "n_epochs": 2,
        "net_arch": (16, 16),
        "lstm_hidden_size": 16,
    },
    "td3": {"n_envs": 4, "batch_size": 32, "buffer_size": 2000, "learning_starts": 64, "net_arch": (16, 16)},
}
TINY_ENV = {"image_size": 32}


def tiny_config(algo="ppo", modality="lidar", steps=256, out="", env=None, **run):
    run.setdefault("checkpoint_every", 128)
    run.setdefault("eval_every", 0)
    run.setdefault("eval_episodes", 4)
    return make_train_config(
        algo,
        modality,
        steps=steps,
        preset="cpu",
        env={**TINY_ENV, **(env or {})},
        params=TINY_PARAMS[algo],
        out=str(out),
        **run,
    )


TINY_SUITE = """
name = "tiny"
[[evaluations]]
name = "main"
zones = [0, 3]
[[studies]]
name = "one"
[[studies.train]]
algos = ["ppo", "td3"]
zones = [0, 3]
steps = 300
[budgets.tiny]
preset = "smoke"
step_scale = 1.0
min_steps = 64
episodes = 4
repeats = 2
checkpoints = 1
evaluations = 0
eval_episodes = 2
"""
"""A suite of four tiny Lidar runs (PPO and TD3, clean and on 3 m zones) and their evaluations, at its own budget."""

"""Training speed: deniednav's lean TD3 and PPO against plain Stable-Baselines3, in one run, on the same env.

    python benchmarks/bench_learners.py                      # TD3 and PPO, cpu preset, Lidar, one thread
    python benchmarks/bench_learners.py --algo td3 --rounds 5 --td3-steps 2000 --ppo-steps 40960

Both models get the same hyper-parameters (the preset's), the same network shapes and the same batched env; the
plain one is ``stable_baselines3.TD3`` / ``PPO`` with SB3's default optimiser settings. TD3 first fills its
replay buffer past ``learning_starts`` (not timed), then the two models train in alternating timed chunks, so
that a busy machine slows both alike; the script prints each chunk's env-steps/s and the median ratio.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import torch as th
from stable_baselines3 import PPO, TD3
from stable_baselines3.common.base_class import BaseAlgorithm

from deniednav.agents.builders import algorithm_kwargs, build_model
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.training.config import make_train_config


def models(algo: str, preset: str, modality: str, seed: int) -> dict[str, BaseAlgorithm]:
    """The plain SB3 model and deniednav's, each on its own env of the preset."""
    config = make_train_config(algo, modality, steps=1, preset=preset, seed=seed)
    params = config.params
    arch = list(params.net_arch)  # type: ignore[union-attr]
    plain_cls = TD3 if algo == "td3" else PPO
    arch_kwargs = {"net_arch": {"pi": arch, "qf": arch} if algo == "td3" else {"pi": arch, "vf": arch}}
    plain_env = DeniedNavSB3VecEnv(config.env, params.n_envs)  # type: ignore[union-attr]
    lean_env = DeniedNavSB3VecEnv(config.env, params.n_envs)  # type: ignore[union-attr]
    plain = plain_cls("MlpPolicy", plain_env, policy_kwargs=arch_kwargs, seed=seed, **algorithm_kwargs(params))
    lean = build_model(algo, params, lean_env, modality, seed)
    return {"sb3": plain, "deniednav": lean}


def timed(model: BaseAlgorithm, steps: int) -> float:
    """Env-steps per second of ``steps`` more training steps."""
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algo", choices=("td3", "ppo", "both"), default="both")
    p.add_argument("--preset", default="cpu")
    p.add_argument("--modality", default="lidar")
    p.add_argument("--rounds", type=int, default=5, help="timed chunks per model")
    p.add_argument("--td3-steps", type=int, default=2000, help="env-steps per TD3 chunk")
    p.add_argument("--ppo-steps", type=int, default=4 * 2048 * 16 // 16, help="env-steps per PPO chunk")
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args()
    th.set_num_threads(a.threads)
    for algo in ("td3", "ppo") if a.algo == "both" else (a.algo,):
        pair = models(algo, a.preset, a.modality, seed=0)
        chunk = a.td3_steps if algo == "td3" else a.ppo_steps
        for model in pair.values():  # TD3: past learning_starts; PPO: one chunk of warm-up
            warm = model.learning_starts + 400 if algo == "td3" else chunk  # type: ignore[attr-defined]
            model.learn(warm)
        rates: dict[str, list[float]] = {name: [] for name in pair}
        for r in range(a.rounds):
            for name, model in pair.items() if r % 2 == 0 else reversed(pair.items()):
                rates[name].append(timed(model, chunk))
            print(f"{algo} round {r + 1}: " + "  ".join(f"{n} {rates[n][-1]:8.0f} env-steps/s" for n in rates))
        med = {name: statistics.median(values) for name, values in rates.items()}
        ratios = [x / y for x, y in zip(rates["deniednav"], rates["sb3"], strict=True)]
        print(
            f"{algo} {a.preset} {a.modality}, {a.threads} thread(s): SB3 {med['sb3']:.0f}, deniednav "
            f"{med['deniednav']:.0f} env-steps/s (medians); ratio {statistics.median(ratios):.2f}x "
            f"(median of {a.rounds} paired chunks)"
        )


if __name__ == "__main__":
    main()

"""Where a training step's milliseconds go: SB3's TD3 and PPO, plain and deniednav's lean ones, by part.

    python benchmarks/profile_learners.py                   # TD3 and PPO, cpu preset, Lidar, one thread
    python benchmarks/profile_learners.py --algo td3 --td3-steps 4000

Each part of a learner (sampling the replay buffer, the forward passes of the actor and critics, the backward
passes, Adam, the target updates, the env, the policy's action in collection, ...) is wrapped in a timer, the
two models train in alternating chunks, and the script prints the milliseconds per TD3 update (one update per
env step of the 4-env batch) or per PPO rollout (2048 env-steps) that each part took. "Rest" is what no timer
covers: the losses' small tensor operations, SB3's loop and bookkeeping. Timers add about a microsecond per
call.
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import stable_baselines3.td3.td3 as sb3_td3
import torch as th
from bench_learners import models
from stable_baselines3.common.base_class import BaseAlgorithm

import deniednav.agents.lean as lean_module

Timings = dict[str, float]


class Timers:
    """Seconds per part, accumulated by wrapped callables; nested parts are subtracted from their parents."""

    def __init__(self) -> None:
        self.seconds: Timings = defaultdict(float)
        self._stack: list[list[float]] = []

    def wrap(self, part: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            self._stack.append([0.0])
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - start
                inner = self._stack.pop()[0]
                self.seconds[part] += elapsed - inner
                if self._stack:
                    self._stack[-1][0] += elapsed

        return timed

    def patch(self, obj: Any, name: str, part: str) -> None:
        setattr(obj, name, self.wrap(part, getattr(obj, name)))


def instrument_td3(model: Any, timers: Timers) -> None:
    timers.patch(model.replay_buffer, "sample", "replay buffer: sample, numpy to torch")
    timers.patch(model.replay_buffer, "add", "replay buffer: add")
    timers.patch(model.actor_target, "forward", "target actor forward")
    timers.patch(model.critic_target, "forward", "target critics forward")
    timers.patch(model.critic, "forward", "critics forward")
    timers.patch(model.critic, "q1_forward", "actor loss: critic 1 forward")
    timers.patch(model.actor, "forward", "actor forward (update and collection)")
    for net, name in ((model.critic, "critics"), (model.actor, "actor")):
        timers.patch(net.optimizer, "step", f"Adam step, {name}")
        timers.patch(net.optimizer, "zero_grad", "zero_grad")
    timers.patch(model.policy, "set_training_mode", "set_training_mode")
    timers.patch(model, "predict", "collection: predict (obs to torch, to numpy)")
    timers.patch(model.env, "step_wait", "env step (batched env + SB3 adapter)")
    timers.patch(model, "_store_transition", "collection: store transition")


def instrument_ppo(model: Any, timers: Timers) -> None:
    timers.patch(model.rollout_buffer, "get", "rollout buffer: minibatches, numpy to torch")
    timers.patch(model.rollout_buffer, "add", "rollout buffer: add")
    timers.patch(model.rollout_buffer, "compute_returns_and_advantage", "returns and advantages (GAE)")
    timers.patch(model.policy, "evaluate_actions", "update: forward, log-prob, entropy")
    timers.patch(model.policy, "forward", "collection: policy forward, sample")
    timers.patch(model.policy.optimizer, "step", "Adam step")
    timers.patch(model.policy.optimizer, "zero_grad", "zero_grad")
    timers.patch(model.env, "step_wait", "env step (batched env + SB3 adapter)")


def profile(model: BaseAlgorithm, timers: Timers, steps: int) -> float:
    """Train ``steps`` more env-steps, the shared functions timed into ``timers`` (the model's parts were
    instrumented once); returns the seconds it took."""
    backward = th.Tensor.backward
    clip = th.nn.utils.clip_grad_norm_
    th.Tensor.backward = timers.wrap("backward passes", backward)  # type: ignore[method-assign]
    th.nn.utils.clip_grad_norm_ = timers.wrap("gradient clipping", clip)
    averages = [(sb3_td3, "polyak_update", sb3_td3.polyak_update), (lean_module, "polyak", lean_module.polyak)]
    for module, name, fn in averages:
        setattr(module, name, timers.wrap("target updates (Polyak)", fn))
    start = time.perf_counter()
    try:
        model.learn(steps, reset_num_timesteps=False)
    finally:
        th.Tensor.backward = backward  # type: ignore[method-assign]
        th.nn.utils.clip_grad_norm_ = clip
        for module, name, fn in averages:
            setattr(module, name, fn)
    return time.perf_counter() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algo", choices=("td3", "ppo", "both"), default="both")
    p.add_argument("--preset", default="cpu")
    p.add_argument("--td3-steps", type=int, default=4000)
    p.add_argument("--ppo-steps", type=int, default=20480)
    p.add_argument("--rounds", type=int, default=4, help="alternating chunks per model")
    a = p.parse_args()
    th.set_num_threads(1)
    for algo in ("td3", "ppo") if a.algo == "both" else (a.algo,):
        pair = models(algo, a.preset, "lidar", seed=0)
        steps = a.td3_steps if algo == "td3" else a.ppo_steps
        for model in pair.values():  # TD3: past learning_starts; PPO: one rollout
            model.learn(model.learning_starts + 400 if algo == "td3" else 2048)  # type: ignore[attr-defined]
        timers = {name: Timers() for name in pair}
        for name, model in pair.items():
            (instrument_td3 if algo == "td3" else instrument_ppo)(model, timers[name])
        totals = dict.fromkeys(pair, 0.0)
        for r in range(a.rounds):  # alternating chunks: a busy machine slows both alike
            for name, model in pair.items() if r % 2 == 0 else reversed(pair.items()):
                totals[name] += profile(model, timers[name], steps // a.rounds)
        results = {name: (dict(timers[name].seconds), totals[name]) for name in pair}
        unit = steps / (4 if algo == "td3" else 2048)  # TD3 updates (one per 4-env step), PPO rollouts
        label = "ms per update" if algo == "td3" else "ms per rollout"
        sb3_parts = results["sb3"][0]
        parts = sorted({k for timings, _ in results.values() for k in timings}, key=lambda k: -sb3_parts.get(k, 0))
        print(f"\n{algo} {a.preset} lidar, one thread: {label}")
        print("| part | SB3 | deniednav |\n|---|---:|---:|")
        for part in parts:
            row = [results[n][0].get(part, 0.0) / unit * 1e3 for n in pair]
            print(f"| {part} | {row[0]:.2f} | {row[1]:.2f} |")
        rest = [(total - sum(t.values())) / unit * 1e3 for t, total in results.values()]
        totals = [total / unit * 1e3 for _, total in results.values()]
        print(f"| rest (losses' small ops, SB3's loop, logging) | {rest[0]:.2f} | {rest[1]:.2f} |")
        print(f"| **total** | **{totals[0]:.2f}** | **{totals[1]:.2f}** |")
        rates = [steps / total for _, total in results.values()]
        print(f"env-steps/s: SB3 {rates[0]:.0f}, deniednav {rates[1]:.0f} (ratio {rates[1] / rates[0]:.2f}x)")


if __name__ == "__main__":
    main()

"""The lean learners: Stable-Baselines3's TD3 and PPO with the same updates and less overhead around them.

On one CPU core most of an update of the ``cpu`` presets' networks is matrix products and their backward
passes (docs/performance.md, ``benchmarks/profile_learners.py``); around them SB3 spends time on a single-tensor
Adam that runs ten tensor operations per parameter, a parameter-by-parameter Polyak average, a walk over every
module to set a training mode that no module here reads, gradients of the critics that the actor loss computes
and the next critic update throws away, and the argument checks of ``torch.distributions`` on every action
distribution. The lean classes remove those and nothing else: the same batches from the same random calls, the
same losses, the same order of updates. The first updates match SB3's within float tolerance
(tests/agents/test_lean.py); what changes is the Adam kernel (``fused=True``, the same algorithm in one pass) and
the rounding order of a few sums.

Models stay SB3 models: the policy classes are SB3's own, so ``TD3.load`` and ``PPO.load`` of plain SB3 read a
lean model's file, and the lean classes read plain SB3 files.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any

import torch as th
import torch.nn.functional as F
from stable_baselines3 import PPO, TD3
from torch import nn

MODE_DEPENDENT = (nn.modules.dropout._DropoutNd, nn.modules.batchnorm._BatchNorm, nn.LayerNorm, nn.GroupNorm)
"""Modules whose output depends on ``train()`` / ``eval()`` (LayerNorm and GroupNorm do not, but a subclass
might; they are kept here so that the check errs on the side of SB3's behaviour)."""

FUSED_ADAM: dict[str, Any] = {"fused": True}
"""``optimizer_kwargs`` of the lean policies: PyTorch's fused Adam, the same update in one kernel per step."""


def reads_training_mode(module: nn.Module) -> bool:
    """Whether any submodule behaves differently in training and evaluation mode (dropout, batch norm)."""
    return any(isinstance(m, MODE_DEPENDENT) for m in module.modules())


def polyak(params: list[th.Tensor], targets: list[th.Tensor], tau: float) -> None:
    """SB3's ``polyak_update`` (``target = (1 - tau) target + tau param``, the same two operations per element) in
    two foreach calls instead of two calls per tensor."""
    if not targets:
        return
    with th.no_grad():
        th._foreach_mul_(targets, 1.0 - tau)
        th._foreach_add_(targets, params, alpha=tau)


@contextmanager
def frozen(params: Iterable[th.Tensor]) -> Iterator[None]:
    """No gradients for ``params`` inside the block (the actor loss needs the critic's input gradient only)."""
    params = [p for p in params if p.requires_grad]
    for p in params:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p in params:
            p.requires_grad_(True)


@contextmanager
def unchecked_distributions() -> Iterator[None]:
    """``torch.distributions`` without argument validation inside the block (restored after it)."""
    before = th.distributions.Distribution._validate_args
    th.distributions.Distribution.set_default_validate_args(False)
    try:
        yield
    finally:
        th.distributions.Distribution.set_default_validate_args(before)


LEAN_ATTRIBUTES = ("_reads_mode", "_critic_params", "_averaged", "_copied")
"""What :class:`LeanTD3` adds to SB3's TD3; never saved."""


class LeanTD3(TD3):
    """SB3's TD3, update for update (the same replay samples, target noise, losses, delays and Polyak averages),
    with foreach Polyak averages, frozen critics under the actor loss, and no walk over the modules per update
    to set a training mode that none of them reads. Build it with :data:`FUSED_ADAM` as the policy's
    ``optimizer_kwargs`` for the fused Adam (:func:`deniednav.agents.builders.policy_kwargs` does)."""

    def _setup_model(self) -> None:
        super()._setup_model()
        self._reads_mode = reads_training_mode(self.policy)
        shared = {id(p) for p in self.actor.parameters()}  # a features extractor the actor shares, if any
        self._critic_params = [p for p in self.critic.parameters() if id(p) not in shared]
        # Loading a model copies into these same tensors. Running statistics are copied (SB3 GH issue #996).
        self._averaged: list[tuple[list[th.Tensor], list[th.Tensor]]] = [
            (list(self.critic.parameters()), list(self.critic_target.parameters())),
            (list(self.actor.parameters()), list(self.actor_target.parameters())),
        ]
        self._copied: list[tuple[list[th.Tensor], list[th.Tensor]]] = [
            (self.critic_batch_norm_stats, self.critic_batch_norm_stats_target),
            (self.actor_batch_norm_stats, self.actor_batch_norm_stats_target),
        ]

    def _excluded_save_params(self) -> list[str]:
        """The lean attributes are rebuilt by :meth:`_setup_model`: a saved file holds what SB3's TD3 saves."""
        return [*super()._excluded_save_params(), *LEAN_ATTRIBUTES]

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        if self._reads_mode:
            self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])
        actor_losses: list[th.Tensor] = []
        critic_losses: list[th.Tensor] = []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            discounts = data.discounts if data.discounts is not None else self.gamma
            with th.no_grad():
                noise = data.actions.clone().normal_(0, self.target_policy_noise)
                noise = noise.clamp(-self.target_noise_clip, self.target_noise_clip)
                next_actions = (self.actor_target(data.next_observations) + noise).clamp(-1, 1)
                next_q = th.cat(self.critic_target(data.next_observations, next_actions), dim=1)
                next_q = th.min(next_q, dim=1, keepdim=True)[0]
                target_q = data.rewards + (1 - data.dones) * discounts * next_q
            current_q = self.critic(data.observations, data.actions)
            critic_loss = sum(F.mse_loss(q, target_q) for q in current_q)
            assert isinstance(critic_loss, th.Tensor)
            critic_losses.append(critic_loss.detach())
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()
            if self._n_updates % self.policy_delay == 0:
                with frozen(self._critic_params):  # SB3 computes these gradients, then zeroes them unused
                    actor_loss = -self.critic.q1_forward(data.observations, self.actor(data.observations)).mean()
                    self.actor.optimizer.zero_grad()
                    actor_loss.backward()
                actor_losses.append(actor_loss.detach())
                self.actor.optimizer.step()
                for sources, targets in self._averaged:
                    polyak(sources, targets, self.tau)
                for sources, targets in self._copied:
                    polyak(sources, targets, 1.0)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if actor_losses:
            self.logger.record("train/actor_loss", float(th.stack(actor_losses).mean()))
        self.logger.record("train/critic_loss", float(th.stack(critic_losses).mean()))


class LeanPPO(PPO):
    """SB3's PPO, update for update, without the argument checks of ``torch.distributions`` on every action
    distribution it builds while it learns. Build it with :data:`FUSED_ADAM` in the policy's
    ``optimizer_kwargs`` (next to SB3's default ``eps=1e-5``) for the fused Adam."""

    def learn(self, *args: Any, **kwargs: Any) -> LeanPPO:
        with unchecked_distributions():
            return super().learn(*args, **kwargs)

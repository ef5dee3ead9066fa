"""Scripted policies with SB3's ``predict``, for tests that need real episodes without training."""

import math

import numpy as np


class TurnToGoal:
    """A Lidar policy: turn towards the goal, slow down near obstacles. Stateless and deterministic."""

    def __init__(self):
        self.calls = 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        theta = obs[:, 1] * 2 * math.pi - math.pi
        front = obs[:, 11:17].min(axis=1) * 10
        v = np.clip((front - 0.4) / 1.0, 0, 1) * np.where(np.abs(theta) < 0.5, 1.0, 0.2)
        return np.stack([v, np.clip(2 * theta, -1, 1)], axis=1), None


class Straight:
    """Drives straight ahead at full speed: another policy on the same episodes."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.tile([1.0, 0.0], (len(obs), 1)), None


class CountStarts:
    """Counts, per environment of the batch, how many episodes started in it."""

    def __init__(self):
        self.starts = None

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        flags = np.asarray(episode_start, dtype=np.int64)
        self.starts = flags if self.starts is None else self.starts + flags
        return np.tile([0.0, 1.0], (len(obs), 1)), None

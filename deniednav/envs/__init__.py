"""The gymnasium environments: the batched VectorEnv, its one-env view, and their registration."""

from deniednav.envs.config import EnvConfig
from deniednav.envs.env import DeniedNavEnv
from deniednav.envs.task import Outcome
from deniednav.envs.vector_env import DeniedNavVectorEnv

__all__ = ["DeniedNavEnv", "DeniedNavVectorEnv", "EnvConfig", "Outcome"]

"""deniednav: a benchmark for deep reinforcement learning navigation when sensors are denied."""

from deniednav.envs import DeniedNavEnv, DeniedNavVectorEnv, EnvConfig, Outcome
from deniednav.envs.registration import ENV_IDS, register_envs
from deniednav.sim.maps import load_map

__version__ = "0.1.0"

register_envs()

__all__ = ["ENV_IDS", "DeniedNavEnv", "DeniedNavVectorEnv", "EnvConfig", "Outcome", "__version__", "load_map"]
